"""Releasing a tendon with friction: from the end of a loading, the actuator tension falls back
to zero in steps, and at each corner of the path the tendon sticks or slides back.

Unknowns of a step: the state (joint angles, flexible pulleys) and each corner's log tension
ratio rho. Equations: the equilibrium of ``tpsopt.model.statics.residual`` with the segment
tensions exp(sum of rho) times the actuator's (every joint free to leave its limit), and at each
corner the friction law ``tpsopt.model.friction.slip_rows`` against the previous step's path:
rho = +mu phi where the tendon slid back (distally) through the corner, -mu phi where it slid
on (proximally), anything between where it stuck. A semismooth Newton with exact CasADi
Jacobians solves each step from the last. The loading's end is the start: rho = -mu phi.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import casadi as ca
import numpy as np

from tpsopt.model.friction import pulling_ratios, slip_rows
from tpsopt.model.geometry import finger_geometry
from tpsopt.model.statics import RAD_PER_DEG, residual
from tpsopt.model.tendon import path_length, tendon_path
from tpsopt.solvers.compiled import Symbols
from tpsopt.solvers.inputs import layout_of, parameter_vector, parameters_of

NEWTON_TOL = 1e-10
MAX_ITERATIONS = 60
MAX_HALVINGS = 8


def corners(tendon) -> int:
    """Corners of a tendon's path with a tension ratio: the ground pulley and each pulley's Q and S."""
    return 1 + 2 * len(tendon.pulleys)


@lru_cache(maxsize=64)
def release_function(layout) -> ca.Function:
    """(F, dF/dz) of one release step, z = (state, rho per tendon and corner), given the previous
    state, the parameters, the actuator tension and the FDS share."""
    s = Symbols(layout)
    previous = ca.SX.sym("x_previous", layout.state_size)
    rho = {t.name: ca.SX.sym(f"rho_{t.name}", corners(t)) for t in layout.tendons}
    ratios = {name: [r[k] for k in range(r.shape[0])] for name, r in rho.items()}
    rows = residual(layout, s.params, s.state, s.tension, s.share, [0.0, 0.0, 0.0], ratios)
    now = finger_geometry(layout, s.params, s.state)
    before = finger_geometry(layout, s.params, [previous[i] for i in range(layout.state_size)])
    for t in layout.tendons:
        rows += slip_rows(tendon_path(t, now), tendon_path(t, before), ratios[t.name], layout, s.params)
    z = ca.vertcat(s.x, *rho.values())
    f = ca.vertcat(*rows)
    return ca.Function("release_step", [z, previous, s.p, s.tension, s.share], [f, ca.jacobian(f, z)])


@dataclass
class ReleaseResult:
    """The release branch: actuator tensions (N, falling), states, ROF (deg), the tension at the
    insertion (N), and the hysteresis against the loading."""

    tensions_N: np.ndarray
    states: np.ndarray
    rof_deg: np.ndarray
    insertion_tension_N: np.ndarray
    summary: dict = field(default_factory=dict)
    failure: str | None = None


def loading_ratios(layout, params, state) -> dict:
    """Each corner's log tension ratio at the end of a loading (sliding on): -mu phi."""
    geometry = finger_geometry(layout, params, state)
    return {t.name: pulling_ratios(tendon_path(t, geometry), layout, params) for t in layout.tendons}


def _norm(fn, z, previous, p, tension, share) -> float:
    f = np.asarray(fn(z, previous, p, tension, share)[0]).ravel()
    return float(np.abs(f).max()) if np.isfinite(f).all() else np.inf


def _newton(fn, z, previous, p, tension, share):
    """Semismooth Newton with backtracking on the residual's max-norm; (z, residual) with an
    infinite residual where it fails."""
    for _ in range(MAX_ITERATIONS):
        f, jac = (np.asarray(a) for a in fn(z, previous, p, tension, share))
        f = f.ravel()
        norm = float(np.abs(f).max()) if np.isfinite(f).all() else np.inf
        if norm <= NEWTON_TOL:
            return z, norm
        try:  # least squares: where a corner sticks at a locked joint its ratio is undetermined, and
            # the minimum-norm step leaves it where it was
            dz = np.linalg.lstsq(jac, -f, rcond=1e-12)[0]
        except np.linalg.LinAlgError:
            return z, np.inf
        if not np.isfinite(dz).all():
            return z, np.inf
        alpha = 1.0
        while alpha > 1e-4 and not _norm(fn, z + alpha * dz, previous, p, tension, share) < norm:
            alpha /= 2
        if alpha <= 1e-4:
            return z, norm
        z = z + alpha * dz
    return z, _norm(fn, z, previous, p, tension, share)


