"""CLI process time: ``python -m tpsopt simulate`` and ``import tpsopt``, this tree against a baseline.

    python benchmarks/bench_cli.py [--baseline REV] [--repeats 15]

The baseline (default: main before the package was laid out by layer) is checked out in a
temporary git worktree; both trees run the same commands alternately in one run, so the ratio is
measured under the same machine load. Reports the median CPU time (user + system) of the child
process and its wall time.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DESIGN = "problems/paper/table2/row04.yaml"
COMMANDS = {"import tpsopt": ["-c", "import tpsopt"],
            f"simulate {DESIGN}": ["-m", "tpsopt", "simulate", DESIGN]}


def run(tree: Path, args, **env) -> tuple[float, float]:
    """CPU seconds (user + system) and wall seconds of one child Python process in ``tree``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    # (bytecode written and read as a user's install does: with PYTHONDONTWRITEBYTECODE set, a tree
    # whose cached bytecode is stale or missing, a fresh baseline's, compiles every module each run)
    environment = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    subprocess.run([sys.executable, *args], cwd=tree, env={**environment, "PYTHONPATH": str(tree), **env}, check=True,
                   stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime, wall


@contextlib.contextmanager
def worktree(revision: str):
    """A temporary git worktree of ``revision`` (the baseline a benchmark compares against), removed after."""
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp) / "baseline"
        subprocess.run(["git", "worktree", "add", "--detach", str(base), revision], cwd=ROOT, check=True,
                       capture_output=True)
        try:
            yield base
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(base)], cwd=ROOT, check=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default="9eaa817", help="git revision to compare against")
    parser.add_argument("--repeats", type=int, default=15)
    args = parser.parse_args()
    with worktree(args.baseline) as base:
        trees = {"baseline": base, "this tree": ROOT}
        for tree in trees.values():  # warm the file cache, CasADi's shared libraries and the compiled functions
            run(tree, COMMANDS[f"simulate {DESIGN}"], TPSOPT_JIT="1")
        for name, command in COMMANDS.items():
            times = {k: [] for k in trees}
            for _ in range(args.repeats):
                for k, tree in trees.items():
                    times[k].append(run(tree, command))
            cpu = {k: statistics.median(c for c, _ in v) for k, v in times.items()}
            wall = {k: statistics.median(w for _, w in v) for k, v in times.items()}
            print(f"{name}: baseline {cpu['baseline'] * 1e3:.0f} ms CPU ({wall['baseline'] * 1e3:.0f} ms wall), "
                  f"this tree {cpu['this tree'] * 1e3:.0f} ms CPU ({wall['this tree'] * 1e3:.0f} ms wall): "
                  f"ratio {cpu['this tree'] / cpu['baseline']:.2f}")


if __name__ == "__main__":
    main()
