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
from functools import cached_property

import numpy as np

from tpsopt.design import requirements as catalogue
from tpsopt.design.domain import Design, stiffness_band_corners, with_scenario
from tpsopt.design.errors import ConfigError
from tpsopt.design.problem import read_sizes
from tpsopt.design.requirements import meets
from tpsopt.design.schema import read_band
from tpsopt.design.spec import Spec, on_finger
from tpsopt.names import JOINTS, locked_column, theta_column
from tpsopt.solvers.functions import sensitivity_function
from tpsopt.solvers.loading import simulate
from tpsopt.solvers.model_inputs import layout_of, parameter_vector


@dataclass
class RequirementCheck:
    """One line of a check: the requirement, its value (worst case over the stiffness band), the
    limit; ``entry`` is its catalogue entry (``tpsopt.design.requirements``; None for a posture's
    joint angle, whose output is ``quantity``), and ``quantity`` the output a suggestion follows."""

    name: str
    unit: str
    sense: str  # "min" or "max"
    limit: float
    value: float = math.nan
    quantity: str = ""
    tension_N: float = math.nan
    worst_stiffness: tuple = (1.0, 1.0, 1.0)  # the stiffness multipliers (MCP, PIP, DIP) where it is worst
    worst_size: float = 1.0  # and the hand size there
    suggestion: dict = field(default_factory=dict)
    joints: tuple = ()
    entry: catalogue.Requirement | None = None

    def value_in(self, row) -> float:
        """This requirement's value in a curve row (the catalogue's measure of it)."""
        if self.entry is not None:
            return float(self.entry.measure(row, self.joints))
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
                "worst_stiffness_multipliers": list(self.worst_stiffness), "worst_size": self.worst_size,
                "suggestion": self.suggestion or None}


class Probe:
    """What ``check`` measures besides the state at the spec's tension, each computed once when a
    requirement asks (``tpsopt.design.requirements.Requirement.checked``)."""

    def __init__(self, design: Design, run):
        self.design, self.run = design, run

    @cached_property
    def release(self) -> dict:
        """The tendon released from the spec's tension to zero, step by step: its summary."""
        from tpsopt.solvers.release import release

        back = release(self.run)
        if back.failure:
            raise RuntimeError(f"{self.design.name}: {back.failure}")
        return back.summary

    @cached_property
    def pinch_force_N(self) -> float:
        """The fingertip held where it touched (``tpsopt.solvers.pinch``): its normal force at the
        spec's tension, 0 where it does not touch or slips or lifts off before."""
        from tpsopt.solvers.pinch import pinch

        return pinch(self.run).held_force_N

    def full_flexion_tension_N(self, limit: float) -> float:
        """The tension at which the last joint locks, loading up to ``limit`` (inf if it does not)."""
        locks = simulate(self.design, tension_N=limit).summary["lock_tension_N"]
        return max(locks.values()) if len(locks) == 3 else math.inf


def _evaluate(spec: Spec, design: Design) -> list[RequirementCheck]:
    """Requirements' values for one finger: each catalogued requirement of the spec, in the
    catalogue's order, then the posture's joint angles."""
    req, t = spec.requirements, spec.tension_N
    posture = req.get("posture")
    tensions = sorted({t, *([posture["tension_N"]] if posture else [])})
    run = simulate(design, tension_N=t, at=tensions)
    if run.failure:
        raise RuntimeError(f"{design.name}: {run.failure}")
    row, probe, joints = run.state_row(t), Probe(design, run), tuple(req.get("bowstringing_joints", JOINTS))
    out = []
    for key, entry in catalogue.CATALOGUE.items():
        if key not in req or not entry.spec:
            continue
        lack = catalogue.missing(key, design)
        if lack:
            raise ConfigError(f"requirements.{key}", lack)
        value = entry.checked(probe, req[key]) if entry.checked else entry.measure(row, joints)
        at = 0.0 if entry.at_zero else req[key] if entry.solve == "case" else t
        column = (entry.column(row, joints) or "") if entry.column else ""
        out.append(RequirementCheck(entry.label.format(t=at, joints=", ".join(joints)), entry.unit, entry.sense,
                                    req[key], float(value), column, at, joints=joints, entry=entry))
    if posture:
        row = run.outputs_at(posture["tension_N"])
        for j, minimum in posture["theta_deg_min"].items():
            out.append(RequirementCheck(f"{j} angle at {posture['tension_N']:g} N", "deg", "min", minimum,
                                        float(row[theta_column(j)]), theta_column(j), posture["tension_N"]))
    return out


