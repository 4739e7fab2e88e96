"""The domain model: a finger, its pulleys, tendons and loading as validated, immutable dataclasses,
changed only through :meth:`Design.with_values` (which checks what a design file is checked for).
Defaults are the paper's Table 1."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path

from tpsopt.design.errors import LIMITS, RANGES, ConfigError, number, show, whole
from tpsopt.design.errors import name as valid_name
from tpsopt.names import (
    EXTENSOR_PARAMETERS,
    FINGER_PARAMETERS,
    INSERTION_PARAMETERS,
    JOINTS,
    LOAD_PARAMETERS,
    LOADING_VALUES,
    OBJECT_PARAMETERS,
    PAD_PARAMETER,
    PHALANGES,
    PULLEY_PARAMETERS,
    SPOOL_PARAMETERS,
    TENDONS,
    extension_limit_parameter,
    load_parameter,
    scales_with_size,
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
CONTROLS = ("tension", "stroke")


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
    joint_model: str = "pin"  # "pin": the paper's 1R joint at the flexure centre; "arc": constant curvature
    ground_friction: float | None = None  # the tendon on the ground pulley; None: no friction model
    extension_limits_deg: tuple[float, float, float] | None = None  # hyperextension stops; None: none
    pad_radius_mm: float | None = None  # the fingertip pad's radius; None: the bone's half width
    # Where the lengths came from (``finger.hand``, ``finger.digit``; tpsopt.design.anthropometry):
    # the hand's length and breadth, mm, and the digit; None for a finger given by its lengths.
    hand_length_mm: float | None = None
    hand_breadth_mm: float | None = None
    digit: str | None = None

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
    friction: float | None = None  # Coulomb coefficient of the tendon on it; None: no friction model

    @property
    def phalanx_index(self) -> int:
        return PHALANGES.index(self.phalanx)

    @property
    def flexible(self) -> bool:
        return self.kind == "flexible"


@dataclass(frozen=True)
class Extensor:
    """A dorsal return tendon or elastic band (``tendons.extensor``): it inserts on ``phalanx`` and
    runs over the dorsum of every joint proximal to it at a constant ``moment_arm_mm``; its
    tension is ``preload_N`` on the straight finger plus ``stiffness_N_per_mm`` times its
    elongation, r times the sum of the spanned joints' flexion (a constant tension: stiffness 0).
    With ``spool_ratio`` it is wound on the flexor's spool: the motor pays it out by the ratio times
    the flexor's stroke (``tpsopt.model.loads``)."""

    phalanx: str = "distal"
    preload_N: float = 0.0
    stiffness_N_per_mm: float = 0.0
    moment_arm_mm: float = 4.0
    spool_ratio: float | None = None  # wound on the flexor's spool: its radius over the flexor's (None: anchored)

    @property
    def phalanx_index(self) -> int:
        return PHALANGES.index(self.phalanx)


@dataclass(frozen=True)
class Load:
    """A fixed external force (``loads[]``) on a phalanx, at ``at_mm`` along its axis from its
    proximal joint, in the drawing's frame (N; +x along the straight finger, -y toward the palm)."""

    phalanx: str
    at_mm: float
    force_x_N: float
    force_y_N: float

    @property
    def phalanx_index(self) -> int:
        return PHALANGES.index(self.phalanx)


@dataclass(frozen=True)
class GraspedObject:
    """An object the phalanges' palmar surfaces touch (``object``), in the drawing's frame (MCP at
    the origin, the straight finger along +x, the palm toward -y): a ``cylinder`` of
    ``diameter_mm`` centred at (x_mm, y_mm), or a ``plane`` through (x_mm, y_mm) whose normal,
    ``normal_deg`` from +x, points toward the finger. ``friction`` is reported, not modelled (the
    contact is frictionless)."""

    kind: str
    x_mm: float
    y_mm: float
    diameter_mm: float = 0.0
    normal_deg: float = 90.0
    friction: float = 0.0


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
    """Loading to ``tension_N`` in the more loaded tendon, in ``steps`` equal increments; then, if
    given, the actuator tension goes to each of ``then_tensions_N`` in turn (a release: (0.0,)),
    with friction sticking and sliding back (``tpsopt.solvers.release``)."""

    tension_N: float = LOADING_DEFAULTS["tension_N"]
    fds_share: float = 0.0
    steps: int = LOADING_DEFAULTS["steps"]
    then_tensions_N: tuple[float, ...] = ()
    control: str = "tension"  # "stroke": the actuator's stroke rises in ``steps`` to the last of ``stroke_mm``
    stroke_mm: tuple[float, ...] = ()  # with control "stroke": the strokes to report, mm (the last the target)


