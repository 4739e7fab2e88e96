"""Spec files: what a design must deliver (units in the names), validated into a :class:`Spec`."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from tpsopt.design.errors import ConfigError, check_keys, number, show
from tpsopt.design.schema import read_finger, read_yaml
from tpsopt.names import JOINTS

REQUIREMENT_KEYS = ("rof_deg_min", "bowstringing_mm_max", "bowstringing_joints", "pulley_stress_MPa_max",
                    "full_flexion_tension_N_max", "posture")


@dataclass(frozen=True)
class Spec:
    """What a design must deliver (units in the names); ``finger`` overrides the design's finger."""

    name: str
    tension_N: float
    requirements: dict
    finger: dict | None = None
    source: str = ""


def read_spec(data, *, name="spec", source="") -> Spec:
    check_keys(data, "", ("name", "tension_N", "requirements", "finger"), required=("tension_N", "requirements"))
    tension = number(data["tension_N"], "tension_N", positive=True)
    req = data["requirements"]
    check_keys(req, "requirements", REQUIREMENT_KEYS)
    if not req:
        raise ConfigError("requirements", f"needs at least one of {', '.join(REQUIREMENT_KEYS)}")
    out = {}
    for key in ("bowstringing_mm_max", "pulley_stress_MPa_max", "full_flexion_tension_N_max"):
        if key in req:
            out[key] = number(req[key], f"requirements.{key}", positive=True)
    if "rof_deg_min" in req:
        out["rof_deg_min"] = number(req["rof_deg_min"], "requirements.rof_deg_min", minimum=0.0, maximum=270.0)
    joints = req.get("bowstringing_joints", list(JOINTS))
    if not isinstance(joints, list) or not joints or any(j not in JOINTS for j in joints):
        raise ConfigError("requirements.bowstringing_joints", f"must be a list from MCP, PIP, DIP; got {show(joints)}")
    out["bowstringing_joints"] = tuple(joints)
    if "posture" in req:
        posture = req["posture"]
        check_keys(posture, "requirements.posture", ("tension_N", "theta_deg_min"),
                    required=("tension_N", "theta_deg_min"))
        angles = posture["theta_deg_min"]
        check_keys(angles, "requirements.posture.theta_deg_min", JOINTS)
        out["posture"] = {"tension_N": number(posture["tension_N"], "requirements.posture.tension_N", positive=True),
                          "theta_deg_min": {j: number(v, f"requirements.posture.theta_deg_min.{j}")
                                            for j, v in angles.items()}}
    finger = data.get("finger")
    if finger is not None:
        read_finger(finger)  # validated here, applied to the design in check()
    return Spec(data.get("name", name), tension, out, finger, source)


def load_spec(path) -> Spec:
    """Read and validate a spec file (see the README's schema).

    Raises
    ------
    ConfigError
        With a one-line message naming the key path and what is allowed.
    """
    return read_spec(read_yaml(path), name=Path(path).stem, source=str(path))