def release(loading, steps: int | None = None) -> ReleaseResult:
    """Release a loading's tendon from its final tension back to zero.

    Parameters
    ----------
    loading : LoadingResult
        From :func:`tpsopt.simulate`, converged; its design's friction decides the hysteresis
        (without friction the release retraces the loading).
    steps : int, optional
        Equal tension decrements (default the design's ``loading.steps``).

    Returns
    -------
    ReleaseResult
        The branch and ``summary``: ``hysteresis_deg`` (largest release - loading ROF at equal
        tension), ``extends_below_N`` (the actuator tension at which the finger starts to extend
        again), ``residual_flexion_deg`` (the ROF at zero tension).
    """
    design = loading.design
    layout = layout_of(design)
    p, params = parameter_vector(design, layout), parameters_of(design)
    top = float(loading.tensions_N.max())
    x = np.asarray(loading.state_at(top), dtype=float)
    ratios = loading_ratios(layout, params, x)
    z = np.concatenate([x, *[np.asarray(ratios[t.name], dtype=float) for t in layout.tendons]])
    fn = release_function(layout)
    steps = steps or design.loading.steps
    tensions, states, rho_rows = [top], [x.copy()], [z[layout.state_size:].copy()]
    share, failure = design.loading.fds_share, None
    for target in top * (1 - np.arange(1, steps + 1) / steps):
        z_new, norm = _step(fn, z, p, tensions[-1], float(target), share)
        if not norm <= NEWTON_TOL:
            failure = f"no equilibrium of the release found below {tensions[-1]:.4g} N (residual {norm:.1e})"
            break
        z = z_new
        tensions.append(float(target))
        states.append(z[: layout.state_size].copy())
        rho_rows.append(z[layout.state_size:].copy())
    result = _result(layout, params, np.array(tensions), np.array(states), rho_rows, failure)
    result.summary = hysteresis(loading, result)
    return result


def _step(fn, z, p, start, target, share):
    """One release step, cut in halves (up to ``MAX_HALVINGS``) where Newton does not converge."""
    norm = np.inf
    for halving in range(MAX_HALVINGS + 1):
        pieces = 2**halving
        trial, ok, norm = z.copy(), True, 0.0
        for k in range(1, pieces + 1):
            tension = start + (target - start) * k / pieces
            previous = trial[: fn.size1_in(1)].copy()
            trial, norm = _newton(fn, trial, previous, p, tension, share)
            if not norm <= NEWTON_TOL:
                ok = False
                break
        if ok:
            return trial, norm
    return z, norm


def _result(layout, params, tensions, states, rho_rows, failure) -> ReleaseResult:
    rof = states[:, :3].sum(axis=1) / RAD_PER_DEG
    tendon = layout.tendons[0]
    n = corners(tendon)
    insertion = np.array([t * np.exp(np.sum(r[:n])) for t, r in zip(tensions, rho_rows, strict=True)])
    return ReleaseResult(tensions, states, rof, insertion, failure=failure)


def hysteresis(loading, release_result: ReleaseResult) -> dict:
    """Release against loading: the largest ROF difference at equal tension (deg), the tension
    below which the finger extends again (N), the ROF left at zero tension (deg)."""
    curve = loading.curve
    rows = curve[curve["event"] != "at"].sort_values("tension_N")
    on_loading = np.interp(release_result.tensions_N, rows["tension_N"].to_numpy(), rows["rof_deg"].to_numpy())
    difference = release_result.rof_deg - on_loading
    moving = np.nonzero(release_result.rof_deg < release_result.rof_deg[0] - 1e-6)[0]
    extends = float(release_result.tensions_N[moving[0] - 1]) if len(moving) else None
    return {"hysteresis_deg": float(difference.max()),
            "extends_below_N": extends,
            "residual_flexion_deg": float(release_result.rof_deg[-1]) if release_result.failure is None else None,
            "release_failure": release_result.failure}


def actuator_work_Nmm(design, tensions, states) -> np.ndarray:
    """Work done by the actuator along a sequence of states (trapezoid rule), N mm: the integral
    of T d(-L), L the tendon's path length (pulling it in shortens the path)."""
    layout, params = layout_of(design), parameters_of(design)
    t = layout.tendons[0]
    lengths = np.array([float(path_length(tendon_path(t, finger_geometry(layout, params, x)))) for x in states])
    steps = -(lengths[1:] - lengths[:-1]) * (tensions[1:] + tensions[:-1]) / 2
    return np.concatenate([[0.0], np.cumsum(steps)])


def elastic_energy_Nmm(design, states) -> np.ndarray:
    """Energy stored in the joints' springs, N mm: sum of K (theta - theta0)^2 / 2."""
    k = np.array(design.finger.stiffness_Nmm_per_deg) / RAD_PER_DEG
    neutral = np.radians(design.finger.neutral_deg)
    return 0.5 * ((states[:, :3] - neutral) ** 2 * k).sum(axis=1)
