"""The catalogue of requirements and objectives: one entry per quantity a design can be held to.

Each :class:`Requirement` holds its quantity (units in the name), its sense (an upper limit, key
``<quantity>_max``, or a lower one, ``<quantity>_min``), the physical range of its bound, what the
design needs for it, its label in reports, how it is measured on a state (``measure``: from the
state's named outputs, the same names in the loading, the compiled batch and the program), and how
its NLP expression is built (``nlp``: the terms that must meet the bound, from the program's
context at one ``stage`` of the program's assembly). Each :class:`Objective` names its quantity,
sense, tie tolerance and how the program scales it.

``solve`` (problem bounds, the program's rows, verification), ``check`` (spec requirements),
``pareto`` (which bounds may be swept), ``sweep`` (columns and filters), the reports and the
error messages all read this module; adding a requirement is one entry here (with its measure and
NLP expression) and nothing else. ``python -m tpsopt requirements`` prints the catalogue as the
documentation's requirements page.

The program's context (``nlp``'s argument) at each stage, one object per stiffness scenario
unless said otherwise:

- ``scenario``: ``outputs`` (the state's named outputs, symbolic), ``rof_deg``,
  ``bowstringing_terms`` (per tendon and constrained joint, mm), ``stress_terms`` (four smooth
  rows per pulley whose max is its stress, MPa), ``full_flexion_deg``, ``fmin``;
- ``program`` (once): ``tension_N``, ``contact_forces_N`` (per scenario, the pushes on the three
  phalanges);
- ``released``: ``rof_deg`` of the equilibrium at 0 N;
- ``unloaded``: ``stroke_mm`` and ``work_Nmm`` of the scenario's state against its equilibrium at
  0 N (``tpsopt.solvers.actuation.end_values``), and ``extensor_tension_terms`` (the extensor's
  tension at both: the program's ends of the motion, the loading's extremes verify between);
- ``pinch``: ``normal_force_N`` of the held fingertip;
- ``release``: built by the program's release block (a closed-form onset with simplex weights).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

# A value meets its limit when past it by at most this fraction of the limit (1e-7: 0.9 nm of a
# 9 mm limit, 3e-5 deg of full flexion; above the 1e-8 by which the program's complementarity
# relaxation and the loading from zero differ). The program aims ``BACKOFF`` inside each limit.
LIMIT_TOLERANCE = 1e-7
# A constraint is active when its margin is below this fraction of its limit (the program's
# back-off from each limit is 1e-6 of it).
ACTIVE = 1e-4
BACKOFF = 1e-6
UNIT_SUFFIXES = {"_Nmm": "N mm", "_mm": "mm", "_deg": "deg", "_N": "N", "_MPa": "MPa"}


def unit_of(quantity: str) -> str:
    """The unit a quantity's name ends with (``bowstringing_mm`` -> mm)."""
    return next((u for s, u in UNIT_SUFFIXES.items() if quantity.endswith(s)), "")


def _bowstringing(row, joints):
    values = [row[f"bowstringing_{j}_mm"] for j in joints if f"bowstringing_{j}_mm" in row]
    return max(values) if values else None


def _rof(row, joints):
    if "rof_deg" in row:
        return row["rof_deg"]
    return sum(row[f"theta_{j}_deg"] for j in ("MCP", "PIP", "DIP"))


def _pulley_stress(row, joints):
    if "pulley_stress_MPa" in row:  # the batch's table has the worst already
        return row["pulley_stress_MPa"]
    return max((v for k, v in row.items() if k.startswith("stress_") and k.endswith("_MPa")), default=0.0)


def _worst_bowstringing_column(row, joints):
    present = [f"bowstringing_{j}_mm" for j in joints if f"bowstringing_{j}_mm" in row]
    return max(present, key=row.get) if present else None


def _worst_stress_column(row, joints):
    present = [k for k in row if k.startswith("stress_") and k.endswith("_MPa")]
    return max(present, key=row.get) if present else None


