"""Tendon friction at the pulleys and the ground pulley: the capstan law, while the tendon is pulled.

At each corner of its path the tendon turns by a wrap angle phi (the angle between the segments
before and after it); while the tendon slides distally (the actuator pulls) the tension drops
across the corner, T_after = T_before exp(-mu phi), mu the coefficient of the pulley that owns the
corner (``pulleys[].friction``) or of the ground pulley (``finger.ground_friction``). At the
ground pulley the tendon arrives from the actuator along the metacarpal, +x. The joints see the
tension of the segment that spans them (cut the tendon there: the distal chain is a free body),
so friction changes the joint moments, not the path geometry. Release (the tendon sliding back,
and sticking while it reverses) is not modelled yet.
"""

from __future__ import annotations

from tpsopt.model import backend as bk
from tpsopt.names import FRICTION_PULLEY_PARAMETER, GROUND_FRICTION

# The actuator's pull arrives at the ground pulley along the metacarpal, toward +x.
ACTUATOR_DIRECTION = (1.0, 0.0)


def wrap_angles(path) -> list:
    """The angle (rad, >= 0) by which the tendon turns at each corner of its path; the insertion,
    where it ends, has none."""
    out = []
    for k in range(len(path) - 1):
        before = ACTUATOR_DIRECTION if k == 0 else bk.unit(bk.sub(path[k].position, path[k - 1].position))
        after = bk.unit(bk.sub(path[k + 1].position, path[k].position))
        out.append(bk.atan2(bk.fabs(bk.cross(before, after)), bk.dot(before, after)))
    return out


def coefficient(point, layout, params):
    """The friction coefficient at one corner of a path (0 at the insertion)."""
    if point.corner == "G":
        return params[GROUND_FRICTION]
    if point.pulley is not None:
        return params[f"{layout.pulleys[point.pulley].name}.{FRICTION_PULLEY_PARAMETER}"]
    return 0.0


def segment_factors(path, layout, params) -> list:
    """Tension of each segment of a path (segment k from corner k to k + 1) per unit tension at
    the actuator: the product of exp(-mu phi) over the corners up to k."""
    factors, total = [], 0.0
    for k, phi in enumerate(wrap_angles(path)):
        total = total + coefficient(path[k], layout, params) * phi
        factors.append(bk.exp(-total))
    return factors
