"""Design files: YAML to validated, immutable dataclasses.

Every error is a :class:`ConfigError` whose message is one line: the key path (``pulleys[1].at``)
and what is allowed there. Defaults are the paper's Table 1.
"""

from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass, field, replace
from pathlib import Path

import yaml

from tpsopt.design import keypaths
from tpsopt.names import (
    FINGER_PARAMETERS,
    INSERTION_PARAMETERS,
    JOINTS,
    LOADING_VALUES,
    PHALANGES,
    PULLEY_PARAMETERS,
    TENDONS,
)

KINDS = ("annular", "flexible")
PLACEMENTS = ("P", "C", "D")

# Table 1 of the paper.
TABLE1 = {
    "lengths_mm": (42.0, 27.0, 19.5),
    "flexure_length_mm": 5.0,
    "bone_width_mm": 7.0,
    "stiffness_Nmm_per_deg": (0.95, 0.60, 0.60),
    "neutral_deg": (0.0, 0.0, 0.0),
    "limits_deg": (90.0, 100.0, 80.0),
    "ground_pulley_mm": (-7.5, -5.0),
}
PULLEY_DEFAULTS = {"height_mm": 0.5, "width_mm": 1.0, "depth_mm": 10.0, "offset": 4.0}
INSERTION_DEFAULTS = {"height_mm": 0.5, "width_mm": 1.0, "offset": 4.0}
LOADING_DEFAULTS = {"tension_N": 8.0, "steps": 200}


class ConfigError(ValueError):
    """A design or problem file that cannot be used; the message names the key path."""

    def __init__(self, path: str, message: str):
        self.path = path
        super().__init__(f"{path}: {message}" if path else message)


@dataclass(frozen=True)
class Flexure:
    """A rectangular flexure strip: length along the finger, width out of plane, thickness in plane
    (mm), Young's modulus (MPa)."""

    length_mm: float
    width_mm: float
    thickness_mm: float
    youngs_modulus_MPa: float

    @property
    def second_moment_mm4(self) -> float:
        return self.width_mm * self.thickness_mm**3 / 12

    @property
    def stiffness_Nmm_per_deg(self) -> float:
        """The 1R pseudo-rigid-body stiffness K = E I / L, in N mm/deg."""
        return self.youngs_modulus_MPa * self.second_moment_mm4 / self.length_mm * math.pi / 180


@dataclass(frozen=True)
class Finger:
    """Finger data (Table 1 of the paper by default). Lengths mm, stiffness N mm/deg, angles deg."""

    lengths_mm: tuple[float, float, float] = TABLE1["lengths_mm"]
    flexure_length_mm: float = TABLE1["flexure_length_mm"]
    bone_width_mm: float = TABLE1["bone_width_mm"]
    stiffness_Nmm_per_deg: tuple[float, float, float] = TABLE1["stiffness_Nmm_per_deg"]
    neutral_deg: tuple[float, float, float] = TABLE1["neutral_deg"]
    limits_deg: tuple[float, float, float] = TABLE1["limits_deg"]
    ground_pulley_mm: tuple[float, float] = TABLE1["ground_pulley_mm"]
    flexures: tuple[Flexure, Flexure, Flexure] | None = None
    bone_youngs_modulus_MPa: float = 2000.0
    bone_depth_mm: float = 20.0

    def bone_span_mm(self, phalanx: int) -> tuple[float, float]:
        """Where bone is on a phalanx, between its flexures: mm from its proximal joint."""
        half = self.flexure_length_mm / 2
        return half, self.lengths_mm[phalanx] - half


@dataclass(frozen=True)
class Pulley:
    """A pulley: its base ``at_mm`` from its phalanx's proximal joint; sizes in mm."""

    name: str
    phalanx: str
    at_mm: float
    kind: str = "annular"
    height_mm: float = PULLEY_DEFAULTS["height_mm"]
    width_mm: float = PULLEY_DEFAULTS["width_mm"]
    depth_mm: float = PULLEY_DEFAULTS["depth_mm"]

    @property
    def phalanx_index(self) -> int:
        return PHALANGES.index(self.phalanx)

    @property
    def flexible(self) -> bool:
        return self.kind == "flexible"