@dataclass
class CheckResult:
    spec: Spec
    design: Design
    requirements: list[RequirementCheck]
    band: tuple | None
    sizes: tuple = ()

    @property
    def passed(self) -> bool:
        return all(r.passed for r in self.requirements)

    def __repr__(self) -> str:
        return (f"CheckResult({self.design.name!r} against {self.spec.name!r}: {'PASS' if self.passed else 'FAIL'}; "
                "tpsopt.output.text.format_check(result) prints the table)")

    def as_dict(self) -> dict:
        return {"spec": self.spec.name, "design": self.design.name, "passed": self.passed,
                "stiffness_band": list(self.band) if self.band else None,
                "population_sizes": list(self.sizes) or None,
                "requirements": [r.as_dict() for r in self.requirements]}


def check(spec: Spec, design: Design, stiffness_band=None, suggest=True, sizes=None) -> CheckResult:
    """Check a design against a spec, on the spec's finger, at the worst case over a stiffness band
    and a population of hand sizes.

    Parameters
    ----------
    spec : Spec
        From :func:`tpsopt.load_spec`.
    design : Design
    stiffness_band : (low, high), optional
        Multipliers of the joint stiffnesses (0.1 to 10); the nominal finger and the band's eight
        corners are checked and each requirement reported at its worst.
    sizes : sequence of float, optional
        Hand sizes, factors of the finger's lengths (``tpsopt.design.domain.with_size``, 0.5 to 2):
        the same layout on each (crossed with the band), each requirement at its worst.
    suggest : bool
        Suggest, for each failing requirement, the single design change that fixes it.

    Returns
    -------
    CheckResult
        ``passed``, and per requirement its value, limit, margin (units in its name) and suggestion.
    """
    if not isinstance(spec, Spec):
        raise ConfigError("spec", f"must be a Spec (tpsopt.load_spec); got {type(spec).__name__}")
    if not isinstance(design, Design):
        raise ConfigError("design", f"must be a Design (tpsopt.load_design); got {type(design).__name__}")
    stiffness_band = read_band(stiffness_band, "stiffness_band") if stiffness_band is not None else None
    sizes = read_sizes(sizes, "sizes") if sizes is not None else ()
    scenarios = stiffness_band_corners(stiffness_band, sizes)
    base = on_finger(design, spec.finger)
    worst = _worst(spec, base, scenarios)
    if suggest:
        for r in worst:
            if not r.passed and r.quantity:
                r.suggestion = suggest_change(with_scenario(base, (*r.worst_stiffness, r.worst_size)), r)
                _recheck(spec, base, scenarios, worst, r)
    return CheckResult(spec, base, worst, stiffness_band, sizes)


def _worst(spec: Spec, design: Design, scenarios) -> list[RequirementCheck]:
    """Every requirement at its worst over the scenarios (``stiffness_band_corners``: the nominal
    finger, the band's corners, the hand sizes)."""
    worst: list[RequirementCheck] | None = None
    for m in scenarios:
        reqs = _evaluate(spec, with_scenario(design, m))
        for r in reqs:
            r.worst_stiffness, r.worst_size = tuple(m[:3]), m[3]
        worst = reqs if worst is None else [r if r.margin < w.margin else w for r, w in zip(reqs, worst, strict=True)]
    return worst


def _recheck(spec: Spec, design: Design, scenarios, before: list[RequirementCheck],
             failing: RequirementCheck) -> None:
    """Re-check every requirement with a failing one's suggested change made (over the whole band):
    the requirements the change breaks are recorded in the suggestion (``breaks``), with their values."""
    s = failing.suggestion
    if not s.get("parameter"):
        return
    try:
        after = _worst(spec, design.with_values({s["parameter"]: s["to"]}), scenarios)
    except (ConfigError, RuntimeError) as exc:
        s["breaks"] = [f"the changed design cannot be checked ({exc})"]
        return
    s["rechecked"] = {r.name: r.value for r in after}
    s["breaks"] = [f"{a.name}: {a.value:.2f} vs {a.limit:g} {a.unit}" for b, a in zip(before, after, strict=True)
                   if b.passed and not a.passed]
    s["fixes"] = bool(s.get("fixes")) and not s["breaks"]  # a fix that breaks another limit is no fix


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


