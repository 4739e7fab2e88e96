"""Every key of every file kind (design, problem, spec, sweep): its type, unit, default, allowed
range, an example and what it means. Built from the loader's own tables (its key tuples, the
physical ``RANGES``, the requirement catalogue, the IPOPT options), and checked against them as it
is built, so that the JSON Schemas (:func:`json_schema`) and the reference pages
(:func:`reference_rows`) cannot name a key the loader refuses or miss one it accepts.

The schemas check keys, types, choices and ranges; rules between values (a neutral angle below its
limit, pulleys in order along the tendon, a pulley on its bone) are the loader's alone.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from tpsopt.design import hand as hand_file
from tpsopt.design import requirements as catalogue
from tpsopt.design.anthropometry import DIGITS
from tpsopt.design.domain import (
    ACTUATOR_FIELDS,
    ACTUATOR_RANGES,
    CONTROLS,
    FLEXURE_RANGES,
    INSERTION_DEFAULTS,
    KINDS,
    LOADING_DEFAULTS,
    PLACEMENTS,
    PULLEY_DEFAULTS,
    TABLE1,
)
from tpsopt.design.errors import LIMITS, RANGES, unit
from tpsopt.design.problem import (
    DEFAULT_IPOPT,
    FREE_EXTENSOR_KEYS,
    FREE_INSERTION_KEYS,
    FREE_KEYS,
    FREE_LOADING_KEYS,
    FREE_PULLEY_KEYS,
    IPOPT_OPTIONS,
    OTHER_CONSTRAINT_KEYS,
    PROBLEM_KEYS,
    PROBLEM_REQUIRED,
    constraint_keys,
)
from tpsopt.design.schema import (
    ACTUATOR_KEYS,
    DESIGN_KEYS,
    DESIGN_REQUIRED,
    EXTENSOR_KEYS,
    FINGER_KEYS,
    FLEXURE_KEYS,
    HAND_KEYS,
    INSERTION_KEYS,
    JOINT_MODELS,
    MAX_DESIGNS,
    METHODS,
    OBJECT_KEYS,
    PULLEY_KEYS,
    RANGE_KINDS,
    SWEEP_KEYS,
    SWEEPABLE,
)
from tpsopt.design.spec import OTHER_KEYS as SPEC_OTHER_KEYS
from tpsopt.design.spec import SPEC_KEYS, SPEC_REQUIRED, requirement_keys
from tpsopt.names import FILE_KINDS, JOINTS, PHALANGES, TENDONS

SCHEMA_ID = "https://tpsopt.invalid/schemas/{kind}.schema.json"  # an identifier, never fetched


@dataclass(frozen=True)
class Key:
    """One key of a file: ``type`` is number, integer, boolean, string, choice, numbers (a fixed
    count of numbers; one number stands for three), list (of ``item``), mapping (of ``keys``),
    named (a mapping of ``item`` by names the file gives, at most ``count``) or any (see
    ``text``); ``low``/``high`` the allowed range in ``unit``."""

    name: str
    text: str
    type: str = "number"
    unit: str = ""
    low: float | None = None
    high: float | None = None
    default: str = ""
    example: object = None
    choices: tuple = ()
    count: int | None = None
    keys: tuple[Key, ...] = ()
    item: Key | None = None
    required: tuple[str, ...] = ()
    also: tuple[dict, ...] = ()  # further JSON Schema forms the value may take (a P/C/D code, N%)
    pattern: str = ""

    def member(self, name: str) -> Key:
        return next(k for k in self.keys if k.name == name)


def ranged(name: str, text: str, kind: str | tuple | None = None, **kw) -> Key:
    """A number within ``RANGES[kind]`` (default the key's own name), its unit from the kind's name
    or ``(low, high, unit)``."""
    kind = name if kind is None else kind
    if isinstance(kind, tuple):
        low, high, shown = kind
        return Key(name, text, low=low, high=high, unit=shown.strip(), **kw)
    low, high = RANGES[kind]
    return Key(name, text, low=low, high=high, unit=unit(kind), **kw)


def mapping(name: str, text: str, loader_keys, members: list[Key], required=(), **kw) -> Key:
    """A mapping whose keys are exactly the loader's ``loader_keys`` (else a developer's error)."""
    names = [m.name for m in members]
    if sorted(names) != sorted(loader_keys):
        raise RuntimeError(f"the reference of {name} has keys {sorted(names)}; the loader's are {sorted(loader_keys)}")
    return Key(name, text, "mapping", keys=tuple(members), required=tuple(required), **kw)


def _triple(name, text, kind, default, what=JOINTS):
    return replace(ranged(name, f"{text} ({', '.join(what)}; one number for all three)", kind, count=3,
                          default=", ".join(f"{v:g}" for v in default)), type="numbers")


CODE = {"type": "string", "enum": list(PLACEMENTS)}
PERCENT = {"type": "string", "pattern": r"^\s*\d+(\.\d+)?\s*%\s*$"}


def _position_keys(default_offset: float) -> list[Key]:
    return [
        ranged("at", "P, C or D (x = e, l/2, l - e) or mm from the phalanx's proximal joint", "position_mm",
               also=(CODE,), example="C", default="required (or at_fraction)"),
        ranged("at_fraction", "instead of at: the position as a fraction of the phalanx's length from its proximal "
               "joint, so that one layout fits every hand size", "fraction", example=0.4),
        ranged("offset", "e of a P or D placement: mm, or N% for the paper's N/100 (l - l_f) + l_f/2", "offset_mm",
               also=(PERCENT,), default=f"{default_offset:g}", example="10%"),
    ]


def _finger() -> Key:
    flexure = mapping("flexures[]", "a flexure strip", FLEXURE_KEYS, [
        ranged(k, text, FLEXURE_RANGES[k], example=e) for k, text, e in (
            ("length_mm", "strip length L", 5.0), ("width_mm", "strip width", 8.0),
            ("thickness_mm", "strip thickness", 0.8), ("youngs_modulus_MPa", "the strip's Young's modulus", 1500.0))],
        required=FLEXURE_KEYS)
    hand = mapping("hand", "a finger from a hand's measurements: phalanx lengths as the digit's shares of hand "
                   "length from Buchholz, Armstrong and Goldstein (1992), Anthropometric data for describing the "
                   "kinematics of the human hand, Ergonomics 35(3) 261-273 (tpsopt/design/anthropometry.py); the "
                   "bone width, flexure length and ground pulley are Table 1's scaled by geometric similarity; "
                   "explicit keys override", HAND_KEYS, [
                       ranged("length_mm", "hand length, wrist crease to the middle fingertip", "hand_length_mm",
                              example=189.0),
                       ranged("breadth_mm", "hand breadth across the metacarpal heads (recorded only)",
                              "hand_breadth_mm", example=84.0)], required=("length_mm",))
    members = [
        replace(ranged("lengths_mm", "proximal, middle and distal phalanx lengths, joint to joint", "length_mm",
                       count=3, default="42, 27, 19.5", example=[42.0, 27.0, 19.5]), type="numbers"),
        ranged("flexure_length_mm", "flexure length l_f, centred on each joint (shorter than every phalanx)",
               default=f"{TABLE1['flexure_length_mm']:g}"),
        ranged("bone_width_mm", "bone width 2b", default=f"{TABLE1['bone_width_mm']:g}"),
        _triple("stiffness_Nmm_per_deg", "joint stiffnesses", "stiffness_Nmm_per_deg", TABLE1["stiffness_Nmm_per_deg"]),
        _triple("neutral_deg", "spring neutral angles (non-zero for a spastic finger), each below its limit",
                "neutral_deg", TABLE1["neutral_deg"]),
        _triple("limits_deg", "flexion limits", "limits_deg", TABLE1["limits_deg"]),
        replace(ranged("ground_pulley_mm", "the fixed ground pulley (x, y)", "ground_pulley_mm", count=2,
                       default="-7.5, -5"), type="numbers"),
        Key("flexures", "instead of stiffnesses: one flexure for all joints or three (MCP, PIP, DIP); K = E I / L",
            "list", item=flexure, also=({"$ref": "#/$defs/flexure"},)),
        ranged("bone_youngs_modulus_MPa", "the phalanges' Young's modulus, for fem", "youngs_modulus_MPa",
               default="2000"),
        ranged("bone_depth_mm", "the phalanges' out-of-plane depth, for fem", default="20"),
        Key("joint_model", "pin: the paper's pin at each flexure's centre; arc: each flexure bends at constant "
            "curvature (the same spring)", "choice", choices=JOINT_MODELS, default="pin"),
        ranged("ground_friction", "Coulomb coefficient of the tendon on the ground pulley", "friction",
               default="none (frictionless)"),
        replace(Key("extension_limits_deg", "hyperextension stops, each below its flexion limit", count=3, low=-90.0,
                    high=90.0, unit="deg", default="none"), type="numbers"),
        hand,
        Key("digit", "which finger of the hand (with hand)", "choice", choices=DIGITS, default="index"),
        ranged("pad_radius_mm", "the fingertip pad's radius: the distal phalanx's contact capsule around its axis "
               "(the fingertip's pulp; kept by a size scenario)", default="half the bone width"),
    ]
    return mapping("finger", "the finger; every key defaults to the paper's Table 1", FINGER_KEYS, members)


def _pulley() -> Key:
    return mapping("pulleys[]", "a pulley", PULLEY_KEYS, [
        Key("name", "a word of up to 32 letters, digits and _", "string", pattern=r"^[A-Za-z][A-Za-z0-9_]{0,31}$",
            example="A2", default="required"),
        Key("phalanx", "the phalanx it sits on", "choice", choices=PHALANGES, default="required"),
        *_position_keys(PULLEY_DEFAULTS["offset"]),
        Key("kind", "annular (stiff) or flexible (cruciate)", "choice", choices=KINDS, default="annular"),
        ranged("height_mm", "bar height h", default=f"{PULLEY_DEFAULTS['height_mm']:g}"),
        ranged("width_mm", "bar width w", default=f"{PULLEY_DEFAULTS['width_mm']:g}"),
        ranged("depth_mm", "out-of-plane depth D", default=f"{PULLEY_DEFAULTS['depth_mm']:g}"),
        ranged("friction", "Coulomb coefficient of the tendon on the pulley (annular only)", default="none"),
    ], required=("name", "phalanx"))


def _insertion(tendon: str) -> Key:
    phalanx = {"FDP": "distal", "FDS": "middle"}[tendon]
    return mapping("insertion", f"where the {tendon} inserts (a bar)", INSERTION_KEYS, [
        Key("phalanx", f"the {tendon} inserts on the {phalanx} phalanx", "choice", choices=(phalanx,),
            default="required"),
        *_position_keys(INSERTION_DEFAULTS["offset"]),
        ranged("height_mm", "bar height", default=f"{INSERTION_DEFAULTS['height_mm']:g}"),
        ranged("width_mm", "bar width", default=f"{INSERTION_DEFAULTS['width_mm']:g}"),
    ], required=("phalanx",))


def _tendons() -> Key:
    flexors = [mapping(t, f"the {t} tendon", ("insertion",), [_insertion(t)], required=("insertion",))
               for t in TENDONS]
    extensor = mapping("extensor", "a dorsal return tendon or elastic band", EXTENSOR_KEYS, [
        mapping("insertion", "where it inserts", ("phalanx",), [
            Key("phalanx", "its phalanx", "choice", choices=PHALANGES)], required=("phalanx",)),
        ranged("preload_N", "its tension on the straight finger", default="0"),
        ranged("stiffness_N_per_mm", "its stiffness (0: a constant tension)", default="0"),
        ranged("moment_arm_mm", "its dorsal moment arm over every joint it spans", default="half the bone width"),
        ranged("spool_ratio", "wound on the flexor's spool: its radius over the flexor's", default="none (anchored)"),
    ], required=("insertion",))
    return mapping("tendons", "FDP, FDS or both, and optionally an extensor", (*TENDONS, "extensor"),
                   [*flexors, extensor])


def _loading() -> Key:
    history = Key("tensions_N", "instead of tension_N and release: a tension history from 0, like [0, 8, 2, 10, 0]",
                  "list", item=Key("tension", "N", low=0.0, high=RANGES["tension_N"][1], unit="N"),
                  example=[0, 8, 0])
    strokes = ranged("stroke_mm", "with control: stroke, the actuator's stroke to load to (one, or a list)",
                     example=20.0, default="required with control: stroke")
    return mapping("loading", "how the finger is loaded", ("tension_N", "fds_share", "steps", "release", "tensions_N",
                                                          "control", "stroke_mm"), [
        ranged("tension_N", "final tension of the more loaded tendon", default=f"{LOADING_DEFAULTS['tension_N']:g}"),
        ranged("fds_share", "T_FDS / (T_FDP + T_FDS), with both tendons", default="0.5"),
        Key("steps", "equal tension increments", "integer", low=1, high=LIMITS["steps"],
            default=f"{LOADING_DEFAULTS['steps']}"),
        Key("release", "then let the tension fall back to 0", "boolean", default="false"),
        history,
        Key("control", "tension, or stroke (load by the actuator's stroke)", "choice", choices=CONTROLS,
            default="tension"),
        replace(strokes, also=({"type": "array", "items": {"type": "number", "minimum": strokes.low,
                                                          "maximum": strokes.high},
                                "minItems": 1, "maxItems": LIMITS["tensions"]},)),
    ])


def _point(name: str, text: str) -> Key:
    return Key(name, text, "numbers", unit="mm", count=2, low=-500.0, high=500.0)


def _object() -> Key:
    friction = ranged("friction", "Coulomb coefficient on the object (reported; the pinch uses it)", default="0")
    cylinder = mapping("object (cylinder)", "a cylinder across the finger", OBJECT_KEYS["cylinder"], [
        Key("kind", "cylinder", "choice", choices=("cylinder",)),
        Key("diameter_mm", "its diameter", unit="mm", low=0.0, high=500.0, example=40.0),
        _point("centre_mm", "its centre (x, y), the drawing's frame"), friction], required=OBJECT_KEYS["cylinder"][:3])
    plane = mapping("object (plane)", "a plane", OBJECT_KEYS["plane"], [
        Key("kind", "plane", "choice", choices=("plane",)),
        _point("point_mm", "a point of the plane (x, y)"),
        Key("normal", "its normal toward the finger (nx, ny)", "numbers", count=2), friction],
        required=OBJECT_KEYS["plane"][:3])
    return Key("object", "what the palmar surfaces touch: a cylinder or a plane", "any", keys=(cylinder, plane))


def _actuator() -> Key:
    spool = mapping("spool", "a motor's spool instead of tension_N_max and stroke_mm_max", ("radius_mm", "torque_Nmm",
                                                                                           "turns"),
                    [ranged(k, text, ACTUATOR_RANGES[f"spool_{k}"]) for k, text in (
                        ("radius_mm", "spool radius"), ("torque_Nmm", "the motor's torque"),
                        ("turns", "turns it may wind"))], required=("radius_mm", "torque_Nmm", "turns"))
    texts = {"tension_N_max": "the most tension it delivers", "stroke_mm_max": "the longest stroke it delivers",
             "stiffness_N_per_mm": "the cable's series stiffness (default rigid)"}
    members = [ranged(k, texts[k], ACTUATOR_RANGES[ACTUATOR_FIELDS[k]]) for k in ACTUATOR_FIELDS]
    return mapping("actuator", "the actuator and its cable", ACTUATOR_KEYS, [
        *members, ranged("sheath_mm_per_N", "a Bowden sheath's compliance", ACTUATOR_RANGES["sheath_mm_per_N"],
                         default="0"), spool])


def _loads() -> Key:
    load = mapping("loads[]", "a fixed external force", ("phalanx", "at", "offset", "force_N"), [
        Key("phalanx", "the phalanx it acts on", "choice", choices=PHALANGES),
        *[k for k in _position_keys(PULLEY_DEFAULTS["offset"]) if k.name != "at_fraction"],
        Key("force_N", "the force (fx, fy), the drawing's frame", "numbers", unit="N", count=2,
            low=-RANGES["tension_N"][1], high=RANGES["tension_N"][1])], required=("phalanx", "at", "force_N"))
    return Key("loads", f"fixed external forces (at most {LIMITS['loads']})", "list", item=load)


def design_keys() -> list[Key]:
    """The top-level keys of a design file (``tpsopt.design.schema.DESIGN_KEYS``)."""
    members = [Key("name", f"shown in outputs (at most {LIMITS['name_length']} characters)", "string",
                   default="the file's name", example="orthosis"),
               _finger(), Key("pulleys", "the pulleys, any order", "list", item=_pulley()), _tendons(), _loading(),
               _loads(), _object(), _actuator()]
    return list(mapping("design", "", DESIGN_KEYS, members, required=DESIGN_REQUIRED).keys)


def _bound(key: str) -> Key:
    entry = catalogue.HAND_REQUIREMENTS.get(key) or catalogue.requirement(key)
    low, high = entry.range
    return Key(key, f"{'at most' if entry.upper else 'at least'} this: {entry.doc}", low=low, high=high,
               unit=entry.unit)


def _posture() -> Key:
    return mapping("posture", "a grasp posture: the least joint angles at a tension", ("tension_N", "theta_deg_min"), [
        ranged("tension_N", "the tension of the posture"),
        mapping("theta_deg_min", "the least angle of some joints", JOINTS,
                [ranged(j, f"the {j} angle", "theta_deg_min") for j in JOINTS])], required=("tension_N",
                                                                                            "theta_deg_min"))


def _joints() -> Key:
    return Key("bowstringing_joints", "the joints the bowstringing limit covers", "list",
               item=Key("joint", "a joint", "choice", choices=JOINTS), default="MCP, PIP, DIP")


def _constraints() -> Key:
    others = {"bowstringing_joints": _joints(), "posture": _posture(),
              "spec": Key("spec", "a spec file whose requirements (and finger) the problem takes", "string",
                          example="specs/orthosis.yaml")}
    members = [_bound(k) for k in (*catalogue.bound_keys(), *catalogue.case_keys())]
    return mapping("constraints", "the catalogue's requirements solve holds (see the requirements reference)",
                   constraint_keys(), [*members, *(others[k] for k in OTHER_CONSTRAINT_KEYS)])


def _objective() -> Key:
    senses = {"maximize": [], "minimize": []}
    for o in catalogue.OBJECTIVES.values():
        senses[o.sense].append(o.name)
    return mapping("objective", "exactly one of maximize or minimize", tuple(senses), [
        Key(sense, f"the quantity to {sense[:-1]}e", "choice", choices=tuple(names))
        for sense, names in senses.items()], example={"maximize": "rof"})


def _solver() -> Key:
    members = []
    for option, (kind, *allowed) in IPOPT_OPTIONS.items():
        default = f"{DEFAULT_IPOPT[option]:g}" if isinstance(DEFAULT_IPOPT.get(option), float | int) else \
            DEFAULT_IPOPT.get(option, "IPOPT's")
        if kind is str:
            members.append(Key(option, "an IPOPT option", "choice", choices=tuple(allowed[0]), default=default))
        else:
            members.append(Key(option, "an IPOPT option", "integer" if kind is int else "number", low=allowed[0],
                               high=allowed[1], default=default))
    return mapping("solver", "IPOPT options, merged over tpsopt's", tuple(IPOPT_OPTIONS), members)


def _starts() -> Key:
    return mapping("starts", "the multi-start", ("count", "seed", "grid", "screen", "values", "agree"), [
        Key("count", "seeded random starts", "integer", low=0, high=LIMITS["starts"], default="4"),
        Key("seed", "their seed (and the screen's)", "integer", low=0, high=2**32 - 1, default="0"),
        Key("grid", "the P/C/D grid of the positions whose start is a code", "boolean", default="true"),
        Key("screen", "Sobol samples loaded before IPOPT", "integer", low=0, high=LIMITS["screen"],
            default="256 (128 with a stiffness band)"),
        Key("values", "starts given as free values by key path, tried first", "list",
            item=Key("start", "free values by key path", "any"), example=[{"pulleys[0].at": 14.3}]),
        Key("agree", "stop the multi-start once this many verified starts reach the best within the tie "
            "tolerance (0: run every start)", "integer", low=0, high=LIMITS["starts"], default="3")])


def _band(name="stiffness_band") -> Key:
    low, high = RANGES["stiffness_multiplier"]
    return Key(name, "multipliers [low, high] of the nominal stiffnesses, bracketing 1", "numbers", count=2, low=low,
               high=high, example=[0.85, 1.15])


def _population() -> Key:
    low, high = RANGES["hand_length_mm"]
    return mapping("population", "hand sizes the design must serve (one of sizes or hand_length_mm)",
                   ("sizes", "hand_length_mm", "objective_percentile"), [
                       Key("sizes", "factors of the finger's lengths (1 to 20)", "list",
                           item=ranged("size", "a factor"), example=[0.9, 1.0, 1.1]),
                       Key("hand_length_mm", "hand lengths: a list, {normal: {mean, sd}, percentiles: [...]} or "
                           "{normal | uniform: ..., samples: N, seed: S} (with finger.hand)", "any", unit="mm",
                           low=low, high=high, example=[165, 182, 200]),
                       Key("objective_percentile", "the objective's percentile over the hands instead of the worst "
                           "(rof, stroke, work)", low=0.0, high=100.0, default="none (the worst)")])


def _pareto() -> Key:
    return mapping("pareto", "pareto's default sweep", ("vary",), [
        Key("vary", "one or two bounds, each [first, last, points]", "any",
            example={"bowstringing_mm_max": [7, 10, 7]})],
        required=("vary",))


def problem_keys() -> list[Key]:
    """A problem file's keys: a design file's (numbers at free paths may be ``{free: [low, high],
    start}``) and ``tpsopt.design.problem.PROBLEM_KEYS``."""
    members = [_objective(), _constraints(), _solver(), _starts(),
               mapping("robust", "design for every corner of a stiffness band", ("stiffness_band",), [_band()]),
               _population(), _pareto()]
    return design_keys() + list(mapping("problem", "", PROBLEM_KEYS, members).keys)


def spec_keys() -> list[Key]:
    """A spec file's keys (``tpsopt.design.spec.read_spec``)."""
    others = {"bowstringing_joints": _joints(), "posture": _posture()}
    requirements = mapping("requirements", "what the design must deliver (at least one)", requirement_keys(),
                           [*(_bound(k) for k in catalogue.spec_keys()), *(others[k] for k in SPEC_OTHER_KEYS)])
    members = [Key("name", "shown in reports", "string", default="the file's name"),
               ranged("tension_N", "the tension the requirements are tested at", default="required"),
               requirements, replace(_finger(), text="the patient's finger: its keys override the design's")]
    return list(mapping("spec", "", SPEC_KEYS, members, required=SPEC_REQUIRED).keys)