def _output(name: str) -> Callable:
    """A measure that reads one named output of the state (None where the model has none)."""
    return lambda row, joints: row.get(name)


def _scaled_row(term, bound, upper: bool):
    """term / bound - 1, kept ``BACKOFF`` inside the limit (at most -BACKOFF, or at least +BACKOFF)."""
    return (term / bound - 1, -math.inf, -BACKOFF) if upper else (term / bound - 1, BACKOFF, math.inf)


@dataclass(frozen=True)
class Requirement:
    """A limit on one verified quantity (units in its name)."""

    quantity: str
    upper: bool
    range: tuple[float, float]
    label: str  # formatted with t (the tension, N) and joints
    measure: Callable | None = None  # (row of named outputs, constrained joints) -> value or None
    nlp: Callable | None = None  # (context) -> terms that must meet the bound
    stage: str = "scenario"
    row: Callable | None = None  # (term, bound symbol, context) -> (expression, low, high)
    needs: Callable | None = None  # (design) -> what the design lacks for it, or None
    solve_needs: Callable | None = None  # the same for solve and pareto only (check measures it on the loading)
    solve: str = "bound"  # in solve: a "bound" (sweepable by pareto), a "case" (one more equilibrium), or ""
    spec: bool = True  # a requirement of a spec (check)
    sweep: bool = False  # a filter of a sweep's best designs
    takes_tension: bool = False  # something the least tension can be solved for
    at_zero: bool = False  # measured with the tendon let go (0 N)
    actuator: bool = False  # measured on the actuator's columns (stroke, work: along the path from 0 N)
    checked: Callable | None = None  # check's own measure: (probe, limit) -> value (a stepped release, ...)
    column: Callable | None = None  # (row, joints) -> the output whose derivative check's suggestion follows
    short: str = ""  # its name in a figure's legend
    doc: str = ""

    @property
    def key(self) -> str:
        return f"{self.quantity}_{'max' if self.upper else 'min'}"

    @property
    def unit(self) -> str:
        return unit_of(self.quantity)

    @property
    def span(self) -> tuple:
        """(low, high, " unit"): the physical range of the bound, for ``tpsopt.design.errors.number``."""
        return (*self.range, f" {self.unit}" if self.unit else "")

    @property
    def sense(self) -> str:
        return "max" if self.upper else "min"

    def nlp_row(self, term, bound, context=None):
        """One program row of a term of this requirement against its bound (a program parameter)."""
        return self.row(term, bound, context) if self.row else _scaled_row(term, bound, self.upper)

    def worst(self, values):
        """The worst of several values (over stiffness scenarios): the largest of an upper limit's."""
        return max(values) if self.upper else min(values)


@dataclass(frozen=True)
class Objective:
    """What ``solve`` optimises: a quantity, its sense and how close two values tie."""

    name: str
    quantity: str
    sense: str  # "maximize" or "minimize"
    tie: float  # two values closer than this are a tie (solver noise, not a better design)
    disagree: float  # the starts disagree when half end further than this from the best
    needs: Callable | None = None
    scale: float = 1.0  # the program minimises +-value / scale
    epigraph: str = "always"  # "always", "several" (robust), "none", or "release" (the release block's)
    terms: Callable | None = None  # (scenario contexts, program context) -> terms of the value
    least: bool = False  # the tie-break and pareto's knees can minimise it among ties

    @property
    def unit(self) -> str:
        return unit_of(self.quantity)

    def better(self, a: float, b: float) -> bool:
        """Whether objective value a is better than b."""
        return a > b if self.sense == "maximize" else a < b


def _needs_object(design):
    return None if design.grasped is not None else "needs an object (object: {kind: cylinder|plane, ...})"


def _needs_friction(design):
    return None if design.has_friction else ("needs the friction model: give the pulleys' friction or "
                                             "finger.ground_friction (0 for a release without friction)")


def _needs_held_object(design):
    if design.grasped is not None and design.grasped.friction > 0:
        return None
    return "needs an object with friction (object.friction > 0): the fingertip is held where it touches by friction"


