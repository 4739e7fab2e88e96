"""Speed of the FEM (run by hand: python benchmarks/bench_fem.py): one loading of the validation
prototype (FDP) with 20 elements per flexure, to 2 N in 40 steps; building the CasADi residual and
tangent is timed apart from the Newton-Raphson loading. In the same run, the loading with the
dense numpy solve of the tangent that ``fem`` used before (BLAS threads as the machine sets them)."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tpsopt import load_design  # noqa: E402
from tpsopt.solvers import fem  # noqa: E402
from tpsopt.solvers.fem import finger_mesh, newton_loading, tendon_length  # noqa: E402


def dense_solve(k, r):
    return np.linalg.solve(np.asarray(k.full()), -r)


def main():
    design = load_design(ROOT / "problems" / "validation" / "prototype-fdp.yaml")
    t0 = time.perf_counter()
    mesh = finger_mesh(design, 20)
    frame = mesh.frame

    def external(load):
        return -ca.gradient(load * tendon_length(mesh, "FDP", frame.u), frame.u)

    residual, tangent = frame.functions(external)
    t1 = time.perf_counter()
    states, log = newton_loading(frame, residual, tangent, list(np.linspace(0, 2.0, 41)[1:]))
    t2 = time.perf_counter()
    iterations = sum(s["iterations"] for s in log.steps)
    print(f"FEM, {len(frame.nodes)} nodes ({3 * len(frame.nodes) - 3} DOFs), 20 elements per flexure: build "
          f"{t1 - t0:.2f} s, loading to 2 N in 40 steps {t2 - t1:.2f} s ({iterations} Newton iterations, "
          f"{sum(s['cut'] for s in log.steps)} cut steps)")
    sparse_solve, fem._solve = fem._solve, dense_solve
    t3 = time.perf_counter()
    newton_loading(frame, residual, tangent, list(np.linspace(0, 2.0, 41)[1:]))
    t4 = time.perf_counter()
    fem._solve = sparse_solve
    print(f"  the same loading with a dense numpy solve: {t4 - t3:.2f} s (sparse / dense {(t2 - t1) / (t4 - t3):.2f})")


if __name__ == "__main__":
    main()