def sweep_keys() -> list[Key]:
    """A sweep file's keys: a design file's (values may be ranges) and ``SWEEP_KEYS``."""
    members = [
        mapping("samples", "how the drawn ranges are sampled", ("count", "method", "seed"), [
            Key("count", "designs drawn (crossed with the grids)", "integer", low=1, high=MAX_DESIGNS, default="1000"),
            Key("method", "the sampler", "choice", choices=METHODS, default="sobol"),
            Key("seed", "its seed", "integer", low=0, high=2**32 - 1, default="0")]),
        Key("tensions_N", "tensions at which to report the ROF", "list", item=ranged("tension", "N", "tension_N"),
            example=[4, 8]),
        mapping("constraints", "filters for the best designs and the non-dominated set", catalogue.sweep_keys(),
                [_bound(k) for k in catalogue.sweep_keys()])]
    return design_keys() + list(mapping("sweep", "", SWEEP_KEYS, members).keys)


def _hand_finger() -> Key:
    design = {k.name: k for k in design_keys()}
    return mapping("finger", "a finger of the hand: a design file's finger, pulleys and tendons (inline, or from "
                   "a design file)", hand_file.HAND_FINGER_KEYS, [
                       Key("base_mm", "its MCP's position in the hand's frame (x distal, y dorsal, z across the "
                           "hand); it flexes in the plane z = z_base", "numbers", unit="mm", count=3, low=-300.0,
                           high=300.0, example=[0.0, 0.0, 20.0]),
                       Key("design", "instead of finger, pulleys and tendons: a design file (from the hand file's "
                           "folder) without object or actuator (its loading is the hand's)", "string",
                           example="index.yaml"),
                       design["finger"], design["pulleys"], design["tendons"], design["loads"]],
                   required=("base_mm",))


