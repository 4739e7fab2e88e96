"""Finger kinematics and pulley geometry: Eq. (2) of the paper, in tpsopt's frame.

Frame: the straight finger lies along +x, the palm at -y, and flexion turns each phalanx toward
the palm (clockwise). Joint centres sit at flexure centres: MCP at the origin, PIP at l1 along the
proximal phalanx, DIP l2 further. With the ``arc`` joint model each flexure bends at constant
curvature instead of about a pin (:func:`arc_frames`). A point on a phalanx is given in its local frame as (xi, eta):
xi along the phalanx from its proximal joint, eta toward the palm from the phalanx axis.

All lengths in mm; angles in radians inside these functions.
"""

from __future__ import annotations

from dataclasses import dataclass

from tpsopt.model import backend as bk
from tpsopt.names import PHALANGES


@dataclass(frozen=True)
class Frame:
    """A body's frame: origin (its proximal joint centre) and the absolute angle of its axis."""

    origin: tuple
    angle: object

    @property
    def axis(self):
        return (bk.cos(self.angle), bk.sin(self.angle))

    @property
    def palmar(self):
        """Unit normal toward the palm: the axis turned 90 degrees clockwise."""
        return (bk.sin(self.angle), -bk.cos(self.angle))

    def to_world(self, local):
        """World position of a local point (xi along the axis, eta toward the palm)."""
        xi, eta = local
        u, n = self.axis, self.palmar
        return (self.origin[0] + xi * u[0] + eta * n[0], self.origin[1] + xi * u[1] + eta * n[1])

    def direction(self, local):
        """World direction of a local direction vector."""
        u, n = self.axis, self.palmar
        return (local[0] * u[0] + local[1] * n[0], local[0] * u[1] + local[1] * n[1])


def body_frames(theta, lengths_mm):
    """Frames of the ground (body 0) and the proximal, middle and distal phalanges (bodies 1-3),
    each joint a pin at its flexure's centre (the paper's 1R pseudo-rigid-body model).

    Parameters
    ----------
    theta : sequence of 3 scalars
        MCP, PIP, DIP flexion angles, rad (positive flexes toward the palm).
    lengths_mm : sequence of 3 scalars
        Joint-to-joint lengths of the proximal, middle and distal phalanges, mm.
    """
    ground = Frame((0.0, 0.0), 0.0)
    frames = [ground]
    origin, angle = (0.0, 0.0), 0.0
    for j in range(3):
        angle = angle - theta[j]
        if j > 0:
            prev = frames[-1]
            origin = bk.add(prev.origin, bk.scale(prev.axis, lengths_mm[j - 1]))
        frames.append(Frame(origin, angle))
    return frames


def joint_centres(frames):
    """World positions of the MCP, PIP and DIP centres."""
    return [f.origin for f in frames[1:]]


# Below this flexion (rad) the arc's ratios are evaluated by their Taylor series (exact to 1e-16).
SMALL_ANGLE = 1e-3


def _arc_ratios(theta):
    """sin(t)/t, (1 - cos t)/t and their derivatives in t, safe at t = 0 on both backends."""
    small = bk.fabs(theta) < SMALL_ANGLE
    t = bk.where(small, 1.0, theta)  # keeps the exact branch finite where the series is used
    t2 = theta * theta
    s = bk.where(small, 1 - t2 / 6 + t2 * t2 / 120, bk.sin(t) / t)
    c = bk.where(small, theta / 2 - theta * t2 / 24, (1 - bk.cos(t)) / t)
    ds = bk.where(small, -theta / 3 + theta * t2 / 30, (t * bk.cos(t) - bk.sin(t)) / (t * t))
    dc = bk.where(small, 0.5 - t2 / 8 + t2 * t2 / 144, (t * bk.sin(t) - 1 + bk.cos(t)) / (t * t))
    return s, c, ds, dc


def arc_frames(theta, lengths_mm, flexure_mm):
    """Frames, flexure centres and instantaneous pivots when each flexure bends at constant
    curvature over its length ``flexure_mm`` (the ``arc`` joint model).

    The flexure of joint j starts at its proximal body's local x = c_j - l_f/2 (c_j the joint's
    place on the straight finger) and turns by theta_j over l_f; the distal body's frame is placed
    so that its bone starts at local x = l_f/2, as on the straight finger, so every point keeps
    its local coordinates. Returns ``(frames, centres, pivots)``: the flexures' midpoints, and
    each joint's instantaneous centre of rotation (about which -dL/dtheta_j is a moment arm).
    """
    frames = [Frame((0.0, 0.0), 0.0)]
    centres, pivots = [], []
    half = flexure_mm / 2
    for j in range(3):
        prev = frames[-1]
        at = 0.0 if j == 0 else lengths_mm[j - 1]
        start, d0, n0 = prev.to_world((at - half, 0.0)), prev.axis, prev.palmar
        s, c, ds, dc = _arc_ratios(theta[j])
        end = bk.add(start, bk.add(bk.scale(d0, flexure_mm * s), bk.scale(n0, flexure_mm * c)))
        angle = prev.angle - theta[j]
        frame = Frame(bk.sub(end, bk.scale((bk.cos(angle), bk.sin(angle)), half)), angle)
        origin = frame.origin
        # d(origin)/d(theta_j); the distal body turns at -1 rad/rad, about origin - J d(origin)/d(theta)
        velocity = bk.sub(bk.add(bk.scale(d0, flexure_mm * ds), bk.scale(n0, flexure_mm * dc)),
                          bk.scale(frame.palmar, half))
        pivots.append((origin[0] + velocity[1], origin[1] - velocity[0]))
        hs, hc, _, _ = _arc_ratios(theta[j] / 2)
        centres.append(bk.add(start, bk.add(bk.scale(d0, half * hs), bk.scale(n0, half * hc))))
        frames.append(frame)
    return frames, centres, pivots


