"""A stroke-controlled loading against the tension-controlled one of the same design, in one run
(python benchmarks/bench_stroke.py).

Table 2 row 10 (C-C-C) and row 3 (CD~-CD~-C), 200 steps each, warm (every function built): the
tension-controlled loading to 8 N, and the stroke-controlled loading to the stroke it reached
there (the same states). The CPU time of each is the median of 41 runs, the two interleaved;
the ratio is measured in this run. The issue's aim: stroke control at most 1.5 times tension control.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tpsopt import load_design  # noqa: E402
from tpsopt.solvers.loading import simulate  # noqa: E402
from tpsopt.solvers.stroke import simulate_stroke  # noqa: E402


def cpu_ms(a, b, repeats: int = 41) -> tuple[float, float]:
    """Median CPU ms of ``a`` and of ``b``, their runs interleaved (a load that comes and goes
    falls on both alike)."""
    a(), b()  # warm: build and cache every function first
    times = ([], [])
    for _ in range(repeats):
        for fn, out in zip((a, b), times, strict=True):
            start = time.process_time()
            fn()
            out.append(time.process_time() - start)
    return 1000 * statistics.median(times[0]), 1000 * statistics.median(times[1])


def main() -> None:
    print("| design | tension-controlled (ms) | stroke-controlled (ms) | ratio |")
    print("|---|---|---|---|")
    for row, label in (("row10.yaml", "C-C-C"), ("row03.yaml", "CD~-CD~-C")):
        design = load_design(ROOT / "problems" / "paper" / "table2" / row)
        stroke = simulate(design).summary["stroke_mm"]
        by_tension, by_stroke = cpu_ms(lambda d=design: simulate(d), lambda d=design, s=stroke: simulate_stroke(d, s))
        print(f"| {label} | {by_tension:.1f} | {by_stroke:.1f} | {by_stroke / by_tension:.2f} |")


if __name__ == "__main__":
    main()