def _linearised(design: Design, tension_N: float):
    """The loading's state row at a tension and the derivatives of every output by every design
    parameter there (implicit function theorem on the equilibrium, its locks held): (row, dy,
    output names, parameter names)."""
    layout = layout_of(design)
    run = simulate(design, tension_N=tension_N)
    row = run.outputs_at(tension_N)
    x = run.state_at(tension_N)
    locked = [float(row[locked_column(j)]) or float(row[theta_column(j)] >= lim - 1e-7)
              for j, lim in zip(JOINTS, design.finger.limits_deg, strict=True)]
    fn, names = sensitivity_function(layout)
    dy = np.asarray(fn(x, parameter_vector(design, layout), tension_N, design.loading.fds_share, locked))
    return row, dy, names, layout.parameter_names()


def suggest_change(design: Design, requirement: RequirementCheck, candidates: int = 4) -> dict:
    """The single design change that the linearised equilibrium says fixes a failing requirement.

    Candidates are ranked by the size of the change (mm); each is simulated, and the first that
    improves the requirement is returned with its predicted and simulated effects.
    """
    t = requirement.tension_N
    row, dy, names, pnames = _linearised(design, t)
    needed = -requirement.margin if requirement.sense == "min" else requirement.margin
    options, values = [], design.values()
    for label, param, kind in _design_values(design):
        d = dy[names.index(requirement.quantity), pnames.index(param)]
        if abs(d) >= 1e-9 and abs(needed / d) >= SMALLEST_CHANGE_MM:
            options.append((abs(needed / d), label, param, kind, needed / d, values[param]))
    options.sort()
    for _, label, param, kind, delta, current in options[:candidates]:
        try:
            changed = design.with_values({param: current + delta})
        except ConfigError:
            continue
        changed_row = simulate(changed, tension_N=t).outputs_at(t)
        value = requirement.value_in(changed_row)
        if value > requirement.value if requirement.sense == "min" else value < requirement.value:
            effects = _effects(requirement, row, changed_row, dy[:, pnames.index(param)] * delta, names)
            return {"change": f"{_phrase(label, kind, delta)}: {effects.pop('text')}", "parameter": param,
                    "from": current, "to": current + delta, **effects,
                    "simulated_value": value, "fixes": bool(_meets(requirement, value))}
    return _search_change(design, requirement)


def _effects(requirement: RequirementCheck, row, changed_row, change, names) -> dict:
    """A change's predicted (linearised, ``change`` of every output) and simulated effects on the
    ROF, the requirement's own output and the worst bowstringing, and their text."""
    bw_cols = [n for n in names if n.startswith("bowstringing_") and n.count("_") == 2]
    effects = {"rof_deg": "rof_deg", requirement.quantity: requirement.quantity}
    if bw_cols:
        effects["bowstringing_mm"] = max(bw_cols, key=lambda c: float(row[c]))
    predicted = {q: float(change[names.index(col)]) for q, col in effects.items()}
    simulated = {q: float(changed_row[col]) - float(row[col]) for q, col in effects.items()}
    parts = [_effect(q, predicted[q], simulated[q], requirement) for q in effects
             if q in ("rof_deg", "bowstringing_mm") or q.startswith(("stress_", "theta_"))]
    return {"predicted": predicted, "simulated": simulated, "text": ", ".join(parts)}


SEARCH_STEPS_MM = (0.5, 1.0, 2.0, 4.0, 8.0)
SMALLEST_CHANGE_MM = 0.005  # a change that rounds to 0.00 mm cannot be made: not offered
# A linearised effect is shown only where the simulated change agrees with it this closely.
LINEAR_AGREEMENT = 0.5
EFFECT_UNITS = {"rof_deg": ("deg ROF", 1), "bowstringing_mm": ("mm Bw", 2)}


def _effect(quantity: str, predicted: float, simulated: float, requirement: RequirementCheck) -> str:
    """One effect of a change: linearised where the simulation agrees within 50%, else simulated."""
    unit, digits = EFFECT_UNITS.get(quantity, (f"{requirement.unit} {quantity}", 2))
    if abs(predicted - simulated) <= max(LINEAR_AGREEMENT * abs(simulated), 0.5 * 10.0 ** -digits):
        return f"{predicted:+.{digits}f} {unit} (linearised)"
    return f"{simulated:+.{digits}f} {unit} (simulated; the linearisation said {predicted:+.{digits}f})"


def _meets(requirement: RequirementCheck, value: float) -> bool:
    return meets(value, requirement.limit, requirement.sense == "max")


def _search_change(design: Design, requirement: RequirementCheck) -> dict:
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