@dataclass(frozen=True)
class Insertion:
    """A tendon attachment point (TAP): a bar of ``width_mm`` at ``height_mm``; the tendon ends at
    its proximal corner."""

    phalanx: str
    at_mm: float
    height_mm: float = INSERTION_DEFAULTS["height_mm"]
    width_mm: float = INSERTION_DEFAULTS["width_mm"]

    @property
    def phalanx_index(self) -> int:
        return PHALANGES.index(self.phalanx)


@dataclass(frozen=True)
class Loading:
    """Loading to ``tension_N`` in the more loaded tendon, in ``steps`` equal increments."""

    tension_N: float = LOADING_DEFAULTS["tension_N"]
    fds_share: float = 0.0
    steps: int = LOADING_DEFAULTS["steps"]


@dataclass(frozen=True)
class Design:
    """A validated design. ``pulleys`` are sorted along the tendon (by phalanx, then position)."""

    name: str
    finger: Finger
    pulleys: tuple[Pulley, ...]
    tendons: tuple[tuple[str, Insertion], ...]
    loading: Loading
    source: str = field(default="", compare=False)

    @property
    def insertions(self) -> dict[str, Insertion]:
        return dict(self.tendons)

    def values(self) -> dict[str, float]:
        """Every numeric design value by name (the model's parameter names, units in the names),
        plus ``tension_N`` and ``fds_share``: the keys :meth:`with_values` accepts."""
        out = finger_values(self.finger)
        for p in self.pulleys:
            out.update({f"{p.name}.{k}": getattr(p, k) for k in PULLEY_PARAMETERS})
        for name, ins in self.tendons:
            out.update({f"{name}.insertion.{k}": getattr(ins, k) for k in INSERTION_PARAMETERS})
        out.update(tension_N=self.loading.tension_N, fds_share=self.loading.fds_share)
        return out

    def with_values(self, values: dict[str, float]) -> Design:
        """The design with some values changed, validated like a design file.

        Parameters
        ----------
        values : mapping
            New values by name, in the units of the names: any key of :meth:`values` (``A2.at_mm``,
            ``FDP.insertion.height_mm``, ``stiffness_PIP_Nmm_per_deg``, ``tension_N``, ...), or
            ``flexure_thickness_mm`` (every flexure strip; the joint stiffnesses follow).

        Raises
        ------
        ConfigError
            Naming the design value (or the key path it breaks) and what is allowed.
        """
        finger, pulleys, tendons, loading = _changed_parts(self, values)
        check_design_values(finger, pulleys, tendons, loading)
        ordered = tuple(sorted(pulleys, key=lambda p: (p.phalanx_index, p.at_mm)))
        return replace(self, finger=finger, pulleys=ordered, tendons=tendons, loading=loading)

    def to_dict(self) -> dict:
        """The design as plain YAML-ready data that :func:`load_design` accepts back."""
        f = self.finger
        return {
            "name": self.name,
            "finger": {
                "lengths_mm": list(f.lengths_mm),
                "flexure_length_mm": f.flexure_length_mm,
                "bone_width_mm": f.bone_width_mm,
                **({} if f.flexures else {"stiffness_Nmm_per_deg": list(f.stiffness_Nmm_per_deg)}),
                "neutral_deg": list(f.neutral_deg),
                "limits_deg": list(f.limits_deg),
                "ground_pulley_mm": list(f.ground_pulley_mm),
                **({"flexures": [vars(x) for x in f.flexures], "bone_youngs_modulus_MPa": f.bone_youngs_modulus_MPa,
                    "bone_depth_mm": f.bone_depth_mm} if f.flexures else {}),
            },
            "pulleys": [
                {
                    "name": p.name,
                    "phalanx": p.phalanx,
                    "at": _round(p.at_mm),
                    "kind": p.kind,
                    "height_mm": _round(p.height_mm),
                    "width_mm": _round(p.width_mm),
                    "depth_mm": _round(p.depth_mm),
                }
                for p in self.pulleys
            ],
            "tendons": {
                name: {
                    "insertion": {
                        "phalanx": ins.phalanx,
                        "at": _round(ins.at_mm),
                        "height_mm": _round(ins.height_mm),
                        "width_mm": _round(ins.width_mm),
                    }
                }
                for name, ins in self.tendons
            },
            "loading": {
                "tension_N": _round(self.loading.tension_N),
                **({"fds_share": _round(self.loading.fds_share)} if len(self.tendons) == 2 else {}),
                "steps": self.loading.steps,
            },
        }


