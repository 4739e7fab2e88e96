"""A derivative-free polish on the loading itself, for the designs the program cannot see truly.

Where the best verified design is not a program optimum that the loading agrees with (a least
tension found by loading the design, ``multistart.least_tension``; an equilibrium the loading from
zero does not reach; pulleys that meet across a joint), IPOPT's derivatives describe another
finger than the one the loading verifies. Then a Nelder-Mead search (scipy) moves the free
values from that design, each point judged by the loading from zero: its verified objective if it
meets every limit, else a penalty. For the least tension the tension is not one of the searched
values: each point's objective is the least tension at which its loading meets every limit
(``verification.least_tension_N``). The polished design is verified like every start.
"""

from __future__ import annotations

import math

import numpy as np

from tpsopt.design import requirements as catalogue
from tpsopt.design.errors import ConfigError
from tpsopt.optimize.verification import (
    POLISHED,
    Start,
    least_tension,
    least_tension_N,
    load_and_judge,
    worst_loaded,
)

# Nelder-Mead's budget and stopping rule; the first simplex steps this far (scaled free values).
# Its coefficients adapt to the number of free values (scipy's ``adaptive``, Gao and Han 2012):
# on the child's four (patient-child-least-tension) the standard ones ran past 240 evaluations.
MAX_EVALUATIONS = 240
SIMPLEX_STEP = 0.05
PENALTY = 1e6


def polish(program, best):
    """A Nelder-Mead search on the loading from ``best``'s free values (see the module's
    docstring); the polished start (verified like every start), or None where it found nothing
    better than ``best``'s verified objective."""
    from scipy.optimize import minimize

    problem, space = program.problem, program.space
    objective = problem.objective
    tension = next((v for v in space.variables if v.target == "tension_N"), None)
    least = objective.quantity == "tension_N" and tension is not None
    searched = [v for v in space.variables if not (least and v is tension)]
    held = catalogue.on_pinch(problem.constraints)
    if not searched or held:  # (a held pinch is simulated apart: its points would all be penalties)
        return None
    sign = 1.0 if objective.sense == "minimize" else -1.0
    u_best = np.array([(best.values[v.path] - v.low) / (v.high - v.low) for v in searched])

    def values_of(u):
        return {**best.values, **{v.path: v.low + (v.high - v.low) * float(np.clip(x, 0.0, 1.0))
                                  for v, x in zip(searched, u, strict=True)}}

    def cost(u) -> float:
        try:
            design = space.design(values_of(u))
        except ConfigError:
            return PENALTY
        return _least_tension_cost(program, design, tension) if least else _loaded_cost(program, design, sign)

    start_cost = cost(u_best)
    found = minimize(cost, u_best, method="Nelder-Mead",
                     options={"maxfev": MAX_EVALUATIONS, "xatol": 1e-4, "fatol": 1e-5, "adaptive": True,
                              "initial_simplex": _simplex(u_best)})
    if not found.fun < start_cost - 1e-6 or found.fun >= PENALTY:
        return None
    return _polished_start(program, best, values_of(found.x), least)


def _polished_start(program, best, values: dict, least: bool):
    """The polished design as a verified start (for the least tension: at its least tension to the
    program's tolerance), or None where it does not verify."""
    polished = Start("polished on the loading", dict(best.start_values), status=POLISHED, values=values)
    polished.design = program.space.design(values)
    if not least:
        verified = load_and_judge(program, polished, "found by Nelder-Mead on the loading from zero")
        return polished if verified and polished.is_verified else None
    repaired = least_tension(program, polished)
    if repaired is None:
        return None
    repaired.label, repaired.status = polished.label, POLISHED
    return repaired if repaired.is_verified else None


def _simplex(u):
    """The first simplex: the point, and a step along each free value (inward at an upper bound)."""
    points = [np.array(u, dtype=float)]
    for k in range(len(u)):
        p = np.array(u, dtype=float)
        p[k] += SIMPLEX_STEP if p[k] + SIMPLEX_STEP <= 1.0 else -SIMPLEX_STEP
        points.append(p)
    return np.array(points)


def _least_tension_cost(program, design, tension) -> float:
    """The least tension (N) in the free tension's range at which the design's loading from zero
    meets every limit (to the repair's width, ``TENSION_TOL_N``: the least tension on a coarser
    grid, 2e-4 N before, is a staircase on which Nelder-Mead stopped 0.003 N short), or a penalty
    where none does."""
    limits = {k: v for k, v in program.problem.constraints.items() if k in catalogue.CATALOGUE}
    t = least_tension_N(program.problem, design, program.scenarios, limits, tension.low, tension.high)
    return PENALTY if t is None else t


def _loaded_cost(program, design, sign: float) -> float:
    """The design's verified objective (signed to be minimised), or a penalty if it breaks a limit."""
    metrics = worst_loaded(program, design)
    if metrics is None or catalogue.violations(program.problem.constraints, metrics):
        return PENALTY
    value = metrics["objective"]
    return PENALTY if value is None or not math.isfinite(value) else sign * value
