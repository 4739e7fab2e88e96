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


def _preamble(model: str) -> list[str]:
    """The model's opening: radians, no gravity, a short implicit step, stiff joint limits."""
    return [f'<mujoco model="{model}">', '  <compiler angle="radian"/>',
            '  <option gravity="0 0 0" timestep="0.0002" integrator="implicitfast"/>',
            '  <default>',
            '    <joint damping="0.02" armature="1e-5" solreflimit="0.001 1" solimplimit="0.9999 0.99999 0.00001"/>',
            '    <geom contype="0" conaffinity="0" rgba="0.8 0.8 0.8 0.5"/>',
            '    <site size="0.0005"/>',
            "  </default>"]


def _contact_lines(geoms) -> list[str]:
    """Each phalanx's bone (``geoms``) against the object, frictionless as in tpsopt."""
    return ["  <contact>", *[f'    <pair geom1="{g}" geom2="object" condim="1" solref="{CONTACT_SOLREF}" '
                             f'solimp="{CONTACT_SOLIMP}"/>' for g in geoms], "  </contact>"]


def to_mjcf(design: Design, tension_N: float | None = None) -> tuple[str, str]:
    """The MJCF text of a design, and a note on how flexible pulleys were exported."""
    layout = layout_of(design)
    sites, note = local_sites(design, tension_N)
    by_body = {b: [(n, x, y) for n, (bb, x, y) in sites.items() if bb == b] for b in range(4)}
    lines = [*_header_lines(design, note), *_preamble("tpsopt"), "  <worldbody>"]
    lines += [f'    <site name="{n}" pos="{x:.12g} {y:.12g} 0"/>' for n, x, y in by_body[0]]
    lines += _body_lines(design.finger, by_body)
    lines += _object_lines(design)
    lines.append("  </worldbody>")
    if design.grasped is not None:
        lines += _contact_lines(BODY_NAMES)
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


def _body_lines(f, by_body, prefix: str = "", base=(0.0, 0.0, 0.0)) -> list[str]:
    """The three phalanges as nested bodies: each hinge (spring, limits) with its bone and sites;
    names start with ``prefix`` (a hand's finger), the MCP at ``base`` (m)."""
    lengths = [v * MM for v in f.lengths_mm]
    half = f.bone_width_mm / 2 * MM
    lines, indent = [], "    "
    for j in range(3):
        x0 = " ".join(f"{v:.12g}" for v in base) if j == 0 else f"{lengths[j - 1]:.12g} 0 0"
        k = stiffness_Nm_per_rad(f.stiffness_Nmm_per_deg[j])
        lines.append(f'{indent}<body name="{prefix}{BODY_NAMES[j]}" pos="{x0}">')
        indent += "  "
        low = math.radians(f.extension_limits_deg[j]) if f.extension_limits_deg else -math.pi / 2  # a stop, or none
        lines.append(f'{indent}<joint name="{prefix}{JOINTS[j]}" type="hinge" axis="0 0 -1" stiffness="{k:.12g}" '
                     f'springref="{math.radians(f.neutral_deg[j]):.12g}" limited="true" '
                     f'range="{low:.12g} {math.radians(f.limits_deg[j]):.12g}"/>')
        # the phalanx as tpsopt's contact capsule: its axis between the flexures, radius the bone's half width
        # (the distal's: the fingertip pad's)
        start, end = f.flexure_length_mm / 2 * MM, lengths[j] - f.flexure_length_mm / 2 * MM
        radius = pad_radius_mm(f) * MM if j == 2 else half
        lines.append(f'{indent}<geom name="{prefix}{BODY_NAMES[j]}" type="capsule" '
                     f'fromto="{start:.12g} 0 0 {end:.12g} 0 0" size="{radius:.12g}" mass="0.005"/>')
        lines += [f'{indent}<site name="{prefix}{n}" pos="{x:.12g} {y:.12g} 0"/>' for n, x, y in by_body[j + 1]]
    for _ in range(3):
        indent = indent[:-2]
        lines.append(f"{indent}</body>")
    return lines