def _changed_parts(design: Design, values: dict):
    """The finger, pulleys, tendons and loading of ``design`` with ``values`` set (not yet checked)."""
    finger_values, pulleys = {}, {p.name: p for p in design.pulleys}
    tendons, loading = dict(design.tendons), design.loading
    for name, value in values.items():
        value = number(value, name)
        owner, _, key = name.rpartition(".")
        if name in FINGER_PARAMETERS or name == "flexure_thickness_mm":
            finger_values[name] = value
        elif name in LOADING_VALUES:
            loading = replace(loading, **{name: value})
        elif owner in pulleys and key in PULLEY_PARAMETERS:
            pulleys[owner] = replace(pulleys[owner], **{key: value})
        elif owner.endswith(".insertion") and owner[: -len(".insertion")] in tendons and key in INSERTION_PARAMETERS:
            tendon = owner[: -len(".insertion")]
            tendons[tendon] = replace(tendons[tendon], **{key: value})
        else:
            raise ConfigError(name, "is not a value of this design; allowed: finger parameters "
                              "(length_proximal_mm, stiffness_MCP_Nmm_per_deg, ...), PULLEY.at_mm/height_mm/"
                              "width_mm/depth_mm, TENDON.insertion.at_mm/height_mm/width_mm, tension_N, fds_share")
    finger = _changed_finger(design.finger, finger_values) if finger_values else design.finger
    return finger, list(pulleys.values()), tuple((n, tendons[n]) for n, _ in design.tendons), loading


def finger_values(finger: Finger) -> dict[str, float]:
    """The finger's model parameters by name (``tpsopt.names.FINGER_PARAMETERS``)."""
    return dict(zip(FINGER_PARAMETERS, (*finger.lengths_mm, finger.flexure_length_mm, finger.bone_width_mm,
                                        *finger.stiffness_Nmm_per_deg, *finger.neutral_deg, *finger.limits_deg,
                                        *finger.ground_pulley_mm), strict=True))


def _changed_finger(finger: Finger, values: dict) -> Finger:
    flexures = finger.flexures
    if "flexure_thickness_mm" in values:
        if flexures is None:
            raise ConfigError("flexure_thickness_mm", "the finger has no flexures (finger.flexures) to thicken")
        flexures = tuple(replace(f, thickness_mm=values.pop("flexure_thickness_mm")) for f in flexures)
    current = finger_values(finger)
    if flexures is not finger.flexures:
        current.update({f"stiffness_{j}_Nmm_per_deg": f.stiffness_Nmm_per_deg for j, f in zip(JOINTS, flexures,
                                                                                           strict=True)})
    current.update(values)
    v = [current[n] for n in FINGER_PARAMETERS]
    return replace(finger, lengths_mm=tuple(v[0:3]), flexure_length_mm=v[3], bone_width_mm=v[4],
                   stiffness_Nmm_per_deg=tuple(v[5:8]), neutral_deg=tuple(v[8:11]), limits_deg=tuple(v[11:14]),
                   ground_pulley_mm=tuple(v[14:16]), flexures=flexures)


