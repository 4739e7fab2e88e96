"""Speed of ``solve`` (run by hand).

    python benchmarks/bench_solve.py [PROBLEM.yaml ...]
    python benchmarks/bench_solve.py --baseline REV [--repeats 3] [--first] [PROBLEM.yaml ...]

For each problem (default: every problems/*.yaml): the whole solve (building the program, every
start with its loading verification, the tie-break), the IPOPT iterations and the time per start.
With ``--baseline``: this tree against a git revision, in one run: per problem a child process
of each tree, alternately, solves it once with its functions compiled (``TPSOPT_JIT=1``, as any
run after a layout's first finds them) and then ``--repeats`` times; the best of each and the
ratio (this tree / baseline). With ``--first``: a process's first solve instead, as a command runs
it (its functions in the disk cache from a run before, nothing made in the process yet): per problem
``--repeats`` fresh child processes of each tree, alternately, each timing its one solve (wall and
CPU); the best of each.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

CHILD = """
import json, os, sys, time
from tpsopt.design.problem import load_problem
from tpsopt.optimize.multistart import solve
problem = load_problem(sys.argv[1])
os.environ["TPSOPT_JIT"] = "1"
solve(problem)
os.environ.pop("TPSOPT_JIT")
times = []
for _ in range(int(sys.argv[2])):
    t = time.perf_counter(); result = solve(problem); times.append(time.perf_counter() - t)
print(json.dumps({"seconds": min(times), "objective": result.summary["objective"]["value"]}))
"""


def report(paths) -> None:
    from tpsopt.design.problem import load_problem
    from tpsopt.optimize.multistart import solve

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


FIRST = """
import json, sys, time
from tpsopt.design.problem import load_problem
from tpsopt.optimize.multistart import solve
problem = load_problem(sys.argv[1])
t, c = time.perf_counter(), time.process_time()
result = solve(problem)
print(json.dumps({"seconds": time.perf_counter() - t, "cpu": time.process_time() - c,
                  "objective": result.summary["objective"]["value"]}))
"""


def timed(tree: Path, path: Path, repeats: int, code: str = CHILD, jit: str | None = None) -> dict:
    env = {**os.environ, "PYTHONPATH": str(tree), **({"TPSOPT_JIT": jit} if jit else {})}
    done = subprocess.run([sys.executable, "-c", code, str(path.resolve()), str(repeats)], cwd=tree,
                          env=env, check=True, capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def first_solves(base: Path, path: Path, repeats: int) -> tuple[dict, dict]:
    """The best of ``repeats`` first solves in fresh processes of each tree, alternately, after one
    of each that compiles what the cache lacks."""
    for tree in (base, ROOT):
        timed(tree, path, 1, FIRST, jit="1")
    runs = {base: [], ROOT: []}
    for _ in range(repeats):
        for tree in (base, ROOT):
            runs[tree].append(timed(tree, path, 1, FIRST))
    best = {tree: min(r, key=lambda x: x["seconds"]) for tree, r in runs.items()}
    for tree, r in runs.items():
        best[tree]["cpu"] = min(x["cpu"] for x in r)
    return best[base], best[ROOT]


def against(baseline: str, paths, repeats: int, first: bool = False) -> None:
    from bench_cli import worktree  # benchmarks/ is on the path when run

    with worktree(baseline) as base:
        for path in paths:
            if first:
                theirs, ours = first_solves(base, path, repeats)
                print(f"{path.stem:28s} first solve {ours['seconds']:6.2f} s wall, {ours['cpu']:6.2f} s CPU against "
                      f"{theirs['seconds']:6.2f} s, {theirs['cpu']:6.2f} s ({ours['cpu'] / theirs['cpu']:.2f}x CPU); "
                      f"objective {ours['objective']:.6g} against {theirs['objective']:.6g}", flush=True)
                continue
            theirs, ours = timed(base, path, repeats), timed(ROOT, path, repeats)
            print(f"{path.stem:28s} {ours['seconds']:6.2f} s against {theirs['seconds']:6.2f} s "
                  f"({ours['seconds'] / theirs['seconds']:.2f}x); objective {ours['objective']:.6g} against "
                  f"{theirs['objective']:.6g}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("problems", nargs="*", type=Path)
    parser.add_argument("--baseline", help="git revision to compare against")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--first", action="store_true", help="a process's first solve (with --baseline)")
    args = parser.parse_args()
    paths = args.problems or sorted((ROOT / "problems").glob("*.yaml"))
    if args.baseline:
        against(args.baseline, paths, args.repeats, args.first)
    else:
        report(paths)


if __name__ == "__main__":
    main()
