"""What a drawing of the finger shows, as plain coordinates (mm) computed by the model itself.

:func:`finger_shapes` evaluates the model's geometry (numpy backend) at one recorded state and
returns polylines and points that ``tpsopt.output.plots.draw_finger`` renders; the plotting code never
touches the model.
"""

from __future__ import annotations

import numpy as np

from tpsopt.design.domain import Design
from tpsopt.model.contact import contact_forces
from tpsopt.model.geometry import finger_geometry
from tpsopt.model.loads import load_point
from tpsopt.model.outputs import chord_foot, spanning_chord
from tpsopt.model.tendon import tendon_path
from tpsopt.names import JOINTS, bowstringing_column, load_parameter
from tpsopt.solvers.model_inputs import layout_of, parameters_of


def finger_shapes(design: Design, state, row) -> dict:
    """Coordinates of everything a drawing shows, at one model ``state`` whose outputs are ``row``
    (a mapping with a loading curve's columns, for the labels).

    Returns a dict with ``bones`` (closed polygons), ``flexures`` (segments), ``joints`` (points),
    ``pulleys`` (dicts with base, tip corners, kind, taut), ``tendons`` (name to polyline),
    ``insertions`` (segments), ``ground`` (point), ``labels`` (joint name, position, text),
    ``loads`` ((point, force N) per external load), ``extensor`` (a dorsal polyline or None) and
    ``object`` (kind, position, size, and its ``pushes`` (point, force N) on the phalanges, or None),
    ``bowstrings`` ((joint, tendon, joint centre, nearest chord point, distance mm) per spanned joint).
    """
    layout = layout_of(design)
    params = parameters_of(design)
    geometry = finger_geometry(layout, params, state)
    half = design.finger.bone_width_mm / 2
    flex = design.finger.flexure_length_mm / 2
    metacarpal = [(-30.0, -half), (-flex, -half), (-flex, half), (-30.0, half), (-30.0, -half)]
    bones, flexures = [np.array(metacarpal)], []
    for j in range(3):
        frame = geometry.frames[j + 1]
        length = design.finger.lengths_mm[j]
        corners = [(flex, -half), (length - flex, -half), (length - flex, half), (flex, half), (flex, -half)]
        bones.append(np.array([frame.to_world(c) for c in corners]))
    for j in range(3):
        frame = geometry.frames[j + 1]
        start = geometry.frames[j].to_world((design.finger.lengths_mm[j - 1] - flex, 0.0)) if j else (-flex, 0.0)
        flexures.append(np.array([start, geometry.joints[j], frame.to_world((flex, 0.0))]))
    pulleys = []
    for i, p in enumerate(design.pulleys):
        g = geometry.pulleys[i]
        taut = bool(row.get(f"taut_{p.name}", 1.0)) if p.flexible else True
        pulleys.append({"name": p.name, "base": np.array(g.base), "q": np.array(g.q), "s": np.array(g.s),
                        "flexible": p.flexible, "taut": taut})
    paths = {t.name: tendon_path(t, geometry) for t in layout.tendons}
    tendons = {name: np.array([pt.position for pt in path]) for name, path in paths.items()}
    insertions = []
    for _, ins in design.tendons:
        frame = geometry.frames[ins.phalanx_index + 1]
        top = half + ins.height_mm
        insertions.append(np.array([frame.to_world((ins.at_mm - ins.width_mm / 2, top)),
                                    frame.to_world((ins.at_mm + ins.width_mm / 2, top)),
                                    frame.to_world((ins.at_mm, half))]))
    labels = []
    for j, joint in enumerate(JOINTS):
        text = f"{joint} {row[f'theta_{joint}_deg']:.0f}°"
        if bowstringing_column(joint) in row:
            text += f", Bw {row[f'bowstringing_{joint}_mm']:.1f} mm"
        labels.append((joint, np.array(geometry.joints[j]), text))
    loads, extensor, grasped = _beyond_the_paper(layout, params, state, geometry, design)
    return {"bowstrings": _bowstrings(layout, geometry, paths, design, row), "object": grasped, "bones": bones,
            "flexures": flexures, "joints": [np.array(z) for z in geometry.joints], "pulleys": pulleys,
            "tendons": tendons, "insertions": insertions,
            "ground": np.array(geometry.ground), "labels": labels, "loads": loads, "extensor": extensor,
            "tension_N": float(row["tension_N"]), "rof_deg": float(row["rof_deg"])}


def _bowstrings(layout, geometry, paths, design, row) -> list[tuple]:
    """Each tendon's bowstringing at each joint it spans, as the model measures it (``tpsopt.model.outputs``):
    (joint, tendon, joint centre, the nearest point of the spanning chord, distance mm)."""
    taut = {i: bool(row.get(f"taut_{design.pulleys[i].name}", 1.0)) for i in layout.flexible}
    out = []
    for t in layout.tendons:
        for j, joint in enumerate(JOINTS):
            if layout.spans(t, j):
                z = np.array(geometry.joints[j])
                foot = np.array(chord_foot(z, *spanning_chord(paths[t.name], j, taut)))
                out.append((joint, t.name, z, foot, float(np.linalg.norm(foot - z))))
    return out


def _beyond_the_paper(layout, params, state, geometry, design):
    """The external loads (point, force N), the extensor's dorsal polyline and the object with its
    pushes on the phalanges, each as ``finger_shapes`` returns them."""
    flex = design.finger.flexure_length_mm / 2
    loads = [(np.array(load_point(geometry, params, k, p)),
              np.array([params[load_parameter(k, "force_x_N")], params[load_parameter(k, "force_y_N")]]))
             for k, p in enumerate(layout.loads)]
    extensor = None
    if layout.extensor is not None:  # over the dorsum at its moment arm, to its insertion phalanx's middle
        r = params["extensor.moment_arm_mm"]
        points = [(-30.0, r)]
        for j in range(layout.extensor + 1):
            frame, length = geometry.frames[j + 1], design.finger.lengths_mm[j]
            ends = (flex, length / 2) if j == layout.extensor else (flex, length - flex)
            points += [frame.to_world((xi, -r)) for xi in ends]
        extensor = np.array(points)
    grasped = None
    if layout.contact:  # the object, and its push on each phalanx
        grasped = {"kind": layout.contact, "at": np.array([params["object.x_mm"], params["object.y_mm"]]),
                   "diameter_mm": params["object.diameter_mm"], "normal_deg": params["object.normal_deg"],
                   "pushes": [(np.array(point), np.array(force)) for _, point, force, f in
                              contact_forces(layout, params, state, geometry) if f > 1e-9]}
    return loads, extensor, grasped


def shapes_at_tensions(result, tensions) -> list[dict]:
    """Shapes at each requested tension, from the loading result's exact states (or nearest ones)."""
    out = []
    for t in tensions:
        try:
            k = result.index_at(t)
        except LookupError:
            k = int(np.argmin(np.abs(result.tensions_N - t)))
        row = dict(zip(result.output_names, result.outputs[:, k], strict=True), tension_N=result.tensions_N[k])
        out.append(finger_shapes(result.design, result.states[:, k], row))
    return out
