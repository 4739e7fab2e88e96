"""Export a design to OpenSim: ``python -m tpsopt export DESIGN.yaml --osim FILE.osim``.

The metacarpal is the ground; the proximal, middle and distal phalanges are bodies with the
mass and inertia of solid boxes (joint-to-joint length x bone width x bone depth) of density
``DENSITY_KG_PER_M3`` (ABS, the material of the paper's 3D-printed prototype). ``PinJoint``s sit
at the PRBM joints, each with a coordinate ``{joint}_flexion`` (rad, positive flexes; range from
-90 deg to the flexion limit); each flexure is a ``SpringGeneralizedForce`` (N m/rad, rest length
the neutral angle) and each flexion limit a stiff ``CoordinateLimitForce`` with damping; each
tendon is a ``PathActuator`` (optimal force 1 N, so the control is the tension in N) whose
``GeometryPath`` runs through tpsopt's path points in order: the ground pulley, each pulley's
corners Q and S, the insertion. Bones and pulley bars are drawn as boxes.

OpenSim's conventions: metres, kilograms, radians (the limit force's limits in degrees, as the
class defines them). Flexion is clockwise in tpsopt's frame, so the joint frames are turned by
pi about x: their z axis is -z. This module writes XML text only; it does not import opensim
(whose wheel bundles its own CasADi, which clashes with tpsopt's in one process).
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path
from xml.sax.saxutils import escape

from tpsopt.design.domain import Design
from tpsopt.names import JOINTS, PHALANGES
from tpsopt.output.sites import MM, local_sites, stiffness_Nm_per_rad, tendon_site_names
from tpsopt.solvers.model_inputs import layout_of

DENSITY_KG_PER_M3 = 1050.0  # ABS
LIMIT_STIFFNESS_NM_PER_DEG = 10.0
LIMIT_TRANSITION_DEG = 0.01
LIMIT_DAMPING_NMS_PER_DEG = 0.001
SPRING_VISCOSITY_NMS_PER_RAD = 1e-3
HYPEREXTENSION_DEG = -90.0
FLIP = "3.1415926535897931 0 0"  # the joint frames' z axis along -z: positive coordinates flex


def _vec(*values) -> str:
    return " ".join(f"{v:.17g}" for v in values)


def _brick(name, half_lengths, translation, indent) -> list[str]:
    pad = "\t" * indent
    return [f'{pad}<PhysicalOffsetFrame name="{name}_frame">',
            f"{pad}\t<attached_geometry>",
            f'{pad}\t\t<Brick name="{name}">',
            f"{pad}\t\t\t<socket_frame>..</socket_frame>",
            f"{pad}\t\t\t<half_lengths>{_vec(*half_lengths)}</half_lengths>",
            f"{pad}\t\t</Brick>",
            f"{pad}\t</attached_geometry>",
            f"{pad}\t<socket_parent>..</socket_parent>",
            f"{pad}\t<translation>{_vec(*translation)}</translation>",
            f"{pad}\t<orientation>0 0 0</orientation>",
            f"{pad}</PhysicalOffsetFrame>"]


def box_inertia(length_m: float, width_m: float, depth_m: float) -> tuple[float, tuple[float, float, float]]:
    """Mass (kg) and principal moments of inertia about the centre (kg m^2) of a solid box of
    ``DENSITY_KG_PER_M3``: x along the length, y the width, z the depth."""
    mass = DENSITY_KG_PER_M3 * length_m * width_m * depth_m
    return mass, (mass * (width_m**2 + depth_m**2) / 12, mass * (length_m**2 + depth_m**2) / 12,
                  mass * (length_m**2 + width_m**2) / 12)


def _body(design: Design, j: int, pulleys_here) -> list[str]:
    f = design.finger
    length, width, depth = f.lengths_mm[j] * MM, f.bone_width_mm * MM, f.bone_depth_mm * MM
    mass, inertia = box_inertia(length, width, depth)
    lines = [f'\t\t\t\t<Body name="{PHALANGES[j]}">', "\t\t\t\t\t<components>"]
    bone = length - f.flexure_length_mm * MM
    lines += _brick(f"{PHALANGES[j]}_bone", (bone / 2, width / 2, depth / 2), (length / 2, 0, 0), 6)
    for p, (x, y) in pulleys_here:
        lines += _brick(f"{p.name}_bar", (p.width_mm / 2 * MM, 0.15 * MM, p.depth_mm / 2 * MM), (x, y, 0), 6)
    lines += ["\t\t\t\t\t</components>",
              f"\t\t\t\t\t<mass>{mass:.17g}</mass>",
              f"\t\t\t\t\t<mass_center>{_vec(length / 2, 0, 0)}</mass_center>",
              f"\t\t\t\t\t<inertia>{_vec(*inertia, 0, 0, 0)}</inertia>",
              "\t\t\t\t</Body>"]
    return lines


def _joint(design: Design, j: int) -> list[str]:
    f = design.finger
    parent, parent_path = ("ground", "/ground") if j == 0 else (PHALANGES[j - 1], f"/bodyset/{PHALANGES[j - 1]}")
    x = 0.0 if j == 0 else f.lengths_mm[j - 1] * MM
    child = PHALANGES[j]
    low, high = math.radians(HYPEREXTENSION_DEG), math.radians(f.limits_deg[j])
    return [f'\t\t\t\t<PinJoint name="{JOINTS[j]}">',
            f"\t\t\t\t\t<socket_parent_frame>{parent}_offset</socket_parent_frame>",
            f"\t\t\t\t\t<socket_child_frame>{child}_offset</socket_child_frame>",
            "\t\t\t\t\t<coordinates>",
            f'\t\t\t\t\t\t<Coordinate name="{JOINTS[j]}_flexion">',
            f"\t\t\t\t\t\t\t<default_value>{math.radians(f.neutral_deg[j]):.17g}</default_value>",
            f"\t\t\t\t\t\t\t<range>{_vec(low, high)}</range>",
            "\t\t\t\t\t\t\t<clamped>false</clamped>",
            "\t\t\t\t\t\t</Coordinate>",
            "\t\t\t\t\t</coordinates>",
            "\t\t\t\t\t<frames>",
            f'\t\t\t\t\t\t<PhysicalOffsetFrame name="{parent}_offset">',
            f"\t\t\t\t\t\t\t<socket_parent>{parent_path}</socket_parent>",
            f"\t\t\t\t\t\t\t<translation>{_vec(x, 0, 0)}</translation>",
            f"\t\t\t\t\t\t\t<orientation>{FLIP}</orientation>",
            "\t\t\t\t\t\t</PhysicalOffsetFrame>",
            f'\t\t\t\t\t\t<PhysicalOffsetFrame name="{child}_offset">',
            f"\t\t\t\t\t\t\t<socket_parent>/bodyset/{child}</socket_parent>",
            "\t\t\t\t\t\t\t<translation>0 0 0</translation>",
            f"\t\t\t\t\t\t\t<orientation>{FLIP}</orientation>",
            "\t\t\t\t\t\t</PhysicalOffsetFrame>",
            "\t\t\t\t\t</frames>",
            "\t\t\t\t</PinJoint>"]


def _forces(design: Design, layout, sites) -> list[str]:
    f = design.finger
    lines = []
    for j, joint in enumerate(JOINTS):
        coordinate = f"{joint}_flexion"
        lines += [f'\t\t\t\t<SpringGeneralizedForce name="{joint}_flexure">',
                  f"\t\t\t\t\t<coordinate>{coordinate}</coordinate>",
                  f"\t\t\t\t\t<stiffness>{stiffness_Nm_per_rad(f.stiffness_Nmm_per_deg[j]):.17g}</stiffness>",
                  f"\t\t\t\t\t<rest_length>{math.radians(f.neutral_deg[j]):.17g}</rest_length>",
                  f"\t\t\t\t\t<viscosity>{SPRING_VISCOSITY_NMS_PER_RAD:.17g}</viscosity>",
                  "\t\t\t\t</SpringGeneralizedForce>",
                  f'\t\t\t\t<CoordinateLimitForce name="{joint}_limit">',
                  f"\t\t\t\t\t<coordinate>{coordinate}</coordinate>",
                  f"\t\t\t\t\t<upper_stiffness>{LIMIT_STIFFNESS_NM_PER_DEG:.17g}</upper_stiffness>",
                  f"\t\t\t\t\t<upper_limit>{f.limits_deg[j]:.17g}</upper_limit>",
                  f"\t\t\t\t\t<lower_stiffness>{LIMIT_STIFFNESS_NM_PER_DEG:.17g}</lower_stiffness>",
                  f"\t\t\t\t\t<lower_limit>{HYPEREXTENSION_DEG:.17g}</lower_limit>",
                  f"\t\t\t\t\t<damping>{LIMIT_DAMPING_NMS_PER_DEG:.17g}</damping>",
                  f"\t\t\t\t\t<transition>{LIMIT_TRANSITION_DEG:.17g}</transition>",
                  "\t\t\t\t</CoordinateLimitForce>"]
    frames = ["/ground"] + [f"/bodyset/{p}" for p in PHALANGES]
    for t in layout.tendons:
        lines += [f'\t\t\t\t<PathActuator name="{t.name}">', '\t\t\t\t\t<GeometryPath name="path">',
                  "\t\t\t\t\t\t<PathPointSet>", "\t\t\t\t\t\t\t<objects>"]
        for site in tendon_site_names(layout, t):
            body, x, y = sites[site]
            lines += [f'\t\t\t\t\t\t\t\t<PathPoint name="{t.name}-{site}">',
                      f"\t\t\t\t\t\t\t\t\t<socket_parent_frame>{frames[body]}</socket_parent_frame>",
                      f"\t\t\t\t\t\t\t\t\t<location>{_vec(x, y, 0)}</location>",
                      "\t\t\t\t\t\t\t\t</PathPoint>"]
        force = design.actuator.force_N if design.actuator is not None else None
        controls = [] if force is None else ["\t\t\t\t\t<min_control>0</min_control>",
                                             f"\t\t\t\t\t<max_control>{force:.17g}</max_control>"]
        lines += ["\t\t\t\t\t\t\t</objects>", "\t\t\t\t\t\t</PathPointSet>", "\t\t\t\t\t</GeometryPath>",
                  *controls, "\t\t\t\t\t<optimal_force>1</optimal_force>", "\t\t\t\t</PathActuator>"]
    return lines


def model_name(name: str) -> str:
    """A design's name as an OpenSim component name (no spaces, slashes, * or +)."""
    return re.sub(r"[\\/*+\s]+", "_", name).strip("_") or "tpsopt"


