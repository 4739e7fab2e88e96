"""Design files: YAML to the validated, immutable dataclasses of ``tpsopt.design.domain``.

Every error is a :class:`~tpsopt.design.errors.ConfigError` whose message is one line: the key
path (``pulleys[1].at``) and what is allowed there.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import yaml

from tpsopt.design.anthropometry import DIGITS, digit_lengths_mm, similarity_scale
from tpsopt.design.domain import (
    ACTUATOR_FIELDS,
    CONTROLS,
    FLEXURE_RANGES,
    INSERTION_DEFAULTS,
    KINDS,
    LOADING_DEFAULTS,
    PLACEMENTS,
    PULLEY_DEFAULTS,
    TABLE1,
    Actuator,
    Design,
    Extensor,
    Finger,
    Flexure,
    GraspedObject,
    Insertion,
    Load,
    Loading,
    Pulley,
    check_actuator,
    check_arrangement,
    check_on_bone,
)
from tpsopt.design.errors import LIMITS, RANGES, ConfigError, check_keys, number, show, whole
from tpsopt.design.errors import choice as _choice
from tpsopt.design.errors import name as valid_name
from tpsopt.design.errors import numbers as _numbers
from tpsopt.names import JOINTS, PHALANGES, TENDONS

# Re-exported for callers that read files and handle their errors in one import.
__all__ = ["ConfigError", "Design", "load_design", "read_design", "read_finger", "read_yaml"]


def read_band(value, path) -> tuple[float, float]:
    """A stiffness band [low, high] of multipliers of the nominal joint stiffnesses."""
    if not isinstance(value, list | tuple) or len(value) != 2:
        raise ConfigError(path, f"must be [low, high], multipliers of the stiffnesses; got {show(value)}")
    low = number(value[0], f"{path}[0]", within="stiffness_multiplier")
    high = number(value[1], f"{path}[1]", within="stiffness_multiplier")
    if not low <= 1.0 <= high or low == high:
        raise ConfigError(path, f"must bracket 1 with low < high, like [0.85, 1.15]; got [{low:g}, {high:g}]")
    return low, high


FLEXURE_KEYS = ("length_mm", "width_mm", "thickness_mm", "youngs_modulus_MPa")


FINGER_KEYS = tuple(TABLE1) + ("flexures", "bone_youngs_modulus_MPa", "bone_depth_mm", "joint_model",
                                "ground_friction", "extension_limits_deg", "hand", "digit", "pad_radius_mm")
HAND_KEYS = ("length_mm", "breadth_mm")
# How a flexure joint moves: the paper's pin at the flexure centre, or bending at constant curvature
# over the flexure's length (the same spring K = E I / l_f; only the kinematics differ).
JOINT_MODELS = ("pin", "arc")


def read_flexures(data, path) -> tuple[Flexure, Flexure, Flexure]:
    """One flexure for all three joints, or three (MCP, PIP, DIP)."""
    if isinstance(data, dict):
        data = [data]
    if not isinstance(data, list) or len(data) not in (1, 3):
        raise ConfigError(path, f"must be a list of one or three flexures; got {show(data)}")
    flexures = []
    for i, item in enumerate(data):
        check_keys(item, f"{path}[{i}]", FLEXURE_KEYS, required=FLEXURE_KEYS)
        flexures.append(Flexure(*(number(item[k], f"{path}[{i}].{k}", within=FLEXURE_RANGES[k]) for k in FLEXURE_KEYS)))
    return tuple(flexures * 3 if len(flexures) == 1 else flexures)


def read_hand(data, path) -> tuple[dict, dict]:
    """``finger.hand`` and ``finger.digit``: the hand's measurements (mm) and the defaults they give
    the finger (``tpsopt.design.anthropometry``): phalanx lengths from Buchholz et al. (1992), and
    the bone width, flexure length and ground pulley of Table 1 scaled by geometric similarity.
    ({}, {}) without a hand."""
    if "hand" not in data:
        if "digit" in data:
            raise ConfigError(f"{path}.digit", "needs finger.hand: {length_mm: ...} (the digit's lengths are shares "
                              "of the hand's length)")
        return {}, {}
    hand = data["hand"]
    check_keys(hand, f"{path}.hand", HAND_KEYS, required=("length_mm",))
    measured = {k: number(hand[k], f"{path}.hand.{k}", within=f"hand_{k}") for k in HAND_KEYS if k in hand}
    digit = _choice(data.get("digit", "index"), f"{path}.digit", DIGITS)
    lengths = digit_lengths_mm(measured["length_mm"], digit)
    scale = similarity_scale(lengths, TABLE1["lengths_mm"])
    defaults = {"lengths_mm": lengths, "flexure_length_mm": TABLE1["flexure_length_mm"] * scale,
                "bone_width_mm": TABLE1["bone_width_mm"] * scale,
                "ground_pulley_mm": tuple(g * scale for g in TABLE1["ground_pulley_mm"])}
    return {"hand_length_mm": measured["length_mm"], "hand_breadth_mm": measured.get("breadth_mm"),
            "digit": digit}, defaults


def _flexure_length(data, path, lengths, flexures, default=None) -> float:
    """The flexure length, mm: the flexures' one length where they are given, shorter than every phalanx."""
    default_flexure = flexures[0].length_mm if flexures else (default or TABLE1["flexure_length_mm"])
    if flexures and len({f.length_mm for f in flexures}) > 1:
        raise ConfigError(f"{path}.flexures", "all flexures must have one length (the model has one flexure length)")
    flexure = number(data.get("flexure_length_mm", default_flexure), f"{path}.flexure_length_mm",
                     within="flexure_length_mm")
    if flexures and flexure != default_flexure:
        raise ConfigError(f"{path}.flexure_length_mm", f"must equal the flexures' length ({default_flexure:g} mm) "
                          "or be left out")
    if flexure >= min(lengths):
        raise ConfigError(f"{path}.flexure_length_mm",
                          f"must be shorter than the shortest phalanx ({min(lengths):g} mm); got {flexure:g}")
    return flexure