def _hand_actuator() -> Key:
    branch = mapping("tendons[]", "a tendon it drives", hand_file.BRANCH_KEYS, [
        Key("finger", "the finger's name (a key of fingers)", "string", default="required"),
        Key("tendon", "its tendon", "choice", choices=TENDONS, default="required"),
        Key("ratio", "with a differential: this tendon's share of the actuator's tension (the ratios sum to 1; in a "
            "hand problem it may be free, and with two tendons the second's left out)",
            low=0.0, high=1.0, default="required with a differential")], required=("finger", "tendon"))
    friction = mapping("friction", "a series routing's friction at each transfer from one finger to the next "
                       "(capstan: the tension falls by exp(-mu theta))", ("coefficient", "wrap_deg"), [
                           ranged("coefficient", "Coulomb coefficient", "friction"),
                           Key("wrap_deg", "the wrap angle at each transfer", low=0.0, high=360.0, unit="deg")],
                       required=("coefficient", "wrap_deg"))
    cable = _actuator()
    routing = Key("routing", "independent (one tendon), series (one cable through the fingers in turn: one tension, "
                  "the strokes add) or differential (a whiffletree: the tensions in fixed ratios, the stroke the "
                  "ratio-weighted sum)", "choice", choices=hand_file.ROUTINGS, default="required")
    return mapping("actuator", "an actuator: its routing, the tendons it drives and its cable",
                   hand_file.ACTUATOR_BLOCK_KEYS,
                   [routing, Key("tendons", "the tendons it drives, in order from the actuator", "list", item=branch,
                                 default="required"), friction, *cable.keys], required=("routing", "tendons"))