def check_design_values(finger: Finger, pulleys, tendons, loading) -> None:
    """The checks a design file gets, on values changed in Python: sizes, positions on bone,
    arrangement and loading. Raises ConfigError naming the key path."""
    sizes = {"finger.flexure_length_mm": finger.flexure_length_mm, "finger.bone_width_mm": finger.bone_width_mm}
    for j in range(3):
        sizes[f"finger.lengths_mm[{j}]"] = finger.lengths_mm[j]
        sizes[f"finger.stiffness_Nmm_per_deg[{j}]"] = finger.stiffness_Nmm_per_deg[j]
    for key, value in sizes.items():
        number(value, key, positive=True)
    if finger.flexure_length_mm >= min(finger.lengths_mm):
        raise ConfigError("finger.flexure_length_mm", f"must be shorter than the shortest phalanx "
                          f"({min(finger.lengths_mm):g} mm); got {finger.flexure_length_mm:g}")
    for j in range(3):
        if finger.neutral_deg[j] >= finger.limits_deg[j]:
            raise ConfigError(f"finger.neutral_deg[{j}]", f"the {JOINTS[j]} neutral angle must be below its limit "
                              f"({finger.limits_deg[j]:g} deg); got {finger.neutral_deg[j]:g}")
    items = [(f"pulleys[{i}]", p, ("height_mm", "width_mm", "depth_mm")) for i, p in enumerate(pulleys)]
    items += [(f"tendons.{n}.insertion", ins, ("height_mm", "width_mm")) for n, ins in tendons]
    for path, item, sizes in items:
        for key in sizes:
            number(getattr(item, key), f"{path}.{key}", positive=True)
        check_on_bone(item.at_mm, f"{path}.at", finger, item.phalanx_index)
    check_arrangement(pulleys, tendons)
    number(loading.tension_N, "loading.tension_N", positive=True)
    number(loading.fds_share, "loading.fds_share", minimum=0.0, maximum=1.0)


def with_stiffness(design: Design, multipliers) -> Design:
    """The design on a finger whose joint stiffnesses are scaled by ``multipliers`` (MCP, PIP, DIP)."""
    if all(m == 1.0 for m in multipliers):
        return design
    return design.with_values({f"stiffness_{j}_Nmm_per_deg": k * m for j, k, m in
                               zip(JOINTS, design.finger.stiffness_Nmm_per_deg, multipliers, strict=True)})


def stiffness_band_corners(band) -> list[tuple[float, float, float]]:
    """The nominal finger's multipliers, then the eight corners of a stiffness band (low, high)."""
    if not band:
        return [(1.0, 1.0, 1.0)]
    return [(1.0, 1.0, 1.0)] + [tuple(c) for c in itertools.product(band, repeat=3)]


def read_band(value, path) -> tuple[float, float]:
    """A stiffness band [low, high] of multipliers of the nominal joint stiffnesses."""
    if not isinstance(value, list | tuple) or len(value) != 2:
        raise ConfigError(path, f"must be [low, high], multipliers of the stiffnesses; got {show(value)}")
    low = number(value[0], f"{path}[0]", positive=True)
    high = number(value[1], f"{path}[1]", positive=True)
    if not low <= 1.0 <= high or low == high:
        raise ConfigError(path, f"must bracket 1 with low < high, like [0.85, 1.15]; got [{low:g}, {high:g}]")
    return low, high


def _round(x: float) -> float:
    return float(round(x, 9))


# Reading helpers. Each takes the value and its key path.


def check_keys(data, path, allowed, required=()):
    if not isinstance(data, dict):
        raise ConfigError(path, f"must be a mapping with keys {', '.join(allowed)}; got {show(data)}")
    for key in data:
        if key not in allowed:
            raise ConfigError(keypaths.join(path, key), f"unknown key; allowed here: {', '.join(allowed)}")
    for key in required:
        if key not in data:
            raise ConfigError(keypaths.join(path, key), "is required")