@dataclass(frozen=True)
class Actuator:
    """The actuator and its cable (``actuator``): the force and stroke it can deliver
    (``tension_N_max``, ``stroke_mm_max``; a spool's follow from ``spool_radius_mm``,
    ``spool_torque_Nmm`` and ``spool_turns``), the cable's series stiffness
    (``stiffness_N_per_mm``; None: rigid) and a Bowden sheath's compliance (``sheath_mm_per_N``).
    The stroke of a tendon is its excursion plus its tension times :attr:`compliance_mm_per_N`."""

    max_tension_N: float | None = None  # the file's tension_N_max
    max_stroke_mm: float | None = None  # the file's stroke_mm_max
    stiffness_N_per_mm: float | None = None
    sheath_mm_per_N: float = 0.0
    spool_radius_mm: float | None = None
    spool_torque_Nmm: float | None = None
    spool_turns: float | None = None

    @property
    def compliance_mm_per_N(self) -> float:
        """Stretch of the cable and sheath per newton of tension, mm/N (0: rigid)."""
        return (0.0 if self.stiffness_N_per_mm is None else 1.0 / self.stiffness_N_per_mm) + self.sheath_mm_per_N

    @property
    def has_spool(self) -> bool:
        return self.spool_radius_mm is not None

    @property
    def force_N(self) -> float | None:
        """The greatest tension it delivers, N: ``tension_N_max``, or a spool's torque over its radius."""
        return self.spool_torque_Nmm / self.spool_radius_mm if self.has_spool else self.max_tension_N

    @property
    def travel_mm(self) -> float | None:
        """The greatest stroke it delivers, mm: ``stroke_mm_max``, or a spool's turns times its circumference."""
        return 2 * math.pi * self.spool_radius_mm * self.spool_turns if self.has_spool else self.max_stroke_mm


