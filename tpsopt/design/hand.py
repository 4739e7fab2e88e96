"""A hand file: several fingers on a palm, driven by shared actuators through their routings.

The hand's frame is each finger's drawing frame moved to the finger's base: x along the straight
fingers (distal), y dorsal (the palm toward -y), z across the hand; ``base_mm`` places each
finger's MCP in it, and every finger flexes in its own plane z = z_base. An actuator drives
tendons of one or more fingers:

- ``independent``: one tendon;
- ``series``: one cable through several fingers in turn: the same tension in each (less, with
  ``friction``, a capstan factor exp(-mu theta) at each transfer from one finger to the next;
  Euler-Eytelwein), the actuator's stroke the sum of the fingers' strokes;
- ``differential``: a whiffletree or pulley differential: tendon i carries ``ratio`` r_i of the
  actuator's tension (sum r_i = 1) and by virtual work the actuator's stroke is sum r_i s_i, so a
  finger the object blocks lets the others close on.

The object is a ``cylinder`` whose axis runs across the hand (along z; its section in every
finger's plane is the same circle) or a ``sphere`` (its section in a finger's plane a circle of
radius sqrt(R^2 - dz^2), none where the plane misses it). Nothing here computes: the loading is
``tpsopt.solvers.hand``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

from tpsopt.design import keypaths
from tpsopt.design import requirements as catalogue
from tpsopt.design.domain import Actuator, Design, GraspedObject, Loading
from tpsopt.design.errors import LIMITS, ConfigError, check_keys, number, numbers, show, under, whole
from tpsopt.design.errors import choice as _choice
from tpsopt.design.errors import name as valid_name
from tpsopt.design.schema import ACTUATOR_KEYS, is_hand, read_actuator, read_design, read_yaml  # noqa: F401 (is_hand: importable from here too)

ROUTINGS = ("independent", "series", "differential")
HAND_FILE_KEYS = ("name", "fingers", "actuators", "object", "loading")
HAND_FILE_REQUIRED = ("fingers", "actuators")
HAND_FINGER_KEYS = ("base_mm", "design", "finger", "pulleys", "tendons", "loads")
ACTUATOR_BLOCK_KEYS = ("routing", "tendons", "friction", *ACTUATOR_KEYS)
BRANCH_KEYS = ("finger", "tendon", "ratio")
HAND_OBJECT_KEYS = {"cylinder": ("kind", "diameter_mm", "centre_mm", "friction"),
                    "sphere": ("kind", "diameter_mm", "centre_mm", "friction")}
HAND_LOADING_KEYS = ("control", "tension_N", "stroke_mm", "steps")
MAX_FINGERS = 5
RATIO_SUM_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Branch:
    """One tendon an actuator drives: its finger and tendon, ``tension_factor`` (its tension per
    newton of the actuator's) and ``stroke_weight`` (the actuator's stroke per mm of its stroke)."""

    finger: str
    tendon: str
    tension_factor: float
    stroke_weight: float


@dataclass(frozen=True)
class HandActuator:
    """An actuator of the hand: its routing, the tendons it drives (in order from the actuator)
    and its cable and limits (``actuator`` as in a design file)."""

    name: str
    routing: str
    branches: tuple[Branch, ...]
    cable: Actuator
    friction: float = 0.0  # a series routing's coefficient at each transfer
    wrap_deg: float = 0.0

    @property
    def ratios(self) -> tuple[float, ...]:
        """A differential's ratios (its branches' shares), in the order of ``branches``; else ()."""
        return tuple(b.tension_factor for b in self.branches) if self.routing == "differential" else ()

    @property
    def compliance_mm_per_N(self) -> float:
        return self.cable.compliance_mm_per_N


@dataclass(frozen=True)
class HandObject:
    """The object the fingers close on, in the hand's frame (mm): a cylinder along z through
    (x, y), or a sphere centred at (x, y, z)."""

    kind: str
    diameter_mm: float
    centre_mm: tuple[float, ...]
    friction: float = 0.0  # Coulomb's coefficient: with it, each fingertip's held pinch (by tension)

    def section(self, z_mm: float) -> tuple[float, float, float] | None:
        """Its section in the plane z = z_mm: (x, y, diameter) in mm, or None if the plane misses it."""
        x, y = self.centre_mm[:2]
        if self.kind == "cylinder":
            return x, y, self.diameter_mm
        dz = z_mm - self.centre_mm[2]
        radius = self.diameter_mm / 2
        if abs(dz) >= radius:
            return None
        return x, y, 2 * math.sqrt(radius**2 - dz**2)


@dataclass(frozen=True)
class HandFinger:
    """A finger of the hand: its design (finger, pulleys, tendons; its loading and object are the
    hand's) and its base, the MCP's position in the hand's frame (mm)."""

    name: str
    design: Design
    base_mm: tuple[float, float, float]


@dataclass(frozen=True)
class Hand:
    """A validated hand file."""

    name: str
    fingers: tuple[HandFinger, ...]
    actuators: tuple[HandActuator, ...]
    grasped: HandObject | None
    control: str  # tension or stroke
    targets: dict  # actuator -> final tension (N) or stroke (mm)
    steps: int
    source: str = ""

    @property
    def object_centre_mm(self) -> tuple[float, float, float]:
        """The object's centre in the hand's frame, mm: a sphere's; a cylinder's on its axis at the
        fingers' mean z across the hand (where the support's moment is taken)."""
        g = self.grasped
        if g.kind == "sphere":
            return g.centre_mm
        return (*g.centre_mm[:2], sum(f.base_mm[2] for f in self.fingers) / len(self.fingers))

    def finger(self, name: str) -> HandFinger:
        return next(f for f in self.fingers if f.name == name)

    def branches_of(self, finger: str) -> list[tuple[HandActuator, Branch]]:
        return [(a, b) for a in self.actuators for b in a.branches if b.finger == finger]

    def finger_design(self, finger: HandFinger, tensions_N: dict[str, float] | None = None) -> Design:
        """The finger as a single-finger design: the object's section in its plane, moved to its
        base, and a loading of ``steps`` to the tendon tensions the actuators' ``tensions_N`` give
        (default the targets; with control stroke, a nominal 1 N each: the coupled loading sets them)."""
        tensions = tensions_N or {a.name: (self.targets[a.name] if self.control == "tension" else 1.0)
                                  for a in self.actuators}
        by_tendon = {b.tendon: b.tension_factor * tensions[a.name] for a, b in self.branches_of(finger.name)}
        names = [t for t, _ in finger.design.tendons]
        fdp, fds = by_tendon.get("FDP", 0.0), by_tendon.get("FDS", 0.0)
        share = fds / (fdp + fds) if len(names) == 2 else (1.0 if names == ["FDS"] else 0.0)
        loading = Loading(tension_N=max(fdp, fds), fds_share=share, steps=self.steps)
        return replace(finger.design, loading=loading, grasped=self.section_object(finger),
                       name=f"{self.name}.{finger.name}")

    def section_object(self, finger: HandFinger) -> GraspedObject | None:
        if self.grasped is None:
            return None
        section = self.grasped.section(finger.base_mm[2])
        if section is None:
            return None
        x, y, d = section
        return GraspedObject("cylinder", x - finger.base_mm[0], y - finger.base_mm[1], diameter_mm=d,
                             friction=self.grasped.friction)


def _read_finger(name: str, data, folder: Path) -> HandFinger:
    path = f"fingers.{name}"
    check_keys(data, path, HAND_FINGER_KEYS, required=("base_mm",))
    base = tuple(numbers(data["base_mm"], f"{path}.base_mm", 3, minimum=-300.0, maximum=300.0))
    if "design" in data:
        for key in ("finger", "pulleys", "tendons", "loads"):
            if key in data:
                raise ConfigError(f"{path}.{key}", "a finger from a design file takes its finger, pulleys and "
                                  "tendons from there; remove this key or the design key")
        file = data["design"]
        if not isinstance(file, str) or not file:
            raise ConfigError(f"{path}.design", f"must be a design file's path (from the hand file's folder); "
                              f"got {show(file)}")
        with under(f"{path}.design"):
            given = read_yaml(folder / file)
        for key in ("object", "actuator"):
            if key in given:
                raise ConfigError(f"{path}.design", f"{file} has an {key} key: in a hand the object and the "
                                  "actuators are the hand file's; use a design without it")
        with under(f"{path}.design"):  # its loading is read (and checked) but the hand's loads the finger
            design = read_design(given, name=name, source=str(folder / file))
    else:
        if "tendons" not in data:
            raise ConfigError(f"{path}.tendons", "is required (or a design file: design: FILE.yaml)")
        with under(path):
            design = read_design({k: v for k, v in data.items() if k != "base_mm"}, name=name)
    return HandFinger(name, design, base)


def _read_branches(name: str, data, routing: str, fingers: dict) -> tuple[list, list]:
    path = f"actuators.{name}.tendons"
    counts = {"independent": (1, 1), "series": (2, MAX_FINGERS * 2), "differential": (2, MAX_FINGERS * 2)}[routing]
    if not isinstance(data, list) or not counts[0] <= len(data) <= counts[1]:
        many = "one tendon" if routing == "independent" else f"{counts[0]} to {counts[1]} tendons"
        raise ConfigError(path, f"a {routing} routing drives {many}, each {{finger, tendon"
                          f"{', ratio' if routing == 'differential' else ''}}}; got {show(data)}")
    out, ratios = [], []
    for k, item in enumerate(data):
        where = f"{path}[{k}]"
        required = ("finger", "tendon", "ratio") if routing == "differential" else ("finger", "tendon")
        check_keys(item, where, BRANCH_KEYS if routing == "differential" else BRANCH_KEYS[:2], required=required)
        finger = _choice(item["finger"], f"{where}.finger", tuple(fingers))
        tendon = _choice(item["tendon"], f"{where}.tendon", tuple(t for t, _ in fingers[finger].design.tendons))
        if (finger, tendon) in [(b[0], b[1]) for b in out]:
            raise ConfigError(where, f"names {finger}'s {tendon} twice")
        if routing == "differential":
            ratios.append(number(item["ratio"], f"{where}.ratio", positive=True, maximum=1.0))
        out.append((finger, tendon))
    if routing == "differential" and abs(sum(ratios) - 1) > RATIO_SUM_TOLERANCE:
        raise ConfigError(path, f"a differential's ratios (the shares of the actuator's tension) must sum to 1; "
                          f"they sum to {sum(ratios):.6g}")
    return out, ratios


def _read_actuator(name: str, data, fingers: dict) -> HandActuator:
    path = f"actuators.{name}"
    check_keys(data, path, ACTUATOR_BLOCK_KEYS, required=("routing", "tendons"))
    routing = _choice(data["routing"], f"{path}.routing", ROUTINGS)
    pairs, ratios = _read_branches(name, data["tendons"], routing, fingers)
    mu, wrap = 0.0, 0.0
    if "friction" in data:
        if routing != "series":
            raise ConfigError(f"{path}.friction", "is a series routing's (its transfers between fingers); the "
                              f"{routing} routing has none here: remove it")
        check_keys(data["friction"], f"{path}.friction", ("coefficient", "wrap_deg"),
                   required=("coefficient", "wrap_deg"))
        mu = number(data["friction"]["coefficient"], f"{path}.friction.coefficient", within="friction")
        wrap = number(data["friction"]["wrap_deg"], f"{path}.friction.wrap_deg", minimum=0.0, maximum=360.0)
    if routing == "differential":
        branches = [Branch(f, t, r, r) for (f, t), r in zip(pairs, ratios, strict=True)]
    else:
        loss = math.exp(-mu * math.radians(wrap))
        branches = [Branch(f, t, loss**k, 1.0) for k, (f, t) in enumerate(pairs)]
    cable = {k: v for k, v in data.items() if k in ACTUATOR_KEYS}
    with under(path, "actuator"):
        actuator = read_actuator(cable, "actuator") or Actuator()
    return HandActuator(name, routing, tuple(branches), actuator, mu, wrap)


def _read_object(data) -> HandObject | None:
    if data is None:
        return None
    if not isinstance(data, dict):
        raise ConfigError("object", f"must be a cylinder or a sphere {{kind: ...}}; got {show(data)}")
    kind = _choice(data.get("kind"), "object.kind", tuple(HAND_OBJECT_KEYS))
    check_keys(data, "object", HAND_OBJECT_KEYS[kind], required=HAND_OBJECT_KEYS[kind][:3])
    count = 2 if kind == "cylinder" else 3
    centre = numbers(data["centre_mm"], "object.centre_mm", count, minimum=-500.0, maximum=500.0)
    return HandObject(kind, number(data["diameter_mm"], "object.diameter_mm", positive=True, maximum=500.0),
                      tuple(centre), number(data.get("friction", 0.0), "object.friction", within="friction"))


def _read_loading(data, actuators: dict) -> tuple[str, dict, int]:
    data = {} if data is None else data
    check_keys(data, "loading", HAND_LOADING_KEYS)
    control = _choice(data.get("control", "tension"), "loading.control", ("tension", "stroke"))
    key = "tension_N" if control == "tension" else "stroke_mm"
    other = "stroke_mm" if control == "tension" else "tension_N"
    if other in data:
        raise ConfigError(f"loading.{other}", f"is for control: {'stroke' if control == 'tension' else 'tension'}; "
                          f"with control: {control} give loading.{key}")
    if key not in data:
        raise ConfigError(f"loading.{key}", f"is required: each actuator's final {key.split('_')[0]} "
                          f"({'N' if key == 'tension_N' else 'mm'}), e.g. {{{next(iter(actuators))}: "
                          f"{'10' if key == 'tension_N' else '20'}}}")
    given = data[key]
    check_keys(given, f"loading.{key}", tuple(actuators), required=tuple(actuators))
    targets = {a: number(given[a], f"loading.{key}.{a}", within=key) for a in actuators}
    steps = whole(data.get("steps", 200), "loading.steps", 1, LIMITS["steps"])
    return control, targets, steps


def read_hand(data, *, name="hand", source="", folder: Path = Path(".")) -> Hand:
    """Validate a hand from parsed YAML data (``folder``: where design files it names are found)."""
    if isinstance(data, dict) and "objective" in data:
        raise ConfigError("objective", "a hand file has no objective: this is a hand problem, for "
                          "`python -m tpsopt solve HAND-PROBLEM.yaml`")
    check_keys(data, "", HAND_FILE_KEYS, required=HAND_FILE_REQUIRED)
    hand_name = valid_name(data.get("name", name[: LIMITS["name_length"]]), "name")
    raw = data["fingers"]
    if not isinstance(raw, dict) or not 1 <= len(raw) <= MAX_FINGERS:
        raise ConfigError("fingers", f"must be a mapping of 1 to {MAX_FINGERS} fingers by name "
                          f"({{index: {{base_mm: [x, y, z], ...}}}}); got {show(raw)}")
    fingers = {}
    for key, value in raw.items():
        valid_name(key, f"fingers.{key}", "a finger's name")
        fingers[key] = _read_finger(str(key), value, folder)
    _check_bases(fingers)
    raw_act = data["actuators"]
    if not isinstance(raw_act, dict) or not 1 <= len(raw_act) <= 2 * MAX_FINGERS:
        raise ConfigError("actuators", f"must be a mapping of 1 to {2 * MAX_FINGERS} actuators by name "
                          f"({{motor: {{routing, tendons}}}}); got {show(raw_act)}")
    actuators = {str(k): _read_actuator(str(k), v, fingers) for k, v in raw_act.items()}
    _check_driven(fingers, actuators)
    control, targets, steps = _read_loading(data.get("loading"), actuators)
    hand = Hand(hand_name, tuple(fingers.values()), tuple(actuators.values()), _read_object(data.get("object")),
                control, targets, steps, source)
    return hand


@dataclass(frozen=True)
class FreeRatio:
    """A differential's ratios, per tendon its bounds and start (a fixed one: low = high); they
    sum to 1."""

    actuator: str
    low: tuple[float, ...]
    high: tuple[float, ...]
    start: tuple[float, ...]

    @property
    def free(self) -> bool:
        return any(lo < hi for lo, hi in zip(self.low, self.high, strict=True))


@dataclass(frozen=True)
class HandProblem:
    """A hand problem (``solve``): the hand at the start values, its differential's ratios, the
    objective (``tpsopt.design.requirements.HAND_OBJECTIVES``), the constraints' bounds by key and
    the other free values (the fingers' layouts, the spool)."""

    hand: Hand
    free: FreeRatio
    objective: str
    sense: str
    constraints: dict
    data: dict = field(default_factory=dict, compare=False)  # the hand's keys, the free values at their start
    layout: tuple = ()  # (finger, tpsopt.design.problem.FreeValue): each finger's free layout values
    shared: bool = False  # one layout for all fingers: a free value's path is one variable in every finger
    spool: tuple | None = None  # the differential's actuator's free spool radius: (low, high, start), mm

    def groups(self) -> list[list[tuple[str, object]]]:
        """The layout's program variables: the (finger, free value) pairs each one sets (one pair
        each, or with ``shared`` every finger's of one path)."""
        if not self.shared:
            return [[item] for item in self.layout]
        paths = list(dict.fromkeys(fv.path for _, fv in self.layout))
        return [[item for item in self.layout if item[1].path == p] for p in paths]

    def hand_data(self, ratios, values: dict | None = None, tension_N: float | None = None) -> dict:
        """The hand file's keys with the differential's ratios (per tendon), the layout's values
        (by (finger, path), in their keys' units) and, where given, the differential's actuator's
        final tension (N): a hand file."""
        import copy

        data = copy.deepcopy(self.data)
        if tension_N is not None:
            data["loading"]["tension_N"][self.free.actuator] = tension_N
        if "spool_radius_mm" in (values or {}):
            data["actuators"][self.free.actuator]["spool"]["radius_mm"] = values["spool_radius_mm"]
            values = {k: v for k, v in values.items() if k != "spool_radius_mm"}
        for tendon, ratio in zip(data["actuators"][self.free.actuator]["tendons"], ratios, strict=True):
            tendon["ratio"] = ratio
        for (finger, path), value in (values or {}).items():
            parts = keypaths.parse(path)
            node = data["fingers"][finger]
            for part in parts[:-1]:
                node = node[part]
            node[parts[-1]] = value
        return data


HAND_CONSTRAINTS = (*catalogue.HAND_REQUIREMENTS, *catalogue.HAND_FINGER_REQUIREMENTS,
                    *catalogue.HAND_ACTUATOR_REQUIREMENTS)


def read_hand_problem(data, *, name="hand", source="", folder: Path = Path(".")) -> HandProblem:
    """Validate a hand problem: a hand with free values (its one differential's ratios, its
    fingers' pulley and insertion values, the differential's actuator's spool radius), an
    ``objective`` and ``constraints``."""
    check_keys(data, "", (*HAND_FILE_KEYS, *HAND_PROBLEM_KEYS), required=(*HAND_FILE_REQUIRED, "objective"))
    sense, what = _read_objective(data["objective"])
    bounds = _read_bounds(data.get("constraints") or {})
    grasp = catalogue.by_quantity("grasp_force_N").key
    if what in ("tension", "stroke") and grasp not in bounds:
        raise ConfigError(f"constraints.{grasp}", f"is required with minimize: {what} (the push on the object each "
                          "of the differential's fingers must reach)")
    plain, free = _free_ratio(data)
    plain = {k: v for k, v in plain.items() if k not in HAND_PROBLEM_KEYS}
    plain, layout = _free_layout(plain)
    plain, spool = _free_spool(plain, free.actuator)
    hand = read_hand(plain, name=name, source=source, folder=folder)
    for b in next(a for a in hand.actuators if a.name == free.actuator).branches:
        if len(hand.branches_of(b.finger)) > 1:
            raise ConfigError(f"actuators.{free.actuator}.tendons", f"the finger {b.finger} has a tendon on another "
                              "actuator: the differential's fingers are driven by it alone")
    layout = _targets(layout, plain, hand, free)
    shared = data.get("shared_layout", False)
    if not isinstance(shared, bool):
        raise ConfigError("shared_layout", f"must be true or false; got {show(shared)}")
    if shared:
        _check_shared(layout, hand)
    _check_free(free, layout, spool, what)
    return HandProblem(hand, free, what, sense, bounds, plain, tuple(layout), shared, spool)


def _check_free(free: FreeRatio, layout, spool, objective: str) -> None:
    """At least one free value; a free spool only where the objective uses the actuator's limits."""
    if not free.free and not layout and spool is None:
        raise ConfigError("", "no free value: free the differential's ratios ({free: [low, high]} on a tendon's "
                          "ratio), a finger's pulley or insertion, or its actuator's spool.radius_mm")
    if spool is not None and objective == "fingertip_touch_spread":
        raise ConfigError(f"actuators.{free.actuator}.spool.radius_mm", "a free spool trades the actuator's force "
                          "against its travel, which the touch spread does not use: fix it, or choose another "
                          "objective")


def _free_spool(plain: dict, actuator: str) -> tuple[dict, tuple | None]:
    """The differential's actuator's spool radius free (``spool: {radius_mm: {free: [low, high],
    start}, torque_Nmm, turns}``): the data at its start and (low, high, start) in mm, or None."""
    import copy

    block = plain["actuators"][actuator]
    node = (block.get("spool") or {}).get("radius_mm") if isinstance(block.get("spool"), dict) else None
    if not isinstance(node, dict):
        return plain, None
    where = f"actuators.{actuator}.spool.radius_mm"
    check_keys(node, where, ("free", "start"), required=("free",))
    low, high = numbers(node["free"], f"{where}.free", 2, positive=True, maximum=200.0)
    if not low < high:
        raise ConfigError(f"{where}.free", f"needs low < high; got [{low:g}, {high:g}]")
    start = number(node.get("start", (low + high) / 2), f"{where}.start", minimum=low, maximum=high)
    plain = copy.deepcopy(plain)
    plain["actuators"][actuator]["spool"]["radius_mm"] = start
    return plain, (low, high, start)


HAND_PROBLEM_KEYS = ("objective", "constraints", "shared_layout")
LAYOUT_PARTS = ("pulleys", "tendons")  # where a finger's free values may be: its pulleys and insertions


def _free_layout(plain: dict) -> tuple[dict, list]:
    """Each inline finger's free values at their start (``tpsopt.design.problem.substitute_free``):
    the data and the (finger, free value) pairs."""
    from tpsopt.design.problem import substitute_free

    fingers = plain.get("fingers")
    if not isinstance(fingers, dict):
        return plain, []
    out = []
    for name, finger in fingers.items():
        if not isinstance(finger, dict):
            continue
        with under(f"fingers.{name}"):
            substituted, free = substitute_free({k: v for k, v in finger.items() if k != "base_mm"})
        for fv in free:
            if keypaths.parse(fv.path)[0] not in LAYOUT_PARTS or ".extensor." in f".{fv.path}.":
                raise ConfigError(f"fingers.{name}.{fv.path}", "cannot be free in a hand problem: a finger's "
                                  "pulleys' and insertions' values may be free")
        fingers[name] = {**substituted, **({"base_mm": finger["base_mm"]} if "base_mm" in finger else {})}
        out += [(name, fv) for fv in free]
    return plain, out


def _targets(layout, plain, hand, free: FreeRatio) -> list:
    """Each free layout value with the model value it sets (``with_target``), on a finger of the
    free differential (the program's fingers)."""
    from tpsopt.design.problem import with_target

    fingers = {b.finger for b in next(a for a in hand.actuators if a.name == free.actuator).branches}
    out = []
    for name, fv in layout:
        if name not in fingers:
            raise ConfigError(f"fingers.{name}.{fv.path}", f"only the fingers of the differential "
                              f"{free.actuator} may have free values")
        with under(f"fingers.{name}"):
            out.append((name, with_target(fv, plain["fingers"][name], hand.finger(name).design)))
    return out


def _check_shared(layout, hand) -> None:
    """One layout for all: each free path in every finger of the differential, with one set of bounds."""
    names = {n for n, _ in layout}
    for name, fv in layout:
        same = [g for n, g in layout if g.path == fv.path]
        if len(same) != len(names) or any((g.low, g.high) != (fv.low, fv.high) for g in same):
            raise ConfigError(f"fingers.{name}.{fv.path}.free", "with shared_layout each free value is in every "
                              "finger, with the same bounds")


def _read_objective(objective) -> tuple[str, str]:
    check_keys(objective, "objective", ("minimize", "maximize"))
    if len(objective) != 1:
        raise ConfigError("objective", f"must name one objective, {{minimize: NAME}} or {{maximize: NAME}}; got "
                          f"{show(objective)}")
    (sense, what), = objective.items()
    allowed = [o.name for o in catalogue.HAND_OBJECTIVES.values() if o.sense == sense]
    if what not in allowed:
        raise ConfigError(f"objective.{sense}", f"a hand problem can {sense} {', '.join(allowed)}; got {show(what)}")
    return sense, what


def _read_bounds(constraints) -> dict:
    check_keys(constraints, "constraints", HAND_CONSTRAINTS)
    bounds = {}
    for key, value in constraints.items():
        entry = catalogue.HAND_REQUIREMENTS.get(key) or catalogue.requirement(key)
        bounds[key] = number(value, f"constraints.{key}", within=(*entry.range, f" {entry.unit}"))
    return bounds


def _free_ratio(data) -> tuple[dict, FreeRatio]:
    """The data with the differential's ratios at their starts, and the ratios: each tendon's
    ``ratio`` a number (fixed) or ``{free: [low, high], start}``, the starts summing to 1; with two
    tendons the second's may be left out (1 less the first's). Without a free ratio, the hand's one
    differential, fixed."""
    import copy

    actuators = data.get("actuators") if isinstance(data.get("actuators"), dict) else {}
    name = _free_actuator(actuators)
    if name is None:
        return data, _fixed_ratio(actuators)
    where = f"actuators.{name}.tendons"
    tendons = data["actuators"][name]["tendons"]
    if data["actuators"][name].get("routing") != "differential":
        raise ConfigError(f"{where}", "free ratios are a differential's (routing: differential)")
    bounds = [_ratio_bounds(branch, f"{where}[{k}].ratio") for k, branch in enumerate(tendons)]
    if len(tendons) == 2 and bounds[1] is None and bounds[0][0] < bounds[0][1]:  # the second: 1 less the first
        low, high, start = bounds[0]
        bounds[1] = (1 - high, 1 - low, 1 - start)
    if any(b is None for b in bounds):
        k = bounds.index(None)
        raise ConfigError(f"{where}[{k}].ratio", "is required: a number (fixed) or {free: [low, high], start}")
    low, high, start = (tuple(b[i] for b in bounds) for i in range(3))
    _check_sums(where, low, high, start)
    plain = copy.deepcopy(data)
    for k, value in enumerate(start):
        plain["actuators"][name]["tendons"][k]["ratio"] = value
    return plain, FreeRatio(name, low, high, start)


def _free_actuator(actuators: dict) -> str | None:
    """The one actuator with a free ratio (None without one)."""
    found = sorted({name for name, block in actuators.items() if isinstance(block, dict)
                    for branch in (block.get("tendons") if isinstance(block.get("tendons"), list) else [])
                    if isinstance(branch, dict) and isinstance(branch.get("ratio"), dict)})
    if len(found) > 1:
        raise ConfigError("actuators", f"a hand problem frees one differential's ratios; found free ratios on "
                          f"{', '.join(found)}")
    return found[0] if found else None


def _check_sums(where: str, low, high, start) -> None:
    if abs(sum(start) - 1) > RATIO_SUM_TOLERANCE:
        raise ConfigError(where, f"the ratios' starts must sum to 1; they sum to {sum(start):.6g}")
    if sum(low) > 1 + RATIO_SUM_TOLERANCE or sum(high) < 1 - RATIO_SUM_TOLERANCE:
        raise ConfigError(where, f"no ratios within their bounds sum to 1 (the lows sum to {sum(low):.6g}, the "
                          f"highs to {sum(high):.6g})")


def _ratio_bounds(branch, where: str) -> tuple[float, float, float] | None:
    """A tendon's ratio as (low, high, start): a number fixed, or a free one; None where absent."""
    node = branch.get("ratio") if isinstance(branch, dict) else None
    if node is None:
        return None
    if not isinstance(node, dict):
        value = number(node, where, positive=True, maximum=1.0)
        return value, value, value
    check_keys(node, where, ("free", "start"), required=("free",))
    low, high = numbers(node["free"], f"{where}.free", 2, positive=True, maximum=1.0)
    if not low < high < 1:
        raise ConfigError(f"{where}.free", f"needs 0 < low < high < 1; got [{low:g}, {high:g}]")
    return low, high, number(node.get("start", (low + high) / 2), f"{where}.start", minimum=low, maximum=high)


def _fixed_ratio(actuators: dict) -> FreeRatio:
    """The hand's one differential, its ratios fixed (for free layouts or a spool alone)."""
    found = [(name, block["tendons"]) for name, block in actuators.items() if isinstance(block, dict)
             and block.get("routing") == "differential" and isinstance(block.get("tendons"), list)]
    if len(found) != 1:
        raise ConfigError("actuators", f"a hand problem is about one differential; the hand has {len(found)}")
    (name, tendons), = found
    ratios = tuple(number(t.get("ratio") if isinstance(t, dict) else None, f"actuators.{name}.tendons[{k}].ratio",
                          positive=True, maximum=1.0) for k, t in enumerate(tendons))
    return FreeRatio(name, ratios, ratios, ratios)


def with_spool(hand: Hand, actuator: str, radius_mm: float) -> Hand:
    """The hand with the actuator's spool radius set (mm)."""
    return replace(hand, actuators=tuple(replace(a, cable=replace(a.cable, spool_radius_mm=radius_mm))
                                         if a.name == actuator else a for a in hand.actuators))


def with_layout(hand: Hand, targets: dict) -> Hand:
    """The hand with its fingers' model values set (``targets``: by finger, parameter name)."""
    fingers = tuple(replace(f, design=f.design.with_values(targets[f.name])) if f.name in targets else f
                    for f in hand.fingers)
    return replace(hand, fingers=fingers)


def with_ratio(hand: Hand, free: FreeRatio, ratios) -> Hand:
    """The hand with the differential's ratios (one per tendon; with two, a number r stands for
    r and 1 - r)."""
    ratios = (ratios, 1 - ratios) if isinstance(ratios, int | float) else tuple(ratios)
    actuators = []
    for a in hand.actuators:
        if a.name == free.actuator:
            a = replace(a, branches=tuple(replace(b, tension_factor=r, stroke_weight=r)
                                                         for b, r in zip(a.branches, ratios, strict=True)))
        actuators.append(a)
    return replace(hand, actuators=tuple(actuators))


def _check_bases(fingers: dict) -> None:
    """Two fingers side by side must not overlap: their planes at least the sum of their bones'
    half widths apart across the hand (a phalanx is as wide as it is deep, the contact capsule)."""
    items = list(fingers.values())
    for i, a in enumerate(items):
        for b in items[i + 1:]:
            gap = abs(a.base_mm[2] - b.base_mm[2])
            need = (a.design.finger.bone_width_mm + b.design.finger.bone_width_mm) / 2
            if gap < need:
                raise ConfigError(f"fingers.{b.name}.base_mm", f"overlaps {a.name}: their planes are {gap:.3g} mm "
                                  f"apart across the hand (z), less than their bones' half widths, {need:.3g} mm")


def _check_driven(fingers: dict, actuators: dict) -> None:
    """Each finger driven by some actuator, each tendon by at most one."""
    seen = {}
    for a in actuators.values():
        for k, b in enumerate(a.branches):
            if (b.finger, b.tendon) in seen:
                raise ConfigError(f"actuators.{a.name}.tendons[{k}]", f"{b.finger}'s {b.tendon} is driven by "
                                  f"{seen[b.finger, b.tendon]} already; a tendon has one actuator")
            seen[b.finger, b.tendon] = a.name
    for f in fingers:
        if not any(b.finger == f for a in actuators.values() for b in a.branches):
            raise ConfigError("actuators", f"no actuator drives the finger {f}: route one of its tendons")


def load_hand_problem(path, data: dict | None = None) -> HandProblem:
    """Read and validate a hand problem file (ConfigError naming the key path); ``data``: the
    file already parsed (``read_yaml``)."""
    path = Path(path)
    data = read_yaml(path, "hand problem") if data is None else data
    return read_hand_problem(data, name=path.stem, source=str(path), folder=path.parent)


def load_hand(path, data: dict | None = None) -> Hand:
    """Read and validate a hand file; ``data``: the file already parsed (``read_yaml``).

    Raises
    ------
    ConfigError
        With a one-line message naming the key path and what is allowed.
    """
    path = Path(path)
    data = read_yaml(path, "hand") if data is None else data
    return read_hand(data, name=path.stem, source=str(path), folder=path.parent)


def hand_from_dict(data: dict, name: str = "hand", folder=".") -> Hand:
    """A hand from YAML-like data (the schema of a hand file), validated like a file."""
    return read_hand(data, name=name, folder=Path(folder))