def _needs_extensor_or_loads(design):
    if design.extensor is not None or design.loads or design.grasped is not None:
        return None
    return ("needs an extensor (tendons.extensor), loads or an object: without them the ROF at 0 N is the sum of the "
            "neutral angles, fixed")


def _needs_extensor(design):
    return None if design.extensor is not None else "needs an extensor (tendons.extensor)"


def _needs_no_friction_in_solve(design):
    return None if not design.has_friction else (
        "is the work of the path taken: with friction it is measured on the loading only (check), not bounded "
        "by solve or a sweep (without friction it is the energy stored, a function of the state)")


def _rof_row(term, bound, context):
    # inside the limit, but never past full flexion (where the loading's ROF is exact)
    aim = context.fmin(bound * (1 + BACKOFF), context.full_flexion_deg)
    return 1 - term / aim, -math.inf, 0.0


def _unscaled_upper_row(term, bound, context):
    return term - bound, -math.inf, -BACKOFF  # the bound may be 0 or negative (a hyperextended finger)


def _full_flexion(probe, limit):
    return probe.full_flexion_tension_N(limit)


CATALOGUE: dict[str, Requirement] = {r.key: r for r in (
    Requirement("rof_deg", False, (0.0, 270.0), "ROF at {t:g} N", _rof,
                lambda c: [c.rof_deg], row=_rof_row, takes_tension=True, short="ROF",
                column=lambda row, joints: "rof_deg",
                doc="range of flexion at the tension (sum of the three joint angles)"),
    Requirement("bowstringing_mm", True, (0.1, 100.0), "bowstringing at {t:g} N ({joints})", _bowstringing,
                lambda c: c.bowstringing_terms, sweep=True, column=_worst_bowstringing_column, short="Bw",
                doc="the tendon's largest distance from the joint centres (over `bowstringing_joints`)"),
    Requirement("pulley_stress_MPa", True, (1e-3, 1000.0), "pulley stress at {t:g} N", _pulley_stress,
                lambda c: c.stress_terms, sweep=True, column=_worst_stress_column, short="PS",
                doc="the most loaded pulley's stress, axial plus bending (magnitudes)"),
    Requirement("full_flexion_tension_N", True, (1e-3, 1000.0), "tension for full flexion", solve="case",
                checked=_full_flexion, doc="the tension at which the last joint locks (one more equilibrium in "
                "`solve`: every joint at its limit)"),
    Requirement("release_hysteresis_deg", True, (0.0, 270.0), "release from {t:g} N: ROF hysteresis",
                solve="", needs=_needs_friction, checked=lambda probe, limit: probe.release["hysteresis_deg"],
                doc="released step by step, how far the ROF stays above the loading's (`check` only)"),
    Requirement("release_extends_N", False, (1e-3, 1000.0), "release from {t:g} N: extends below",
                _output("release_extends_N"), stage="release", needs=_needs_friction, short="holds to",
                checked=lambda probe, limit: probe.release["extends_below_N"],
                doc="released, the tension below which the finger starts to open"),
    Requirement("grasp_force_N", False, (1e-3, 1000.0), "grasp force at {t:g} N", _output("grasp_force_N"),
                lambda c: [sum(f) for f in c.contact_forces_N], stage="program", needs=_needs_object,
                takes_tension=True, short="grasp", doc="the object's pushes on the three phalanges, summed"),
    Requirement("fingertip_force_N", False, (1e-3, 1000.0), "fingertip force at {t:g} N",
                _output("fingertip_force_N"), lambda c: [f[2] for f in c.contact_forces_N], stage="program",
                needs=_needs_object, takes_tension=True, short="tip", doc="the object's push on the distal phalanx"),
    Requirement("residual_flexion_deg", True, (-90.0, 270.0), "ROF at 0 N", _output("residual_flexion_deg"),
                lambda c: [c.rof_deg], stage="released", row=_unscaled_upper_row, needs=_needs_extensor_or_loads,
                at_zero=True, short="ROF at 0 N", doc="the ROF left with the tendon let go (an extensor or loads)"),
    Requirement("pinch_force_N", False, (1e-3, 1000.0), "held pinch force at {t:g} N", _output("pinch_force_N"),
                lambda c: [c.normal_force_N], stage="pinch", needs=_needs_held_object, takes_tension=True,
                short="pinch",
                checked=lambda probe, limit: probe.pinch_force_N,
                doc="the fingertip held where it first touched: the object's normal force"),
    Requirement("stroke_mm", True, (0.1, 1000.0), "actuator stroke at {t:g} N", _output("stroke_mm"),
                lambda c: [c.stroke_mm], stage="unloaded", sweep=True, actuator=True, short="stroke",
                doc="the driven tendon's excursion since 0 N plus the cable's stretch (`actuator`)"),
    Requirement("work_Nmm", True, (1e-3, 1e5), "actuator work at {t:g} N", _output("work_Nmm"),
                lambda c: [c.work_Nmm], stage="unloaded", solve_needs=_needs_no_friction_in_solve, sweep=True,
                actuator=True, short="work", doc="the actuator's work from 0 N (tension times stroke, integrated)"),
    Requirement("extensor_least_tension_N", False, (0.0, 1000.0), "extensor's least tension up to {t:g} N",
                _output("extensor_least_tension_N"), lambda c: c.extensor_tension_terms, stage="unloaded",
                needs=_needs_extensor, short="ext. least",
                doc="the extensor's least tension over the loading (a cable on a spool must stay taut)"),
    Requirement("extensor_greatest_tension_N", True, (1e-3, 1000.0), "extensor's greatest tension up to {t:g} N",
                _output("extensor_greatest_tension_N"), lambda c: c.extensor_tension_terms, stage="unloaded",
                needs=_needs_extensor, short="ext. most",
                doc="the extensor's greatest tension over the loading (how hard it fights the flexor)"),
    Requirement("tension_N", True, (1e-3, 1000.0), "tension", _output("tension_N"), lambda c: [c.tension_N],
                stage="program", spec=False, short="T", doc="the actuator tension (free in the problem)"),
)}

