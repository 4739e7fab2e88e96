"""``check``: does a design meet a designer's spec? With the single change that would fix a failure.

A spec names what a design must deliver at a tension (ROF, bowstringing, pulley stress), and
optionally the tension for full flexion and a grasp posture (joint angles at a tension), on the
patient's finger. Each requirement gets its value, limit and margin; a failing one gets the design
change the model's derivatives (implicit function theorem on the equilibrium) say fixes it, which
is then simulated to confirm it helps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tpsopt.design.domain import Design, stiffness_band_corners, with_stiffness
from tpsopt.design.errors import ConfigError
from tpsopt.design.spec import RELEASE_KEYS, Spec, on_finger
from tpsopt.names import JOINTS, bowstringing_column, locked_column, stress_column, theta_column
from tpsopt.optimize.limits import meets
from tpsopt.solvers.compiled import sensitivity_function
from tpsopt.solvers.inputs import layout_of, parameter_vector
from tpsopt.solvers.loading import simulate, tension_key


@dataclass
class Requirement:
    """One line of a check: the requirement, its value (worst case over the stiffness band), the limit."""

    name: str
    unit: str
    sense: str  # "min" or "max"
    limit: float
    value: float = math.nan
    quantity: str = ""
    tension_N: float = math.nan
    worst_stiffness: tuple = (1.0, 1.0, 1.0)
    suggestion: dict = field(default_factory=dict)
    joints: tuple = ()

    def value_in(self, row) -> float:
        """This requirement's value in a curve row (the worst of its joints for bowstringing)."""
        if self.joints:
            return max(float(row[bowstringing_column(j)]) for j in self.joints if bowstringing_column(j) in row)
        return float(row[self.quantity])

    @property
    def margin(self) -> float:
        return self.value - self.limit if self.sense == "min" else self.limit - self.value

    @property
    def passed(self) -> bool:
        return meets(self.value, self.limit, self.sense == "max")

    def as_dict(self) -> dict:
        return {"requirement": self.name, "value": self.value, "limit": self.limit, "margin": self.margin,
                "unit": self.unit, "passed": self.passed, "at_tension_N": self.tension_N,
                "worst_stiffness_multipliers": list(self.worst_stiffness), "suggestion": self.suggestion or None}


def _evaluate(spec: Spec, design: Design) -> list[Requirement]:
    """Requirements' values for one finger."""
    req, t = spec.requirements, spec.tension_N
    posture = req.get("posture")
    tensions = sorted({t, *([posture["tension_N"]] if posture else [])})
    run = simulate(design, tension_N=t, at=tensions)
    if run.failure:
        raise RuntimeError(f"{design.name}: {run.failure}")
    s = run.summary
    out = []
    if "rof_deg_min" in req:
        out.append(Requirement(f"ROF at {t:g} N", "deg", "min", req["rof_deg_min"], s["rof_deg"][tension_key(t)],
                               "rof_deg", t))
    if "bowstringing_mm_max" in req:
        bw = {j: v for j, v in s["bowstringing_by_joint_mm"].items() if j in req["bowstringing_joints"]}
        joint = max(bw, key=bw.get)
        out.append(Requirement(f"bowstringing at {t:g} N ({', '.join(req['bowstringing_joints'])})", "mm", "max",
                               req["bowstringing_mm_max"], bw[joint], bowstringing_column(joint), t,
                               joints=tuple(req["bowstringing_joints"])))
    if "pulley_stress_MPa_max" in req and s["stress_by_pulley_MPa"]:
        out.append(Requirement(f"pulley stress at {t:g} N", "MPa", "max", req["pulley_stress_MPa_max"],
                               s["pulley_stress_MPa"], stress_column(s['pulley_stress_at']), t))
    if "full_flexion_tension_N_max" in req:
        limit = req["full_flexion_tension_N_max"]
        full = simulate(design, tension_N=limit)
        locks = full.summary["lock_tension_N"]
        value = max(locks.values()) if len(locks) == 3 else math.inf
        out.append(Requirement("tension for full flexion", "N", "max", limit, value, "", limit))
    if any(k in req for k in RELEASE_KEYS):
        out += _release_requirements(req, run, t)
    out += _beyond_requirements(req, s, t, design)
    if "pinch_force_N_min" in req:
        out.append(_pinch_requirement(req["pinch_force_N_min"], run, t, design))
    if posture:
        row = run.outputs_at(posture["tension_N"])
        for j, minimum in posture["theta_deg_min"].items():
            out.append(Requirement(f"{j} angle at {posture['tension_N']:g} N", "deg", "min", minimum,
                                   float(row[theta_column(j)]), theta_column(j), posture["tension_N"]))
    return out


