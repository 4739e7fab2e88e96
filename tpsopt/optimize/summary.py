"""What a solve found, said so a designer can act on it: what binds (constraints with limit,
value and margin, free values at a bound, the critical joint and pulley, the lock tensions), how
sure it is (how many starts reached the best, the screen's best, warnings), the tie-break, and
for a stiffness band the nominal and worst case side by side, as a JSON-ready summary (the
command line's text of it is ``tpsopt.output.text.format_solve``)."""

from __future__ import annotations

import math

from tpsopt.design import requirements as catalogue
from tpsopt.design.requirements import ACTIVE, margin, violations
from tpsopt.optimize.verification import LEAST_TENSION, POLISHED

SCREENED = "screened design"  # the status of a screened design reported as it is

# A free value is at a bound when within this fraction of its range of it.
AT_BOUND = 1e-4


def agreement(result) -> dict:
    """How many verified starts reached the best objective (within the tie tolerance), their
    spread, the screen's best, and the warnings a designer should read."""
    problem = result.problem
    objective = problem.objective
    tie, unit = objective.tie, objective.unit
    verified = [s.verified["objective"] for s in counted_starts(result)]
    out = {"tie_tolerance": tie, "verified_starts": len(verified), "starts_at_best": 0, "best": None,
           "median": None, "worst": None, "screened_best": None, "warnings": []}
    screen = result.screen
    if screen is not None and screen.best is not None:
        out["screened_best"] = screen.best.objective
    out["warnings"] += _thin_warnings(problem, screen, len(verified))
    if not verified:
        return out
    sign = 1.0 if objective.sense == "maximize" else -1.0
    ordered = sorted(verified, key=lambda v: -sign * v)
    best = ordered[0]
    out.update(best=best, median=ordered[len(ordered) // 2], worst=ordered[-1],
               starts_at_best=sum(abs(v - best) <= tie for v in verified))
    if out["starts_at_best"] == 1 and len(verified) > 1:
        out["warnings"].append(f"only 1 of {len(verified)} verified starts reached the best ({best:.4g} {unit}); "
                               "a better design may exist: raise starts.count or starts.screen")
    if abs(out["median"] - best) > objective.disagree:
        out["warnings"].append(f"the starts disagree: half the verified starts end more than {objective.disagree:g} "
                               f"{unit} from the best ({out['median']:.4g} vs {best:.4g} {unit}); the landscape has "
                               "many local optima")
    return out


def _thin_warnings(problem, screen, verified: int) -> list[str]:
    """Warnings of a thin feasible region: no screened sample feasible, one start verified."""
    out = []
    # (the batch cannot hold a fingertip: with a pinch bound no screened sample is ever feasible)
    judged = not catalogue.on_pinch(problem.constraints)
    if screen is not None and screen.samples and not screen.feasible and judged:
        out.append(f"none of the screen's {screen.samples} samples meets every limit: the feasible region is thin or "
                   "the loading's contacts keep the batch from it; raise starts.screen or widen the free values' "
                   "bounds")
    if verified == 1:
        out.append("only 1 start verified: the optimum rests on one start; raise starts.count or starts.screen")
    return out


def counted_starts(result) -> list:
    """The verified starts the summary counts (the tie-break refines the best: not a start of its own)."""
    return [s for s in result.starts if s.is_verified and s.label != "tie-break"]


def status_of(best) -> str:
    """What the reported design is: a verified program optimum, or one the loading alone found."""
    if best.status == SCREENED:
        return "verified screened design"
    if best.status in (LEAST_TENSION, POLISHED):
        return f"verified design ({best.status})"
    return "verified optimum" if best.agrees else "verified design (the program's equilibrium differed)"


def binding(problem, best) -> dict:
    """Each constraint with its limit, verified value, margin and whether it is active; the free
    values at a bound."""
    constraints = {}
    for key in catalogue.bound_keys():
        if key not in problem.constraints:
            continue
        entry = catalogue.requirement(key)
        limit, value = problem.constraints[key], best.verified[entry.quantity]
        m = margin(value, limit, entry.upper)
        constraints[key] = {"limit": limit, "value": value, "margin": m, "unit": entry.unit,
                            "active": m <= ACTIVE * max(abs(limit), 1.0)}
    at_bounds = {}
    for fv in problem.free:
        value = best.values.get(fv.path)
        if value is None:
            continue
        span = fv.high - fv.low
        if value - fv.low <= AT_BOUND * span:
            at_bounds[fv.path] = {"value": value, "bound": "lower", "limit": fv.low}
        elif fv.high - value <= AT_BOUND * span:
            at_bounds[fv.path] = {"value": value, "bound": "upper", "limit": fv.high}
    return {"constraints": constraints, "free_at_bounds": at_bounds}


def loading_report(loading) -> dict:
    """The optimum's loading from zero (nominal finger): ROF, locks, Bw per joint, PS per pulley."""
    s = loading.summary
    keys = ("rof_deg", "theta_deg", "lock_tension_N", "bowstringing_by_joint_mm", "bowstringing_joint",
            "stress_by_pulley_MPa", "pulley_stress_at", "pulley_contacts")
    return {k: s[k] for k in keys if k in s}


def robust_report(problem, best) -> dict:
    """Nominal and worst case side by side, and the scenario (stiffness corner, size) at which each
    is worst; every scenario's values (``scenarios``)."""
    out = {"stiffness_band": list(problem.robust.get("stiffness_band", (1.0, 1.0))),
           "sizes": list(problem.robust.get("sizes", (1.0,))), "scenarios": best.scenarios if best else []}
    base = problem.design.finger.hand_length_mm
    if base is not None and out["scenarios"]:  # a finger from a hand: each scenario's hand length too
        out["hand_lengths_mm"] = list(problem.robust.get("hand_lengths_mm", (base,)))
        out["scenarios"] = [{**s, "hand_length_mm": base * s["size"]} for s in out["scenarios"]]
    if not best or not best.scenarios:
        return out
    nominal = best.scenarios[0]
    quantities = ("rof_deg", "bowstringing_mm", "pulley_stress_MPa")
    out["nominal"] = {q: nominal[q] for q in quantities}
    out["worst_case"] = {q: best.verified[q] for q in quantities}
    pick = {"rof_deg": min, "bowstringing_mm": max, "pulley_stress_MPa": max}
    worst = {q: pick[q](best.scenarios, key=lambda s, q=q: s[q]) for q in quantities}
    out["worst_stiffness_multipliers"] = {q: s["stiffness_multipliers"] for q, s in worst.items()}
    out["worst_size"] = {q: s["size"] for q, s in worst.items()}
    return out


def _optimum(result) -> dict:
    """The summary's entries that describe the best start (None or empty when none verified)."""
    problem, best = result.problem, result.best
    if best is None:
        return {"status": "failed", "objective_value": None, "rof_deg": None, "bowstringing_mm": None,
                "pulley_stress_MPa": None, "tension_N": None, "verified": False, "design": {}, "free_values": {},
                "margins": {}, "binding": {}, "spec_requirements": [], "loading": {}, "ipopt_status": None,
                "iterations": None, "complementarity_residual": None}
    spec = result.spec_check.requirements if result.spec_check else []
    binds = binding(problem, best)
    return {"status": status_of(best),
            "objective_value": best.verified["objective"], "rof_deg": best.verified["rof_deg"],
            "bowstringing_mm": best.verified["bowstringing_mm"],
            "pulley_stress_MPa": best.verified["pulley_stress_MPa"],
            "tension_N": best.design.loading.tension_N, "verified": True, "design": best.design_values,
            "free_values": dict(best.values),
            "margins": {catalogue.requirement(k).quantity: c["margin"] for k, c in binds["constraints"].items()},
            "binding": binds,
            "spec_requirements": [r.as_dict() for r in spec], "loading": loading_report(result.best_result),
            "ipopt_status": best.status, "iterations": best.iterations,
            "complementarity_residual": best.complementarity}


def summarize(result) -> dict:
    """The JSON-ready summary of a :class:`~tpsopt.optimize.multistart.SolveResult`."""
    problem = result.problem
    optimum = _optimum(result)
    summary = {"name": problem.name, "status": optimum.pop("status"),
               "objective": {"sense": problem.objective.sense, "quantity": problem.objective.name,
                             "value": optimum.pop("objective_value"),
                             "percentile": problem.robust.get("objective_percentile")}}
    summary.update(optimum)
    summary["constraints"] = dict(problem.constraints)
    agree = agreement(result)  # result.warnings: the solve's own (a screen that beat IPOPT)
    summary.update({
        "tie_break": result.tie_break or None,
        "starts": len(result.starts),
        "multistart": dict(result.multistart) or None,
        "verified_starts": len(counted_starts(result)),
        "agreement": {k: v for k, v in agree.items() if k != "warnings"},
        "screen": result.screen.as_dict() if result.screen else None,
        "warnings": list(result.warnings) + agree["warnings"],
        "solve_seconds": result.seconds,
    })
    if result.release is not None:
        summary["release"] = result.release
    if problem.robust:
        summary["robust"] = robust_report(problem, result.best)
    if not result.best:
        summary["least_infeasible"] = least_infeasible(result)
    return summary


def least_infeasible(result) -> dict | None:
    """Among the starts whose optimum loading verified, the one that violates its constraints least."""
    best, worst_sum = None, math.inf
    for s in result.starts:
        if not s.verified or s.design is None:
            continue
        broken = violations(result.problem.constraints, s.verified)
        total = sum(broken.values())
        if total < worst_sum:
            best, worst_sum = (s, broken), total
    if best is None:
        return None
    s, broken = best
    return {"start": s.label, "violations": broken, **s.verified}