@dataclass(frozen=True)
class Design:
    """A validated design: constructing one (directly, with ``dataclasses.replace`` or
    :meth:`with_values`) checks it as a design file is checked, raising the same one-line
    :class:`~tpsopt.design.errors.ConfigError`. ``pulleys`` are sorted along the tendon (by
    phalanx, then position). Build one from YAML-like data with
    :func:`tpsopt.design_from_dict`, write it with :meth:`to_yaml`."""

    name: str
    finger: Finger
    pulleys: tuple[Pulley, ...]
    tendons: tuple[tuple[str, Insertion], ...]
    loading: Loading
    source: str = field(default="", compare=False)
    extensor: Extensor | None = None
    loads: tuple[Load, ...] = ()
    grasped: GraspedObject | None = None
    actuator: Actuator | None = None

    def __post_init__(self):
        _check_types(self)
        pulleys, tendons = tuple(self.pulleys), tuple(self.tendons)
        check_design_values(self.finger, pulleys, tendons, self.loading)
        check_extras(self.finger, self.extensor, tuple(self.loads))
        object.__setattr__(self, "loads", tuple(self.loads))
        object.__setattr__(self, "pulleys", tuple(sorted(pulleys, key=lambda p: (p.phalanx_index, p.at_mm))))
        object.__setattr__(self, "tendons", tendons)

    def to_yaml(self, path) -> None:
        """Write the design as a design file that :func:`~tpsopt.load_design` reads back
        (whole or not at all)."""
        import yaml

        from tpsopt.files import write_file_atomic

        text = f"# {self.name}: a tpsopt design file (mm, N, deg, MPa)\n" + yaml.safe_dump(self.to_dict(),
                                                                                         sort_keys=False)
        write_file_atomic(path, lambda tmp: Path(tmp).write_text(text))

    @property
    def insertions(self) -> dict[str, Insertion]:
        return dict(self.tendons)

    def values(self) -> dict[str, float]:
        """Every numeric design value by name (the model's parameter names, units in the names),
        plus ``tension_N`` and ``fds_share``: the keys :meth:`with_values` accepts."""
        out = finger_values(self.finger)
        for p in self.pulleys:
            out.update({f"{p.name}.{k}": getattr(p, k) for k in PULLEY_PARAMETERS})
        if self.has_friction:
            out.update({f"{p.name}.friction": p.friction or 0.0 for p in self.pulleys})
            out["ground_friction"] = self.finger.ground_friction or 0.0
        for name, ins in self.tendons:
            out.update({f"{name}.insertion.{k}": getattr(ins, k) for k in INSERTION_PARAMETERS})
        out.update(self._extra_values())
        out.update(tension_N=self.loading.tension_N, fds_share=self.loading.fds_share)
        return out

    def _extra_values(self) -> dict[str, float]:
        """The values past the paper's model: stops, extensor, loads, object."""
        out = {}
        if self.finger.extension_limits_deg is not None:
            out.update({extension_limit_parameter(j): e for j, e in zip(JOINTS, self.finger.extension_limits_deg,
                                                                        strict=True)})
        if self.extensor is not None:
            out.update({f"extensor.{k}": getattr(self.extensor, k) for k in EXTENSOR_PARAMETERS})
        if self.extensor is not None and self.extensor.spool_ratio is not None:
            out.update(dict(zip(SPOOL_PARAMETERS, (self.extensor.spool_ratio, self.compliance_mm_per_N), strict=True)))
        for k, load in enumerate(self.loads):
            out.update({load_parameter(k, key): getattr(load, key) for key in LOAD_PARAMETERS})
        if self.grasped is not None:
            out.update({f"object.{k}": getattr(self.grasped, k) for k in OBJECT_PARAMETERS})
            out[PAD_PARAMETER] = pad_radius_mm(self.finger)
        return out

    @property
    def has_friction(self) -> bool:
        """Whether the design gives any friction coefficient (then the model has friction terms;
        without, it is the paper's frictionless model exactly)."""
        return self.finger.ground_friction is not None or any(p.friction is not None for p in self.pulleys)

    def with_values(self, values: dict[str, float]) -> Design:
        """The design with some values changed, validated like a design file.

        Parameters
        ----------
        values : mapping
            New values by name, in the units of the names: any key of :meth:`values` (``A2.at_mm``,
            ``FDP.insertion.height_mm``, ``stiffness_PIP_Nmm_per_deg``, ``tension_N``, ...), or
            ``flexure_thickness_mm`` or ``flexure_width_mm`` (every flexure strip; the joint
            stiffnesses follow).

        Raises
        ------
        ConfigError
            Naming the design value (or the key path it breaks) and what is allowed.
        """
        finger, pulleys, tendons, loading, extensor, loads = _changed_parts(self, values)
        return replace(self, finger=finger, pulleys=tuple(pulleys), tendons=tendons, loading=loading,
                       extensor=extensor, loads=loads)

    def to_dict(self) -> dict:
        """The design as plain YAML-ready data that :func:`load_design` accepts back."""
        return {
            "name": self.name,
            "finger": _finger_yaml(self.finger),
            "pulleys": [_pulley_yaml(p) for p in self.pulleys],
            "tendons": {name: {"insertion": {"phalanx": ins.phalanx, "at": _round(ins.at_mm),
                                             "height_mm": _round(ins.height_mm), "width_mm": _round(ins.width_mm)}}
                        for name, ins in self.tendons}
            | ({"extensor": {"insertion": {"phalanx": self.extensor.phalanx},
                             **{k: _round(getattr(self.extensor, k)) for k in EXTENSOR_PARAMETERS},
                             **({"spool_ratio": _round(self.extensor.spool_ratio)}
                                if self.extensor.spool_ratio is not None else {})}}
               if self.extensor is not None else {}),
            "loading": {
                **_tension_yaml(self.loading),
                **({"fds_share": _round(self.loading.fds_share)} if len(self.tendons) == 2 else {}),
                "steps": self.loading.steps,
            },
            **({"loads": [{"phalanx": load.phalanx, "at": _round(load.at_mm),
                           "force_N": [_round(load.force_x_N), _round(load.force_y_N)]} for load in self.loads]}
               if self.loads else {}),
            **({"object": _object_yaml(self.grasped)} if self.grasped is not None else {}),
            **({"actuator": _actuator_yaml(self.actuator)} if self.actuator is not None else {}),
        }

    @property
    def compliance_mm_per_N(self) -> float:
        """The actuator cable's stretch per newton, mm/N (0 without an actuator block: rigid)."""
        return 0.0 if self.actuator is None else self.actuator.compliance_mm_per_N


def _finger_yaml(f: Finger) -> dict:
    return {
        "lengths_mm": list(f.lengths_mm),
        "flexure_length_mm": f.flexure_length_mm,
        "bone_width_mm": f.bone_width_mm,
        **({} if f.flexures else {"stiffness_Nmm_per_deg": list(f.stiffness_Nmm_per_deg)}),
        "neutral_deg": list(f.neutral_deg),
        "limits_deg": list(f.limits_deg),
        "ground_pulley_mm": list(f.ground_pulley_mm),
        # copies: three equal strips as one dict would be written as YAML aliases
        **({"flexures": [dict(vars(x)) for x in f.flexures],
            "bone_youngs_modulus_MPa": f.bone_youngs_modulus_MPa,
            "bone_depth_mm": f.bone_depth_mm} if f.flexures else {}),
        **({"joint_model": f.joint_model} if f.joint_model != "pin" else {}),
        **({"ground_friction": f.ground_friction} if f.ground_friction is not None else {}),
        **({"extension_limits_deg": list(f.extension_limits_deg)} if f.extension_limits_deg else {}),
        **({"pad_radius_mm": f.pad_radius_mm} if f.pad_radius_mm is not None else {}),
        **({"hand": {"length_mm": f.hand_length_mm, **({"breadth_mm": f.hand_breadth_mm} if f.hand_breadth_mm else {})},
            "digit": f.digit} if f.hand_length_mm else {}),
    }