def _stiffness(data, path, flexures) -> tuple:
    """The joint stiffnesses, N mm/deg: given, or those of the flexures (K = E I / L)."""
    if flexures and "stiffness_Nmm_per_deg" in data:
        raise ConfigError(f"{path}.stiffness_Nmm_per_deg", "give either stiffnesses or flexures, not both")
    if flexures:
        low, high = RANGES["stiffness_Nmm_per_deg"]
        for j, f in enumerate(flexures):
            if not low <= f.stiffness_Nmm_per_deg <= high:
                raise ConfigError(f"{path}.flexures[{j}]", f"gives the {JOINTS[j]} joint a stiffness of "
                                  f"{f.stiffness_Nmm_per_deg:.4g} N mm/deg (K = E I / L); a finger's is {low:g} to "
                                  f"{high:g} N mm/deg")
        return tuple(f.stiffness_Nmm_per_deg for f in flexures)
    return _numbers(data.get("stiffness_Nmm_per_deg", TABLE1["stiffness_Nmm_per_deg"]),
                    f"{path}.stiffness_Nmm_per_deg", 3, within="stiffness_Nmm_per_deg")


def _extension_limits(data, path, limits):
    """The hyperextension stops, deg, each below its flexion limit (None where not given)."""
    if "extension_limits_deg" not in data:
        return None
    stops = _numbers(data["extension_limits_deg"], f"{path}.extension_limits_deg", 3, minimum=-90.0, maximum=90.0)
    for j in range(3):
        if stops[j] >= limits[j]:
            raise ConfigError(f"{path}.extension_limits_deg[{j}]", f"the {JOINTS[j]} hyperextension stop must be "
                              f"below its flexion limit ({limits[j]:g} deg); got {stops[j]:g}")
    return stops