# Spec key: (what it checks, the loading summary's value, unit, min or max, what the design needs).
BEYOND = {"grasp_force_N_min": ("grasp force", "grasp_force_N", "N", "min", "an object"),
          "fingertip_force_N_min": ("fingertip force", "fingertip_force_N", "N", "min", "an object"),
          "residual_flexion_deg_max": ("ROF at 0 N", "residual_flexion_deg", "deg", "max", "an extensor or loads")}


def _beyond_requirements(req: dict, summary: dict, tension: float, design: Design) -> list[Requirement]:
    """The grasp and fingertip forces and the ROF left at 0 N, from the loading's summary."""
    out = []
    for key, (what, value, unit, kind, needs) in BEYOND.items():
        if key not in req:
            continue
        if value not in summary:
            raise RuntimeError(f"{design.name}: the spec's {key} needs {needs} in the design")
        at = 0.0 if key == "residual_flexion_deg_max" else tension
        out.append(Requirement(f"{what} at {at:g} N", unit, kind, req[key], summary[value], "", at))
    return out


def _pinch_requirement(limit: float, run, tension: float, design: Design) -> Requirement:
    """The fingertip held where it touched (``tpsopt.solvers.pinch``): its normal force at the
    spec's tension, 0 where it does not touch or slips or lifts off before."""
    from tpsopt.solvers.pinch import pinch

    if design.grasped is None or not design.grasped.friction > 0:
        raise RuntimeError(f"{design.name}: the spec's pinch_force_N_min needs an object with friction in the design")
    return Requirement(f"held pinch force at {tension:g} N", "N", "min", limit, pinch(run).held_force_N, "", tension)


def _release_requirements(req: dict, run, tension: float) -> list[Requirement]:
    """The tendon released from the spec's tension to zero: its hysteresis and the tension at
    which the finger starts to extend again."""
    from tpsopt.solvers.release import release

    back = release(run)
    if back.failure:
        raise RuntimeError(f"{run.design.name}: {back.failure}")
    s, out = back.summary, []
    if "release_hysteresis_deg_max" in req:
        out.append(Requirement(f"release from {tension:g} N: ROF hysteresis", "deg", "max",
                               req["release_hysteresis_deg_max"], s["hysteresis_deg"], "", tension))
    if "release_extends_N_min" in req:
        out.append(Requirement(f"release from {tension:g} N: extends below", "N", "min",
                               req["release_extends_N_min"], s["extends_below_N"], "", tension))
    return out


@dataclass
class CheckResult:
    spec: Spec
    design: Design
    requirements: list[Requirement]
    band: tuple | None

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self.requirements)

    def __str__(self) -> str:
        """The table ``python -m tpsopt check`` prints."""
        from tpsopt.optimize.report import format_check

        return format_check(self)

    def as_dict(self) -> dict:
        return {"spec": self.spec.name, "design": self.design.name, "passed": self.passed,
                "stiffness_band": list(self.band) if self.band else None,
                "requirements": [r.as_dict() for r in self.requirements]}