def _pulley_yaml(p: Pulley) -> dict:
    return {"name": p.name, "phalanx": p.phalanx, "at": _round(p.at_mm), "kind": p.kind,
            "height_mm": _round(p.height_mm), "width_mm": _round(p.width_mm), "depth_mm": _round(p.depth_mm),
            **({"friction": p.friction} if p.friction is not None else {})}


def _object_yaml(grasped: GraspedObject) -> dict:
    where = [_round(grasped.x_mm), _round(grasped.y_mm)]
    if grasped.kind == "cylinder":
        return {"kind": "cylinder", "diameter_mm": _round(grasped.diameter_mm), "centre_mm": where,
                "friction": grasped.friction}
    angle = math.radians(grasped.normal_deg)
    return {"kind": "plane", "point_mm": where, "normal": [_round(math.cos(angle)), _round(math.sin(angle))],
            "friction": grasped.friction}


def _actuator_yaml(a: Actuator) -> dict:
    out = {key: _round(getattr(a, attr)) for key, attr in ACTUATOR_FIELDS.items() if getattr(a, attr) is not None}
    if a.sheath_mm_per_N:
        out["sheath_mm_per_N"] = _round(a.sheath_mm_per_N)
    if a.has_spool:
        out["spool"] = {"radius_mm": _round(a.spool_radius_mm), "torque_Nmm": _round(a.spool_torque_Nmm),
                        "turns": _round(a.spool_turns)}
    return out


def _tension_yaml(loading: Loading) -> dict:
    """The loading's tensions as a design file gives them: ``tension_N`` (and ``release: true``), or
    the whole history ``tensions_N``; a stroke-controlled loading its ``control`` and ``stroke_mm``."""
    if loading.control == "stroke":
        strokes = [_round(s) for s in loading.stroke_mm]
        return {"control": "stroke", "stroke_mm": strokes[0] if len(strokes) == 1 else strokes}
    if loading.then_tensions_N in ((), (0.0,)):
        return {"tension_N": _round(loading.tension_N), **({"release": True} if loading.then_tensions_N else {})}
    return {"tensions_N": [0.0, _round(loading.tension_N), *(_round(t) for t in loading.then_tensions_N)]}


def _changed_parts(design: Design, values: dict):
    """The finger, pulleys, tendons and loading of ``design`` with ``values`` set (not yet checked)."""
    finger_values, pulleys = {}, {p.name: p for p in design.pulleys}
    tendons, loading = dict(design.tendons), design.loading
    extensor, loads, values = _changed_extras(design, values)
    for name, value in values.items():
        value = number(value, name)
        owner, _, key = name.rpartition(".")
        if name in FINGER_PARAMETERS or name in STRIP_VALUES:
            finger_values[name] = value
        elif name in LOADING_VALUES:
            loading = replace(loading, **{name: value})
        elif name == "ground_friction":
            finger_values[name] = value
        elif owner in pulleys and (key in PULLEY_PARAMETERS or key == "friction"):
            pulleys[owner] = replace(pulleys[owner], **{key: value})
        elif owner.endswith(".insertion") and owner[: -len(".insertion")] in tendons and key in INSERTION_PARAMETERS:
            tendon = owner[: -len(".insertion")]
            tendons[tendon] = replace(tendons[tendon], **{key: value})
        else:
            raise ConfigError(name, "is not a value of this design; allowed: finger parameters "
                              "(length_proximal_mm, stiffness_MCP_Nmm_per_deg, ...), PULLEY.at_mm/height_mm/"
                              "width_mm/depth_mm, TENDON.insertion.at_mm/height_mm/width_mm, tension_N, fds_share")
    finger = _changed_finger(design.finger, finger_values) if finger_values else design.finger
    return (finger, list(pulleys.values()), tuple((n, tendons[n]) for n, _ in design.tendons), loading, extensor,
            tuple(loads))


def _changed_extras(design: Design, values: dict):
    """The extensor and loads of ``design`` with their values in ``values`` set, and the values left."""
    extensor, loads, rest = design.extensor, list(design.loads), {}
    load_names = {load_parameter(k, key): (k, key) for k in range(len(loads)) for key in LOAD_PARAMETERS}
    for name, value in values.items():
        owner, _, key = name.rpartition(".")
        if owner == "extensor" and extensor is not None and (key in EXTENSOR_PARAMETERS or (
                key == "spool_ratio" and extensor.spool_ratio is not None)):
            extensor = replace(extensor, **{key: number(value, name)})
        elif name in load_names:
            k, key = load_names[name]
            loads[k] = replace(loads[k], **{key: number(value, name)})
        else:
            rest[name] = value
    return extensor, tuple(loads), rest


def pad_radius_mm(finger: Finger) -> float:
    """The fingertip pad's radius, mm: ``finger.pad_radius_mm``, or the bone's half width."""
    return finger.bone_width_mm / 2 if finger.pad_radius_mm is None else finger.pad_radius_mm


