"""Equilibrium of the 3R pseudo-rigid-body finger: Eq. (1) of the paper, with joint limits.

K_j (theta_j - theta_j0) = sum_t T_t d_jt at each free joint. A joint at its flexion limit carries
a contact moment c_j = sum_t T_t d_jt - K_j (theta_j - theta_j0) >= 0 (the paper drops its equation;
here the limit is the complementarity 0 <= theta_jm - theta_j  _|_  c_j >= 0, so the same residual
serves the loading simulation and the optimiser). Flexible pulleys add their bar balance
(``tpsopt.model.pulley``). One function, :func:`residual`, is the equilibrium for both consumers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tpsopt.model import backend as bk
from tpsopt.model.contact import contact_forces, contact_pairs
from tpsopt.model.friction import pulling_ratios, ratio_factors, segment_factors
from tpsopt.model.geometry import finger_geometry
from tpsopt.model.loads import external_moments_Nmm
from tpsopt.model.pulley import flexible_balance, passing_tendons, tendon_weights
from tpsopt.model.tendon import moment_arm, q_index, spanning_index, tendon_path
from tpsopt.names import JOINTS, extension_limit_parameter

RAD_PER_DEG = math.pi / 180


@dataclass(frozen=True)
class Statics:
    """A state's geometry, tendon paths, tensions (N), moment arms (mm) and joint moments (N mm)."""

    geometry: object
    paths: dict
    tensions_N: dict
    moment_arms_mm: dict
    tendon_moment_Nmm: list
    spring_moment_Nmm: list
    flexible: list
    segment_factors: dict = None  # with friction: each segment's tension per unit actuator tension
    external_moment_Nmm: list = None  # with loads, an extensor or an object (``tpsopt.model.loads``)
    contacts: list = None  # with an object: per phalanx (gap, point, force, normal force)
    tendon_moments_Nmm: dict = None  # each tendon's part of ``tendon_moment_Nmm``

    def segment_tension_N(self, tendon: str, segment: int):
        """Tension of one segment of a tendon's path, N (the actuator's without friction)."""
        if self.segment_factors is None:
            return self.tensions_N[tendon]
        return self.tensions_N[tendon] * self.segment_factors[tendon][segment]

    @property
    def contact_moment_Nmm(self):
        """Moment the joint limit must supply, N mm (zero at a free joint in equilibrium)."""
        if self.external_moment_Nmm is not None:
            return [m + e - s for m, e, s in zip(self.tendon_moment_Nmm, self.external_moment_Nmm,
                                                 self.spring_moment_Nmm, strict=True)]
        return [m - s for m, s in zip(self.tendon_moment_Nmm, self.spring_moment_Nmm, strict=True)]


def stiffness_Nmm_per_rad(params, j):
    return params[f"stiffness_{JOINTS[j]}_Nmm_per_deg"] / RAD_PER_DEG


def evaluate(layout, params, state, tension_N, fds_share, log_ratios=None, extra_force=None):
    """Forces and moments of the finger in one state.

    Parameters
    ----------
    layout : tpsopt.model.layout.Layout
    params : mapping
        Parameter values by name (units in the names).
    state : sequence
        Joint angles (rad) then (reach fraction, tilt rad) per flexible pulley.
    tension_N : scalar
        Tension of the more loaded tendon, N.
    fds_share : scalar
        gamma = T_FDS / (T_FDP + T_FDS).
    log_ratios : mapping, optional
        Per tendon, each corner's log tension ratio (a release), instead of the pull's.
    extra_force : (phalanx, point mm, force N), optional
        One more external force (a held fingertip, ``tpsopt.solvers.pinch``).
    """
    geometry = finger_geometry(layout, params, state)
    paths = {t.name: tendon_path(t, geometry) for t in layout.tendons}
    weights = tendon_weights(layout, fds_share)
    tensions = {name: tension_N * w for name, w in weights.items()}
    if log_ratios is not None:  # given tension ratios at the corners (a release: sticking or sliding back)
        factors = {t.name: ratio_factors(log_ratios[t.name]) for t in layout.tendons}
    else:
        factors = {t.name: segment_factors(paths[t.name], layout, params) for t in layout.tendons} \
            if layout.friction else None
    arms, tendon_moment, by_tendon = _tendon_moments(layout, geometry, paths, tensions, factors)
    spring = [
        stiffness_Nmm_per_rad(params, j) * (state[j] - params[f"neutral_{JOINTS[j]}_deg"] * RAD_PER_DEG)
        for j in range(3)
    ]
    flexible = _flexible_balances(layout, params, state, geometry, paths, weights, factors)
    contacts = contact_forces(layout, params, state, geometry)
    external = external_moments_Nmm(layout, params, state, geometry, contacts, extra_force,
                                    tensions[layout.tendons[0].name])
    return Statics(geometry, paths, tensions, arms, tendon_moment, spring, flexible, factors, external, contacts,
                   by_tendon)