def show(value):
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def number(value, path, *, positive=False, minimum=None, maximum=None):
    """A finite real number (not a bool), optionally > 0 or within [minimum, maximum]."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(path, f"must be a number; got {show(value)}")
    value = float(value)
    if positive and value <= 0:
        raise ConfigError(path, f"must be greater than 0; got {value:g}")
    if minimum is not None and value < minimum:
        raise ConfigError(path, f"must be at least {minimum:g}; got {value:g}")
    if maximum is not None and value > maximum:
        raise ConfigError(path, f"must be at most {maximum:g}; got {value:g}")
    return value


def _numbers(value, path, count, **kw):
    if isinstance(value, int | float) and not isinstance(value, bool) and count == 3:
        value = [value] * 3
    if not isinstance(value, list | tuple) or len(value) != count:
        raise ConfigError(path, f"must be a list of {count} numbers; got {show(value)}")
    return tuple(number(v, f"{path}[{i}]", **kw) for i, v in enumerate(value))


def _choice(value, path, allowed):
    if value not in allowed:
        raise ConfigError(path, f"must be one of {', '.join(allowed)}; got {show(value)}")
    return value


FLEXURE_KEYS = ("length_mm", "width_mm", "thickness_mm", "youngs_modulus_MPa")
FINGER_KEYS = tuple(TABLE1) + ("flexures", "bone_youngs_modulus_MPa", "bone_depth_mm")


def read_flexures(data, path) -> tuple[Flexure, Flexure, Flexure]:
    """One flexure for all three joints, or three (MCP, PIP, DIP)."""
    if isinstance(data, dict):
        data = [data]
    if not isinstance(data, list) or len(data) not in (1, 3):
        raise ConfigError(path, f"must be a list of one or three flexures; got {show(data)}")
    flexures = []
    for i, item in enumerate(data):
        check_keys(item, f"{path}[{i}]", FLEXURE_KEYS, required=FLEXURE_KEYS)
        flexures.append(Flexure(*(number(item[k], f"{path}[{i}].{k}", positive=True) for k in FLEXURE_KEYS)))
    return tuple(flexures * 3 if len(flexures) == 1 else flexures)


def read_finger(data, path="finger") -> Finger:
    data = {} if data is None else data
    check_keys(data, path, FINGER_KEYS)
    lengths = _numbers(data.get("lengths_mm", TABLE1["lengths_mm"]), f"{path}.lengths_mm", 3, positive=True)
    flexures = read_flexures(data["flexures"], f"{path}.flexures") if "flexures" in data else None
    default_flexure = flexures[0].length_mm if flexures else TABLE1["flexure_length_mm"]
    if flexures and len({f.length_mm for f in flexures}) > 1:
        raise ConfigError(f"{path}.flexures", "all flexures must have one length (the model has one flexure length)")
    flexure = number(data.get("flexure_length_mm", default_flexure), f"{path}.flexure_length_mm", minimum=0.0)
    if flexures and flexure != default_flexure:
        raise ConfigError(f"{path}.flexure_length_mm", f"must equal the flexures' length ({default_flexure:g} mm) "
                          "or be left out")
    if flexure >= min(lengths):
        raise ConfigError(f"{path}.flexure_length_mm",
                          f"must be shorter than the shortest phalanx ({min(lengths):g} mm); got {flexure:g}")
    bone = number(data.get("bone_width_mm", TABLE1["bone_width_mm"]), f"{path}.bone_width_mm", positive=True)
    if flexures and "stiffness_Nmm_per_deg" in data:
        raise ConfigError(f"{path}.stiffness_Nmm_per_deg", "give either stiffnesses or flexures, not both")
    if flexures:
        stiffness = tuple(f.stiffness_Nmm_per_deg for f in flexures)
    else:
        stiffness = _numbers(data.get("stiffness_Nmm_per_deg", TABLE1["stiffness_Nmm_per_deg"]),
                             f"{path}.stiffness_Nmm_per_deg", 3, positive=True)
    neutral = _numbers(data.get("neutral_deg", TABLE1["neutral_deg"]), f"{path}.neutral_deg", 3,
                       minimum=-90.0, maximum=180.0)
    limits = _numbers(data.get("limits_deg", TABLE1["limits_deg"]), f"{path}.limits_deg", 3,
                      minimum=0.0, maximum=180.0)
    for j in range(3):
        if neutral[j] >= limits[j]:
            raise ConfigError(f"{path}.neutral_deg[{j}]",
                              f"the {JOINTS[j]} neutral angle must be below its limit ({limits[j]:g} deg); "
                              f"got {neutral[j]:g}")
    ground = _numbers(data.get("ground_pulley_mm", TABLE1["ground_pulley_mm"]), f"{path}.ground_pulley_mm", 2)
    bone_e = number(data.get("bone_youngs_modulus_MPa", 2000.0), f"{path}.bone_youngs_modulus_MPa", positive=True)
    bone_depth = number(data.get("bone_depth_mm", 20.0), f"{path}.bone_depth_mm", positive=True)
    return Finger(lengths, flexure, bone, stiffness, neutral, limits, ground, flexures, bone_e, bone_depth)


_PERCENT = re.compile(r"^\s*(\d+(?:\.\d+)?)\s*%\s*$")


def read_offset(value, path, finger: Finger, phalanx: int) -> float:
    """Offset e of a P or D placement, mm: a number, or ``N%`` for the paper's
    ^N e_j = N/100 (l_j - l_f) + l_f / 2."""
    if isinstance(value, str):
        match = _PERCENT.match(value)
        if not match:
            raise ConfigError(path, f"must be a distance in mm or a percentage like '10%'; got {show(value)}")
        share = float(match.group(1)) / 100
        return share * (finger.lengths_mm[phalanx] - finger.flexure_length_mm) + finger.flexure_length_mm / 2
    return number(value, path, positive=True)


def read_position(data, path, finger: Finger, phalanx: int, default_offset: float) -> float:
    """``at`` (P, C, D or mm from the phalanx's proximal joint) and ``offset`` to a position in mm."""
    at = data["at"]
    if isinstance(at, str):
        x = placement_mm(at, data.get("offset", default_offset), finger, phalanx, path)
    else:
        if "offset" in data:
            raise ConfigError(f"{path}.offset", "applies only to P and D placements; remove it or use at: P/D")
        x = number(at, f"{path}.at")
    return check_on_bone(x, f"{path}.at", finger, phalanx)


def placement_mm(code: str, offset, finger: Finger, phalanx: int, path: str) -> float:
    """Where a P, C or D placement puts a pulley or insertion: x = e, l/2 or l - e, mm."""
    code = _choice(code, f"{path}.at", PLACEMENTS + ("a distance in mm",))
    e = read_offset(offset, f"{path}.offset", finger, phalanx)
    length = finger.lengths_mm[phalanx]
    return {"P": e, "C": length / 2, "D": length - e}[code]


def check_on_bone(x: float, path: str, finger: Finger, phalanx: int) -> float:
    """A position in mm from the phalanx's proximal joint, if it lies on bone (outside the flexures)."""
    low, high = finger.bone_span_mm(phalanx)
    if not low <= x <= high:
        raise ConfigError(path, f"puts it at {x:g} mm, off the bone of the {PHALANGES[phalanx]} "
                          f"phalanx (outside the flexures): allowed {low:g} to {high:g} mm")
    return x


PULLEY_KEYS = ("name", "phalanx", "at", "offset", "kind", "height_mm", "width_mm", "depth_mm")
INSERTION_KEYS = ("phalanx", "at", "offset", "height_mm", "width_mm")


def read_pulley(data, path, finger: Finger) -> Pulley:
    check_keys(data, path, PULLEY_KEYS, required=("name", "phalanx", "at"))
    name = data["name"]
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]*", name):
        raise ConfigError(f"{path}.name", f"must be a word of letters, digits and _ (like A2); got {show(name)}")
    phalanx = _choice(data["phalanx"], f"{path}.phalanx", PHALANGES)
    j = PHALANGES.index(phalanx)
    x = read_position(data, path, finger, j, PULLEY_DEFAULTS["offset"])
    kind = _choice(data.get("kind", "annular"), f"{path}.kind", KINDS)
    sizes = {k: number(data.get(k, PULLEY_DEFAULTS[k]), f"{path}.{k}", positive=True)
             for k in ("height_mm", "width_mm", "depth_mm")}
    return Pulley(name, phalanx, x, kind, **sizes)