def finger_values(finger: Finger) -> dict[str, float]:
    """The finger's model parameters by name (``tpsopt.names.FINGER_PARAMETERS``)."""
    return dict(zip(FINGER_PARAMETERS, (*finger.lengths_mm, finger.flexure_length_mm, finger.bone_width_mm,
                                        *finger.stiffness_Nmm_per_deg, *finger.neutral_deg, *finger.limits_deg,
                                        *finger.ground_pulley_mm), strict=True))


# Values that change every flexure strip at once (a tolerance band of the strip's section).
STRIP_VALUES = {"flexure_thickness_mm": "thickness_mm", "flexure_width_mm": "width_mm"}


def _changed_finger(finger: Finger, values: dict) -> Finger:
    flexures = finger.flexures
    for name, key in STRIP_VALUES.items():
        if name not in values:
            continue
        if flexures is None:
            raise ConfigError(name, "the finger has no flexures (finger.flexures) to change")
        value = values.pop(name)
        flexures = tuple(replace(f, **{key: value}) for f in flexures)
    ground_friction = values.pop("ground_friction", finger.ground_friction)
    current = finger_values(finger)
    if flexures is not finger.flexures:
        current.update({f"stiffness_{j}_Nmm_per_deg": f.stiffness_Nmm_per_deg for j, f in zip(JOINTS, flexures,
                                                                                           strict=True)})
    current.update(values)
    v = [current[n] for n in FINGER_PARAMETERS]
    return replace(finger, lengths_mm=tuple(v[0:3]), flexure_length_mm=v[3], bone_width_mm=v[4],
                   stiffness_Nmm_per_deg=tuple(v[5:8]), neutral_deg=tuple(v[8:11]), limits_deg=tuple(v[11:14]),
                   ground_pulley_mm=tuple(v[14:16]), flexures=flexures, ground_friction=ground_friction)


def _check_types(design: Design) -> None:
    """Each part of a design is what it must be (a ``dataclasses.replace`` may put anything there)."""
    valid_name(design.name, "name")
    parts = [("finger", design.finger, Finger), ("loading", design.loading, Loading)]
    parts += [(f"pulleys[{i}]", p, Pulley) for i, p in enumerate(design.pulleys)]
    parts += [(f"loads[{k}]", load, Load) for k, load in enumerate(design.loads)]
    parts += [("tendons.extensor", design.extensor, Extensor)] if design.extensor is not None else []
    parts += [("object", design.grasped, GraspedObject)] if design.grasped is not None else []
    parts += [("actuator", design.actuator, Actuator)] if design.actuator is not None else []
    for path, value, kind in parts:
        if not isinstance(value, kind):
            raise ConfigError(path, f"must be a {kind.__name__} (tpsopt.design.domain); got {show(value)}")
    _check_tendon_pairs(design.tendons)
    if design.grasped is not None:
        _check_object(design.grasped)
    if design.actuator is not None:
        check_actuator(design.actuator)


def check_actuator(a: Actuator) -> None:
    """The actuator's limits, cable and spool: each positive and within its range; a spool whole
    (radius, torque and turns) and not beside direct limits."""
    for key, attr in ACTUATOR_FIELDS.items():
        if getattr(a, attr) is not None:
            number(getattr(a, attr), f"actuator.{key}", positive=True, within=ACTUATOR_RANGES[attr])
    number(a.sheath_mm_per_N, "actuator.sheath_mm_per_N", within=ACTUATOR_RANGES["sheath_mm_per_N"])
    spool = {"radius_mm": a.spool_radius_mm, "torque_Nmm": a.spool_torque_Nmm, "turns": a.spool_turns}
    given = [k for k, v in spool.items() if v is not None]
    if given and len(given) < 3:
        lacking = ", ".join(k for k in spool if k not in given)
        raise ConfigError(f"actuator.spool.{lacking.split(',')[0]}", f"is required: a spool needs its radius_mm, "
                          f"the motor's torque_Nmm and its turns (lacking {lacking})")
    for key, value in spool.items():
        if value is not None:
            number(value, f"actuator.spool.{key}", positive=True, within=ACTUATOR_RANGES[f"spool_{key}"])
    if given and (a.max_tension_N is not None or a.max_stroke_mm is not None):
        raise ConfigError("actuator.spool", "give a spool (its force and stroke follow) or tension_N_max and "
                          "stroke_mm_max, not both")


# The physical range of each actuator value (a glove's Bowden cable to a prosthesis's spool).
# The actuator's file keys and the fields that hold them.
ACTUATOR_FIELDS = {"tension_N_max": "max_tension_N", "stroke_mm_max": "max_stroke_mm",
                   "stiffness_N_per_mm": "stiffness_N_per_mm"}
