"""Speed of ``solve`` (run by hand: python benchmarks/bench_solve.py [PROBLEM.yaml ...]).

For each problem (default: every problems/*.yaml): the whole solve (building the program, every
start with its loading verification, the tie-break), the IPOPT iterations and the time per start.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tpsopt.design.problem import load_problem  # noqa: E402
from tpsopt.optimize.multistart import solve  # noqa: E402


def main(paths):
    for path in paths:
        problem = load_problem(path)
        t = time.perf_counter()
        result = solve(problem)
        total = time.perf_counter() - t
        iterations = [s.iterations for s in result.starts if s.iterations]
        print(f"{problem.name:28s} {total:5.2f} s, {len(result.starts)} starts "
              f"({total / len(result.starts) * 1e3:5.1f} ms each, verification included), "
              f"IPOPT iterations per start: median {sorted(iterations)[len(iterations) // 2]}, max {max(iterations)}; "
              f"{result.summary['verified_starts']} verified; {result.summary['status']}")


if __name__ == "__main__":
    main(sys.argv[1:] or sorted((ROOT / "problems").glob("*.yaml")))
