"""Reading primitives: :class:`ConfigError` and the checks every file reader and design change
uses. Every message is one line: the key path (``pulleys[1].at``) and what is allowed there."""

from __future__ import annotations

import math
from contextlib import contextmanager

from tpsopt.design import keypaths


class ConfigError(ValueError):
    """A design or problem file that cannot be used; the message names the key path."""

    def __init__(self, path: str, message: str):
        self.path, self.detail = path, message
        super().__init__(f"{path}: {message}" if path else message)


@contextmanager
def under(prefix: str, part: str = ""):
    """Errors of a block read where a file nests it: each key path under ``prefix`` (a hand's
    ``fingers.index``), with ``part`` (such as ``actuator``), where the path starts with it, replaced."""
    try:
        yield
    except ConfigError as exc:
        path = exc.path
        if part and (path == part or path.startswith((f"{part}.", f"{part}["))):
            path = prefix + path[len(part):]
        elif path:
            path = keypaths.join(prefix, path) if not path.startswith("[") else prefix + path
        else:
            path = prefix
        raise ConfigError(path, exc.detail) from None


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


# The physical range of each kind of number a file may hold (a finger is millimetres to
# centimetres, not 1e300 mm), with its unit; values outside are rejected with the range named.
RANGES = {
    "length_mm": (5.0, 200.0),
    "flexure_length_mm": (0.0, 50.0),
    "bone_width_mm": (1.0, 50.0),
    "pad_radius_mm": (0.5, 25.0),    # the fingertip's pulp, around the distal phalanx's axis
    "stiffness_Nmm_per_deg": (1e-3, 100.0),
    "neutral_deg": (-30.0, 180.0),   # hyperextension to 30 deg at most
    "limits_deg": (0.0, 180.0),
    "ground_pulley_mm": (-100.0, 100.0),
    "height_mm": (0.05, 20.0),       # pulley and insertion bars
    "width_mm": (0.05, 20.0),
    "depth_mm": (0.1, 50.0),
    "offset_mm": (0.0, 200.0),
    "position_mm": (0.0, 200.0),     # from the phalanx's proximal joint
    "strip_length_mm": (0.1, 50.0),
    "tension_N": (1e-3, 1000.0),
    "fds_share": (0.0, 1.0),
    "flexure_width_mm": (0.1, 100.0),
    "flexure_thickness_mm": (0.01, 20.0),
    "youngs_modulus_MPa": (1e-3, 1e6),
    "bone_depth_mm": (1.0, 100.0),
    "stiffness_multiplier": (0.1, 10.0),
    "preload_N": (0.0, 1000.0),           # the extensor's
    "stiffness_N_per_mm": (0.0, 1000.0),
    "moment_arm_mm": (0.1, 50.0),
    "spool_ratio": (0.0, 100.0),          # the extensor's spool radius over the flexor's (above 0)
    "fraction": (0.0, 1.0),               # a position along a phalanx, of its length
    "size": (0.5, 2.0),                   # a hand size: a factor of the finger's lengths
    "hand_length_mm": (80.0, 300.0),      # wrist crease to the middle fingertip (a child's hand to the largest adult's)
    "hand_breadth_mm": (40.0, 150.0),     # across the metacarpal heads
    "stroke_mm": (1e-3, 1000.0),          # an actuator's stroke
    "theta_deg_min": (-30.0, 180.0),
    "friction": (0.0, 2.0),          # Coulomb coefficient of a tendon on a pulley
}
# Sizes of a run, so that a typo cannot ask for a week of computing or all the memory.
LIMITS = {"loads": 10, "steps": 10_000, "starts": 1_000, "sweep_points": 200, "name_length": 100, "tensions": 100,
          "fem_elements": 200, "fem_steps": 2_000,
          "screen": 100_000}
_UNITS = {"_Nmm_per_deg": " N mm/deg", "_N_per_mm": " N/mm", "_Nmm": " N mm", "_mm": " mm", "_deg": " deg",
          "_N": " N", "_MPa": " MPa"}
# A design value's ``RANGES`` kind (``Design.values`` names), by how its name begins and ends; the
# first match wins. Values not listed (a load's force, an object's place) have none.
VALUE_KINDS = (
    ("stiffness_", "_Nmm_per_deg", "stiffness_Nmm_per_deg"), ("neutral_", "_deg", "neutral_deg"),
    ("length_", "_mm", "length_mm"), ("", ".at_mm", "position_mm"), ("", ".height_mm", "height_mm"),
    ("", ".width_mm", "width_mm"), ("", ".depth_mm", "depth_mm"), ("", "friction", "friction"),
    ("", "tension_N", "tension_N"), ("", "fds_share", "fds_share"), ("extensor.", "preload_N", "preload_N"),
    ("extensor.", "stiffness_N_per_mm", "stiffness_N_per_mm"), ("extensor.", "moment_arm_mm", "moment_arm_mm"),
    ("extensor.", "spool_ratio", "spool_ratio"),
)


def value_kind(name: str) -> str | None:
    """The ``RANGES`` kind of a design value (``A2.at_mm`` -> ``position_mm``), or None."""
    return next((kind for head, tail, kind in VALUE_KINDS if name.startswith(head) and name.endswith(tail)), None)


def unit(kind: str) -> str:
    """The unit a kind's or value's name ends with (``mm``, ``N mm/deg``, ``N/mm``), '' for none."""
    return _unit(kind).strip()


def _unit(kind: str) -> str:
    return next((u for suffix, u in _UNITS.items() if kind.endswith(suffix) or f"{suffix}_" in kind), "")


def number(value, path, *, positive=False, minimum=None, maximum=None, within=None):
    """A finite real number (not a bool), optionally > 0, within [minimum, maximum], or within the
    physical range ``RANGES[within]`` (or ``within = (low, high, unit)``, a catalogued bound's)."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(path, f"must be a number; got {show(value)}")
    value = float(value)
    if within is not None:
        low, high = RANGES[within] if isinstance(within, str) else within[:2]
        if not low <= value <= high:  # the unit only for the message (this check runs per design built)
            unit = _unit(within) if isinstance(within, str) else within[2]
            raise ConfigError(path, f"must be from {low:g} to {high:g}{unit}; got {value:g}")
    if positive and value <= 0:
        raise ConfigError(path, f"must be greater than 0; got {value:g}")
    if minimum is not None and value < minimum:
        raise ConfigError(path, f"must be at least {minimum:g}; got {value:g}")
    if maximum is not None and value > maximum:
        raise ConfigError(path, f"must be at most {maximum:g}; got {value:g}")
    return value


def numbers(value, path, count, **kw):
    if isinstance(value, int | float) and not isinstance(value, bool) and count == 3:
        value = [value] * 3
    if not isinstance(value, list | tuple) or len(value) != count:
        raise ConfigError(path, f"must be a list of {count} numbers; got {show(value)}")
    return tuple(number(v, f"{path}[{i}]", **kw) for i, v in enumerate(value))


def whole(value, path, low: int, high: int) -> int:
    """A whole number (not a bool) from low to high."""
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ConfigError(path, f"must be a whole number from {low} to {high}; got {show(value)}")
    return value


def name(value, path, what="a non-empty string") -> str:
    """A name: a non-empty string of at most ``LIMITS['name_length']`` characters."""
    if not isinstance(value, str) or not value.strip() or len(value) > LIMITS["name_length"]:
        raise ConfigError(path, f"must be {what} of at most {LIMITS['name_length']} characters; got {show(value)}")
    return value


def choice(value, path, allowed):
    if value not in allowed:
        raise ConfigError(path, f"must be one of {', '.join(allowed)}; got {show(value)}")
    return value