ACTUATOR_RANGES = {"max_tension_N": "tension_N", "max_stroke_mm": "stroke_mm",
                   "stiffness_N_per_mm": (1e-3, 1e6, " N/mm"), "sheath_mm_per_N": (0.0, 100.0, " mm/N"),
                   "spool_radius_mm": (0.1, 200.0, " mm"), "spool_torque_Nmm": (1e-3, 1e6, " N mm"),
                   "spool_turns": (1e-3, 1000.0, " turns")}


def _check_tendon_pairs(tendons) -> None:
    for item in tendons:
        if not (isinstance(item, tuple) and len(item) == 2 and item[0] in TENDONS and isinstance(item[1], Insertion)):
            raise ConfigError("tendons", f"must be (FDP or FDS, Insertion) pairs; got {show(item)}")
    if not 1 <= len(tendons) <= 2 or len({n for n, _ in tendons}) != len(tendons):
        raise ConfigError("tendons", "must name FDP, FDS or both, each once")


def _check_object(grasped: GraspedObject) -> None:
    if grasped.kind not in ("cylinder", "plane"):
        raise ConfigError("object.kind", f"must be cylinder or plane; got {show(grasped.kind)}")
    number(grasped.friction, "object.friction", within="friction")
    for key in ("x_mm", "y_mm"):
        number(getattr(grasped, key), f"object.{key}", minimum=-500.0, maximum=500.0)
    number(grasped.normal_deg, "object.normal_deg", minimum=-360.0, maximum=360.0)
    if grasped.kind == "cylinder":
        number(grasped.diameter_mm, "object.diameter_mm", positive=True, maximum=500.0)


def check_extras(finger: Finger, extensor: Extensor | None, loads: tuple) -> None:
    """The extensor's sizes and each load's position on its phalanx (forces may be any numbers)."""
    if extensor is not None:
        for key in ("preload_N", "stiffness_N_per_mm", "moment_arm_mm"):
            number(getattr(extensor, key), f"tendons.extensor.{key}", within=key)
        if extensor.spool_ratio is not None:  # a radius ratio: above 0 (0 would pay nothing out)
            number(extensor.spool_ratio, "tendons.extensor.spool_ratio", positive=True, within="spool_ratio")
    for k, load in enumerate(loads):
        length = finger.lengths_mm[load.phalanx_index]
        number(load.at_mm, f"loads[{k}].at", minimum=0.0, maximum=length)
        for key in ("force_x_N", "force_y_N"):
            number(getattr(load, key), f"loads[{k}].force_N", minimum=-RANGES["tension_N"][1],
                   maximum=RANGES["tension_N"][1])


def check_history(loading: Loading) -> None:
    """The tensions after the loading's: each a tension (0 allowed) and none a repeat of the one before."""
    previous = loading.tension_N
    for k, t in enumerate(loading.then_tensions_N):
        number(t, f"loading.tensions_N[{k + 2}]", minimum=0.0, maximum=RANGES["tension_N"][1])
        if t == previous:
            raise ConfigError(f"loading.tensions_N[{k + 2}]", f"repeats the tension before it ({t:g} N); "
                              "each entry is where the actuator goes next")
        previous = t


def check_design_values(finger: Finger, pulleys, tendons, loading) -> None:
    """The checks a design file gets, on values changed in Python: sizes, positions on bone,
    arrangement and loading. Raises ConfigError naming the key path."""
    _check_finger(finger)
    _check_pulleys(pulleys)
    _check_parts(finger, pulleys, tendons)
    check_arrangement(pulleys, tendons)
    number(loading.tension_N, "loading.tension_N", within="tension_N")
    number(loading.fds_share, "loading.fds_share", within="fds_share")
    whole(loading.steps, "loading.steps", 1, LIMITS["steps"])
    check_history(loading)
    check_control(loading)


def check_control(loading: Loading) -> None:
    """A stroke-controlled loading: ``control`` one of ``CONTROLS``; with ``stroke``, 1 to
    ``LIMITS['tensions']`` strokes, each within ``RANGES["stroke_mm"]``, and no release after."""
    if loading.control not in CONTROLS:
        raise ConfigError("loading.control", f"must be one of {', '.join(CONTROLS)}; got {show(loading.control)}")
    if loading.control == "tension":
        if loading.stroke_mm:
            raise ConfigError("loading.stroke_mm", "is for control: stroke (a tension-controlled loading reports "
                              "the stroke it needs)")
        return
    if not isinstance(loading.stroke_mm, tuple) or not 1 <= len(loading.stroke_mm) <= LIMITS["tensions"]:
        raise ConfigError("loading.stroke_mm", f"with control: stroke, must be a stroke or a list of 1 to "
                          f"{LIMITS['tensions']} strokes in mm; got {show(loading.stroke_mm)}")
    for k, s in enumerate(loading.stroke_mm):
        path = "loading.stroke_mm" if len(loading.stroke_mm) == 1 else f"loading.stroke_mm[{k}]"
        number(s, path, within="stroke_mm")
    if loading.then_tensions_N:
        raise ConfigError("loading.control", "a stroke-controlled loading has no release or tension history "
                          "(remove release or tensions_N)")