def _hand_friction() -> Key:
    return ranged("friction", "Coulomb coefficient on the object: with it, by tension, each fingertip's held pinch "
                  "(the single finger's, in its plane) is reported", "friction", default="0")


def _hand_object() -> Key:
    kinds = hand_file.HAND_OBJECT_KEYS
    cylinder = mapping("object (cylinder)", "a cylinder whose axis runs across the hand (z)", kinds["cylinder"], [
        Key("kind", "cylinder", "choice", choices=("cylinder",)),
        Key("diameter_mm", "its diameter", unit="mm", low=0.0, high=500.0, example=60.0),
        _point("centre_mm", "its axis (x, y) in the hand's frame"), _hand_friction()], required=kinds["cylinder"][:3])
    sphere = mapping("object (sphere)", "a ball", kinds["sphere"], [
        Key("kind", "sphere", "choice", choices=("sphere",)),
        Key("diameter_mm", "its diameter", unit="mm", low=0.0, high=500.0, example=80.0),
        Key("centre_mm", "its centre (x, y, z) in the hand's frame", "numbers", unit="mm", count=3, low=-500.0,
            high=500.0), _hand_friction()], required=kinds["sphere"][:3])
    return Key("object", "what the fingers close on, held by its support", "any", keys=(cylinder, sphere))


