"""Flexible (cruciate) pulleys: the balance of a string loop that holds a tip bar.

A flexible-inextensible C-pulley is a loop of length h from its base U to a bar of width w. The
tendon, frictionless, takes the shortest path the loop allows: with the bar at reach rho <= h and
tilt alpha, the weighted path length L = sum_t w_t L_t is stationary in alpha, and

    mu = -dL/drho = sum_t w_t (u1 + u2) . a >= 0,   h - rho >= 0,   mu (h - rho) = 0,

with a the pulley direction and u1, u2 the unit vectors along the tendon away from Q and S.
mu is the loop force per unit tension (the paper's cos(phi1) + cos(phi2)). Taut (rho = h, mu > 0):
dL/dalpha = 0 turns the pulley to the bisector of its two tendon segments, phi1 = phi2, free of
bending moment (the paper's Delta phi = 0). Slack (mu = 0, rho < h): the bar lies on the straight
line between its neighbours, so the tendon passes as if the pulley were not there. This is the
paper's rule "active once the straight path would pass farther than h from U".
"""

from __future__ import annotations

from tpsopt.model import backend as bk
from tpsopt.model.tendon import pulley_segments


def tendon_weights(layout, fds_share):
    """Tension of each tendon per newton of the more loaded one.

    Parameters
    ----------
    fds_share : scalar
        gamma = T_FDS / (T_FDP + T_FDS); ignored when the layout has one tendon.
    """
    if len(layout.tendons) == 1:
        return {layout.tendons[0].name: 1.0}
    top = bk.fmax(fds_share, 1 - fds_share)
    return {"FDP": (1 - fds_share) / top, "FDS": fds_share / top}


def passing_tendons(layout, pulley):
    """Names of the tendons whose path crosses pulley index ``pulley``."""
    return [t.name for t in layout.tendons if pulley in t.pulleys]


def flexible_balance(layout, geometry, paths, weights, reach_mm, width_mm, pulley):
    """Balance of one flexible pulley's bar.

    Returns ``(dL_dtilt, mu)``: the derivative of the weighted path length with respect to the
    pulley's tilt (mm per rad; zero in balance), and the loop force per unit tension mu.
    """
    a, e = geometry.pulleys[pulley].direction, geometry.pulleys[pulley].across
    # d(Q)/d(tilt) = rho e + (w/2) a and d(S)/d(tilt) = rho e - (w/2) a, since da/dtilt = e.
    dq = bk.add(bk.scale(e, reach_mm), bk.scale(a, width_mm / 2))
    ds = bk.sub(bk.scale(e, reach_mm), bk.scale(a, width_mm / 2))
    dL_dtilt, mu = 0.0, 0.0
    for name in passing_tendons(layout, pulley):
        u1, u2 = pulley_segments(paths[name], pulley)
        dL_dtilt = dL_dtilt - weights[name] * (bk.dot(u1, dq) + bk.dot(u2, ds))
        mu = mu + weights[name] * bk.dot(bk.add(u1, u2), a)
    return dL_dtilt, mu


def is_taut(mu, reach_fraction):
    """Whether a flexible pulley holds the tendon: the complementarity's active branch."""
    return mu > 1 - reach_fraction
