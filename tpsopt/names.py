"""Names used across tpsopt, in one place: joints, phalanges, tendons, model parameters and the
columns of a loading curve. Units are in the names (mm, N, deg, MPa, N mm)."""

from __future__ import annotations

JOINTS = ("MCP", "PIP", "DIP")
FILE_KINDS = ("design", "problem", "spec", "sweep", "hand")  # the kinds of input file, each with a schema
PHALANGES = ("proximal", "middle", "distal")
TENDONS = ("FDP", "FDS")

# Model parameters (see ``tpsopt.model.layout.Layout.parameter_names``).
FINGER_PARAMETERS = (
    *(f"length_{p}_mm" for p in PHALANGES),
    "flexure_length_mm",
    "bone_width_mm",
    *(f"stiffness_{j}_Nmm_per_deg" for j in JOINTS),
    *(f"neutral_{j}_deg" for j in JOINTS),
    *(f"limit_{j}_deg" for j in JOINTS),
    "ground_x_mm",
    "ground_y_mm",
)
PULLEY_PARAMETERS = ("at_mm", "height_mm", "width_mm", "depth_mm")
# With friction (a design that gives any ``friction``), each pulley has a coefficient too, and the
# ground pulley one of its own.
FRICTION_PULLEY_PARAMETER = "friction"
GROUND_FRICTION = "ground_friction"
INSERTION_PARAMETERS = ("at_mm", "height_mm", "width_mm")
# With an extensor (``tendons.extensor``): its parameters, named ``extensor.{key}``.
EXTENSOR_PARAMETERS = ("preload_N", "stiffness_N_per_mm", "moment_arm_mm")
# With the extensor wound on the flexor's spool (``tendons.extensor.spool_ratio``): the radius ratio
# and the flexor cable's compliance (its stretch pays out extensor too).
SPOOL_PARAMETERS = ("extensor.spool_ratio", "actuator.compliance_mm_per_N")
# With external loads (``loads``): each one's parameters, named ``loads[k].{key}``.
LOAD_PARAMETERS = ("at_mm", "force_x_N", "force_y_N")
# With an object (``object``): its parameters, named ``object.{key}`` (a cylinder's centre and
# diameter, or a plane's point and normal direction; the friction coefficient is reported only).
OBJECT_PARAMETERS = ("x_mm", "y_mm", "diameter_mm", "normal_deg", "friction")
# The fingertip pad's radius, mm (``finger.pad_radius_mm``; default the bone's half width): the
# distal phalanx's contact capsule, a parameter where there is an object.
PAD_PARAMETER = "pad_radius_mm"
# Values of a design that are not model parameters but inputs of a loading.
LOADING_VALUES = ("tension_N", "fds_share")


def scales_with_size(name: str) -> bool:
    """Whether a model parameter is a length of the finger that scales with the hand (a size
    scenario, ``population.sizes``): phalanx and flexure lengths, bone width, the ground pulley and
    every position along a phalanx. Pulley and insertion bars (the device's parts), stiffnesses and
    angles do not."""
    return (name.startswith("length_") or name in ("flexure_length_mm", "bone_width_mm", "ground_x_mm", "ground_y_mm")
            or name.endswith(".at_mm"))


def extension_limit_parameter(joint: str) -> str:
    """A joint's hyperextension stop, deg (with ``finger.extension_limits_deg``)."""
    return f"extension_limit_{joint}_deg"


def load_parameter(k: int, key: str) -> str:
    return f"loads[{k}].{key}"


def stiffness_parameter(joint: str) -> str:
    return f"stiffness_{joint}_Nmm_per_deg"


# Curve columns.


def theta_column(joint: str) -> str:
    return f"theta_{joint}_deg"


def bowstringing_column(joint: str, tendon: str | None = None) -> str:
    return f"bowstringing_{tendon}_{joint}_mm" if tendon else f"bowstringing_{joint}_mm"


def stress_column(pulley: str) -> str:
    return f"stress_{pulley}_MPa"


def locked_column(joint: str) -> str:
    return f"locked_{joint}"