def _tendon_moments(layout, geometry, paths, tensions, factors):
    """Each spanning tendon's moment arm at each joint (mm), the joints' tendon moments and each
    tendon's share of them (N mm), with friction the tension of the segment that spans the joint."""
    arms = {}
    tendon_moment, by_tendon = [], {t.name: [0.0, 0.0, 0.0] for t in layout.tendons}
    for j in range(3):
        total = 0.0
        for t in layout.tendons:
            if layout.spans(t, j):
                arms[t.name, j] = moment_arm(paths[t.name], geometry.pivots[j], j)
                tension = tensions[t.name]
                if factors is not None:  # the tension of the segment that spans the joint
                    tension = tension * factors[t.name][spanning_index(paths[t.name], j)]
                by_tendon[t.name][j] = tension * arms[t.name, j]
                total = total + by_tendon[t.name][j]
        tendon_moment.append(total)
    return arms, tendon_moment, by_tendon


def _flexible_balances(layout, params, state, geometry, paths, weights, factors) -> list:
    """Each flexible pulley's bar balance (``flexible_balance``) at its reach."""
    flexible = []
    for k, i in enumerate(layout.flexible):
        name = layout.pulleys[i].name
        reach = state[3 + 2 * k] * params[f"{name}.height_mm"]
        local = weights if factors is None else {  # its own friction is 0: one tension on both sides
            t: weights[t] * factors[t][q_index(paths[t], i) - 1] for t in passing_tendons(layout, i)}
        flexible.append(
            flexible_balance(layout, geometry, paths, local, reach, params[f"{name}.width_mm"], i)
        )
    return flexible


def release_capacity_Nmm_per_N(layout, params, statics, fds_share) -> list:
    """Per joint, the largest tendon moment per newton of actuator tension once the actuator lets go,
    N mm/N: every corner's tension ratio at its release bound, T_after = T_before exp(+mu phi), so
    the segment spanning the joint carries the actuator's tension times exp(+mu Phi), Phi the turn
    of the path up to it. Released from a state, the finger holds that state while this capacity
    times the tension still meets every joint's spring moment (:func:`release_onset_N`). None at
    a joint no tendon spans (its spring has nothing to hold: it stays at rest)."""
    weights = tendon_weights(layout, fds_share)
    out = []
    for j in range(3):
        if not any(layout.spans(t, j) for t in layout.tendons):
            out.append(None)
            continue
        total = 0.0
        for t in layout.tendons:
            if layout.spans(t, j):
                path = statics.paths[t.name]
                factors = ratio_factors([-r for r in pulling_ratios(path, layout, params)])
                total = total + weights[t.name] * factors[spanning_index(path, j)] * statics.moment_arms_mm[t.name, j]
        out.append(total)
    return out


def release_onset_N(layout, params, statics, fds_share):
    """The actuator tension below which a released finger starts to extend from this state, N (of
    the more loaded tendon, the share kept): max over joints of spring moment / release capacity.

    While the tension T is at least that, the segment tensions min(T exp(+mu Phi_k), T_k) (T_k this
    state's) meet the friction bound at every corner, keep every free joint's moment and every locked
    joint's moment at least its spring's: the state holds. Below it the joint that sets it cannot be
    held. Exact with one tendon; with two a bound from below (each tendon at its largest at once).
    """
    capacity = release_capacity_Nmm_per_N(layout, params, statics, fds_share)
    onset = 0.0
    for spring, most in zip(statics.spring_moment_Nmm, capacity, strict=True):
        if most is not None:
            onset = bk.fmax(onset, spring / most)
    return onset


