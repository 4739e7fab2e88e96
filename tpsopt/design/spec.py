"""Spec files: what a design must deliver (units in the names), validated into a :class:`Spec`."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from tpsopt.design import requirements as catalogue
from tpsopt.design.domain import Design, finger_values
from tpsopt.design.errors import LIMITS, ConfigError, check_keys, number, show
from tpsopt.design.errors import name as valid_name
from tpsopt.design.schema import read_finger, read_yaml
from tpsopt.names import JOINTS

# Besides the catalogue's scalar requirements (``tpsopt.design.requirements``): which joints the
# bowstringing limit covers, and a grasp posture (least joint angles at a tension).
OTHER_KEYS = ("bowstringing_joints", "posture")
SPEC_KEYS = ("name", "tension_N", "requirements", "finger")
SPEC_REQUIRED = ("tension_N", "requirements")


def requirement_keys() -> tuple[str, ...]:
    """Every key a spec's ``requirements`` may hold."""
    return (*catalogue.spec_keys(), *OTHER_KEYS)


def read_joints(req: dict, path: str, limited_elsewhere: bool = False) -> tuple[str, ...]:
    """The joints a bowstringing limit covers (default all); the key limits nothing alone (unless
    the bowstringing is ``limited_elsewhere``: a problem's objective, or its spec file)."""
    joints = req.get("bowstringing_joints", list(JOINTS))
    if not isinstance(joints, list) or not joints or any(j not in JOINTS for j in joints):
        raise ConfigError(f"{path}.bowstringing_joints", f"must be a list from MCP, PIP, DIP; got {show(joints)}")
    bw = catalogue.by_quantity("bowstringing_mm").key
    if "bowstringing_joints" in req and bw not in req and not limited_elsewhere:
        raise ConfigError(f"{path}.bowstringing_joints", f"limits nothing without {bw}; add the limit or remove the "
                          "key")
    return tuple(joints)


def read_limits(req: dict, path: str, keys) -> dict:
    """Each catalogued bound among ``keys`` that ``req`` holds, checked against its physical range."""
    out = {}
    for key in keys:
        if key in req:
            entry = catalogue.requirement(key)
            out[key] = number(req[key], f"{path}.{key}", within=(*entry.range, f" {entry.unit}" if entry.unit else ""))
    return out


@dataclass(frozen=True)
class Spec:
    """What a design must deliver (units in the names); ``finger`` overrides the design's finger."""

    name: str
    tension_N: float
    requirements: dict
    finger: dict | None = None
    source: str = ""


def read_spec(data, *, name="spec", source="") -> Spec:
    """Validate a spec from parsed YAML; a spec with nothing to check is bad input."""
    if "tendons" in data or "pulleys" in data:
        raise ConfigError("", "this is a design file, not a spec: the command is `check SPEC.yaml DESIGN.yaml`, "
                          "the spec first")
    check_keys(data, "", SPEC_KEYS, required=SPEC_REQUIRED)
    tension = number(data["tension_N"], "tension_N", within="tension_N")
    req = data["requirements"]
    check_keys(req, "requirements", requirement_keys())
    out = read_limits(req, "requirements", catalogue.spec_keys())
    out["bowstringing_joints"] = read_joints(req, "requirements")
    if "posture" in req:
        out["posture"] = read_posture(req["posture"], "requirements.posture")
    if len(out) == 1:  # only the joints' default: nothing to check
        limits = ", ".join(k for k in requirement_keys() if k != "bowstringing_joints")
        raise ConfigError("requirements", f"needs at least one of {limits}")
    finger = data.get("finger")
    if finger is not None:
        read_finger(finger)  # validated here, applied to the design in check()
    return Spec(valid_name(data.get("name", name[: LIMITS["name_length"]]), "name"), tension, out, finger, source)


def read_posture(posture, path) -> dict:
    """A grasp posture: ``{tension_N, theta_deg_min: {joint: least angle in deg}}``."""
    check_keys(posture, path, ("tension_N", "theta_deg_min"), required=("tension_N", "theta_deg_min"))
    angles = posture["theta_deg_min"]
    check_keys(angles, f"{path}.theta_deg_min", JOINTS)
    if not angles:
        raise ConfigError(f"{path}.theta_deg_min", "needs at least one of MCP, PIP, DIP with its least angle in deg")
    return {"tension_N": number(posture["tension_N"], f"{path}.tension_N", within="tension_N"),
            "theta_deg_min": {j: number(v, f"{path}.theta_deg_min.{j}", within="theta_deg_min")
                              for j, v in angles.items()}}


def load_spec(path) -> Spec:
    """Read and validate a spec file (every key: the documentation's file reference, docs/reference).

    Returns
    -------
    Spec
        The tension (N), the requirements (units in their names), the patient's finger if given.

    Raises
    ------
    ConfigError
        With a one-line message naming the key path and what is allowed.
    """
    return read_spec(read_yaml(path, "spec"), name=Path(path).stem, source=str(path))


def on_finger(design: Design, finger: dict | None) -> Design:
    """The design on a spec's finger (its keys override the design's)."""
    if not finger:
        return design
    merged = read_finger({**design.to_dict()["finger"], **finger})
    try:
        return design.with_values(finger_values(merged))
    except ConfigError as exc:
        raise ConfigError(f"finger ({exc.path})", f"the design does not fit the spec's finger: {exc}") from None
