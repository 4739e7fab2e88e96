"""Trade-off fronts by epsilon-constraint sweeps: ``python -m tpsopt pareto``.

One or two constraint bounds of a problem are swept over a grid. Every point is solved with the
same program as ``solve`` (its bounds are parameters, so it is built once), started from its
neighbour's optimum and from the best distinct designs of one screened Sobol sample (loaded
once, ranked per point), falling back to the full multi-start where none verifies, and verified
by loading from zero. Then the sweep is repaired and refined:

- a point that another verified point's design beats while meeting its bounds (a front that is
  not monotone, or a dominated point) is re-solved from that optimum, and takes it if the
  re-solve does not reach it;
- where a bound has stopped binding, the bounded quantity is minimised among designs that tie on
  the objective, and a point is added at that least value: the knee where the front bends.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from tpsopt.design import requirements as catalogue
from tpsopt.design.errors import ConfigError
from tpsopt.design.problem import Problem, vary_for
from tpsopt.design.requirements import ACTIVE, margin, meets, violations
from tpsopt.optimize import screen as screening
from tpsopt.optimize.multistart import best_verified, grid_starts, multistart, run_start, verify_start
from tpsopt.optimize.program import Program
from tpsopt.optimize.space import DesignSpace
from tpsopt.optimize.verification import Start, verified_metrics
from tpsopt.solvers.loading import simulate


def least_objective(key: str) -> str | None:
    """The objective (``bowstringing``, ``pulley_stress``) the program can minimise among ties
    (``Program.solve_tie_break``) for a bound's quantity, or None."""
    quantity = catalogue.requirement(key).quantity
    return next((o.name for o in catalogue.OBJECTIVES.values() if o.least and o.quantity == quantity), None)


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


def dominates(a: dict, b: dict, senses: dict, tolerances: dict | None = None) -> bool:
    """Whether point a is at least as good as b in every quantity and better in one, each by
    more than its tolerance (default 1e-9): values closer than that are equal."""
    better_somewhere = False
    for q, less in senses.items():
        tol = (tolerances or {}).get(q, 1e-9)
        x, y = (a[q], b[q]) if less else (-a[q], -b[q])
        if x > y + tol:
            return False
        better_somewhere |= x < y - tol
    return better_somewhere


def non_dominated(metrics: list[dict], senses: dict, tolerances: dict | None = None) -> list[bool]:
    return [not any(dominates(o, m, senses, tolerances) for o in metrics if o is not m) for m in metrics]


def front_tolerances(problem: Problem) -> dict:
    """Equal on a front: every quantity within its tie tolerance (0.01 deg, 1e-3 N, mm, MPa)."""
    return {o.quantity: o.tie for o in catalogue.OBJECTIVES.values()}


def _warm(program: Program, start: Start, bounds: dict, label: str) -> Start:
    """A point solved from another point's optimum."""
    warm = Start(label, dict(start.values))
    w, status, iterations = program.solve(start.solution, bounds)
    verify_start(program, warm, w, status, iterations, bounds)
    return warm


def solve_point(program: Program, bounds: dict, neighbours: list, sample) -> Start:
    """One point: from its neighbours' optima and the screened sample's best distinct designs,
    then the full multi-start if none of those verifies."""
    problem = program.problem
    tried = [_warm(program, n, bounds, f"warm start ({label})") for label, n in neighbours]
    for k, c in enumerate(sample.screen(bounds).starts[: screening.FEASIBLE_STARTS]):
        start = Start(f"screen {k + 1}", dict(c.values), start_design=c.design)
        run_start(program, start, bounds)
        tried.append(start)
    best = best_verified(problem, tried)
    if best is None:
        starts = multistart(program, bounds)
        best = best_verified(problem, starts)
        if best is not None:
            best.label = f"multi-start ({best.label})"
    return best or (tried[0] if tried else Start("no start", {}))


def _meets_bounds(problem: Problem, start: Start, bounds: dict) -> bool:
    # a verified start has passed the problem's spec requirements already; only the bounds vary
    return start.is_verified and not violations({**problem.constraints, **bounds}, start.verified)


def repair(program: Program, points: list) -> int:
    """Re-solve each point that another point's verified design beats while meeting its bounds,
    from that design's optimum; take that design itself if the re-solve falls short. Returns
    the number of points changed."""
    problem = program.problem
    objective, tie = problem.objective, problem.objective.tie
    changed = 0
    for i, (bounds, start) in enumerate(points):
        rivals = [(j, s) for j, (_, s) in enumerate(points) if j != i and s.is_verified
                  and (not start.is_verified or objective.better(s.verified["objective"], start.verified["objective"]))
                  and (not start.is_verified or abs(s.verified["objective"] - start.verified["objective"]) > tie)
                  and _meets_bounds(problem, s, bounds)]
        if not rivals:
            continue
        j, rival = max(rivals, key=lambda r: r[1].verified["objective"] * (1 if objective.sense == "maximize" else -1))
        again = _warm(program, rival, bounds, f"re-solved from point {j + 1}")
        slack = tie if objective.sense == "maximize" else -tie
        if again.is_verified and not objective.better(rival.verified["objective"] - slack, again.verified["objective"]):
            points[i][1] = again
        else:
            points[i][1] = _adopted(rival, j)
        changed += 1
    return changed