def equilibrium_rows(layout, params, state, statics):
    """The equilibrium, once for both consumers: joint complementarity pairs, then per flexible
    pulley its bar balance and its complementarity pair.

    Returns ``(joint_pairs, pulley_rows)``: ``joint_pairs[j] = (gap, moment)`` with the gap to the
    limit ``theta_jm - theta_j`` (rad) and the contact moment over the stiffness ``c_j / K_j`` (rad);
    ``pulley_rows[k] = (balance, (gap, force))`` with ``dL/dtilt / (h + w/2)`` (zero in equilibrium),
    the loop's slack ``1 - rho/h`` and its force ``mu``. Every pair must satisfy gap >= 0,
    force >= 0, gap * force = 0: the simulation solves ``min(gap, force) = 0``, the optimiser
    relaxes the product.
    """
    joint_pairs = []
    for j in range(3):
        limit = params[f"limit_{JOINTS[j]}_deg"] * RAD_PER_DEG
        joint_pairs.append((limit - state[j], statics.contact_moment_Nmm[j] / stiffness_Nmm_per_rad(params, j)))
    if layout.extension_stops:  # a third entry: the gap to the hyperextension stop
        joint_pairs = [(gap, moment, state[j] - params[extension_limit_parameter(JOINTS[j])] * RAD_PER_DEG)
                       for j, (gap, moment) in enumerate(joint_pairs)]
    pulley_rows = []
    for k, i in enumerate(layout.flexible):
        name = layout.pulleys[i].name
        dL_dtilt, mu = statics.flexible[k]
        size = params[f"{name}.height_mm"] + params[f"{name}.width_mm"] / 2
        pulley_rows.append((dL_dtilt / size, (1 - state[3 + 2 * k], mu)))
    return joint_pairs, pulley_rows


def _limit_row(gap, moment, extension_gap=None):
    """Zero where a joint is in equilibrium within its limits: ``min(gap, moment)`` (free, or at
    its flexion limit with moment >= 0); with a hyperextension stop ``min(gap, max(moment,
    -extension_gap))`` (also at the stop with moment <= 0)."""
    if extension_gap is None:
        return bk.fmin(gap, moment)
    return bk.fmin(gap, bk.fmax(moment, -extension_gap))


def residual(layout, params, state, tension_N, fds_share, locked, log_ratios=None, extra_force=None):
    """Scaled equilibrium residual, one entry per state unknown; zero in equilibrium.

    Joints: ``locked_j (theta_j - theta_jm) + (1 - locked_j) min(gap_j, c_j / K_j)``, in rad, where
    ``locked`` (0 or 1 per joint) holds joints the loading has locked for good and the min is the
    limit's complementarity (a semismooth Newton picks the active branch). Flexible pulleys: the bar
    balance and ``min(mu, 1 - rho/h)``, both dimensionless (:func:`equilibrium_rows`).
    """
    st = evaluate(layout, params, state, tension_N, fds_share, log_ratios, extra_force)
    joint_pairs, pulley_rows = equilibrium_rows(layout, params, state, st)
    out = [locked[j] * (-pair[0]) + (1 - locked[j]) * _limit_row(*pair) for j, pair in enumerate(joint_pairs)]
    for balance, (gap, force) in pulley_rows:
        out += [balance, bk.fmin(force, gap)]
    out += [bk.fmin(gap, force) for gap, force in contact_pairs(st.contacts)]
    return out


def unloaded_guess(layout, params) -> list:
    """Guess of the unloaded state: neutral angles, each flexible pulley's bar on the straight line
    between the nearest stiff corners around it (its slack shape), or reaching toward it if taut.
    Numbers or CasADi symbols (``params`` by name), so that a batch computes it compiled."""
    x = [params[f"neutral_{j}_deg"] * (RAD_PER_DEG) for j in JOINTS]
    contact = [0.0] * 3 if layout.contact else []  # no push: the object is clear of the finger at rest
    if not layout.flexible:
        return x + contact
    geometry = finger_geometry(layout, params, [*x, *([0.5, 0.0] * len(layout.flexible)), *contact])
    for i in layout.flexible:
        tendon = next(t for t in layout.tendons if i in t.pulleys)
        path = tendon_path(tendon, geometry)
        at = next(n for n, p in enumerate(path) if p.pulley == i)
        fixed = [n for n, p in enumerate(path) if p.pulley not in layout.flexible]
        a = path[max(n for n in fixed if n < at)].position
        b = path[min(n for n in fixed if n > at)].position
        frame = geometry.frames[layout.pulleys[i].phalanx + 1]
        base = geometry.pulleys[i].base
        chord = bk.sub(b, a)
        foot = bk.add(a, bk.scale(chord, bk.dot(bk.sub(base, a), chord) / bk.dot(chord, chord)))
        toward = bk.sub(foot, base)
        local = (bk.dot(toward, frame.axis), bk.dot(toward, frame.palmar))
        height = params[f"{layout.pulleys[i].name}.height_mm"]
        x += [bk.clip(bk.norm(local) / height, 0.05, 1.0), bk.clip(bk.atan2(local[0], local[1]), -1.2, 1.2)]
    return x + contact