def read_insertion(data, path, finger: Finger, tendon: str) -> Insertion:
    check_keys(data, path, INSERTION_KEYS, required=("phalanx", "at"))
    allowed = {"FDP": ("distal",), "FDS": ("middle",)}[tendon]
    phalanx = data["phalanx"]
    if phalanx not in allowed:
        raise ConfigError(f"{path}.phalanx", f"the {tendon} inserts on the {allowed[0]} phalanx; got {show(phalanx)}")
    j = PHALANGES.index(phalanx)
    x = read_position(data, path, finger, j, INSERTION_DEFAULTS["offset"])
    sizes = {k: number(data.get(k, INSERTION_DEFAULTS[k]), f"{path}.{k}", positive=True)
             for k in ("height_mm", "width_mm")}
    return Insertion(phalanx, x, **sizes)


def read_tendons(data, path, finger: Finger):
    check_keys(data, path, TENDONS)
    if not data:
        raise ConfigError(path, "needs at least one tendon: FDP, FDS or both")
    tendons = []
    for name in TENDONS:
        if name in data:
            check_keys(data[name], f"{path}.{name}", ("insertion",), required=("insertion",))
            tendons.append((name, read_insertion(data[name]["insertion"], f"{path}.{name}.insertion", finger, name)))
    return tuple(tendons)


