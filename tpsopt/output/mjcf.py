"""Export a design to MuJoCo (MJCF): ``python -m tpsopt export DESIGN.yaml --mjcf FILE.xml``.

Three bodies chained by hinges with the design's stiffness, neutral angles and limits; a site at
the ground pulley, at every pulley's Q and S corners and at each insertion; one spatial tendon per
tendon through its sites in order, with a motor on it. SI units (m, N, rad) in the file. This
module writes XML text only; it does not need MuJoCo.

Conventions met building such a model by hand: flexion is clockwise in tpsopt's frame, so the
hinge axes are -z; a motor's positive force lengthens its tendon, so a pull of T newtons is the
control -T; MuJoCo's joint limits are soft, so solref/solimp are tightened.
"""

from __future__ import annotations

import math
from xml.sax.saxutils import escape

import numpy as np

from tpsopt.design.domain import Design, pad_radius_mm
from tpsopt.names import JOINTS, PHALANGES
from tpsopt.output.sites import MM, local_sites, stiffness_Nm_per_rad, tendon_site_names
from tpsopt.solvers.loading import unloaded_lengths_mm
from tpsopt.solvers.model_inputs import layout_of

BODY_NAMES = PHALANGES


# The contacts' soft constraint as a spring of its own (MuJoCo's negative solref: stiffness N/m and
# damping N s/m, not scaled by the bodies' tiny masses): 3e5 N/m, 3 um of penetration per newton.
# At 1e6 N/m the exported time step no longer settles (tests/test_mujoco.py).
CONTACT_SOLREF = "-3e5 -100"
CONTACT_SOLIMP = "0.99 0.99 0.001"


def _object_lines(design: Design) -> list[str]:
    """The object as a world geom: a cylinder along z, or a plane whose normal is tpsopt's."""
    g = design.grasped
    if g is None:
        return []
    where = f'pos="{g.x_mm * MM:.12g} {g.y_mm * MM:.12g} 0"'
    if g.kind == "cylinder":
        return [f'    <geom name="object" type="cylinder" size="{g.diameter_mm / 2 * MM:.12g} 0.05" {where} '
                'rgba="0.3 0.6 0.9 0.4"/>']
    angle = math.radians(g.normal_deg)
    return [f'    <geom name="object" type="plane" size="0.2 0.2 0.01" {where} '
            f'zaxis="{math.cos(angle):.12g} {math.sin(angle):.12g} 0" rgba="0.3 0.6 0.9 0.4"/>']


def to_mjcf(design: Design, tension_N: float | None = None) -> tuple[str, str]:
    """The MJCF text of a design, and a note on how flexible pulleys were exported."""
    layout = layout_of(design)
    sites, note = local_sites(design, tension_N)
    by_body = {b: [(n, x, y) for n, (bb, x, y) in sites.items() if bb == b] for b in range(4)}
    lines = _header_lines(design, note)
    lines += ['<mujoco model="tpsopt">', '  <compiler angle="radian"/>',
              '  <option gravity="0 0 0" timestep="0.0002" integrator="implicitfast"/>',
              '  <default>',
              '    <joint damping="0.02" armature="1e-5" solreflimit="0.001 1" solimplimit="0.9999 0.99999 0.00001"/>',
              '    <geom contype="0" conaffinity="0" rgba="0.8 0.8 0.8 0.5"/>',
              '    <site size="0.0005"/>',
              "  </default>",
              "  <worldbody>"]
    lines += [f'    <site name="{n}" pos="{x:.12g} {y:.12g} 0"/>' for n, x, y in by_body[0]]
    lines += _body_lines(design.finger, by_body)
    lines += _object_lines(design)
    lines.append("  </worldbody>")
    if design.grasped is not None:  # each phalanx's bone against the object, frictionless as in tpsopt
        lines.append("  <contact>")
        lines += [f'    <pair geom1="{b}" geom2="object" condim="1" solref="{CONTACT_SOLREF}" '
                  f'solimp="{CONTACT_SOLIMP}"/>' for b in BODY_NAMES]
        lines.append("  </contact>")
    lines += _tendon_lines(design, layout)
    lines += ["</mujoco>", ""]
    return "\n".join(lines), note