def read_finger(data, path="finger") -> Finger:
    data = {} if data is None else data
    check_keys(data, path, FINGER_KEYS)
    hand, defaults = read_hand(data, path)
    defaults = {**TABLE1, **defaults}
    lengths = _numbers(data.get("lengths_mm", defaults["lengths_mm"]), f"{path}.lengths_mm", 3, within="length_mm")
    flexures = read_flexures(data["flexures"], f"{path}.flexures") if "flexures" in data else None
    flexure = _flexure_length(data, path, lengths, flexures, defaults["flexure_length_mm"])
    bone = number(data.get("bone_width_mm", defaults["bone_width_mm"]), f"{path}.bone_width_mm",
                  within="bone_width_mm")
    stiffness = _stiffness(data, path, flexures)
    neutral = _numbers(data.get("neutral_deg", TABLE1["neutral_deg"]), f"{path}.neutral_deg", 3,
                       within="neutral_deg")
    limits = _numbers(data.get("limits_deg", TABLE1["limits_deg"]), f"{path}.limits_deg", 3,
                      within="limits_deg")
    for j in range(3):
        if neutral[j] >= limits[j]:
            raise ConfigError(f"{path}.neutral_deg[{j}]",
                              f"the {JOINTS[j]} neutral angle must be below its limit ({limits[j]:g} deg); "
                              f"got {neutral[j]:g}")
    ground = _numbers(data.get("ground_pulley_mm", defaults["ground_pulley_mm"]), f"{path}.ground_pulley_mm", 2,
                      within="ground_pulley_mm")
    bone_e = number(data.get("bone_youngs_modulus_MPa", 2000.0), f"{path}.bone_youngs_modulus_MPa",
                    within="youngs_modulus_MPa")
    bone_depth = number(data.get("bone_depth_mm", 20.0), f"{path}.bone_depth_mm", within="bone_depth_mm")
    joint_model = _choice(data.get("joint_model", "pin"), f"{path}.joint_model", JOINT_MODELS)
    ground_friction = number(data["ground_friction"], f"{path}.ground_friction", within="friction") \
        if "ground_friction" in data else None
    stops = _extension_limits(data, path, limits)
    pad = number(data["pad_radius_mm"], f"{path}.pad_radius_mm", within="pad_radius_mm") \
        if "pad_radius_mm" in data else None
    return Finger(lengths, flexure, bone, stiffness, neutral, limits, ground, flexures, bone_e, bone_depth, joint_model,
                  ground_friction, stops, pad_radius_mm=pad, **hand)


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
    return number(value, path, within="offset_mm")


def read_position(data, path, finger: Finger, phalanx: int, default_offset: float) -> float:
    """``at`` (P, C, D or mm from the phalanx's proximal joint) and ``offset``, or ``at_fraction``
    (of the phalanx's length from its proximal joint: a layout that scales with the hand), to a
    position in mm."""
    if "at_fraction" in data:
        for key in ("at", "offset"):
            if key in data:
                raise ConfigError(f"{path}.{key}", "give at (with offset) or at_fraction, not both")
        share = number(data["at_fraction"], f"{path}.at_fraction", within="fraction")
        return check_on_bone(share * finger.lengths_mm[phalanx], f"{path}.at_fraction", finger, phalanx)
    if "at" not in data:
        raise ConfigError(f"{path}.at", "is required (P, C, D or mm from the proximal joint; or at_fraction)")
    at = data["at"]
    if isinstance(at, str):
        x = placement_mm(at, data.get("offset", default_offset), finger, phalanx, path)
    else:
        if "offset" in data:
            raise ConfigError(f"{path}.offset", "applies only to P and D placements; remove it or use at: P/D")
        x = number(at, f"{path}.at", within="position_mm")
    return check_on_bone(x, f"{path}.at", finger, phalanx)


def placement_mm(code: str, offset, finger: Finger, phalanx: int, path: str) -> float:
    """Where a P, C or D placement puts a pulley or insertion: x = e, l/2 or l - e, mm."""
    code = _choice(code, f"{path}.at", PLACEMENTS + ("a distance in mm",))
    e = read_offset(offset, f"{path}.offset", finger, phalanx)
    length = finger.lengths_mm[phalanx]
    return {"P": e, "C": length / 2, "D": length - e}[code]


PULLEY_KEYS = ("name", "phalanx", "at", "at_fraction", "offset", "kind", "height_mm", "width_mm", "depth_mm",
               "friction")


INSERTION_KEYS = ("phalanx", "at", "at_fraction", "offset", "height_mm", "width_mm")