def read_loading(data, path, tendons) -> Loading:
    data = {} if data is None else data
    check_keys(data, path, ("tension_N", "fds_share", "steps"))
    tension = number(data.get("tension_N", LOADING_DEFAULTS["tension_N"]), f"{path}.tension_N", positive=True)
    steps = data.get("steps", LOADING_DEFAULTS["steps"])
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise ConfigError(f"{path}.steps", f"must be a whole number of at least 1; got {show(steps)}")
    names = [t for t, _ in tendons]
    if len(names) == 2:
        share = number(data.get("fds_share", 0.5), f"{path}.fds_share", minimum=0.0, maximum=1.0)
    else:
        share = 1.0 if names == ["FDS"] else 0.0
        if "fds_share" in data and number(data["fds_share"], f"{path}.fds_share") != share:
            raise ConfigError(f"{path}.fds_share", f"with the {names[0]} alone the share is {share:g}; remove the key")
    return Loading(tension, share, steps)


def check_arrangement(pulleys, tendons, path="pulleys"):
    """Pulleys on one phalanx must not overlap, pulleys on the distal phalanx must be proximal to the
    FDP insertion, and each pulley must be passed by some tendon."""
    indexed = sorted(enumerate(pulleys), key=lambda ip: (ip[1].phalanx_index, ip[1].at_mm))
    for (_, a), (ib, b) in zip(indexed[:-1], indexed[1:], strict=True):
        if a.phalanx == b.phalanx and b.at_mm - a.at_mm < (a.width_mm + b.width_mm) / 2:
            raise ConfigError(f"{path}[{ib}]", f"{b.name} overlaps {a.name} on the {a.phalanx} phalanx: their bars "
                              f"need {(a.width_mm + b.width_mm) / 2:g} mm between centres, they have "
                              f"{b.at_mm - a.at_mm:g}")
    names = [p.name for p in pulleys]
    for i, p in enumerate(pulleys):
        if names.index(p.name) != i:
            raise ConfigError(f"{path}[{i}].name", f"{p.name} names two pulleys; give each its own name")
        if p.name in TENDONS:
            raise ConfigError(f"{path}[{i}].name", "FDP and FDS name tendons; choose another pulley name")
        if not any(passes(p, ins) for _, ins in tendons):
            raise ConfigError(f"{path}[{i}].at", f"no tendon passes {p.name}: it lies distal to every insertion")
    for name, ins in tendons:
        for p in pulleys:
            if passes(p, ins) and p.phalanx == ins.phalanx and p.at_mm + p.width_mm / 2 > ins.at_mm - ins.width_mm / 2:
                raise ConfigError(f"tendons.{name}.insertion.at", f"the {name} attachment bar overlaps {p.name}, which "
                                  f"the {name} passes: put it at {p.at_mm + (p.width_mm + ins.width_mm) / 2:g} mm "
                                  "or further")
    fdp = dict(tendons).get("FDP")
    for i, p in enumerate(pulleys):
        if p.phalanx == "distal" and fdp is not None and not passes(p, fdp):
            raise ConfigError(f"{path}[{i}].at", f"pulleys on the distal phalanx must be proximal to the FDP "
                              f"insertion ({fdp.at_mm:g} mm); got {p.at_mm:g}")


