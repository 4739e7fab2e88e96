"""What each tendon contributes to a grasp: the object's pushes split by the moments that cause them.

At a converged state the free joints (off their limits and stops) balance
tau_tendons + tau_loads - tau_springs + G f = 0, G the pushes' joint moments per newton
(``tpsopt.model.contact``) over the contacts that push. The pushes are linear in the moments,
f = -G^+ (sum of them), so each source's part is -G^+ tau_source: exact where the contacts hold
every free joint (G square), the least-squares projection onto the contacts otherwise. The parts
sum to the grasp force. Numbers only (numpy), after a loading.
"""

from __future__ import annotations

import numpy as np

from tpsopt.model import backend as bk
from tpsopt.model.statics import RAD_PER_DEG, evaluate
from tpsopt.names import JOINTS

PUSHING_N = 1e-9  # a contact pushes harder than this
FREE_RAD = 1e-9  # a joint this far inside its limits (and stops) is free


def grasp_shares(layout, params, state, tension_N: float, fds_share: float) -> dict:
    """Each tendon's part of the grasp force (N), and the rest's (springs, loads, extensor): a
    dict by tendon name and ``"springs and loads"``, summing to the grasp force; empty without a push."""
    st = evaluate(layout, params, list(state), tension_N, fds_share)
    contacts = [(i, point, force, f) for i, (_, point, force, f) in enumerate(st.contacts) if f > PUSHING_N]
    free = [j for j in range(3) if _free(layout, params, state, j)]
    if not contacts or not free:
        return {}
    g = np.zeros((len(free), len(contacts)))
    for c, (i, point, force, f) in enumerate(contacts):
        unit = np.asarray(force, dtype=float) / f
        for r, j in enumerate(free):
            if j <= i:
                g[r, c] = -float(bk.cross(bk.sub(point, st.geometry.pivots[j]), tuple(unit)))
    sources = {name: np.array(moments, dtype=float) for name, moments in st.tendon_moments_Nmm.items()}
    loads = np.array(st.external_moment_Nmm, dtype=float) - _push_moments(contacts, st)  # loads and extensor
    sources["springs and loads"] = loads - np.array(st.spring_moment_Nmm, dtype=float)
    inverse = np.linalg.pinv(g)
    return {name: float(-(inverse @ tau[free]).sum()) for name, tau in sources.items()}


def _push_moments(contacts, st) -> np.ndarray:
    """The pushes' joint moments at every joint, N mm."""
    out = np.zeros(3)
    for i, point, force, _ in contacts:
        for j in range(i + 1):
            out[j] -= float(bk.cross(bk.sub(point, st.geometry.pivots[j]), force))
    return out


def _free(layout, params, state, j: int) -> bool:
    limit = params[f"limit_{JOINTS[j]}_deg"] * RAD_PER_DEG
    if state[j] > limit - FREE_RAD:
        return False
    if layout.extension_stops:
        return state[j] > params[f"extension_limit_{JOINTS[j]}_deg"] * RAD_PER_DEG + FREE_RAD
    return True