def read_pulley(data, path, finger: Finger) -> Pulley:
    check_keys(data, path, PULLEY_KEYS, required=("name", "phalanx"))
    name = data["name"]
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z][A-Za-z0-9_]{0,31}", name):
        raise ConfigError(f"{path}.name", f"must be a word of up to 32 letters, digits and _ (like A2); "
                          f"got {show(name)}")
    phalanx = _choice(data["phalanx"], f"{path}.phalanx", PHALANGES)
    j = PHALANGES.index(phalanx)
    x = read_position(data, path, finger, j, PULLEY_DEFAULTS["offset"])
    kind = _choice(data.get("kind", "annular"), f"{path}.kind", KINDS)
    sizes = {k: number(data.get(k, PULLEY_DEFAULTS[k]), f"{path}.{k}", within=k)
             for k in ("height_mm", "width_mm", "depth_mm")}
    friction = number(data["friction"], f"{path}.friction", within="friction") if "friction" in data else None
    if friction and kind == "flexible":
        raise ConfigError(f"{path}.friction", "friction on a flexible (cruciate) pulley is not modelled: its bar "
                          "balance assumes one tension on both sides; give 0 or leave it out")
    return Pulley(name, phalanx, x, kind, **sizes, friction=friction)


def read_insertion(data, path, finger: Finger, tendon: str) -> Insertion:
    check_keys(data, path, INSERTION_KEYS, required=("phalanx",))
    allowed = {"FDP": ("distal",), "FDS": ("middle",)}[tendon]
    phalanx = data["phalanx"]
    if phalanx not in allowed:
        raise ConfigError(f"{path}.phalanx", f"the {tendon} inserts on the {allowed[0]} phalanx; got {show(phalanx)}")
    j = PHALANGES.index(phalanx)
    x = read_position(data, path, finger, j, INSERTION_DEFAULTS["offset"])
    sizes = {k: number(data.get(k, INSERTION_DEFAULTS[k]), f"{path}.{k}", within=k)
             for k in ("height_mm", "width_mm")}
    return Insertion(phalanx, x, **sizes)


def read_tendons(data, path, finger: Finger):
    check_keys(data, path, (*TENDONS, "extensor"))
    if not data or not any(t in data for t in TENDONS):
        raise ConfigError(path, "needs at least one tendon: FDP, FDS or both (an extensor alone flexes nothing)")
    tendons = []
    for name in TENDONS:
        if name in data:
            check_keys(data[name], f"{path}.{name}", ("insertion",), required=("insertion",))
            tendons.append((name, read_insertion(data[name]["insertion"], f"{path}.{name}.insertion", finger, name)))
    return tuple(tendons)


def read_loading(data, path, tendons) -> Loading:
    data = {} if data is None else data
    check_keys(data, path, ("tension_N", "fds_share", "steps", "release", "tensions_N", "control", "stroke_mm"))
    control, strokes = read_control(data, path)
    tension = number(data.get("tension_N", LOADING_DEFAULTS["tension_N"]), f"{path}.tension_N", within="tension_N")
    then = read_history(data, path)
    if "tensions_N" in data:
        tension = number(data["tensions_N"][1], f"{path}.tensions_N[1]", within="tension_N")
    steps = whole(data.get("steps", LOADING_DEFAULTS["steps"]), f"{path}.steps", 1, LIMITS["steps"])
    names = [t for t, _ in tendons]
    if len(names) == 2:
        share = number(data.get("fds_share", 0.5), f"{path}.fds_share", minimum=0.0, maximum=1.0)
    else:
        share = 1.0 if names == ["FDS"] else 0.0
        if "fds_share" in data and number(data["fds_share"], f"{path}.fds_share") != share:
            raise ConfigError(f"{path}.fds_share", f"with the {names[0]} alone the share is {share:g}; remove the key")
    return Loading(tension, share, steps, then, control, strokes)


