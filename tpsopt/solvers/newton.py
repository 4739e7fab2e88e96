"""Newton's method and two ways along a tension, shared by the solvers that step a state with it
(the release, the held pinch, the loading's ROF levels): a step cut in halves until it converges,
and a bisection of the tension at which something happens.

Numbers only (numpy); the residuals and Jacobians come from CasADi functions of the model.
"""

from __future__ import annotations

import math

import numpy as np

SMALLEST_STEP = 1e-4  # of a Newton step, in the backtracking


def max_norm(f) -> float:
    """The largest |f_i|; infinite where any f_i is not finite."""
    f = np.asarray(f, dtype=float).ravel()
    return float(np.abs(f).max()) if np.isfinite(f).all() else np.inf


def newton(fn, z, tol: float, iterations: int, least_squares: bool = False):
    """Semismooth Newton with backtracking on the residual's max-norm.

    Parameters
    ----------
    fn : callable
        ``fn(z) -> (f, J)``.
    least_squares : bool
        Minimum-norm steps (``lstsq``) where unknowns may be undetermined (a release's sticking
        corners); else ``solve``.

    Returns
    -------
    (z, norm)
        ``norm`` infinite where a step fails; compare it with ``tol``.
    """
    values = fn(z)
    for _ in range(iterations):
        f, jac = (np.asarray(a, dtype=float) for a in values)
        f = f.ravel()
        norm = max_norm(f)
        if norm <= tol:
            return z, norm
        try:
            dz = np.linalg.lstsq(jac, -f, rcond=1e-12)[0] if least_squares else np.linalg.solve(jac, -f)
        except np.linalg.LinAlgError:
            return z, np.inf
        if not np.isfinite(dz).all():
            return z, np.inf
        alpha = 1.0
        while alpha > SMALLEST_STEP:
            trial = fn(z + alpha * dz)  # accepted, its (f, J) are the next iteration's
            if max_norm(trial[0]) < norm:
                break
            alpha /= 2
        if alpha <= SMALLEST_STEP:
            return z, norm
        z, values = z + alpha * dz, trial
    return z, max_norm(values[0])


def in_halves(solve_at, z, start: float, target: float, tol: float, halvings: int = 8):
    """From ``z`` at tension ``start`` to ``target``: ``solve_at(z, tension) -> (z, norm)`` once,
    or in 2, 4, ... equal pieces (up to ``2**halvings``) where a piece does not converge (a joint
    reaching or leaving its limit within the step). Returns (z, norm); z unchanged where it fails."""
    norm = np.inf
    for halving in range(halvings + 1):
        pieces, trial = 2**halving, z
        for k in range(1, pieces + 1):
            trial, norm = solve_at(trial, start + (target - start) * k / pieces)
            if not norm <= tol:
                break
        if norm <= tol:
            return trial, norm
    return z, norm


def bisect(solve_between, z, before: float, after: float, crossed, tol: float, relative: float = 1e-9,
           failure_crosses: bool = False):
    """The tension between ``before`` (state ``z``, ``crossed`` false) and ``after`` (true) at
    which ``crossed(state)`` turns true, to ``relative`` of it; each trial solved from the last
    state before, ``solve_between(z, its tension, the trial's) -> (z, norm)``. Where a trial does
    not converge the bisection stops there, or with ``failure_crosses`` counts it as crossed.
    Returns (before, its state, after)."""
    while abs(after - before) > relative * max(abs(before), abs(after), 1.0):
        middle = (before + after) / 2
        z_mid, norm = solve_between(z, before, middle)
        if not norm <= tol and not failure_crosses:
            break
        if not norm <= tol or crossed(z_mid):
            after = middle
        else:
            before, z = middle, z_mid
    return before, z, after


