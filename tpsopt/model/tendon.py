"""Tendon paths, path lengths and moment arms.

A tendon runs from the ground pulley G over the tip bar of every pulley it passes, entering at the
bar's proximal corner Q and leaving at its distal corner S, and ends at the proximal corner Q of
its attachment bar (TAP). A slack flexible pulley stays in the path with its bar lying on the
straight line between its neighbours (see ``tpsopt.model.pulley``), so the path's topology never changes
and its length is continuous through every taut/slack switch.
"""

from __future__ import annotations

from dataclasses import dataclass

from tpsopt.model import backend as bk


@dataclass(frozen=True)
class PathPoint:
    """One corner of a tendon path: where it is, on which body, and what it belongs to.

    ``pulley`` is the pulley's index in the layout (None for the ground pulley and the insertion);
    ``corner`` is ``"G"``, ``"Q"``, ``"S"`` or ``"insertion"``.
    """

    position: tuple
    body: int
    pulley: int | None
    corner: str


def tendon_path(tendon, geometry):
    """Path corners of one tendon, from the ground pulley to its insertion.

    Parameters
    ----------
    tendon : tpsopt.model.layout.TendonLayout
    geometry : tpsopt.model.geometry.FingerGeometry
    """
    path = [PathPoint(geometry.ground, 0, None, "G")]
    for i in tendon.pulleys:
        pulley = geometry.pulleys[i]
        path.append(PathPoint(pulley.q, pulley.body, i, "Q"))
        path.append(PathPoint(pulley.s, pulley.body, i, "S"))
    path.append(PathPoint(geometry.insertions[tendon.name], tendon.insertion_phalanx + 1, None, "insertion"))
    return path


def path_length(path):
    """Length of a tendon path from the ground pulley to the insertion, mm."""
    return sum(bk.norm(bk.sub(b.position, a.position)) for a, b in zip(path[:-1], path[1:], strict=True))


def spanning_index(path, joint):
    """Index k of the path segment (k, k+1) that crosses joint ``joint`` (0 MCP, 1 PIP, 2 DIP)."""
    for k in range(len(path) - 1):
        if path[k].body <= joint < path[k + 1].body:
            return k
    raise ValueError(f"the tendon does not cross joint {joint}")


def moment_arm(path, joint_centre, joint):
    """Signed moment arm of a tendon about a joint centre, mm (positive flexes).

    The perpendicular distance from the joint centre to the line of the path segment spanning
    the joint (Eqs. 5-8 of the paper, d_jt = |Z_j N_jt|), signed so that tension flexes the joint
    when it is positive. It equals -dL/dtheta_j, L the path length.
    """
    k = spanning_index(path, joint)
    proximal, distal = path[k].position, path[k + 1].position
    toward_proximal = bk.unit(bk.sub(proximal, distal))
    return bk.cross(toward_proximal, bk.sub(distal, joint_centre))


def q_index(path, pulley) -> int:
    """Index in a path of a pulley's proximal corner Q (S follows it)."""
    return next(k for k, p in enumerate(path) if p.pulley == pulley and p.corner == "Q")


def pulley_segments(path, pulley):
    """Unit vectors at a pulley's corners along its two tendon segments.

    Returns ``(u1, u2)``: u1 from Q toward the previous path corner, u2 from S toward the next.
    """
    k = q_index(path, pulley)
    q, s = path[k].position, path[k + 1].position
    return bk.unit(bk.sub(path[k - 1].position, q)), bk.unit(bk.sub(path[k + 2].position, s))