FINGER_RANGES = {"lengths_mm": "length_mm", "flexure_length_mm": "flexure_length_mm",
                 "bone_width_mm": "bone_width_mm", "stiffness_Nmm_per_deg": "stiffness_Nmm_per_deg",
                 "neutral_deg": "neutral_deg", "limits_deg": "limits_deg", "ground_pulley_mm": "ground_pulley_mm",
                 "bone_youngs_modulus_MPa": "youngs_modulus_MPa", "bone_depth_mm": "bone_depth_mm"}
FLEXURE_RANGES = {"length_mm": "strip_length_mm", "width_mm": "flexure_width_mm",
                  "thickness_mm": "flexure_thickness_mm", "youngs_modulus_MPa": "youngs_modulus_MPa"}


@lru_cache(maxsize=1024)  # a valid finger is valid again: sweeps build 10^5 designs on one finger
def _check_ranges(finger: Finger) -> None:
    """Every number of the finger within its physical range (``RANGES``); optional ones where given."""
    for key, kind in FINGER_RANGES.items():
        value = getattr(finger, key)
        if isinstance(value, tuple | list):
            for j, v in enumerate(value):
                number(v, f"finger.{key}[{j}]", within=kind)
        else:
            number(value, f"finger.{key}", within=kind)
    for key, kind in (("ground_friction", "friction"), ("pad_radius_mm", "pad_radius_mm")):
        if getattr(finger, key) is not None:
            number(getattr(finger, key), f"finger.{key}", within=kind)


def _check_finger(finger: Finger) -> None:
    """Every value of the finger within its physical range (``RANGES``), as a design file's."""
    _check_ranges(finger)
    for j, f in enumerate(finger.flexures or ()):
        for key, kind in FLEXURE_RANGES.items():
            number(getattr(f, key), f"finger.flexures[{j}].{key}", within=kind)
    if finger.joint_model not in ("pin", "arc"):
        raise ConfigError("finger.joint_model", f"must be pin or arc; got {finger.joint_model!r}")
    for j, stop in enumerate(finger.extension_limits_deg or ()):
        number(stop, f"finger.extension_limits_deg[{j}]", minimum=-90.0, maximum=90.0)
        if stop >= finger.limits_deg[j]:
            raise ConfigError(f"finger.extension_limits_deg[{j}]", f"the {JOINTS[j]} hyperextension stop must be "
                              f"below its flexion limit ({finger.limits_deg[j]:g} deg); got {stop:g}")
    if finger.flexure_length_mm >= min(finger.lengths_mm):
        raise ConfigError("finger.flexure_length_mm", f"must be shorter than the shortest phalanx "
                          f"({min(finger.lengths_mm):g} mm); got {finger.flexure_length_mm:g}")
    for j in range(3):
        if finger.neutral_deg[j] >= finger.limits_deg[j]:
            raise ConfigError(f"finger.neutral_deg[{j}]", f"the {JOINTS[j]} neutral angle must be below its limit "
                              f"({finger.limits_deg[j]:g} deg); got {finger.neutral_deg[j]:g}")


@lru_cache(maxsize=4096)
def _check_pulleys(pulleys) -> None:
    for i, p in enumerate(pulleys):
        if p.friction is not None:
            number(p.friction, f"pulleys[{i}].friction", within="friction")
            if p.flexible and p.friction > 0:
                raise ConfigError(f"pulleys[{i}].friction", "friction on a flexible (cruciate) pulley is not "
                                  "modelled: its bar balance assumes one tension on both sides; give 0 or leave it out")
        if p.phalanx not in PHALANGES or p.kind not in KINDS:
            raise ConfigError(f"pulleys[{i}]", f"phalanx must be one of {', '.join(PHALANGES)} and kind one of "
                              f"{', '.join(KINDS)}; got {p.phalanx!r}, {p.kind!r}")


def _check_parts(finger: Finger, pulleys, tendons) -> None:
    """Each insertion on its tendon's phalanx; every bar's sizes positive and its position on bone."""
    for name, ins in tendons:
        if ins.phalanx != {"FDP": "distal", "FDS": "middle"}.get(name):
            raise ConfigError(f"tendons.{name}.insertion.phalanx", f"the {name} inserts on the "
                              f"{'distal' if name == 'FDP' else 'middle'} phalanx; got {ins.phalanx!r}")
    items = [(f"pulleys[{i}]", p, ("height_mm", "width_mm", "depth_mm")) for i, p in enumerate(pulleys)]
    items += [(f"tendons.{n}.insertion", ins, ("height_mm", "width_mm")) for n, ins in tendons]
    for path, item, sizes in items:
        for key in sizes:
            number(getattr(item, key), f"{path}.{key}", within=key)
        check_on_bone(item.at_mm, f"{path}.at", finger, item.phalanx_index)