def hand_keys() -> list[Key]:
    """The top-level keys of a hand file (``tpsopt.design.hand.HAND_FILE_KEYS``)."""
    per = "each actuator's, by its name"
    loading = mapping("loading", "how the actuators are loaded (every one from 0 to its target together)",
                      hand_file.HAND_LOADING_KEYS, [
                          Key("control", "tension, or stroke (the actuators' strokes)", "choice",
                              choices=CONTROLS, default="tension"),
                          Key("tension_N", f"with control: tension, {per} final tension", "named",
                              item=ranged("tension", "N", "tension_N"), count=2 * hand_file.MAX_FINGERS),
                          Key("stroke_mm", f"with control: stroke, {per} final stroke", "named",
                              item=ranged("stroke", "mm", "stroke_mm"), count=2 * hand_file.MAX_FINGERS),
                          Key("steps", "equal increments", "integer", low=1, high=LIMITS["steps"], default="200")])
    members = [Key("name", f"shown in outputs (at most {LIMITS['name_length']} characters)", "string",
                   default="the file's name"),
               Key("fingers", f"the fingers by name (1 to {hand_file.MAX_FINGERS})", "named", item=_hand_finger(),
                   count=hand_file.MAX_FINGERS, default="required"),
               Key("actuators", "the actuators by name", "named", item=_hand_actuator(),
                   count=2 * hand_file.MAX_FINGERS, default="required"),
               _hand_object(), loading]
    objectives = catalogue.HAND_OBJECTIVES.values()
    problem = [
        mapping("objective", "a hand problem's objective (solve): its free values are one differential's "
                "ratios (a tendon's: {free: [low, high], start}), its fingers' pulley and insertion values and its "
                "actuator's spool radius", ("minimize", "maximize"), [
                    Key(sense, f"the quantity to {sense}", "choice", choices=tuple(
                        o.name for o in objectives if o.sense == sense) or ("",))
                    for sense in ("minimize", "maximize")]),
        mapping("constraints", "a hand problem's bounds, verified on the hand's loading (each finger's at its "
                "final state)", hand_file.HAND_CONSTRAINTS, [_bound(k) for k in hand_file.HAND_CONSTRAINTS]),
        Key("shared_layout", "a hand problem's one layout for all its fingers: each free pulley or insertion "
            "value (in every finger, with the same bounds; at_fraction for fingers of different lengths) one "
            "variable", "boolean", default="false")]
    keys = (*hand_file.HAND_FILE_KEYS, *hand_file.HAND_PROBLEM_KEYS)
    return list(mapping("hand", "", keys, [*members, *problem], required=hand_file.HAND_FILE_REQUIRED).keys)


