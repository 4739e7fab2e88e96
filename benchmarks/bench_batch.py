"""Batch evaluation against a plain loop of ``simulate``, in one run (python benchmarks/bench_batch.py).

For C-C-C (Table 2 row 10, stiff pulleys, 3 unknowns) and CD~-CD~-C (row 3, flexible, 7 unknowns),
designs with A2 and A4 moved at random: the CPU time of a warm single ``simulate``, and designs per
CPU-second of a ``simulate`` loop, of ``evaluate`` in CasADi's virtual machine and of ``evaluate``
compiled (the compiled functions already cached). Ratios are to the loop, measured in this run.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from tpsopt import load_design, simulate  # noqa: E402
from tpsopt.solvers.batch import evaluate  # noqa: E402


def family(row: str, count: int):
    base = load_design(ROOT / "problems" / "paper" / "table2" / row)
    rng = np.random.default_rng(0)
    a2, a4 = base.pulleys[0].name, next(p.name for p in base.pulleys if p.phalanx == "middle")
    return [base.with_values({f"{a2}.at_mm": rng.uniform(3, 18), f"{a4}.at_mm": rng.uniform(3, 12)})
            for _ in range(count)]


def cpu(fn) -> float:
    t = time.process_time()
    fn()
    return time.process_time() - t


def main(count: int = 2000) -> None:
    for label, row in (("C-C-C", "row10.yaml"), ("CD~-CD~-C", "row03.yaml")):
        designs = family(row, count)
        simulate(designs[0])
        evaluate(designs[:4], compile_code=False)
        evaluate(designs[:4], compile_code=True)  # compile (or load from the cache) before timing
        single = statistics.median(cpu(lambda d=d: simulate(d)) for d in designs[:50]) * 1e3
        loop = 300 / cpu(lambda ds=designs: [simulate(d) for d in ds[:300]])
        vm = count / cpu(lambda ds=designs: evaluate(ds, compile_code=False))
        compiled = count / cpu(lambda ds=designs: evaluate(ds, compile_code=True))
        print(f"{label:10s} warm simulate {single:.2f} ms; designs per CPU-second: loop {loop:.0f}, "
              f"batch VM {vm:.0f} ({vm / loop:.1f}x), batch compiled {compiled:.0f} ({compiled / loop:.1f}x)")


if __name__ == "__main__":
    main()