@dataclass(frozen=True)
class PulleyGeometry:
    """A pulley's points in the world: base U, tip corners Q (proximal) and S (distal).

    ``direction`` is the unit vector from U toward the tip, ``across`` the unit vector from Q to S.
    """

    base: tuple
    q: tuple
    s: tuple
    direction: tuple
    across: tuple
    body: int


def pulley_geometry(frame, body, at_mm, base_eta_mm, reach_mm, tilt, width_mm):
    """Corners of a pulley whose base sits on the palmar bone surface (Eq. 2 of the paper).

    Parameters
    ----------
    frame : Frame
        Frame of the phalanx that carries the pulley.
    body : int
        That phalanx's body index (1 proximal, 2 middle, 3 distal).
    at_mm : scalar
        Distance x of the base from the phalanx's proximal joint, mm.
    base_eta_mm : scalar
        Half the bone width b: the base's distance from the phalanx axis, mm.
    reach_mm : scalar
        Distance of the tip bar's midpoint R from the base, mm (the height h when taut or stiff).
    tilt : scalar
        Angle of the pulley from the palmar normal, rad, positive toward distal (0 for stiff ones;
        the paper's beta_p = -pi/2 - tilt in its own frame).
    width_mm : scalar
        Width w of the tip bar, mm.
    """
    direction_local = (bk.sin(tilt), bk.cos(tilt))
    across_local = (bk.cos(tilt), -bk.sin(tilt))
    base = (at_mm, base_eta_mm)
    mid = bk.add(base, bk.scale(direction_local, reach_mm))
    q_local = bk.sub(mid, bk.scale(across_local, width_mm / 2))
    s_local = bk.add(mid, bk.scale(across_local, width_mm / 2))
    return PulleyGeometry(
        base=frame.to_world(base),
        q=frame.to_world(q_local),
        s=frame.to_world(s_local),
        direction=frame.direction(direction_local),
        across=frame.direction(across_local),
        body=body,
    )


@dataclass(frozen=True)
class FingerGeometry:
    """Every point of the model in one state: frames, joint centres, pulleys, insertions, ground."""

    frames: list
    joints: list
    pulleys: list
    insertions: dict
    ground: tuple
    pivots: list = None  # each joint's instantaneous centre of rotation (the joint centre for pins)

    def __post_init__(self):
        if self.pivots is None:
            object.__setattr__(self, "pivots", self.joints)


def insertion_point(frame, at_mm, base_eta_mm, height_mm, width_mm):
    """Where a tendon ends: the proximal corner Q of its attachment bar (TAP), mm."""
    return frame.to_world((at_mm - width_mm / 2, base_eta_mm + height_mm))


def finger_geometry(layout, params, state):
    """All model points for one state.

    Parameters
    ----------
    layout : tpsopt.model.layout.Layout
    params : mapping
        Parameter name (see ``Layout.parameter_names``) to value, in the names' units.
    state : sequence
        Joint angles (rad), then per flexible pulley its reach as a fraction of its height and its
        tilt (rad), as in ``Layout.state_size``.
    """
    lengths = [params[f"length_{p}_mm"] for p in PHALANGES]
    if layout.joint_model == "arc":
        frames, joints, pivots = arc_frames(state[:3], lengths, params["flexure_length_mm"])
    else:
        frames = body_frames(state[:3], lengths)
        joints = pivots = joint_centres(frames)
    half_bone = params["bone_width_mm"] / 2
    flexible = {i: k for k, i in enumerate(layout.flexible)}
    pulleys = []
    for i, pulley in enumerate(layout.pulleys):
        p = pulley.name
        height = params[f"{p}.height_mm"]
        if i in flexible:
            k = flexible[i]
            reach, tilt = state[3 + 2 * k] * height, state[4 + 2 * k]
        else:
            reach, tilt = height, 0.0
        body = pulley.phalanx + 1
        pulleys.append(
            pulley_geometry(
                frames[body], body, params[f"{p}.at_mm"], half_bone, reach, tilt, params[f"{p}.width_mm"]
            )
        )
    insertions = {
        t.name: insertion_point(
            frames[t.insertion_phalanx + 1],
            params[f"{t.name}.insertion.at_mm"],
            half_bone,
            params[f"{t.name}.insertion.height_mm"],
            params[f"{t.name}.insertion.width_mm"],
        )
        for t in layout.tendons
    }
    ground = (params["ground_x_mm"], params["ground_y_mm"])
    return FingerGeometry(frames, joints, pulleys, insertions, ground, pivots)