KEYS_OF = {"design": design_keys, "problem": problem_keys, "spec": spec_keys, "sweep": sweep_keys, "hand": hand_keys}
TOP_REQUIRED = {"design": DESIGN_REQUIRED, "problem": PROBLEM_REQUIRED, "spec": SPEC_REQUIRED,
                "sweep": DESIGN_REQUIRED, "hand": hand_file.HAND_FILE_REQUIRED}  # the loaders' own


# JSON Schema (draft 2020-12)

FREE_AT = {"pulleys[]": FREE_PULLEY_KEYS, "insertion": FREE_INSERTION_KEYS, "loading": FREE_LOADING_KEYS,
           "extensor": FREE_EXTENSOR_KEYS}
FREE_NODE = {"type": "object", "properties": {"free": {"type": "array", "items": {"type": "number"}, "minItems": 2,
                                                       "maxItems": 2},
                                              "start": {"type": ["number", "string"]}},
             "required": ["free"], "additionalProperties": False}
RANGE_NODE = {"type": "object", "minProperties": 1, "maxProperties": 1, "additionalProperties": False,
              "properties": {"grid": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
                             "uniform": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
                             "normal": {"type": "array", "items": {"type": "number"}, "minItems": 2, "maxItems": 2},
                             "choice": {"type": "array", "items": {"enum": list(KINDS)}, "minItems": 1}}}
