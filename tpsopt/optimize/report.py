"""What a solve found, said so a designer can act on it: what binds (constraints with limit,
value and margin, free values at a bound, the critical joint and pulley, the lock tensions), how
sure it is (how many starts reached the best, the screen's best, warnings), the tie-break, and
for a stiffness band the nominal and worst case side by side. As a JSON-ready summary and as the
text the command line prints (``print(result)`` prints the same)."""

from __future__ import annotations

import math

from tpsopt.optimize.limits import BOUND_QUANTITY, OBJECTIVE_QUANTITY, TIE, UNITS, margin, violations
from tpsopt.optimize.multistart import SCREENED

# A constraint is active when its margin is below this fraction of its limit (the program's
# back-off from each limit is 1e-6 of it).
ACTIVE = 1e-4
# A free value is at a bound when within this fraction of its range of it.
AT_BOUND = 1e-4
# Starts "disagree" when half the verified ones end further than this from the best.
DISAGREE = {"rof": 1.0, "tension": 0.05, "bowstringing": 0.05, "pulley_stress": 0.05, "release_extends": 0.05,
            "grasp_force": 0.05}


def agreement(result) -> dict:
    """How many verified starts reached the best objective (within the tie tolerance), their
    spread, the screen's best, and the warnings a designer should read."""
    problem = result.problem
    quantity = problem.objective[1]
    tie, unit = TIE[quantity], UNITS[OBJECTIVE_QUANTITY[quantity]]
    verified = [s.verified["objective"] for s in result.starts if s.is_verified and s.label != "tie-break"]
    out = {"tie_tolerance": tie, "verified_starts": len(verified), "starts_at_best": 0, "best": None,
           "median": None, "worst": None, "screened_best": None, "warnings": []}
    screen = result.screen
    if screen is not None and screen.best is not None:
        out["screened_best"] = screen.best.objective
    if not verified:
        return out
    sign = 1.0 if problem.objective[0] == "maximize" else -1.0
    ordered = sorted(verified, key=lambda v: -sign * v)
    best = ordered[0]
    out.update(best=best, median=ordered[len(ordered) // 2], worst=ordered[-1],
               starts_at_best=sum(abs(v - best) <= tie for v in verified))
    if out["starts_at_best"] == 1 and len(verified) > 1:
        out["warnings"].append(f"only 1 of {len(verified)} verified starts reached the best ({best:.4g} {unit}); "
                               "a better design may exist: raise starts.count or starts.screen")
    if abs(out["median"] - best) > DISAGREE[quantity]:
        out["warnings"].append(f"the starts disagree: half the verified starts end more than {DISAGREE[quantity]:g} "
                               f"{unit} from the best ({out['median']:.4g} vs {best:.4g} {unit}); the landscape has "
                               "many local optima")
    return out


def binding(problem, best) -> dict:
    """Each constraint with its limit, verified value, margin and whether it is active; the free
    values at a bound."""
    constraints = {}
    for key, (quantity, upper) in BOUND_QUANTITY.items():
        if key not in problem.constraints:
            continue
        limit, value = problem.constraints[key], best.verified[quantity]
        m = margin(value, limit, upper)
        constraints[key] = {"limit": limit, "value": value, "margin": m, "unit": UNITS[quantity],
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
    """Nominal and worst case side by side, and the stiffness corner at which each is worst."""
    out = {"stiffness_band": list(problem.robust["stiffness_band"]), "scenarios": best.scenarios if best else []}
    if not best or not best.scenarios:
        return out
    nominal = best.scenarios[0]
    quantities = ("rof_deg", "bowstringing_mm", "pulley_stress_MPa")
    out["nominal"] = {q: nominal[q] for q in quantities}
    out["worst_case"] = {q: best.verified[q] for q in quantities}
    pick = {"rof_deg": min, "bowstringing_mm": max, "pulley_stress_MPa": max}
    out["worst_stiffness_multipliers"] = {q: pick[q](best.scenarios, key=lambda s, q=q: s[q])["stiffness_multipliers"]
                                          for q in quantities}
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
    return {"status": "verified screened design" if best.status == SCREENED else "verified optimum",
            "objective_value": best.verified["objective"], "rof_deg": best.verified["rof_deg"],
            "bowstringing_mm": best.verified["bowstringing_mm"],
            "pulley_stress_MPa": best.verified["pulley_stress_MPa"],
            "tension_N": best.design.loading.tension_N, "verified": True, "design": best.design_values,
            "free_values": dict(best.values),
            "margins": {BOUND_QUANTITY[k][0]: c["margin"] for k, c in binds["constraints"].items()},
            "binding": binds,
            "spec_requirements": [r.as_dict() for r in spec], "loading": loading_report(result.best_result),
            "ipopt_status": best.status, "iterations": best.iterations,
            "complementarity_residual": best.complementarity}


def summarize(result) -> dict:
    """The JSON-ready summary of a :class:`~tpsopt.optimize.multistart.SolveResult`."""
    problem = result.problem
    optimum = _optimum(result)
    summary = {"name": problem.name, "status": optimum.pop("status"),
               "objective": {"sense": problem.objective[0], "quantity": problem.objective[1],
                             "value": optimum.pop("objective_value")}}
    summary.update(optimum)
    summary["constraints"] = dict(problem.constraints)
    agree = agreement(result)  # result.warnings: the solve's own (a screen that beat IPOPT)
    summary.update({
        "tie_break": result.tie_break or None,
        "starts": len(result.starts),
        "verified_starts": sum(s.is_verified for s in result.starts),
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


def _fmt(values: dict, digits: int = 2) -> str:
    return "  ".join(f"{k} {v:.{digits}f}" for k, v in values.items())


def _failed_lines(summary: dict) -> list[str]:
    lines = [f"{summary['name']}: no verified optimum ({summary['starts']} starts)"]
    worst = summary.get("least_infeasible")
    if worst:
        broken = ", ".join(f"{k} by {v:.3g}" for k, v in worst["violations"].items()) or "none"
        lines.append(f"  least infeasible verified point ({worst['start']}): ROF {worst['rof_deg']:.1f} deg, "
                     f"Bw {worst['bowstringing_mm']:.2f} mm, PS {worst['pulley_stress_MPa']:.2f} MPa; "
                     f"violates {broken}")
    return lines


def _loading_lines(summary: dict) -> list[str]:
    load = summary["loading"]
    locks = ", ".join(f"{j} at {t:.2f} N" for j, t in load["lock_tension_N"].items())
    lines = [f"  ROF {summary['rof_deg']:.1f} deg at {summary['tension_N']:.3g} N; "
             + (f"locked {locks}" if locks else "no joint locked")]
    if "robust" in summary and "nominal" in summary["robust"]:
        r = summary["robust"]
        corner = r["worst_stiffness_multipliers"]
        lines.append(f"  stiffness x {r['stiffness_band'][0]:g}..{r['stiffness_band'][1]:g}:  nominal / worst case "
                     f"(worst corner, multipliers MCP PIP DIP)")
        for q, label in (("rof_deg", "ROF (deg)"), ("bowstringing_mm", "Bw (mm)"),
                         ("pulley_stress_MPa", "PS (MPa)")):
            lines.append(f"    {label:10s} {r['nominal'][q]:8.2f} / {r['worst_case'][q]:8.2f}   "
                         f"({' '.join(f'{m:g}' for m in corner[q])})")
        lines.append("  (the per-joint values below are the nominal finger's)")
    lines.append(f"  bowstringing (mm)   {_fmt(load['bowstringing_by_joint_mm'])}   critical "
                 f"{load['bowstringing_by_joint_mm'][load['bowstringing_joint']]:.2f} at {load['bowstringing_joint']}")
    if load.get("stress_by_pulley_MPa"):
        lines.append(f"  pulley stress (MPa) {_fmt(load['stress_by_pulley_MPa'])}   critical "
                     f"{load['stress_by_pulley_MPa'][load['pulley_stress_at']]:.2f} at {load['pulley_stress_at']}")
    return lines


def _binding_lines(summary: dict) -> list[str]:
    b = summary["binding"]
    lines = []
    if b["constraints"]:
        lines.append(f"  {'constraint':24s} {'limit':>9s} {'value':>11s} {'margin':>11s}")
        for key, c in b["constraints"].items():
            lines.append(f"  {key:24s} {c['limit']:9.3f} {c['value']:11.5f} {c['margin']:+11.5f}"
                         f"{'  active' if c['active'] else ''}")
    for r in summary.get("spec_requirements", []):
        active = r["margin"] <= ACTIVE * max(abs(r["limit"]), 1.0)
        lines.append(f"  {r['requirement'] + ' (' + r['unit'] + ')':24s} {r['limit']:9.3f} {r['value']:11.5f} "
                     f"{r['margin']:+11.5f}{'  active' if active else ''}")
    for path, f in b["free_at_bounds"].items():
        lines.append(f"  {path} = {f['value']:.2f}, at its {f['bound']} bound")
    return lines


def _confidence_lines(summary: dict) -> list[str]:
    a, quantity = summary["agreement"], summary["objective"]["quantity"]
    unit = UNITS[OBJECTIVE_QUANTITY[quantity]]
    lines = [f"  starts: {summary['verified_starts']} of {summary['starts']} verified; {a['starts_at_best']} reached "
             f"the best within {a['tie_tolerance']:g} {unit}"]
    screen = summary.get("screen")
    if screen and screen["samples"]:
        best = "none feasible" if screen["best_objective"] is None else f"best {screen['best_objective']:.2f} {unit}"
        lines[-1] += (f"; screen: {screen['samples']} Sobol samples, {screen['feasible']} feasible, {best}, "
                      f"{screen['starts']} starts")
    t = summary["tie_break"]
    if t:
        lines.append(f"  tie-break: within {t['tolerance']:g} {unit} of the best ({t['best_objective']:.3f} {unit}), "
                     f"the least pulley stress: {t['stress_MPa']:.2f} vs {t['best_stress_MPa']:.2f} MPa, giving up "
                     f"{t['gave_up']:.4f} {unit}")
    lines += [f"  warning: {w}" for w in summary["warnings"]]
    return lines


def format_solve(summary: dict) -> str:
    """The final table of ``solve``: objective, the loading, what binds, how sure it is, the design."""
    if not summary["verified"]:
        return "\n".join(_failed_lines(summary) + [f"  warning: {w}" for w in summary["warnings"]])
    o = summary["objective"]
    unit = UNITS[OBJECTIVE_QUANTITY[o["quantity"]]]
    how = (f"IPOPT {summary['ipopt_status']}, {summary['iterations']} iterations, complementarity residual "
           f"{summary['complementarity_residual']:.1e}") if summary["status"] == "verified optimum" else \
        "the screened design as it is"
    lines = [f"{summary['name']}: {o['sense']} {o['quantity']} = {o['value']:.3f} {unit} (verified by loading "
             f"from zero; {how})"]
    lines += _loading_lines(summary) + _binding_lines(summary)
    release = summary.get("release")
    if release and not release["release_failure"]:
        limit = summary["constraints"].get("release_extends_N_min")
        shown = f" (limit {limit:g} N)" if limit is not None else ""
        lines.append(f"  released step by step: it holds until {release['extends_below_N']:.6g} N{shown}, "
                     f"ROF up to {release['hysteresis_deg']:.1f} deg above the loading's at equal tension")
    lines += _confidence_lines(summary)
    lines.append("  design: " + ", ".join(f"{k} = {v:.2f}" for k, v in summary["design"].items()))
    if "solve_seconds" in summary:
        lines.append(f"  {summary['solve_seconds']:.2f} s")
    return "\n".join(lines)


def format_check(result) -> str:
    """A pass/fail table, one row per requirement, with the suggested change under each failure."""
    band = f", worst case over stiffness x {result.band[0]:g}..{result.band[1]:g}" if result.band else ""
    lines = [f"{result.design.name} against {result.spec.name}{band}: {'PASS' if result.passed else 'FAIL'}",
             f"  {'requirement':44s} {'value':>9s} {'limit':>9s} {'margin':>9s}  result"]
    for r in result.requirements:
        value = "not reached" if r.value == float("inf") else f"{r.value:9.2f}"
        shown = "" if r.value == float("inf") else f"{r.margin:+9.2f}"
        lines.append(f"  {r.name + ' (' + r.unit + ')':44s} {value:>9s} {r.limit:9.2f} {shown:>9s}  "
                     f"{'pass' if r.passed else 'FAIL'}")
        if r.suggestion:
            lines += [f"      {line}" for line in suggestion_lines(r)]
    return "\n".join(lines)


def suggestion_lines(requirement) -> list[str]:
    """A failing requirement's suggestion: the change, its simulated effect and what it costs."""
    s = requirement.suggestion
    if not s.get("parameter"):
        return [f"suggestion: {s['change']}"]
    outcome = "fixes it" if s["fixes"] else "improves it"
    lines = [f"suggestion: {s['change']}; simulated: {s['simulated_value']:.2f} {requirement.unit}, {outcome}"]
    broken = s.get("breaks") or []
    if broken:
        lines.append("  but it breaks " + "; ".join(broken))
    return lines