def hand_to_mjcf(hand) -> tuple[str, str]:
    """The MJCF text of a hand: every finger's bodies, hinges and sites (names prefixed with the
    finger's, ``index_PIP``) at its base, the object, a frictionless contact pair per phalanx,
    and per actuator one spatial tendon whose branches are its fingers' tendons, each started by
    a ``pulley`` whose divisor is one over the tendon's stroke weight: MuJoCo's tendon length is
    then the routing's weighted sum (sum r_i L_i for a differential, sum L_i in series) and each
    branch carries the tension the routing gives it; a motor on it. Returns the text and a note."""
    bodies, layouts, notes = _hand_bodies(hand)
    friction = [a.name for a in hand.actuators if a.friction]
    if friction:
        notes.append(f"not exported: the series routing's friction ({', '.join(friction)}), which MJCF's pulleys "
                     "have not")
    head = ["<!--", f"  tpsopt export of hand: {escape(hand.name)}",
            *(["  from: " + escape(hand.source)] if hand.source else []),
            "  units: m, N, rad. Flexion is clockwise: hinge axes are -z. A pull of T newtons by an actuator is",
            "  the control -T. Each actuator's tendon has a branch per finger tendon, its pulley divisor one over",
            "  the routing's stroke weight.", *[f"  {escape(n)}" for n in notes], "-->"]
    out = [*head, *_preamble("tpsopt-hand"), "  <worldbody>", *bodies, *_hand_object_lines(hand), "  </worldbody>"]
    if hand.grasped is not None:
        out += _contact_lines(f"{f.name}_{b}" for f in hand.fingers for b in BODY_NAMES)
    return "\n".join([*out, *_hand_tendon_lines(hand, layouts), "</mujoco>", ""]), "; ".join(notes)


def _hand_tendon_lines(hand, layouts) -> list[str]:
    """Per actuator its tendon (a pulley branch per finger tendon it drives) and its motor."""
    out = ["  <tendon>"]
    for a in hand.actuators:
        path = ""
        for b in a.branches:
            t = next(t for t in layouts[b.finger].tendons if t.name == b.tendon)
            path += f'<pulley divisor="{1 / b.stroke_weight:.12g}"/>' + "".join(
                f'<site site="{b.finger}_{s}"/>' for s in tendon_site_names(layouts[b.finger], t))
        out.append(f'    <spatial name="{a.name}">{path}</spatial>')
    out += ["  </tendon>", "  <actuator>"]
    for a in hand.actuators:
        force = a.cable.force_N if a.cable.force_N is not None else 200.0
        out.append(f'    <motor name="{a.name}" tendon="{a.name}" gear="1" ctrllimited="true" '
                   f'ctrlrange="-{force:.12g} 0"/>')
    return [*out, "  </actuator>"]


def _hand_bodies(hand):
    """Every finger's ground sites and bodies at its base; its layout; the notes of its export."""
    lines, layouts, notes = [], {}, []
    for f in hand.fingers:
        design = hand.finger_design(f)
        sites, note = local_sites(design)
        if note:
            notes.append(f"{f.name}: {note}")
        by_body = {b: [(n, x, y) for n, (bb, x, y) in sites.items() if bb == b] for b in range(4)}
        base = [v * MM for v in f.base_mm]
        lines += [f'    <site name="{f.name}_{n}" pos="{base[0] + x:.12g} {base[1] + y:.12g} {base[2]:.12g}"/>'
                  for n, x, y in by_body[0]]
        lines += _body_lines(design.finger, by_body, f"{f.name}_", base)
        layouts[f.name] = layout_of(design)
    return lines, layouts, notes


def _hand_object_lines(hand) -> list[str]:
    """A hand's object as a world geom: a cylinder along z across every finger, or a sphere."""
    g = hand.grasped
    if g is None:
        return []
    x, y, z = (v * MM for v in hand.object_centre_mm)
    if g.kind == "sphere":
        return [f'    <geom name="object" type="sphere" size="{g.diameter_mm / 2 * MM:.12g}" '
                f'pos="{x:.12g} {y:.12g} {z:.12g}" rgba="0.3 0.6 0.9 0.4"/>']
    zs = [f.base_mm[2] * MM for f in hand.fingers]
    half = (max(zs) - min(zs)) / 2 + 0.05
    return [f'    <geom name="object" type="cylinder" size="{g.diameter_mm / 2 * MM:.12g} {half:.12g}" '
            f'pos="{x:.12g} {y:.12g} {z:.12g}" rgba="0.3 0.6 0.9 0.4"/>']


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