def _tendon_lines(design: Design, layout) -> list[str]:
    """The tendons and their actuators. Without an ``actuator`` block: a motor each (control -T,
    up to 100 N). With one: the motor's range is its force; a rigid cable's stroke limit is the
    tendon's least length (its unloaded length less the stroke); a compliant cable (a stiffness or a
    sheath) is a position actuator of that stiffness whose control is the motor's cable length
    (the unloaded length less the stroke, m), limited to the stroke, its force to a pull."""
    a = design.actuator
    force = a.force_N if a is not None and a.force_N is not None else 100.0
    compliant = design.compliance_mm_per_N > 0
    travel = a.travel_mm if a is not None else None
    lengths = unloaded_lengths_mm(design) if compliant or travel is not None else {}
    lines = ["  <tendon>"]
    for t in layout.tendons:
        path = "".join(f'<site site="{s}"/>' for s in tendon_site_names(layout, t))
        limit = (f' limited="true" range="{(lengths[t.name] - travel) * MM:.12g} 1"'
                 if travel is not None and not compliant else "")
        lines.append(f'    <spatial name="{t.name}"{limit}>{path}</spatial>')
    lines += ["  </tendon>", "  <actuator>"]
    for t in layout.tendons:
        if compliant:
            reach = f' ctrllimited="true" ctrlrange="{(lengths[t.name] - travel) * MM:.12g} 1"' if travel else ""
            kp = 1000.0 / design.compliance_mm_per_N  # N/m
            lines.append(f'    <position name="{t.name}" tendon="{t.name}" kp="{kp:.12g}" '
                         f'forcelimited="true" forcerange="-{force:.12g} 0"{reach}/>')
        else:
            lines.append(f'    <motor name="{t.name}" tendon="{t.name}" gear="1" ctrllimited="true" '
                         f'ctrlrange="-{force:.12g} 0"/>')
    return lines + ["  </actuator>"]


def _header_lines(design: Design, note: str) -> list[str]:
    """The MJCF's leading comment: the design, its finger and pulleys, units and the export's note."""
    f = design.finger
    lines = ["<!--", f"  tpsopt export of design: {escape(design.name)}"]
    if design.source:
        lines.append(f"  from: {escape(design.source)}")
    lines += [f"  finger: lengths {list(f.lengths_mm)} mm, stiffness {list(f.stiffness_Nmm_per_deg)} N mm/deg "
              f"(exported in N m/rad), neutral {list(f.neutral_deg)} deg, limits {list(f.limits_deg)} deg",
              "  pulleys: " + "; ".join(f"{p.name} {p.kind} on the {p.phalanx} phalanx at {p.at_mm:g} mm, "
                                         f"h {p.height_mm:g} w {p.width_mm:g}" for p in design.pulleys),
              "  units: m, N, rad. Flexion is clockwise: hinge axes are -z. A pull of T newtons on a tendon is the",
              "  control -T (a motor's positive force lengthens its tendon)."]
    if design.compliance_mm_per_N > 0:
        lines.append(f"  the actuator's cable: {1 / design.compliance_mm_per_N:g} N/mm in series (a position actuator: "
                     "its control is the motor's cable length, the tendon's unloaded length less the stroke, m)")
    if design.extensor is not None:
        lines.append("  not exported: the extensor (and its spool), which MJCF has no tendon for here")
    if note:
        lines.append(f"  {escape(note)}")
    return lines + ["-->"]


def _body_lines(f, by_body) -> list[str]:
    """The three phalanges as nested bodies: each hinge (spring, limits) with its bone and sites."""
    lengths = [v * MM for v in f.lengths_mm]
    half = f.bone_width_mm / 2 * MM
    lines, indent = [], "    "
    for j in range(3):
        x0 = 0.0 if j == 0 else lengths[j - 1]
        k = stiffness_Nm_per_rad(f.stiffness_Nmm_per_deg[j])
        lines.append(f'{indent}<body name="{BODY_NAMES[j]}" pos="{x0:.12g} 0 0">')
        indent += "  "
        low = math.radians(f.extension_limits_deg[j]) if f.extension_limits_deg else -math.pi / 2  # a stop, or none
        lines.append(f'{indent}<joint name="{JOINTS[j]}" type="hinge" axis="0 0 -1" stiffness="{k:.12g}" '
                     f'springref="{math.radians(f.neutral_deg[j]):.12g}" limited="true" '
                     f'range="{low:.12g} {math.radians(f.limits_deg[j]):.12g}"/>')
        # the phalanx as tpsopt's contact capsule: its axis between the flexures, radius the bone's half width
        # (the distal's: the fingertip pad's)
        start, end = f.flexure_length_mm / 2 * MM, lengths[j] - f.flexure_length_mm / 2 * MM
        radius = pad_radius_mm(f) * MM if j == 2 else half
        lines.append(f'{indent}<geom name="{BODY_NAMES[j]}" type="capsule" fromto="{start:.12g} 0 0 {end:.12g} 0 0" '
                     f'size="{radius:.12g}" mass="0.005"/>')
        lines += [f'{indent}<site name="{n}" pos="{x:.12g} {y:.12g} 0"/>' for n, x, y in by_body[j + 1]]
    for _ in range(3):
        indent = indent[:-2]
        lines.append(f"{indent}</body>")
    return lines



def mujoco_site_positions(text: str, theta_deg) -> dict:
    """World positions (mm) of the exported sites as MuJoCo computes them at joint angles ``theta_deg``.

    Needs the optional ``mujoco`` package (``pip install mujoco``, in the test extra).
    """
    try:
        import mujoco
    except ImportError:
        raise RuntimeError("drawing MuJoCo's sites needs the mujoco package: pip install mujoco") from None
    model = mujoco.MjModel.from_xml_string(text)
    data = mujoco.MjData(model)
    data.qpos[:] = np.radians(theta_deg)
    mujoco.mj_kinematics(model, data)
    return {model.site(i).name: data.site_xpos[i][:2] * 1e3 for i in range(model.nsite)}