def check(spec: Spec, design: Design, stiffness_band=None, suggest=True) -> CheckResult:
    """Check a design against a spec, on the spec's finger, at the worst case over a stiffness band.

    Parameters
    ----------
    spec : Spec
        From :func:`tpsopt.load_spec`.
    design : Design
    stiffness_band : (low, high), optional
        Multipliers of the joint stiffnesses (0.1 to 10); the nominal finger and the band's eight
        corners are checked and each requirement reported at its worst.
    suggest : bool
        Suggest, for each failing requirement, the single design change that fixes it.

    Returns
    -------
    CheckResult
        ``passed``, and per requirement its value, limit, margin (units in its name) and suggestion.
    """
    base = on_finger(design, spec.finger)
    worst = _worst(spec, base, stiffness_band)
    if suggest:
        for r in worst:
            if not r.passed and r.quantity:
                r.suggestion = suggest_change(with_stiffness(base, r.worst_stiffness), r)
                _recheck(spec, base, stiffness_band, worst, r)
    return CheckResult(spec, base, worst, stiffness_band)


def _worst(spec: Spec, design: Design, stiffness_band) -> list[Requirement]:
    """Every requirement at its worst over the nominal finger and the band's corners."""
    worst: list[Requirement] | None = None
    for m in stiffness_band_corners(stiffness_band):
        reqs = _evaluate(spec, with_stiffness(design, m))
        for r in reqs:
            r.worst_stiffness = m
        worst = reqs if worst is None else [r if r.margin < w.margin else w for r, w in zip(reqs, worst, strict=True)]
    return worst


def _recheck(spec: Spec, design: Design, stiffness_band, before: list[Requirement], failing: Requirement) -> None:
    """Re-check every requirement with a failing one's suggested change made (over the whole band):
    the requirements the change breaks are recorded in the suggestion (``breaks``), with their values."""
    s = failing.suggestion
    if not s.get("parameter"):
        return
    try:
        after = _worst(spec, design.with_values({s["parameter"]: s["to"]}), stiffness_band)
    except (ConfigError, RuntimeError) as exc:
        s["breaks"] = [f"the changed design cannot be checked ({exc})"]
        return
    s["rechecked"] = {r.name: r.value for r in after}
    s["breaks"] = [f"{a.name}: {a.value:.2f} vs {a.limit:g} {a.unit}" for b, a in zip(before, after, strict=True)
                   if b.passed and not a.passed]


def _design_values(design: Design):
    """The design values a single change may touch: (label, value name, kind)."""
    out = []
    for p in design.pulleys:
        out += [(p.name, f"{p.name}.at_mm", "position"), (p.name, f"{p.name}.height_mm", "height"),
                (p.name, f"{p.name}.width_mm", "width")]
    out += [(f"the {name} insertion", f"{name}.insertion.at_mm", "position") for name, _ in design.tendons]
    return out


def _phrase(label, kind, delta) -> str:
    size = abs(delta)
    if kind == "position":
        return f"move {label} {size:.2f} mm {'distally' if delta > 0 else 'proximally'}"
    verb = {"height": ("raise", "lower"), "width": ("widen", "narrow")}[kind]
    return f"{verb[0] if delta > 0 else verb[1]} {label} by {size:.2f} mm"