def read_control(data: dict, path: str) -> tuple[str, tuple[float, ...]]:
    """``control`` (tension, the default, or stroke) and, with stroke, ``stroke_mm``: one stroke or
    a list (mm; the last is where the loading ends); checked in full with the loading
    (``tpsopt.design.domain.check_control``)."""
    control = _choice(data.get("control", "tension"), f"{path}.control", CONTROLS)
    if control == "tension":
        if "stroke_mm" in data:
            raise ConfigError(f"{path}.stroke_mm", "is for control: stroke (a tension-controlled loading reports the "
                              "stroke it needs); add control: stroke or remove it")
        return control, ()
    for key in ("tension_N", "tensions_N", "release"):
        if key in data:
            raise ConfigError(f"{path}.{key}", "with control: stroke the tension follows from the stroke; remove "
                              f"{key} (stroke_mm sets the loading)")
    if "stroke_mm" not in data:
        raise ConfigError(f"{path}.stroke_mm", "is required with control: stroke (a stroke in mm, or a list)")
    given = data["stroke_mm"]
    values = given if isinstance(given, list) else [given]
    if not 1 <= len(values) <= LIMITS["tensions"]:
        raise ConfigError(f"{path}.stroke_mm", f"must be a stroke or a list of 1 to {LIMITS['tensions']} strokes in "
                          f"mm; got {show(given)}")
    where = (lambda k: f"{path}.stroke_mm[{k}]") if isinstance(given, list) else (lambda k: f"{path}.stroke_mm")
    return control, tuple(number(v, where(k), within="stroke_mm") for k, v in enumerate(values))


ACTUATOR_KEYS = (*ACTUATOR_FIELDS, "sheath_mm_per_N", "spool")


def read_actuator(data, path="actuator") -> Actuator | None:
    """``actuator``: the force and stroke it can deliver (or a spool: ``{radius_mm, torque_Nmm,
    turns}``), the cable's stiffness and a sheath's compliance; None without one."""
    if data is None:
        return None
    check_keys(data, path, ACTUATOR_KEYS)
    values = {ACTUATOR_FIELDS.get(k, k): number(data[k], f"{path}.{k}") for k in ACTUATOR_KEYS[:4] if k in data}
    if "spool" in data:
        check_keys(data["spool"], f"{path}.spool", ("radius_mm", "torque_Nmm", "turns"),
                   required=("radius_mm", "torque_Nmm", "turns"))
        values.update({f"spool_{k}": number(v, f"{path}.spool.{k}") for k, v in data["spool"].items()})
    actuator = Actuator(**values)
    check_actuator(actuator)
    return actuator


def read_history(data: dict, path: str) -> tuple[float, ...]:
    """The tensions after the loading's: ``release: true`` (back to 0) or what follows the peak of
    ``tensions_N: [0, peak, ...]``."""
    if "release" in data and not isinstance(data["release"], bool):
        raise ConfigError(f"{path}.release", f"must be true or false; got {show(data['release'])}")
    if "tensions_N" not in data:
        return (0.0,) if data.get("release") else ()
    for key in ("tension_N", "release"):
        if key in data:
            raise ConfigError(f"{path}.{key}", "give either tensions_N (the whole history) or tension_N and "
                              "release, not both")
    history = data["tensions_N"]
    if not isinstance(history, list) or not 2 <= len(history) <= LIMITS["tensions"]:
        raise ConfigError(f"{path}.tensions_N", f"must be a list of 2 to {LIMITS['tensions']} tensions in N starting "
                          f"at 0, e.g. [0, 8, 0]; got {show(history)}")
    if number(history[0], f"{path}.tensions_N[0]") != 0:
        raise ConfigError(f"{path}.tensions_N[0]", f"must be 0 (the loading starts from the unloaded finger); "
                          f"got {show(history[0])}")
    return tuple(number(t, f"{path}.tensions_N[{k}]", minimum=0.0, maximum=RANGES["tension_N"][1])
                 for k, t in enumerate(history[2:], start=2))


