"""Trade-off fronts by epsilon-constraint sweeps: ``python -m tpsopt pareto``.

One or two constraint bounds of a problem are swept over a grid. Every point is solved with the
same program as ``solve`` (its bounds are parameters, so it is built once), warm-started from its
neighbour's optimum, falling back to the full multi-start where the warm start does not verify,
and verified by loading from zero. The non-dominated verified points form the front.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from tpsopt.design.problem import Problem
from tpsopt.optimize.multistart import Start, best_verified, grid_starts, multistart, verified_metrics, verify_start
from tpsopt.optimize.program import Program
from tpsopt.optimize.space import DesignSpace
from tpsopt.solvers.loading import simulate

# Which verified quantity each swept bound limits, and whether less of it is better.
BOUND_QUANTITY = {"bowstringing_mm_max": ("bowstringing_mm", True),
                  "pulley_stress_MPa_max": ("pulley_stress_MPa", True),
                  "rof_deg_min": ("rof_deg", False), "tension_N_max": ("tension_N", True)}
OBJECTIVE_QUANTITY = {"rof": "rof_deg", "tension": "tension_N", "bowstringing": "bowstringing_mm",
                      "pulley_stress": "pulley_stress_MPa"}


@dataclass
class ParetoResult:
    problem: Problem
    vary: dict
    table: object  # pandas DataFrame
    points: list
    grid: object  # pandas DataFrame
    seconds: float


def sweep_values(vary: dict) -> list[dict]:
    """Bound combinations in serpentine order, so each point's neighbour is the one before it."""
    # rounded to 12 significant digits, so that 0.1 steps read 0.3, not 0.30000000000000004
    axes = [(key, [float(f"{v:.12g}") for v in np.linspace(first, last, n)]) for key, (first, last, n) in vary.items()]
    if len(axes) == 1:
        key, values = axes[0]
        return [{key: float(v)} for v in values]
    (k1, v1), (k2, v2) = axes
    out = []
    for i, a in enumerate(v1):
        for b in (v2 if i % 2 == 0 else v2[::-1]):
            out.append({k1: float(a), k2: float(b)})
    return out


def _metrics(start: Start) -> dict:
    return {**start.verified, "tension_N": start.design.loading.tension_N} if start.design else {}


def dominates(a: dict, b: dict, senses: dict) -> bool:
    """Whether point a is at least as good as b in every quantity and better in one."""
    better = False
    for q, less in senses.items():
        x, y = (a[q], b[q]) if less else (-a[q], -b[q])
        if x > y + 1e-9:
            return False
        better |= x < y - 1e-9
    return better


def non_dominated(metrics: list[dict], senses: dict) -> list[bool]:
    return [not any(dominates(o, m, senses) for o in metrics if o is not m) for m in metrics]


def pareto(problem: Problem, vary: dict, progress=None) -> ParetoResult:
    """Trade-off fronts by epsilon-constraint sweeps of one or two constraint bounds.

    Parameters
    ----------
    problem : Problem
    vary : dict
        ``{bound: (first, last, points)}``, bounds such as ``bowstringing_mm_max`` in their units.
    progress : callable, optional
        ``progress(i, n, point)``, called after each point.

    Returns
    -------
    ParetoResult
        ``table`` (a DataFrame, one row per point: bounds, status, verified values, non-dominated
        flag, design values), the points' starts and the P/C/D ``grid`` for comparison.
    """
    import pandas as pd

    t0 = time.perf_counter()
    program = Program(problem, extra_bounds=tuple(vary))
    points, previous = [], None
    combos = sweep_values(vary)
    for i, bounds in enumerate(combos):
        start = None
        if previous is not None:
            start = Start("warm start", dict(previous.values))
            w, status, iterations = program.solve(previous.solution, bounds)
            verify_start(program, start, w, status, iterations, bounds)
        if start is None or not start.is_verified:
            starts = multistart(program, bounds)
            best = best_verified(problem, starts)
            start = best or (start if start is not None else starts[0])
            if best is not None:
                start.label = f"multi-start ({start.label})"
        if start.is_verified:
            previous = start
        points.append((bounds, start))
        if progress:
            progress(i + 1, len(combos), start)
    objective = OBJECTIVE_QUANTITY[problem.objective[1]]
    senses = {objective: problem.objective[0] == "minimize"}
    senses.update({BOUND_QUANTITY[k][0]: BOUND_QUANTITY[k][1] for k in vary})
    verified = [(b, s) for b, s in points if s.is_verified]
    keep = non_dominated([_metrics(s) for _, s in verified], senses)
    kept = {id(s): k for (_, s), k in zip(verified, keep, strict=True)}
    rows = []
    for bounds, s in points:
        row = {**{f"bound_{k}": v for k, v in bounds.items()}, "status": s.status, "start": s.label,
               "verified": s.is_verified, "non_dominated": bool(kept.get(id(s), False)),
               f"objective_{objective}": s.verified.get("objective"), "program_objective": s.objective,
               "iterations": s.iterations, "note": s.note}
        row.update({f"verified_{k}": v for k, v in _metrics(s).items() if k != "objective"})
        row.update({f"design_{k}": v for k, v in s.design_values.items()})
        rows.append(row)
    return ParetoResult(problem, vary, pd.DataFrame(rows), points, grid_designs(problem), time.perf_counter() - t0)


def grid_designs(problem: Problem):
    """The paper's P/C/D grid of the problem's coded positions, each loaded from zero (for comparison),
    as a DataFrame."""
    import pandas as pd

    rows, space = [], DesignSpace(problem)
    for combo in grid_starts(problem):
        design = space.design(combo)
        m = verified_metrics(problem, simulate(design))
        rows.append({"design": "-".join(combo.values()), **m, "tension_N": design.loading.tension_N})
    return pd.DataFrame(rows)