def to_osim(design: Design, tension_N: float | None = None) -> tuple[str, str]:
    """The OpenSim model (``.osim`` XML text) of a design, and a note on how flexible pulleys were
    exported (empty if there are none)."""
    layout = layout_of(design)
    sites, note = local_sites(design, tension_N, target="OpenSim")
    f = design.finger
    bars = {j: [] for j in range(4)}
    for p in design.pulleys:
        body, qx, qy = sites[f"{p.name}_Q"]
        _, sx, sy = sites[f"{p.name}_S"]
        bars[body].append((p, ((qx + sx) / 2, (qy + sy) / 2)))
    comment = [f"tpsopt export of design: {design.name}", *([f"from: {design.source}"] if design.source else []),
               f"finger: lengths {list(f.lengths_mm)} mm, stiffness {list(f.stiffness_Nmm_per_deg)} N mm/deg "
               f"(exported in N m/rad), neutral {list(f.neutral_deg)} deg, limits {list(f.limits_deg)} deg",
               f"bodies: solid boxes of density {DENSITY_KG_PER_M3:g} kg/m^3 (ABS), bone width {f.bone_width_mm:g} mm, "
               f"depth {f.bone_depth_mm:g} mm",
               "units: m, kg, rad; a PathActuator's control is its tension in N (optimal force 1 N)",
               *(["the actuator's force is the PathActuators' control range; not represented: its cable's series "
                  "stiffness and its stroke limit (a PathActuator sets the tension)"] if design.actuator else []),
               *([note] if note else [])]
    lines = ['<?xml version="1.0" encoding="UTF-8" ?>', '<OpenSimDocument Version="40600">',
             "\t<!--", *[f"\t\t{escape(c).replace('--', '- -')}" for c in comment], "\t-->",
             f'\t<Model name="{escape(model_name(design.name))}">',
             '\t\t<Ground name="ground">', "\t\t\t<components>"]
    lines += _brick("metacarpal_bone", (15 * MM, f.bone_width_mm / 2 * MM, f.bone_depth_mm / 2 * MM),
                    (-(15 + f.flexure_length_mm / 2) * MM, 0, 0), 4)
    lines += ["\t\t\t</components>", "\t\t</Ground>", "\t\t<gravity>0 0 0</gravity>",
              '\t\t<BodySet name="bodyset">', "\t\t\t<objects>"]
    for j in range(3):
        lines += _body(design, j, bars[j + 1])
    lines += ["\t\t\t</objects>", "\t\t</BodySet>", '\t\t<JointSet name="jointset">', "\t\t\t<objects>"]
    for j in range(3):
        lines += _joint(design, j)
    lines += ["\t\t\t</objects>", "\t\t</JointSet>", '\t\t<ForceSet name="forceset">', "\t\t\t<objects>"]
    lines += _forces(design, layout, sites)
    lines += ["\t\t\t</objects>", "\t\t</ForceSet>", "\t</Model>", "</OpenSimDocument>", ""]
    return "\n".join(lines), note


WORKER = Path(__file__).with_name("opensim_worker.py")


def run_opensim(request: dict, timeout_s: float = 600) -> dict:
    """Run OpenSim on an exported model in a separate process (``opensim_worker.py``; see its
    docstring for the request and answer) and return its answer.

    Needs the optional ``opensim`` package (``pip install opensim``, in the test extra).
    """
    try:
        done = subprocess.run([sys.executable, str(WORKER)], input=json.dumps(request), capture_output=True,
                              text=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        raise RuntimeError(f"OpenSim did not answer within {timeout_s:g} s") from None
    if done.returncode:
        last = (done.stderr.strip().splitlines() or ["no message"])[-1]
        if "No module named 'opensim'" in done.stderr:
            last = "the opensim package is not installed (pip install opensim)"
        raise RuntimeError(f"OpenSim failed: {last}")
    return json.loads(done.stdout)