DESIGN_KEYS = ("name", "finger", "pulleys", "tendons", "loading", "loads", "object", "actuator")
DESIGN_REQUIRED = ("tendons",)
# A sweep file's own keys, its ranges' kinds, its samplers and its size limit (``tpsopt.studies.sweep``).
SWEEP_KEYS = ("samples", "tensions_N", "constraints")
RANGE_KINDS = ("grid", "uniform", "normal", "choice")
METHODS = ("sobol", "latin", "random")
MAX_DESIGNS = 10_000_000
# What a sweep may range over, by the mapping that holds it (a finger's triples element by element).
SWEEPABLE = {"pulleys[]": ("at", "height_mm", "width_mm", "depth_mm", "friction", "kind"),
             "insertion": ("at", "height_mm", "width_mm"), "loading": ("tension_N", "fds_share"),
             "finger": ("lengths_mm", "stiffness_Nmm_per_deg", "neutral_deg", "ground_friction"),
             "hand": ("length_mm",)}
OBJECT_KEYS = {"cylinder": ("kind", "diameter_mm", "centre_mm", "friction"),
               "plane": ("kind", "point_mm", "normal", "friction")}


def read_object(data, path) -> GraspedObject | None:
    """``object``: a cylinder ``{kind: cylinder, diameter_mm, centre_mm: [x, y]}`` or a plane
    ``{kind: plane, point_mm: [x, y], normal: [nx, ny]}`` (toward the finger), with ``friction``."""
    if data is None:
        return None
    if not isinstance(data, dict):
        raise ConfigError(path, f"must be a cylinder or a plane {{kind: ...}}; got {show(data)}")
    kind = _choice(data.get("kind"), f"{path}.kind", tuple(OBJECT_KEYS))
    check_keys(data, path, OBJECT_KEYS[kind], required=OBJECT_KEYS[kind][:3])
    friction = number(data.get("friction", 0.0), f"{path}.friction", within="friction")
    if kind == "cylinder":
        x, y = _numbers(data["centre_mm"], f"{path}.centre_mm", 2, minimum=-500.0, maximum=500.0)
        return GraspedObject(kind, x, y, diameter_mm=number(data["diameter_mm"], f"{path}.diameter_mm",
                                                            positive=True, maximum=500.0), friction=friction)
    x, y = _numbers(data["point_mm"], f"{path}.point_mm", 2, minimum=-500.0, maximum=500.0)
    nx, ny = _numbers(data["normal"], f"{path}.normal", 2)
    if math.hypot(nx, ny) < 1e-9:
        raise ConfigError(f"{path}.normal", f"must be a direction (not zero); got {show(data['normal'])}")
    return GraspedObject(kind, x, y, normal_deg=math.degrees(math.atan2(ny, nx)), friction=friction)
EXTENSOR_KEYS = ("insertion", "preload_N", "stiffness_N_per_mm", "moment_arm_mm", "spool_ratio")


def read_extensor(data, path, finger: Finger) -> Extensor | None:
    """``tendons.extensor``: a dorsal return tendon or band; None without one."""
    if data is None:
        return None
    check_keys(data, path, EXTENSOR_KEYS, required=("insertion",))
    insertion = data["insertion"]
    check_keys(insertion, f"{path}.insertion", ("phalanx",), required=("phalanx",))
    phalanx = _choice(insertion["phalanx"], f"{path}.insertion.phalanx", PHALANGES)
    return Extensor(phalanx, **{k: number(data.get(k, getattr(Extensor, k)), f"{path}.{k}")
                                for k in ("preload_N", "stiffness_N_per_mm")},
                    moment_arm_mm=number(data.get("moment_arm_mm", finger.bone_width_mm / 2), f"{path}.moment_arm_mm"),
                    spool_ratio=number(data["spool_ratio"], f"{path}.spool_ratio") if "spool_ratio" in data else None)


def read_loads(data, path, finger: Finger) -> tuple[Load, ...]:
    """``loads``: fixed external forces, each ``{phalanx, at, force_N: [fx, fy]}`` (``at`` as a
    pulley's: P, C, D or mm from the phalanx's proximal joint)."""
    if data is None:
        return ()
    if not isinstance(data, list) or len(data) > LIMITS["loads"]:
        raise ConfigError(path, f"must be a list of at most {LIMITS['loads']} loads {{phalanx, at, force_N: "
                          f"[fx, fy]}}; got {show(data)}")
    out = []
    for k, load in enumerate(data):
        where = f"{path}[{k}]"
        check_keys(load, where, ("phalanx", "at", "offset", "force_N"), required=("phalanx", "at", "force_N"))
        phalanx = _choice(load["phalanx"], f"{where}.phalanx", PHALANGES)
        x = read_position(load, where, finger, PHALANGES.index(phalanx), PULLEY_DEFAULTS["offset"])
        fx, fy = _numbers(load["force_N"], f"{where}.force_N", 2)
        out.append(Load(phalanx, x, fx, fy))
    return tuple(out)