def with_stiffness(design: Design, multipliers) -> Design:
    """The design on a finger whose joint stiffnesses are scaled by ``multipliers`` (MCP, PIP, DIP)."""
    if all(m == 1.0 for m in multipliers):
        return design
    return design.with_values({f"stiffness_{j}_Nmm_per_deg": k * m for j, k, m in
                               zip(JOINTS, design.finger.stiffness_Nmm_per_deg, multipliers, strict=True)})


def with_joint_model(design: Design, joint_model: str) -> Design:
    """The design with its flexure joints modelled as ``pin`` or ``arc`` (see ``finger.joint_model``)."""
    if joint_model not in ("pin", "arc"):
        raise ConfigError("finger.joint_model", f"must be pin or arc; got {joint_model!r}")
    return replace(design, finger=replace(design.finger, joint_model=joint_model))


def stiffness_band_corners(band, sizes=()) -> list[tuple[float, float, float, float]]:
    """The scenarios of a robust problem, each (MCP, PIP, DIP stiffness multipliers, size): the
    nominal finger first, then the eight corners of a stiffness band (low, high), each on every
    hand size of ``sizes`` (scale factors of the finger's lengths; ``with_size``)."""
    corners = [(1.0, 1.0, 1.0)] + ([tuple(c) for c in itertools.product(band, repeat=3)] if band else [])
    out = [(1.0, 1.0, 1.0, 1.0)]
    for c in corners:
        out += [(*c, float(s)) for s in (sizes or (1.0,)) if (*c, float(s)) not in out]
    return out


def with_size(design: Design, scale: float) -> Design:
    """The design on a finger ``scale`` times as long (``tpsopt.names.scales_with_size``: its phalanges,
    flexures, bone width, ground pulley and every position along a phalanx; its pulleys' bars,
    stiffnesses and angles kept): one layout on another hand size."""
    if scale == 1.0:
        return design
    scaled = design.with_values({k: v * scale for k, v in design.values().items() if scales_with_size(k)})
    f = scaled.finger
    if f.hand_length_mm is None:
        return scaled
    hand = {"hand_length_mm": f.hand_length_mm * scale,
            "hand_breadth_mm": f.hand_breadth_mm * scale if f.hand_breadth_mm else None}
    return replace(scaled, finger=replace(f, **hand))


def with_scenario(design: Design, scenario) -> Design:
    """The design in one scenario of ``stiffness_band_corners``: stiffnesses scaled, then the size."""
    design = with_stiffness(design, scenario[:3])
    return with_size(design, scenario[3]) if len(scenario) > 3 else design


def _round(x: float) -> float:
    """A value as a file holds it: exactly (a design written and read back is the same design, so a
    written optimum loads as the verified one did)."""
    return float(x)


def check_on_bone(x: float, path: str, finger: Finger, phalanx: int) -> float:
    """A position in mm from the phalanx's proximal joint, if it lies on bone (outside the flexures)."""
    low, high = finger.bone_span_mm(phalanx)
    if not low <= x <= high:
        raise ConfigError(path, f"puts it at {x:g} mm, off the bone of the {PHALANGES[phalanx]} "
                          f"phalanx (outside the flexures): allowed {low:g} to {high:g} mm")
    return x


def check_arrangement(pulleys, tendons, path="pulleys"):
    """Pulleys on one phalanx must not overlap, pulleys on the distal phalanx must be proximal to the
    FDP insertion, and each pulley must be passed by some tendon."""
    _check_overlaps(pulleys, path)
    _check_names(pulleys, tendons, path)
    _check_insertions(pulleys, tendons, path)


def _check_overlaps(pulleys, path) -> None:
    indexed = sorted(enumerate(pulleys), key=lambda ip: (ip[1].phalanx_index, ip[1].at_mm))
    for (_, a), (ib, b) in zip(indexed[:-1], indexed[1:], strict=True):
        if a.phalanx == b.phalanx and b.at_mm - a.at_mm < (a.width_mm + b.width_mm) / 2:
            raise ConfigError(f"{path}[{ib}]", f"{b.name} overlaps {a.name} on the {a.phalanx} phalanx: their bars "
                              f"need {(a.width_mm + b.width_mm) / 2:g} mm between centres, they have "
                              f"{b.at_mm - a.at_mm:g}")


def _check_names(pulleys, tendons, path) -> None:
    names = [p.name for p in pulleys]
    for i, p in enumerate(pulleys):
        if names.index(p.name) != i:
            raise ConfigError(f"{path}[{i}].name", f"{p.name} names two pulleys; give each its own name")
        if p.name in TENDONS:
            raise ConfigError(f"{path}[{i}].name", "FDP and FDS name tendons; choose another pulley name")
        if not any(passes(p, ins) for _, ins in tendons):
            raise ConfigError(f"{path}[{i}].at", f"no tendon passes {p.name}: it lies distal to every insertion")


def _check_insertions(pulleys, tendons, path) -> None:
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