def brent(f, a: float, b: float, xtol: float, rtol: float, maxiter: int = 100) -> float:
    """A zero of f in [a, b] (f(a), f(b) of opposite signs) by Brent's method (Brent, *Algorithms
    for Minimization without Derivatives*, 1973, ch. 4): inverse quadratic interpolation or the
    secant where it gains, halving where it does not; the same steps as ``scipy.optimize.brentq``
    (tested trial for trial), here so that a loading does not import ``scipy.optimize`` (a third of
    a second of a command's start-up). Within ``xtol + rtol |x|`` of the zero; ValueError where
    the signs do not differ, RuntimeError after ``maxiter`` trials."""
    x_pre, x_cur = a, b
    f_pre, f_cur = f(x_pre), f(x_cur)
    if f_pre == 0:
        return x_pre
    if f_cur == 0:
        return x_cur
    if math.copysign(1.0, f_pre) == math.copysign(1.0, f_cur):
        raise ValueError("f(a) and f(b) must have different signs")
    x_blk = f_blk = s_pre = s_cur = 0.0
    for _ in range(maxiter):
        if f_pre != 0 and f_cur != 0 and math.copysign(1.0, f_pre) != math.copysign(1.0, f_cur):
            x_blk, f_blk = x_pre, f_pre  # the zero lies between x_cur and x_blk
            s_pre = s_cur = x_cur - x_pre
        if abs(f_blk) < abs(f_cur):
            x_pre, x_cur, x_blk = x_cur, x_blk, x_cur
            f_pre, f_cur, f_blk = f_cur, f_blk, f_cur
        delta = (xtol + rtol * abs(x_cur)) / 2
        s_bis = (x_blk - x_cur) / 2
        if f_cur == 0 or abs(s_bis) < delta:
            return x_cur
        s_pre, s_cur = _brent_step(x_pre, x_cur, x_blk, f_pre, f_cur, f_blk, s_pre, s_bis, delta, s_cur)
        x_pre, f_pre = x_cur, f_cur
        x_cur += s_cur if abs(s_cur) > delta else (delta if s_bis > 0 else -delta)
        f_cur = f(x_cur)
    raise RuntimeError(f"no zero within {maxiter} trials")


def _brent_step(x_pre, x_cur, x_blk, f_pre, f_cur, f_blk, s_pre, s_bis, delta, s_cur):
    """The next (previous step, step) of :func:`brent`: an interpolation if it is short enough,
    else a halving."""
    if abs(s_pre) > delta and abs(f_cur) < abs(f_pre):
        if x_pre == x_blk:  # the secant
            trial = -f_cur * (x_cur - x_pre) / (f_cur - f_pre)
        else:  # inverse quadratic interpolation
            d_pre = (f_pre - f_cur) / (x_pre - x_cur)
            d_blk = (f_blk - f_cur) / (x_blk - x_cur)
            trial = -f_cur * (f_blk * d_blk - f_pre * d_pre) / (d_blk * d_pre * (f_blk - f_pre))
        if 2 * abs(trial) < min(abs(s_pre), 3 * abs(s_bis) - delta):
            return s_cur, trial
    return s_bis, s_bis


def crossing(solve_at, z, before: float, after: float, measure, tol: float, relative: float = 1e-9):
    """Where ``measure(state)``, positive at ``before`` (state ``z``) and at most zero at ``after``,
    reaches zero (a ROF level, or a gap closing, past which the measure is the push: another
    function), by Brent's method (:func:`brent`: interpolation where it gains, halving where it
    does not, as at a kink; about 8 trials where bisection takes 30); each trial solved from the
    nearest state before it, ``solve_at(z, t) -> (z, norm)``. Returns (t, its
    state) to ``relative`` of t (t where the measure is at most zero), or None where a trial does
    not converge."""
    below, crossed = [(before, z)], []

    class Failed(Exception):
        pass

    def f(t):
        start = max((b for b in below if b[0] <= t), key=lambda b: b[0])[1]
        zt, norm = solve_at(start, t)
        if not norm <= tol:
            raise Failed
        value = measure(zt)
        (below if value > 0 else crossed).append((t, zt))
        return value

    try:
        if not f(after) <= 0:
            return None
        brent(f, before, after, xtol=relative * max(abs(before), abs(after), 1.0), rtol=1e-15)
    except (Failed, ValueError, RuntimeError):
        return None
    return min(crossed, key=lambda c: c[0])  # the first trial past the zero: within ``relative`` of it