assert set(FREE_NODE["properties"]) == set(FREE_KEYS)


def _number(key: Key) -> dict:
    out = {"type": "integer" if key.type == "integer" else "number"}
    if key.low is not None:
        out["minimum"] = key.low
    if key.high is not None:
        out["maximum"] = key.high
    return out


def _typed_schema(key: Key, kind: str, parent: str) -> dict:
    """The JSON Schema of a key's value by its type (before free values, ranges and alternatives)."""
    if key.type in ("number", "integer"):
        return _number(key)
    if key.type == "string":
        return {"type": "string", "minLength": 1, "maxLength": LIMITS["name_length"],
                **({"pattern": key.pattern} if key.pattern else {})}
    if key.type == "numbers":
        item = _number(replace(key, type="number"))
        if kind == "sweep" and key.name in SWEEPABLE.get(parent, ()):
            item = {"anyOf": [item, RANGE_NODE]}
        out = {"type": "array", "items": item, "minItems": key.count, "maxItems": key.count}
        return {"anyOf": [out, item]} if key.count == 3 else out
    if key.type == "list":
        return {"type": "array", "items": _value_schema(key.item, kind, key.name) if key.item else {}}
    if key.type == "mapping":
        return _mapping_schema(key, kind)
    if key.type == "named":
        return {"type": "object", "minProperties": 1, "maxProperties": key.count,
                "propertyNames": {"minLength": 1, "maxLength": LIMITS["name_length"]},
                "additionalProperties": _value_schema(key.item, kind, key.name)}
    if key.type == "any" and key.keys:  # one of several mappings (an object's kinds)
        return {"oneOf": [_mapping_schema(k, kind) for k in key.keys]}
    return {"boolean": {"type": "boolean"}, "choice": {"enum": list(key.choices)}}.get(key.type, {})