OBJECTIVES: dict[str, Objective] = {o.name: o for o in (
    Objective("rof", "rof_deg", "maximize", 0.01, 1.0, scale=1 / math.radians(1), epigraph="several",
              terms=lambda scenarios, program: [s.rof_deg for s in scenarios]),
    Objective("release_extends", "release_extends_N", "maximize", 1e-3, 0.05, needs=_needs_friction, scale=10.0,
              epigraph="release"),
    Objective("grasp_force", "grasp_force_N", "maximize", 1e-3, 0.05, needs=_needs_object, scale=10.0,
              epigraph="several", terms=lambda scenarios, program: [sum(f) for f in program.contact_forces_N]),
    Objective("tension", "tension_N", "minimize", 1e-3, 0.05, epigraph="none",
              terms=lambda scenarios, program: [program.tension_N]),
    Objective("stroke", "stroke_mm", "minimize", 1e-4, 0.05, scale=10.0, epigraph="several",
              terms=lambda scenarios, program: [s.stroke_mm for s in scenarios]),
    Objective("work", "work_Nmm", "minimize", 1e-3, 0.05, needs=_needs_no_friction_in_solve, scale=100.0,
              epigraph="several", terms=lambda scenarios, program: [s.work_Nmm for s in scenarios]),
    Objective("bowstringing", "bowstringing_mm", "minimize", 1e-3, 0.05, scale=10.0, least=True,
              terms=lambda scenarios, program: [t for s in scenarios for t in s.bowstringing_terms]),
    Objective("pulley_stress", "pulley_stress_MPa", "minimize", 1e-3, 0.05, least=True,
              terms=lambda scenarios, program: [t for s in scenarios for t in s.stress_terms]),
)}


