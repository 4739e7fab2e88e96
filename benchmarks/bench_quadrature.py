"""The work integrals of a loading, numpy's path against the compiled one, in one run
(python benchmarks/bench_quadrature.py [--repeats 200]).

For Table 2 row 3 (CD~-CD~-C) and row 10 (C-C-C): what a loading's work column costs
(``tpsopt.solvers.actuation.PathQuadrature`` set up on its recorded states, then the integral of
the FDP's tension over its excursion), on numpy's path and on the compiled function
(``tpsopt.solvers.functions.quadrature_function``, built first: ``TPSOPT_JIT=1``), best of five
rounds of ``--repeats`` each, and whether the two give the same doubles.
"""

from __future__ import annotations

import argparse
import sys
import timeit
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from tpsopt import load_design, simulate  # noqa: E402
from tpsopt.settings import Settings, run_with  # noqa: E402
from tpsopt.solvers.actuation import PathQuadrature  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200)
    repeats = parser.parse_args().repeats
    with run_with(Settings(jit=True)):
        for row in ("row03", "row10"):
            loading = simulate(load_design(ROOT / "problems" / "paper" / "table2" / f"{row}.yaml"))
            control, events = loading.tensions_N, loading.events
            tension = loading.column("tension_FDP_N")
            excursion = loading.column("path_length_FDP_mm")[0] - loading.column("path_length_FDP_mm")

            def work(compiled, control=control, events=events, tension=tension, excursion=excursion):
                return PathQuadrature(control, events, compiled=compiled).integral(tension, excursion)

            times = {c: min(timeit.repeat(lambda c=c: work(c), number=repeats, repeat=5)) / repeats
                     for c in (False, True)}
            same = np.array_equal(work(False), work(True))
            print(f"{row}: the work column {times[True] * 1e3:.3f} ms compiled against {times[False] * 1e3:.3f} ms "
                  f"on numpy's path ({times[True] / times[False]:.2f}x); the same doubles: {same}")


if __name__ == "__main__":
    main()