def _value_schema(key: Key, kind: str, parent: str) -> dict:
    """The JSON Schema of one key's value in a file of ``kind`` under a mapping named ``parent``:
    its type's, or another form (``also``), a free value (problems) or a range (sweeps)."""
    out = _typed_schema(key, kind, parent)
    if key.also:
        out = {"anyOf": [out, *key.also]}
    hand_free = kind == "hand" and ((parent, key.name) in (("tendons[]", "ratio"), ("spool", "radius_mm"))
                                    or parent in ("pulleys[]", "insertion") and key.name in FREE_AT[parent])
    if kind == "problem" and key.name in FREE_AT.get(parent, ()) or hand_free:
        out = {"anyOf": [out, FREE_NODE]}
    if kind == "sweep" and key.type != "numbers" and key.name in SWEEPABLE.get(parent, ()):
        out = {"anyOf": [out, RANGE_NODE]}
    return {**out, "description": _describe(key)}


def _mapping_schema(key: Key, kind: str) -> dict:
    out = {"type": "object", "additionalProperties": False,
           "properties": {k.name: _value_schema(k, kind, key.name) for k in key.keys}}
    if key.required:
        out["required"] = list(key.required)
    return out


def _describe(key: Key) -> str:
    parts = [key.text]
    if key.unit:
        parts.append(f"unit: {key.unit}")
    if key.default:
        parts.append(f"default: {key.default}")
    return "; ".join(p for p in parts if p)


def json_schema(kind: str) -> dict:
    """The JSON Schema (draft 2020-12) of a file kind (``FILE_KINDS``), for editors and validators."""
    if kind not in FILE_KINDS:
        raise ValueError(f"kind must be one of {', '.join(FILE_KINDS)}; got {kind!r}")
    top = Key(kind, "", "mapping", keys=tuple(KEYS_OF[kind]()), required=TOP_REQUIRED[kind])
    out = {"$schema": "https://json-schema.org/draft/2020-12/schema", "$id": SCHEMA_ID.format(kind=kind),
           "title": f"tpsopt {kind} file",
           "description": f"A tpsopt {kind} file (python -m tpsopt schema {kind}). Keys, types, choices and ranges; "
                          "rules between values are the loader's.",
           **_mapping_schema(top, kind)}
    finger = top.member("fingers").item.member("finger") if kind == "hand" else top.member("finger")
    out["$defs"] = {"flexure": _mapping_schema(finger.member("flexures").item, kind)}
    return out


# reference pages

@dataclass
class Row:
    """One line of a reference table: the key's path in the file and its description."""

    path: str
    key: Key
    notes: list[str] = field(default_factory=list)


def reference_rows(kind: str) -> list[Row]:
    """Every key of a file kind with its full path (``pulleys[].height_mm``), depth first; the
    alternatives of one key (an object's kinds) share their paths, their choices merged."""
    rows: dict[str, Row] = {}

    def walk(keys, prefix):
        for key in keys:
            path = prefix + key.name.split(" ")[0]
            if path in rows:
                seen = rows[path].key
                rows[path].key = replace(seen, choices=(*seen.choices, *key.choices))
            else:
                rows[path] = Row(path, key)
            if key.type == "list" and key.item is not None:
                walk(key.item.keys, f"{path}[].")
            elif key.type == "named":
                walk(key.item.keys, f"{path}.NAME.")
            elif key.type == "mapping":
                walk(key.keys, f"{path}.")
            elif key.type == "any":
                for alternative in key.keys:
                    walk(alternative.keys, f"{path}.")

    walk(KEYS_OF[kind](), "")
    return list(rows.values())


def file_kind(data) -> str:
    """Which kind of file parsed YAML is: a hand (it has fingers), a problem (an objective), a spec
    (requirements), a sweep (a range such as ``{uniform: [low, high]}`` anywhere, or a sweep's own
    keys) or a design."""
    if not isinstance(data, dict):
        return "design"
    if "fingers" in data:
        return "hand"
    if "objective" in data:
        return "problem"
    if "requirements" in data:
        return "spec"

    def has_range(node) -> bool:
        if isinstance(node, dict):
            return bool(node) and set(node) <= set(RANGE_KINDS) or any(has_range(v) for v in node.values())
        return isinstance(node, list) and any(has_range(v) for v in node)

    return "sweep" if set(SWEEP_KEYS) & set(data) or has_range(data) else "design"


SCHEMA_FOLDER = "tpsopt/schemas"  # in the package: tpsopt/schemas/<kind>.schema.json


def editor_line(kind: str, relative_root: str) -> str:
    """The first line YAML editors read (the YAML language server's modeline): the file's schema,
    by its path from the file's folder (``relative_root`` is that folder's way up to the project)."""
    return f"# yaml-language-server: $schema={relative_root}{SCHEMA_FOLDER}/{kind}.schema.json"