def read_design(data, *, name="design", source="", extra_keys=()) -> Design:
    """Validate a design from parsed YAML data; ``extra_keys`` are top-level keys left to the caller."""
    check_keys(data, "", DESIGN_KEYS + tuple(extra_keys), required=DESIGN_REQUIRED)
    design_name = valid_name(data.get("name", name[: LIMITS["name_length"]]), "name")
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
    extensor = read_extensor((data["tendons"] or {}).get("extensor"), "tendons.extensor", finger)
    loads = read_loads(data.get("loads"), "loads", finger)
    grasped = read_object(data.get("object"), "object")
    actuator = read_actuator(data.get("actuator"))
    ordered = tuple(sorted(pulleys, key=lambda p: (p.phalanx_index, p.at_mm)))
    return Design(design_name, finger, ordered, tendons, loading, source, extensor, loads, grasped, actuator)


class _Loader(yaml.SafeLoader):
    """Safe YAML with YAML 1.2's core schema numbers (``1e-9``, ``1.0e6``, ``0o10``, ``0x1F``;
    not YAML 1.1's ``010`` = 8, ``1:30`` = 90 or ``1_000``, which PyYAML reads by default), no
    duplicate keys (a second ``tension_N`` would silently win) and no aliases (``*a``: a few lines
    of nested aliases expand to billions of nodes)."""

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            raise yaml.YAMLError(f"line {event.start_mark.line + 1}: YAML aliases (*{event.anchor}) are not "
                                 "accepted; write the values out")
        return super().compose_node(parent, index)

    def construct_mapping(self, node, deep=False):
        seen = {}
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=True)
            line = key_node.start_mark.line + 1
            if isinstance(key, str | int | float | bool) and key in seen:
                raise yaml.YAMLError(f"line {line}: the key {key!r} is given twice (lines {seen[key]} and {line}); "
                                     "give it once")
            if isinstance(key, str | int | float | bool):
                seen[key] = line
        return super().construct_mapping(node, deep)


# YAML 1.2 core schema (https://yaml.org/spec/1.2.2/#1032-tag-resolution): the only numbers.
_INT = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")
_FLOAT = re.compile(r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?|[-+]?\.(?:inf|Inf|INF)"
                    r"|\.(?:nan|NaN|NAN))$")


def _core_int(loader, node):
    text = loader.construct_scalar(node)
    return int(text[2:], 8) if text.startswith("0o") else int(text, 16) if text.startswith("0x") else int(text)


_SPECIAL_FLOATS = {".inf": math.inf, "+.inf": math.inf, "-.inf": -math.inf, ".nan": math.nan}


def _core_float(loader, node):
    text = loader.construct_scalar(node)
    return _SPECIAL_FLOATS[text.lower()] if text.lower() in _SPECIAL_FLOATS else float(text)


_Loader.yaml_implicit_resolvers = {
    first: [(tag, regexp) for tag, regexp in resolvers if tag not in ("tag:yaml.org,2002:int",
                                                                      "tag:yaml.org,2002:float")]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_Loader.yaml_implicit_resolvers = {  # booleans too: true and false (YAML 1.1's yes, no, on, off are words)
    first: [(tag, regexp) for tag, regexp in resolvers if tag != "tag:yaml.org,2002:bool"]
    for first, resolvers in _Loader.yaml_implicit_resolvers.items()}
_Loader.add_implicit_resolver("tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"),
                              list("tTfF"))