def passes(pulley: Pulley, insertion: Insertion) -> bool:
    """Whether a tendon with this insertion runs over the pulley (the pulley is proximal to it)."""
    return (pulley.phalanx_index, pulley.at_mm) < (insertion.phalanx_index, insertion.at_mm)


DESIGN_KEYS = ("name", "finger", "pulleys", "tendons", "loading")


def read_design(data, *, name="design", source="", extra_keys=()) -> Design:
    """Validate a design from parsed YAML data; ``extra_keys`` are top-level keys left to the caller."""
    check_keys(data, "", DESIGN_KEYS + tuple(extra_keys), required=("tendons",))
    design_name = data.get("name", name)
    if not isinstance(design_name, str) or not design_name.strip():
        raise ConfigError("name", f"must be a non-empty string; got {show(design_name)}")
    finger = read_finger(data.get("finger"))
    raw_pulleys = data.get("pulleys", [])
    if raw_pulleys is None:
        raw_pulleys = []
    if not isinstance(raw_pulleys, list):
        raise ConfigError("pulleys", f"must be a list of pulleys; got {show(raw_pulleys)}")
    pulleys = [read_pulley(p, f"pulleys[{i}]", finger) for i, p in enumerate(raw_pulleys)]
    tendons = read_tendons(data["tendons"], "tendons", finger)
    check_arrangement(pulleys, tendons)
    loading = read_loading(data.get("loading"), "loading", tendons)
    ordered = tuple(sorted(pulleys, key=lambda p: (p.phalanx_index, p.at_mm)))
    return Design(design_name, finger, ordered, tendons, loading, source)


def read_yaml(path) -> dict:
    """Parse a YAML file into a mapping, with one-line errors for a missing or malformed file."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError("", f"{path}: no such file")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        raise ConfigError("", f"{path}: not valid YAML{where}") from None
    if not isinstance(data, dict):
        raise ConfigError("", f"{path}: must hold a mapping of design keys ({', '.join(DESIGN_KEYS)})")
    return data


def load_design(path) -> Design:
    """Read and validate a design file.

    Raises
    ------
    ConfigError
        With a one-line message naming the key path and what is allowed.
    """
    data = read_yaml(path)
    if "objective" in data:
        raise ConfigError("objective", "a design file has no objective: this is a problem file, for "
                          "`python -m tpsopt solve` (or `pareto`)")
    if "requirements" in data:
        raise ConfigError("requirements", "a design file has no requirements: this is a spec file, for "
                          "`python -m tpsopt check SPEC.yaml DESIGN.yaml`")
    return read_design(data, name=Path(path).stem, source=str(path))
