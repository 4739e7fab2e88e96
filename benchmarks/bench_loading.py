"""Speed of the loading simulation (run by hand: python benchmarks/bench_loading.py).

Measures, plotting excluded (with TPSOPT_JIT=1 the "cold" first call includes compiling the
layout's functions, or loading them from the disk cache when an earlier run compiled them):
- one 200-step loading of CD~-CD~-C (Table 2 row 4) and of C-C-C (row 10), warm (CasADi functions
  already built for the layout) and cold (first call, building them);
- all 28 Table 2 rows together, cold and warm.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tpsopt import load_design, simulate  # noqa: E402
from tpsopt.solvers.functions import clear_caches  # noqa: E402


def best_of(fn, repeat=30):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times), sorted(times)[len(times) // 2]


def main():
    for jit in ("0", "1"):
        os.environ["TPSOPT_JIT"] = jit
        clear_caches()
        print("-- compiled, from the disk cache (TPSOPT_JIT=1)" if jit == "1" else "-- CasADi virtual machine")
        run()


def run():
    rows = sorted((ROOT / "problems" / "paper" / "table2").glob("row*.yaml"))
    designs = [load_design(p) for p in rows]
    for label, name in (("CD~-CD~-C (row 4)", "row04.yaml"), ("C-C-C (row 10)", "row10.yaml")):
        design = load_design(ROOT / "problems" / "paper" / "table2" / name)
        clear_caches()
        t = time.perf_counter()
        simulate(design)
        cold = time.perf_counter() - t
        best, median = best_of(lambda d=design: simulate(d))
        print(f"{label:20s} 200 steps: warm best {best * 1e3:6.2f} ms, median {median * 1e3:6.2f} ms; "
              f"cold {cold * 1e3:6.1f} ms")
    clear_caches()
    t = time.perf_counter()
    for d in designs:
        simulate(d, at=[5.0, d.loading.tension_N])
    cold = time.perf_counter() - t
    best, median = best_of(lambda: [simulate(d, at=[5.0, d.loading.tension_N]) for d in designs], repeat=5)
    print(f"all {len(designs)} Table 2 rows: cold {cold:.3f} s, warm best {best:.3f} s, median {median:.3f} s")


if __name__ == "__main__":
    main()