# A hand's own quantities (``tpsopt.solvers.hand``: measured on a hand loading's summary), and the
# finger requirements a hand problem holds every finger to (measured on each finger's final state).
HAND_REQUIREMENTS: dict[str, Requirement] = {r.key: r for r in (
    Requirement("fingertip_touch_spread_mm", True, (0.0, 100.0), "fingertip touch spread",
                lambda row, joints: row.get("fingertip_touch_spread_mm"), solve="", spec=False, short="spread",
                doc="per actuator driving several fingers, the spread of its stroke at their fingertips' first "
                    "touches of the object (0: they close together)"),
)}
HAND_FINGER_REQUIREMENTS = tuple(k for k, r in CATALOGUE.items() if r.quantity in (
    "bowstringing_mm", "pulley_stress_MPa", "grasp_force_N", "fingertip_force_N"))
# and the bounds it holds the differential's actuator to (its final tension and stroke)
HAND_ACTUATOR_REQUIREMENTS = tuple(k for k, r in CATALOGUE.items() if r.upper and r.quantity in (
    "tension_N", "stroke_mm"))
HAND_OBJECTIVES: dict[str, Objective] = {o.name: o for o in (
    Objective("fingertip_touch_spread", "fingertip_touch_spread_mm", "minimize", 1e-6, 0.01, epigraph="none"),
    Objective("tension", "tension_N", "minimize", 1e-6, 0.01, epigraph="none"),  # for a grasp: a grasp bound
    Objective("stroke", "stroke_mm", "minimize", 1e-6, 0.01, epigraph="none"),  # the same
    Objective("grasp_force", "grasp_force_N", "maximize", 1e-6, 0.01, epigraph="none"),
)}


def requirement(key: str) -> Requirement:
    """The catalogue entry of a bound or spec key (KeyError if there is none)."""
    return CATALOGUE[key]


def by_quantity(quantity: str) -> Requirement:
    """The catalogue entry that limits a quantity."""
    return next(r for r in CATALOGUE.values() if r.quantity == quantity)


def bound_keys() -> tuple[str, ...]:
    """The keys a problem may bound (``constraints``) and ``pareto`` may sweep, in catalogue order."""
    return tuple(k for k, r in CATALOGUE.items() if r.solve == "bound")


def case_keys() -> tuple[str, ...]:
    """The requirements ``solve`` meets by one more equilibrium of the program, checked after."""
    return tuple(k for k, r in CATALOGUE.items() if r.solve == "case")


def spec_keys() -> tuple[str, ...]:
    """The scalar requirements a spec may state, in catalogue order."""
    return tuple(k for k, r in CATALOGUE.items() if r.spec)


def sweep_keys() -> tuple[str, ...]:
    """The bounds a sweep may filter its best designs by."""
    return tuple(k for k, r in CATALOGUE.items() if r.sweep)


def quantities() -> tuple[str, ...]:
    """Every verified quantity of the catalogue."""
    return tuple(r.quantity for r in CATALOGUE.values())


def measure(row, joints, keys=None) -> dict:
    """Every catalogued quantity a state's named outputs (``row``) give, by quantity (``keys``:
    only those of these requirements)."""
    out = {}
    for r in CATALOGUE.values() if keys is None else [CATALOGUE[k] for k in keys if k in CATALOGUE]:
        value = r.measure(row, joints) if r.measure else None
        if value is not None:
            out[r.quantity] = float(value)
    return out


def on_pinch(keys) -> bool:
    """Whether any catalogued key of ``keys`` is measured on the held fingertip (stage ``pinch``:
    simulated apart from the loading)."""
    return any(k in CATALOGUE and CATALOGUE[k].stage == "pinch" for k in keys)


def on_states(keys) -> bool:
    """Whether every catalogued key of ``keys`` is measured on a state's own outputs, as a
    loading's exact states give them without its curve (``tpsopt.solvers.loading.ExactStates``):
    none on the actuator's columns or the held pinch."""
    return not on_pinch(keys) and not any(k in CATALOGUE and CATALOGUE[k].actuator for k in keys)