def suggest_change(design: Design, requirement: Requirement, candidates: int = 4) -> dict:
    """The single design change that the linearised equilibrium says fixes a failing requirement.

    Candidates are ranked by the size of the change (mm); each is simulated, and the first that
    improves the requirement is returned with its predicted and simulated effects.
    """
    layout = layout_of(design)
    run = simulate(design, tension_N=requirement.tension_N)
    row = run.outputs_at(requirement.tension_N)
    x = run.state_at(requirement.tension_N)
    locked = [float(row[locked_column(j)]) or float(row[theta_column(j)] >= lim - 1e-7)
              for j, lim in zip(JOINTS, design.finger.limits_deg, strict=True)]
    fn, names = sensitivity_function(layout)
    dy = np.asarray(fn(x, parameter_vector(design, layout), requirement.tension_N, design.loading.fds_share, locked))
    pnames = layout.parameter_names()
    bw_cols = [n for n in names if n.startswith("bowstringing_") and n.count("_") == 2]
    needed = -requirement.margin if requirement.sense == "min" else requirement.margin
    options = []
    values = design.values()
    for label, param, kind in _design_values(design):
        d = dy[names.index(requirement.quantity), pnames.index(param)]
        if abs(d) < 1e-9:
            continue
        delta = needed / d
        options.append((abs(delta), label, param, kind, delta, values[param]))
    options.sort()
    for _, label, param, kind, delta, current in options[:candidates]:
        try:
            changed = design.with_values({param: current + delta})
        except ConfigError:
            continue
        t = requirement.tension_N
        changed_row = simulate(changed, tension_N=t).outputs_at(t)
        value = requirement.value_in(changed_row)
        improves = value > requirement.value if requirement.sense == "min" else value < requirement.value
        if not improves:
            continue
        k = pnames.index(param)
        worst_bw = max(bw_cols, key=lambda c: float(row[c])) if bw_cols else None
        effects = {"rof_deg": "rof_deg", requirement.quantity: requirement.quantity}
        if worst_bw:
            effects["bowstringing_mm"] = worst_bw
        predicted = {q: float(dy[names.index(col), k] * delta) for q, col in effects.items()}
        simulated = {q: float(changed_row[col]) - float(row[col]) for q, col in effects.items()}
        parts = [_effect(q, predicted[q], simulated[q], requirement) for q in effects
                 if q in ("rof_deg", "bowstringing_mm") or q.startswith(("stress_", "theta_"))]
        return {"change": f"{_phrase(label, kind, delta)}: {', '.join(parts)}", "parameter": param,
                "from": current, "to": current + delta, "predicted": predicted, "simulated": simulated,
                "simulated_value": value, "fixes": bool(_meets(requirement, value))}
    return _search_change(design, requirement)


SEARCH_STEPS_MM = (0.5, 1.0, 2.0, 4.0, 8.0)
# A linearised effect is shown only where the simulated change agrees with it this closely.
LINEAR_AGREEMENT = 0.5
EFFECT_UNITS = {"rof_deg": ("deg ROF", 1), "bowstringing_mm": ("mm Bw", 2)}


def _effect(quantity: str, predicted: float, simulated: float, requirement: Requirement) -> str:
    """One effect of a change: linearised where the simulation agrees within 50%, else simulated."""
    unit, digits = EFFECT_UNITS.get(quantity, (f"{requirement.unit} {quantity}", 2))
    if abs(predicted - simulated) <= max(LINEAR_AGREEMENT * abs(simulated), 0.5 * 10.0 ** -digits):
        return f"{predicted:+.{digits}f} {unit} (linearised)"
    return f"{simulated:+.{digits}f} {unit} (simulated; the linearisation said {predicted:+.{digits}f})"


def _meets(requirement: Requirement, value: float) -> bool:
    return meets(value, requirement.limit, requirement.sense == "max")


def _search_change(design: Design, requirement: Requirement) -> dict:
    """Where the derivatives see no fix (a bowstringing chord clamped at a fixed corner has zero
    derivative), try single changes of each position and height in steps, smallest first."""
    best, values = None, design.values()
    for step in SEARCH_STEPS_MM:
        for label, param, kind in _design_values(design):
            if kind == "width":
                continue
            current = values[param]
            for delta in (-step, step):
                try:
                    changed = design.with_values({param: current + delta})
                except ConfigError:
                    continue
                run = simulate(changed, tension_N=requirement.tension_N)
                if run.failure:
                    continue
                value = requirement.value_in(run.outputs_at(requirement.tension_N))
                gain = value - requirement.value if requirement.sense == "min" else requirement.value - value
                if gain > 1e-6 and (best is None or gain > best[0]):
                    best = (gain, label, param, kind, delta, current, value)
        if best is not None:
            gain, label, param, kind, delta, current, value = best
            fixes = _meets(requirement, value)
            return {"change": f"{_phrase(label, kind, delta)} (found by search: the derivatives are zero here)",
                    "parameter": param, "from": current, "to": current + delta,
                    "predicted": {}, "simulated_value": value, "fixes": bool(fixes)}
    return {"change": "no single change of a position or height improves it", "parameter": None}
