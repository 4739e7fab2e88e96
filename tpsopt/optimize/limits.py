"""When a value meets a limit: one rule for ``solve``'s verification, ``check`` and ``pareto``.

A value meets its limit when it is on the right side of it or past it by at most
``LIMIT_TOLERANCE`` of the limit (1e-7: 0.9 nm of a 9 mm limit, 3e-5 deg of full flexion; far
below anything a designer can make, and above the 1e-8 by which the program's complementarity
relaxation and the loading from zero differ). The program aims ``BACKOFF`` (1e-6 of the limit)
inside each limit (but never past full flexion), so the verified value of a solved design meets
the limit it was solved for, and ``check`` of that design against the same limits passes.
"""

from __future__ import annotations

LIMIT_TOLERANCE = 1e-7
BACKOFF = 1e-6
# The verified quantity each constraint bound limits, and whether it is an upper limit.
BOUND_QUANTITY = {"bowstringing_mm_max": ("bowstringing_mm", True),
                  "pulley_stress_MPa_max": ("pulley_stress_MPa", True),
                  "rof_deg_min": ("rof_deg", False), "tension_N_max": ("tension_N", True),
                  "release_extends_N_min": ("release_extends_N", False),
                  "residual_flexion_deg_max": ("residual_flexion_deg", True),
                  "grasp_force_N_min": ("grasp_force_N", False),
                  "fingertip_force_N_min": ("fingertip_force_N", False),
                  "pinch_force_N_min": ("pinch_force_N", False)}
OBJECTIVE_QUANTITY = {"rof": "rof_deg", "tension": "tension_N", "bowstringing": "bowstringing_mm",
                      "release_extends": "release_extends_N", "grasp_force": "grasp_force_N",
                      "pulley_stress": "pulley_stress_MPa"}
UNITS = {"rof_deg": "deg", "tension_N": "N", "bowstringing_mm": "mm", "pulley_stress_MPa": "MPa",
         "release_extends_N": "N", "residual_flexion_deg": "deg", "grasp_force_N": "N",
         "fingertip_force_N": "N", "pinch_force_N": "N"}
# Two objective values closer than this are a tie (solver noise, not a better design).
TIE = {"rof": 0.01, "tension": 1e-3, "bowstringing": 1e-3, "pulley_stress": 1e-3, "release_extends": 1e-3,
       "grasp_force": 1e-3}


# Metrics a model has only past the paper's assumptions: with friction, an extensor or loads, an object.
EXTRA_METRICS = ("release_extends_N", "residual_flexion_deg", "grasp_force_N", "fingertip_force_N", "pinch_force_N")


def extra_metrics(outputs) -> dict:
    """The ``EXTRA_METRICS`` a state's outputs (a mapping by name) have."""
    return {k: float(outputs[k]) for k in EXTRA_METRICS if k in outputs}


def meets(value: float, limit: float, upper: bool) -> bool:
    """Whether ``value`` meets ``limit`` (at most it when ``upper``, else at least it)."""
    slack = LIMIT_TOLERANCE * max(abs(limit), 1.0)
    return value <= limit + slack if upper else value >= limit - slack


def margin(value: float, limit: float, upper: bool) -> float:
    """How far ``value`` is inside ``limit`` (negative: past it), in the limit's units."""
    return limit - value if upper else value - limit


def violations(bounds: dict, metrics: dict) -> dict:
    """The bounds a design's metrics (``rof_deg``, ``bowstringing_mm``, ``pulley_stress_MPa``,
    ``tension_N``, with friction ``release_extends_N``) do not meet, by bound key, each with how
    far past it (positive)."""
    out = {}
    for key, (quantity, upper) in BOUND_QUANTITY.items():
        if key not in bounds:
            continue
        if quantity not in metrics:  # not computed (the screen's batch has no held pinch): not met
            out[key] = abs(bounds[key])
        elif not meets(metrics[quantity], bounds[key], upper):
            out[key] = -margin(metrics[quantity], bounds[key], upper)
    return out


def objective_value(quantity: str, metrics: dict) -> float:
    """The objective (``rof``, ``tension``, ``bowstringing``, ``pulley_stress``) in its units."""
    return metrics[OBJECTIVE_QUANTITY[quantity]]


def better(sense: str, a: float, b: float) -> bool:
    """Whether objective value a is better than b."""
    return a > b if sense == "maximize" else a < b