def worst_of(metrics: list[dict]) -> dict:
    """The worst of each quantity over stiffness scenarios (the least ROF, the most bowstringing,
    ...); the tension is the first scenario's (all share it)."""
    out = {}
    for q in metrics[0]:
        entry = next((r for r in CATALOGUE.values() if r.quantity == q), None)
        out[q] = entry.worst([m[q] for m in metrics]) if entry and q != "tension_N" else metrics[0][q]
    return out


def meets(value: float, limit: float, upper: bool) -> bool:
    """Whether ``value`` meets ``limit`` (at most it when ``upper``, else at least it)."""
    slack = LIMIT_TOLERANCE * max(abs(limit), 1.0)
    return value <= limit + slack if upper else value >= limit - slack


def margin(value: float, limit: float, upper: bool) -> float:
    """How far ``value`` is inside ``limit`` (negative: past it), in the limit's units."""
    return limit - value if upper else value - limit


def violations(bounds: dict, metrics: dict) -> dict:
    """The bounds (by key) that a design's metrics (by quantity) do not meet, each with how far
    past it (positive); a bounded quantity the metrics lack is not met (by the bound's size)."""
    out = {}
    for key, limit in bounds.items():
        entry = CATALOGUE.get(key)
        if entry is None or entry.solve != "bound":
            continue
        if entry.quantity not in metrics:
            out[key] = abs(limit)
        elif not meets(metrics[entry.quantity], limit, entry.upper):
            out[key] = -margin(metrics[entry.quantity], limit, entry.upper)
    return out


def missing(key: str, design, solving: bool = False) -> str | None:
    """What a design lacks for a requirement or objective (None if nothing); ``solving``: as a
    bound or objective of ``solve`` or ``pareto`` (some are measured on the loading only)."""
    entry = CATALOGUE.get(key) or OBJECTIVES.get(key)
    if entry is None:
        return None
    for needs in (entry.needs, getattr(entry, "solve_needs", None) if solving else None):
        lack = needs(design) if needs else None
        if lack:
            return lack
    return None


def markdown_table() -> str:
    """The catalogue as a Markdown table (the documentation's requirements page): key, unit, sense, use."""
    lines = ["| key | sense | bound (unit) | used by | what it limits |", "|---|---|---|---|---|"]
    for r in CATALOGUE.values():
        where = ", ".join(w for w, on in (("solve", r.solve), ("pareto", r.solve == "bound"), ("check", r.spec),
                                           ("sweep", r.sweep)) if on)
        lines.append(f"| `{r.key}` | {'at most' if r.upper else 'at least'} | {r.range[0]:g} to {r.range[1]:g} "
                     f"{r.unit} | {where} | {r.doc} |")
    lines += ["", "| objective | quantity | tie |", "|---|---|---|"]
    lines += [f"| `{o.sense}: {o.name}` | `{o.quantity}` | {o.tie:g} {o.unit} |" for o in OBJECTIVES.values()]
    lines += ["", "A hand problem's (`solve HAND-PROBLEM.yaml`): the hand's own bounds and objectives, the "
              f"finger bounds it holds every finger to ({', '.join(f'`{k}`' for k in HAND_FINGER_REQUIREMENTS)}) "
              f"and the actuator's ({', '.join(f'`{k}`' for k in HAND_ACTUATOR_REQUIREMENTS)}: its final "
              "tension and stroke).",
              "", "| key | sense | bound (unit) | what it limits |", "|---|---|---|---|"]
    lines += [f"| `{r.key}` | {'at most' if r.upper else 'at least'} | {r.range[0]:g} to {r.range[1]:g} {r.unit} | "
              f"{r.doc} |" for r in HAND_REQUIREMENTS.values()]
    what = {"fingertip_touch_spread": "the least spread of the differential's fingertip touches",
            "tension": "the least actuator tension at which each of its fingers pushes the grasp bound",
            "stroke": "the least actuator stroke at which each of its fingers pushes the grasp bound",
            "grasp_force": "the most total push of its fingers at the actuator's final tension"}
    lines += [f"| `{o.sense}: {o.name}` | objective | {o.unit} | {what[o.name]} |" for o in HAND_OBJECTIVES.values()]
    return "\n".join(lines)