def _adopted(start: Start, j: int) -> Start:
    """A copy of another point's verified optimum, which meets this point's bounds too."""
    copy = Start(f"point {j + 1}'s optimum (it meets these bounds)", dict(start.start_values))
    copy.__dict__.update({k: v for k, v in start.__dict__.items() if k not in ("label", "start_values")})
    return copy


def least_other(program: Program, bounds: dict, start: Start, key: str) -> Start:
    """Where the bound ``key`` does not bind, the design with the least of its quantity among
    those within the tie tolerance of the objective (``start`` if none verifies)."""
    quantity, least = catalogue.requirement(key).quantity, least_objective(key)
    if least is None or not start.is_verified:
        return start
    if bounds[key] - start.verified[quantity] <= ACTIVE * max(abs(bounds[key]), 1.0):
        return start  # the bound binds: the point is on the front's rising part
    problem = program.problem
    tie = problem.objective.tie
    value = start.verified["objective"]
    # a tenth of the tie: the front's points keep their objective while the quantity falls
    aim = value - tie / 10 if problem.objective.sense == "maximize" else value + tie / 10
    w, status, iterations = program.solve_tie_break(start.solution, aim, bounds, least=least)
    least = Start(f"{start.label}, least {quantity} among ties", dict(start.values))
    verify_start(program, least, w, status, iterations, bounds)
    if least.is_verified and abs(least.verified["objective"] - value) <= tie \
            and least.verified[quantity] < start.verified[quantity] - 1e-6:
        return least
    return start


def _knees(program: Program, points: list, key: str) -> list:
    """Points added where the front bends: at the least bounded quantity reached by a point
    whose bound does not bind, solved from that point's design."""
    quantity, upper = catalogue.requirement(key).quantity, catalogue.requirement(key).upper
    added = []
    for bounds, start in points:
        if not start.is_verified:
            continue
        value = start.verified[quantity]
        if margin(value, bounds[key], upper) <= ACTIVE * max(abs(bounds[key]), 1.0):
            continue
        knee = float(f"{value:.6g}")
        if not meets(value, knee, upper):
            knee = value
        if any(abs(b[key] - knee) <= 1e-4 * max(abs(knee), 1.0) for b, _ in points + added):
            continue
        point = {**bounds, key: knee}
        added.append((point, _warm(program, start, point, f"knee (from the point at {bounds[key]:g})")))
    return [[b, s] for b, s in added]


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
        ``table`` (a DataFrame, one row per point in order of the bounds: bounds, status, start,
        verified values, non-dominated flag, design values), the points' starts and the P/C/D
        ``grid`` for comparison.
    """
    if not isinstance(problem, Problem):
        raise ConfigError("problem", f"must be a Problem (tpsopt.load_problem); got {type(problem).__name__}")
    t0 = time.perf_counter()
    vary = vary_for(problem, vary)  # checked as a file's pareto.vary (ConfigError naming the key)
    program = Program(problem, extra_bounds=tuple(vary))
    sample = screening.load_sample(program.space, program.scenarios)
    combos = sweep_values(vary)
    points, previous = [], None
    for i, bounds in enumerate(combos):
        neighbours = [(f"point {i}", previous)] if previous is not None else []
        start = solve_point(program, bounds, neighbours, sample)
        if start.is_verified:
            previous = start
        points.append([bounds, start])
        if progress:
            progress(i + 1, len(combos), start)
    repair(program, points)
    if len(vary) == 1:
        (key,) = vary
        for point in points:
            point[1] = least_other(program, point[0], point[1], key)
        points += _knees(program, points, key)
        points.sort(key=lambda p: p[0][key])
        repair(program, points)
    return ParetoResult(problem, vary, _table(problem, vary, points), points, grid_designs(problem),
                        time.perf_counter() - t0)


def _table(problem: Problem, vary: dict, points: list):
    import pandas as pd

    objective = problem.objective.quantity
    senses = {objective: problem.objective.sense == "minimize"}
    senses.update({catalogue.requirement(k).quantity: catalogue.requirement(k).upper for k in vary})
    verified = [(b, s) for b, s in points if s.is_verified]
    keep = non_dominated([_metrics(s) for _, s in verified], senses, front_tolerances(problem))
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
    return pd.DataFrame(rows)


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

