"""Tendon friction at the pulleys and the ground pulley: the capstan law, while the tendon is pulled.

At each corner of its path the tendon turns by a wrap angle phi (the angle between the segments
before and after it); while the tendon slides distally (the actuator pulls) the tension drops
across the corner, T_after = T_before exp(-mu phi), mu the coefficient of the pulley that owns the
corner (``pulleys[].friction``) or of the ground pulley (``finger.ground_friction``). At the
ground pulley the tendon arrives from the actuator along the metacarpal, +x. The joints see the
tension of the segment that spans them (cut the tendon there: the distal chain is a free body),
so friction changes the joint moments, not the path geometry.

Released, the tendon slides back (distally) where the length of path beyond a corner grows, and
the tension rises across it by up to exp(+mu phi); where that length does not change the tendon
sticks and the ratio is anywhere between (:func:`slip_rows`, used by ``tpsopt.solvers.release``).
"""

from __future__ import annotations

from tpsopt.model import backend as bk
from tpsopt.names import FRICTION_PULLEY_PARAMETER, GROUND_FRICTION

# The actuator's pull arrives at the ground pulley along the metacarpal, toward +x.
ACTUATOR_DIRECTION = (1.0, 0.0)


def corners(tendon) -> int:
    """Corners of a tendon's path with a tension ratio: the ground pulley and each pulley's Q and S."""
    return 1 + 2 * len(tendon.pulleys)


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
    """The friction coefficient at one corner of a path (0 at the insertion, and everywhere in a
    layout without friction)."""
    if not layout.friction:
        return 0.0
    if point.corner == "G":
        return params[GROUND_FRICTION]
    if point.pulley is not None:
        return params[f"{layout.pulleys[point.pulley].name}.{FRICTION_PULLEY_PARAMETER}"]
    return 0.0


def pulling_ratios(path, layout, params) -> list:
    """Each corner's log tension ratio while the tendon is pulled (slides proximally): -mu phi."""
    return [-coefficient(path[k], layout, params) * phi for k, phi in enumerate(wrap_angles(path))]


def segment_factors(path, layout, params) -> list:
    """Tension of each segment of a path (segment k from corner k to k + 1) per unit tension at
    the actuator while it is pulled: the product of exp(-mu phi) over the corners up to k."""
    return ratio_factors(pulling_ratios(path, layout, params))


def ratio_factors(log_ratios) -> list:
    """Segment tensions per unit actuator tension from each corner's log tension ratio."""
    factors, total = [], 0.0
    for rho in log_ratios:
        total = total + rho
        factors.append(bk.exp(total))
    return factors


def distal_lengths(path) -> list:
    """Length of the path from each corner to the insertion, mm (how much tendon lies beyond it)."""
    lengths = [bk.norm(bk.sub(b.position, a.position)) for a, b in zip(path[:-1], path[1:], strict=True)]
    out, total = [], 0.0
    for segment in reversed(lengths):
        total = total + segment
        out.append(total)
    return out[::-1]


def slip_rows(path, previous_path, log_ratios, layout, params, scale_per_mm=1.0) -> list:
    """The friction law at each corner as equations, zero when it holds: the log tension ratio
    rho in [-mu phi, +mu phi], at +mu phi where the tendon slides distally (the length beyond the
    corner grew since ``previous_path``), at -mu phi where it slides proximally, anywhere in
    between where it sticks: rho - clip(rho + c dL, -mu phi, mu phi) (a projection)."""
    rows = []
    now, before = distal_lengths(path), distal_lengths(previous_path)
    for k, (phi, rho) in enumerate(zip(wrap_angles(path), log_ratios, strict=True)):
        bound = coefficient(path[k], layout, params) * phi
        rows.append(rho - bk.clip(rho + scale_per_mm * (now[k] - before[k]), -bound, bound))
    return rows
