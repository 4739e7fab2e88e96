"""Contact with an object: a cylinder (a grasped can) or a plane (a table, or a pinch against the
thumb), touched by the phalanges' palmar surfaces.

Each phalanx's palmar surface is the palmar edge of the bone tpsopt draws: from xi = l_f / 2 to
l - l_f / 2 along the phalanx, at eta = w_b / 2 toward the palm. Its gap to the object, g (mm),
and the object's normal push on it, f (N), are a complementarity like the joint limits:
g >= 0, f >= 0, g f = 0. The contact is frictionless (the finger may slide over the object; the
friction the contact would need is zero); f acts at the surface's point nearest the object,
along the object's normal, and enters the joint moments as an external force does
(``tpsopt.model.loads``).

Cylinder: centre C, diameter D; g = |C - P| - D/2, P the nearest point of the surface, the push
along P - C. Plane: a point Q and the normal m (``normal_deg`` from +x) toward the finger's side;
g = min over the surface's two ends of (P - Q).m, the push along m at the nearer end.
"""

from __future__ import annotations

import math

from tpsopt.model import backend as bk

# The contact unknowns are forces in N, their gaps in mm: rows of one scale.
FORCE_SCALE_N = 1.0
PHALANX_COUNT = 3


def palmar_surface(geometry, params, phalanx: int):
    """Ends of a phalanx's palmar surface, world coordinates, mm."""
    lengths = (params["length_proximal_mm"], params["length_middle_mm"], params["length_distal_mm"])
    half, flex = params["bone_width_mm"] / 2, params["flexure_length_mm"] / 2
    frame = geometry.frames[phalanx + 1]
    return frame.to_world((flex, half)), frame.to_world((lengths[phalanx] - flex, half))


def contact_geometry(layout, params, geometry, phalanx: int):
    """(gap mm, contact point, unit push direction on the finger) of one phalanx and the object."""
    a, b = palmar_surface(geometry, params, phalanx)
    x, y = params["object.x_mm"], params["object.y_mm"]
    if layout.contact == "cylinder":
        centre = (x, y)
        along = bk.sub(b, a)
        t = bk.clip(bk.dot(bk.sub(centre, a), along) / bk.dot(along, along), 0.0, 1.0)
        point = bk.add(a, bk.scale(along, t))
        away = bk.sub(point, centre)
        distance = bk.norm(away)
        return distance - params["object.diameter_mm"] / 2, point, bk.scale(away, 1.0 / distance)
    angle = params["object.normal_deg"] * (math.pi / 180)
    normal = (bk.cos(angle), bk.sin(angle))
    gap_a = bk.dot(bk.sub(a, (x, y)), normal)
    gap_b = bk.dot(bk.sub(b, (x, y)), normal)
    nearer_a = gap_a < gap_b
    point = (bk.where(nearer_a, a[0], b[0]), bk.where(nearer_a, a[1], b[1]))
    return bk.fmin(gap_a, gap_b), point, normal


def along_phalanx(geometry, phalanx: int, point):
    """Where a point lies along a phalanx, mm from its proximal joint (its projection on the axis)."""
    frame = geometry.frames[phalanx + 1]
    return bk.dot(bk.sub(point, frame.origin), frame.axis)


def contact_index(layout, phalanx: int) -> int:
    """Where a phalanx's contact force sits in the state vector."""
    return 3 + 2 * len(layout.flexible) + phalanx


def contact_forces(layout, params, state, geometry) -> list:
    """Per phalanx (gap mm, point, force vector N on the finger, normal force N); empty without an object."""
    if layout.contact is None:
        return []
    out = []
    for i in range(PHALANX_COUNT):
        gap, point, push = contact_geometry(layout, params, geometry, i)
        f = state[contact_index(layout, i)] * FORCE_SCALE_N
        out.append((gap, point, bk.scale(push, f), f))
    return out


def contact_pairs(contacts) -> list:
    """The complementarity pairs (gap, force), both scaled to one: gap >= 0, force >= 0, product 0."""
    return [(gap, f / FORCE_SCALE_N) for gap, _, _, f in contacts]