_Loader.add_implicit_resolver("tag:yaml.org,2002:int", _INT, list("-+0123456789"))
_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789."))
_Loader.add_constructor("tag:yaml.org,2002:int", _core_int)
_Loader.add_constructor("tag:yaml.org,2002:float", _core_float)
MAX_FILE_BYTES = 1_000_000
# A design, problem, spec or sweep file holds tens of values; past this many (commas and lines,
# counted before parsing, which for a 400,000-element list takes a minute) it is not one.
MAX_FILE_ITEMS = 20_000


def _plain_text(path: Path, kind: str) -> str:
    """The file's text, if it can be a tpsopt file: no NUL byte, not hundreds of thousands of
    values (counted before parsing, which would take a minute)."""
    text = path.read_text(encoding="utf-8")
    if "\x00" in text:
        raise ConfigError("", f"{path}: holds a NUL byte, so it is not a text file (a {kind} file is YAML text)")
    items = text.count(",") + text.count("\n")
    if items > MAX_FILE_ITEMS:
        raise ConfigError("", f"{path}: holds about {items:,} values; a {kind} file holds at most {MAX_FILE_ITEMS:,}")
    return text


def is_hand(data) -> bool:
    """Whether parsed YAML is a hand file (it has ``fingers``): here, not in ``tpsopt.design.hand``,
    so that a command on a design file tells the two apart without importing the hand's schema."""
    return isinstance(data, dict) and "fingers" in data


def read_yaml(path, kind: str = "design") -> dict:
    """Parse a YAML file into a mapping, with one-line errors for a missing, unreadable or
    malformed file. ``kind`` (design, problem, spec) names the file in messages."""
    path = Path(path)
    if path.is_dir():
        raise ConfigError("", f"{path}: is a folder, not a {kind} file")
    if not path.is_file():
        raise ConfigError("", f"{path}: no such file")
    try:
        if path.stat().st_size > MAX_FILE_BYTES:
            raise ConfigError("", f"{path}: larger than {MAX_FILE_BYTES // 1000} kB, too large for a {kind} file")
        data = yaml.load(_plain_text(path, kind), Loader=_Loader)  # noqa: S506 (a safe loader)
    except UnicodeDecodeError:
        raise ConfigError("", f"{path}: not UTF-8 text (a {kind} file is YAML text)") from None
    except OSError as exc:
        raise ConfigError("", f"{path}: cannot be read ({exc.strerror or exc})") from None
    except RecursionError:
        raise ConfigError("", f"{path}: nested too deeply to be a {kind} file") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        detail = "" if mark or not str(exc) else f": {' '.join(str(exc).split())}"
        raise ConfigError("", f"{path}: not valid YAML{where}{detail}") from None
    if data is None:
        raise ConfigError("", f"{path}: is empty; a {kind} file holds a mapping of keys")
    if not isinstance(data, dict):
        raise ConfigError("", f"{path}: must hold a mapping of {kind} keys")
    return data


def design_from_dict(data: dict, name: str = "design") -> Design:
    """A design from YAML-like data (the schema of a design file), validated like a file.

    Raises
    ------
    ConfigError
        With a one-line message naming the key path and what is allowed.
    """
    return read_design(data, name=name)


def load_design(path, data: dict | None = None) -> Design:
    """Read and validate a design file (``data``: the file already parsed, ``read_yaml``).

    Returns
    -------
    Design

    Raises
    ------
    ConfigError
        With a one-line message naming the key path and what is allowed.
    """
    data = read_yaml(path) if data is None else data
    if "objective" in data:
        raise ConfigError("objective", "a design file has no objective: this is a problem file, for "
                          "`python -m tpsopt solve` (or `pareto`)")
    if "requirements" in data:
        raise ConfigError("requirements", "a design file has no requirements: this is a spec file, for "
                          "`python -m tpsopt check SPEC.yaml DESIGN.yaml`")
    if "samples" in data:
        raise ConfigError("samples", "a design file has no samples: this is a sweep file, for "
                          "`python -m tpsopt sweep SWEEP.yaml`")
    if "fingers" in data:
        raise ConfigError("fingers", "a design file has one finger: this is a hand file, for `python -m tpsopt "
                          "simulate HAND.yaml` (or `export HAND.yaml --mjcf FILE.xml`)")
    return read_design(data, name=Path(path).stem, source=str(path))
