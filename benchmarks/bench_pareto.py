"""Speed of ``pareto`` (run by hand: python benchmarks/bench_pareto.py): a 15-point front of
problems/orthosis.yaml over bowstringing_mm_max = 7..14 mm, every point verified by loading."""

from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tpsopt.design.problem import load_problem  # noqa: E402
from tpsopt.optimize.pareto import pareto  # noqa: E402


def main():
    problem = load_problem(ROOT / "problems" / "orthosis.yaml")
    t = time.perf_counter()
    result = pareto(problem, {"bowstringing_mm_max": (7.0, 14.0, 15)})
    total = time.perf_counter() - t
    table = result.table
    print(f"15-point front of orthosis: {total:.2f} s ({total / 15 * 1e3:.0f} ms per point, P/C/D grid "
          f"comparison included), {int(table['verified'].sum())} verified, {int(table['non_dominated'].sum())} "
          f"non-dominated; warm starts used at {int((table['start'] == 'warm start').sum())} points")


if __name__ == "__main__":
    main()
