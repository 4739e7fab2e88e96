"""Warm single ``simulate``, this tree against a baseline, in one run.

    python benchmarks/bench_warm.py [--baseline REV] [--rounds 3]

Each round runs one child process per tree, alternately (the same machine load for both): it
builds the layout's functions, then times 30 warm ``simulate`` calls of Table 2 row 3
(CD~-CD~-C) and row 10 (C-C-C) and reports the best. Prints each round's best per tree and the
ratio (this tree / baseline). ``TPSOPT_JIT`` passes through (0: the virtual machine).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

from bench_cli import worktree  # the baseline's worktree (benchmarks/ is on the path when run)

ROOT = Path(__file__).resolve().parents[1]
ROWS = ("row03", "row10")
CHILD = """
import json, sys, time
from tpsopt import load_design, simulate
out = {}
for row in sys.argv[1:]:
    design = load_design(f"problems/paper/table2/{row}.yaml")
    for _ in range(3):
        simulate(design)
    times = []
    for _ in range(30):
        t = time.perf_counter(); simulate(design); times.append(time.perf_counter() - t)
    out[row] = min(times)
print(json.dumps(out))
"""


def best(tree: Path) -> dict:
    done = subprocess.run([sys.executable, "-c", CHILD, *ROWS], cwd=tree, env={**os.environ, "PYTHONPATH": str(tree)},
                          check=True, capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="3b5a598", help="git revision to compare against")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    with worktree(args.baseline) as base:
        for k in range(args.rounds):
            theirs, ours = best(base), best(ROOT)
            print(f"round {k + 1}: " + "; ".join(f"{row} {ours[row] * 1e3:.2f} ms against "
                                                 f"{theirs[row] * 1e3:.2f} ms ({ours[row] / theirs[row]:.2f}x)"
                                                 for row in ROWS))


if __name__ == "__main__":
    main()
