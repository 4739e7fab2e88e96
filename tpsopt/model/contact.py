"""Contact with an object: a cylinder (a grasped can) or a plane (a table, or a pinch against the
thumb), touched by the phalanges.

Each phalanx is a capsule: the points within r of its axis from xi = l_f / 2 to l - l_f / 2, r
the bone's half width w_b / 2 (for the distal phalanx the fingertip pad's radius,
``finger.pad_radius_mm``, by default the same). Its palmar side is the palmar edge of the bone
tpsopt draws (eta = w_b / 2), and its ends are rounded: the fingertip's pad and the corners at the joints, so that
an object touches the finger wherever it reaches it, not only along the edge. Its gap to the
object, g (mm), and the object's normal push on it, f (N), are a complementarity like the joint
limits: g >= 0, f >= 0, g f = 0. The contact is frictionless (the finger may slide over the
object; the friction the contact would need is zero); f acts at the capsule's point nearest the
object, along the object's normal, and enters the joint moments as an external force does
(``tpsopt.model.loads``).

Cylinder: centre C, diameter D; A the axis point nearest C; g = |C - A| - r - D/2, the contact
point A + r (C - A) / |C - A|, the push along A - C (where A is inside the segment this is the
palmar edge's point: the same contact as an edge's). Plane: a point Q and the normal m
(``normal_deg`` from +x) toward the finger's side; g = min over the axis's two ends E of
(E - Q).m - r, the contact point E - r m at the nearer end, the push along m.
"""

from __future__ import annotations

import math

from tpsopt.model import backend as bk
from tpsopt.names import PAD_PARAMETER

# The contact unknowns are forces in N, their gaps in mm: rows of one scale.
FORCE_SCALE_N = 1.0
PHALANX_COUNT = 3


def capsule(geometry, params, phalanx: int):
    """A phalanx's contact capsule: the ends of its axis segment (world coordinates, mm) and its
    radius (mm): the bone's half width, the fingertip pad's radius for the distal phalanx."""
    lengths = (params["length_proximal_mm"], params["length_middle_mm"], params["length_distal_mm"])
    flex = params["flexure_length_mm"] / 2
    frame = geometry.frames[phalanx + 1]
    radius = params[PAD_PARAMETER] if phalanx == PHALANX_COUNT - 1 else params["bone_width_mm"] / 2
    return frame.to_world((flex, 0.0)), frame.to_world((lengths[phalanx] - flex, 0.0)), radius


def contact_geometry(layout, params, geometry, phalanx: int):
    """(gap mm, contact point, unit push direction on the finger) of one phalanx and the object."""
    a, b, radius = capsule(geometry, params, phalanx)
    x, y = params["object.x_mm"], params["object.y_mm"]
    if layout.contact == "cylinder":
        centre = (x, y)
        along = bk.sub(b, a)
        nearest = bk.add(a, bk.scale(along, bk.clip(axis_fraction(a, b, centre), 0.0, 1.0)))
        away = bk.sub(nearest, centre)
        distance = bk.norm(away)
        push = bk.scale(away, 1.0 / distance)
        return distance - radius - params["object.diameter_mm"] / 2, bk.sub(nearest, bk.scale(push, radius)), push
    angle = params["object.normal_deg"] * (math.pi / 180)
    normal = (bk.cos(angle), bk.sin(angle))
    gap_a = bk.dot(bk.sub(a, (x, y)), normal)
    gap_b = bk.dot(bk.sub(b, (x, y)), normal)
    nearer_a = gap_a < gap_b
    end = (bk.where(nearer_a, a[0], b[0]), bk.where(nearer_a, a[1], b[1]))
    return bk.fmin(gap_a, gap_b) - radius, bk.sub(end, bk.scale(normal, radius)), normal


def axis_fraction(a, b, point):
    """Where a point's projection falls on the capsule's axis from a (0) to b (1), unclipped: in
    (0, 1) the object meets the phalanx's palmar face, beyond the ends its rounded ends."""
    along = bk.sub(b, a)
    return bk.dot(bk.sub(point, a), along) / bk.dot(along, along)


def end_fractions(layout, params, geometry) -> list:
    """Per phalanx, :func:`axis_fraction` of a cylinder's centre (where the profile of its contact
    changes: at 0 and 1 the flat face meets a rounded end, the curvature jumps from 0 to 1/r)."""
    centre = (params["object.x_mm"], params["object.y_mm"])
    return [axis_fraction(*capsule(geometry, params, i)[:2], centre) for i in range(PHALANX_COUNT)]


def along_phalanx(geometry, phalanx: int, point):
    """Where a point lies along a phalanx, mm from its proximal joint (its projection on the axis)."""
    return local_point(geometry, phalanx, point)[0]



def local_point(geometry, phalanx: int, point):
    """A world point in a phalanx's frame: (xi along its axis from its proximal joint, eta toward
    the palm), mm; a held fingertip keeps these (``tpsopt.solvers.pinch``)."""
    frame = geometry.frames[phalanx + 1]
    away = bk.sub(point, frame.origin)
    return bk.dot(away, frame.axis), bk.dot(away, frame.palmar)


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
