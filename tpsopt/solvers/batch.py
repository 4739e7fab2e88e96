"""Many designs in one call: :func:`evaluate` returns a table of loading summaries.

Designs are grouped by layout (and step count). For each group the unloaded guess, its Newton
solve and the whole incremental loading run as CasADi functions mapped over the designs, one
call each, compiled to machine code where it pays (``compiled_function``: generated C, built
with the system's C compiler and cached on disk); the rest of each loading (unconverged steps,
lock tensions, the exact states at the requested tensions, the outputs) is the very code of
``simulate``, so a batch gives the numbers a single ``simulate`` gives.
"""

from __future__ import annotations

import math

import numpy as np

from tpsopt.control import checkpoint
from tpsopt.names import JOINTS
from tpsopt.solvers.compiled import evaluators
from tpsopt.solvers.loading import (
    CONTACT_MM,
    RESIDUAL_TOLERANCE,
    finish_loading,
    plan_loading,
    settle,
    tension_key,
    unloaded_state,
)


def evaluate(designs, tension_N: float | None = None, at=(), compile_code: bool | None = None):
    """Load many designs from zero and tabulate their summaries, one row per design.

    Parameters
    ----------
    designs : sequence of Design
        Any layouts; grouped by layout internally.
    tension_N : float, optional
        Final tension, N, for every design (default each design's ``loading.tension_N``).
    at : sequence of float
        Further tensions (N) at which to report the ROF exactly.
    compile_code : bool, optional
        Compile the mapped functions to machine code (cached on disk); default: for groups of
        more than ``COMPILE_FROM`` designs.

    Returns
    -------
    pandas.DataFrame
        ``converged``, ``failure``, ``rof_{T}_deg`` per requested tension, ``lock_{joint}_N``,
        ``theta_{joint}_deg``, ``bowstringing_{joint}_mm``, ``bowstringing_mm`` and its joint,
        ``stress_{pulley}_MPa``, ``pulley_stress_MPa`` and its pulley, in the order of ``designs``.
    """
    import pandas as pd

    plans = [plan_loading(d, tension_N, at) for d in designs]
    groups = {}
    for k, plan in enumerate(plans):
        groups.setdefault((plan.run.layout, len(plan.tensions)), []).append(k)
    rows = [None] * len(plans)
    for (layout, steps), members in groups.items():
        compile_code_here = len(members) > COMPILE_FROM if compile_code is None else compile_code
        for k, row in zip(members, _evaluate_group([plans[k] for k in members], layout, steps, compile_code_here),
                          strict=True):
            rows[k] = row
    return pd.DataFrame(rows)


COMPILE_FROM = 200


def _evaluate_group(plans, layout, steps, compile_code):
    fns = evaluators(layout, compile_code)
    guess, newton, loading = fns.guess, fns.newton, fns.loading(steps)
    for plan in plans:  # the rest of each loading calls the same (compiled or not) functions
        plan.run.evaluators = fns
    n = len(plans)
    p = np.column_stack([plan.run.p for plan in plans])
    share = np.array([[plan.run.share for plan in plans]])
    x0, r0 = (np.asarray(a) for a in _map(newton, n)(_map(guess, n)(p), p, np.zeros((1, n)), share, np.zeros((3, n))))
    tensions = np.hstack([plan.tensions[None, :] for plan in plans])
    states, residuals, locks, gaps = (np.asarray(a) for a in _map(loading, n)(x0, tensions, p, share))
    residuals = residuals.ravel()
    fast = _finish_together(plans, fns, steps, x0, r0, states, locks, residuals, gaps, p, share)
    rows = []
    for i, plan in enumerate(plans):
        checkpoint()
        if fast[i] is not None:
            rows.append(_row(plan, fast[i], fast[i].failure))
            continue
        block = slice(i * steps, (i + 1) * steps)
        x_start, r_start = x0[:, i], float(r0[0, i])
        if r_start > RESIDUAL_TOLERANCE:  # the batch's plain Newton did not do: simulate's own way
            x_start, r_start = unloaded_state(plan.run, plan.design)
        if r_start > RESIDUAL_TOLERANCE or not math.isfinite(r_start):
            rows.append(_row(plan, None, f"no unloaded equilibrium found (residual {r_start:.1e})"))
            continue
        loaded = (states[:, block], locks[:, block], residuals[block]) if float(r0[0, i]) <= RESIDUAL_TOLERANCE \
            else None
        result = finish_loading(plan, x_start, settle(plan.run, x_start, plan.tensions, loaded), steps_recorded=False)
        rows.append(_row(plan, result, result.failure))
    return rows


_MAPS: dict = {}


def _map(fn, n: int):
    """``fn.map(n)``, kept: building a map of thousands is not free, and chunks repeat sizes."""
    key = (id(fn), n)
    if key not in _MAPS:
        if len(_MAPS) > 256:
            _MAPS.clear()
        _MAPS[key] = (fn, fn.map(n))
    return _MAPS[key][1]


def _mapped(fn, *columns):
    """``fn`` on many argument sets at once: each argument a list of columns (one per set)."""
    if not columns[0]:
        return []
    args = [np.column_stack(c) if np.ndim(c[0]) else np.array([c]) for c in columns]
    out = _map(fn, len(columns[0]))(*args)
    return [np.asarray(o) for o in (out if isinstance(out, tuple | list) else [out])]


def _finish_together(plans, fns, steps, x0, r0, states, locks, residuals, gaps, p, share):
    """What ``finish_loading`` does, for all designs of a group at once: their lock tensions,
    exact states and outputs each in one mapped call, by the same rules as ``simulate``. A design
    that needs anything else (a step to re-solve, pulleys that meet, two joints locking in one
    step, an exact state Newton alone does not find, a non-finite output) gets None: it takes
    ``simulate``'s own path."""
    n = len(plans)
    ok = _plainly_loaded(fns, steps, n, r0, residuals, locks, gaps)
    blocks = {i: (states[:, i * steps:(i + 1) * steps], locks[:, i * steps:(i + 1) * steps]) for i in range(n) if ok[i]}
    events = _lock_events_together(plans, fns, blocks, ok, x0, p, share)
    rows = {i: [(0.0, x0[:, i], np.zeros(3), "start"), *events.get(i, [])] for i in blocks if ok[i]}
    exact = [(i, t, *_exact_start(plans[i].tensions, *blocks[i], rows[i], events.get(i, []), t))
             for i in rows for t in sorted({*plans[i].at, plans[i].target})]
    solved = _mapped(fns.newton, [e[2] for e in exact], [p[:, e[0]] for e in exact], [e[1] for e in exact],
                     [share[0, e[0]] for e in exact], [e[3] for e in exact])
    for m, (i, t, _, lock) in enumerate(exact):
        x_t, r = solved[0][:, m], float(solved[1].ravel()[m])
        if r > RESIDUAL_TOLERANCE:
            ok[i] = False
        elif ok[i]:
            rows[i].append((t, x_t, plans[i].run.newly_locked(x_t, lock), "at"))
    return _outputs_together(plans, fns, rows, ok, p, share)


def _plainly_loaded(fns, steps, n, r0, residuals, locks, gaps) -> list[bool]:
    """Designs whose unloaded state and every step converged and whose pulleys met nowhere."""
    ok = [float(r0[0, i]) <= RESIDUAL_TOLERANCE and
          not (residuals[i * steps:(i + 1) * steps] > RESIDUAL_TOLERANCE).any() for i in range(n)]
    if fns.gap_joints:  # the loading computed the gaps at every step
        for i in range(n):
            block = slice(i * steps, (i + 1) * steps)
            met = (gaps[:, block] <= CONTACT_MM) & (locks[list(fns.gap_joints), block] < 0.5)
            ok[i] = ok[i] and not met.any()
    return ok


def _exact_start(tensions, S, L, rows, events, t):
    """(state, locks) from which ``simulate`` solves the exact state at ``t``: the recorded state of
    highest tension at most t (the unloaded state, the last step, a lock event), a non-step first."""
    k = int(np.searchsorted(tensions, t + 1e-12, side="right")) - 1
    candidates = [rows[0]] + ([(tensions[k], S[:, k], L[:, k], "step")] if k >= 0 else []) + \
        [e for e in events if e[0] <= t + 1e-12]
    _, x, lock, _ = max(candidates, key=lambda r: (r[0], r[3] != "step"))
    return x, lock


def _lock_events_together(plans, fns, blocks, ok, x0, p, share) -> dict:
    """The exact lock states of every design's lock events, in one mapped call of the lock solve:
    {design: [(tension, state, locks, "lock PIP"), ...]}."""
    requests = []  # (design, joint, z0, locks before, which, t_start, t_now)
    for i, (S, L) in blocks.items():
        run, tensions = plans[i].run, plans[i].tensions
        before = np.hstack([np.zeros((3, 1)), L[:, :-1]])
        for k in np.flatnonzero((before < L).any(axis=0)):
            pending = np.flatnonzero(L[:, k] > before[:, k])
            if len(pending) > 1:  # two joints in one step: their order matters; simulate's own way
                ok[i] = False
                break
            j = int(pending[0])
            x_start = x0[:, i] if k == 0 else S[:, k - 1]
            t_start, t_now = (tensions[k - 1] if k else 0.0), tensions[k]
            guess = t_start + (t_now - t_start) * 0.5 if run.limits_rad[j] - x_start[j] > 0 else t_start
            requests.append((i, j, np.append(x_start, guess), before[:, k], np.eye(3)[j], t_start, t_now))
    solved = _mapped(fns.lock, [r[2] for r in requests], [p[:, r[0]] for r in requests],
                     [share[0, r[0]] for r in requests], [r[3] for r in requests], [r[4] for r in requests])
    events = {}
    for m, (i, j, _, lock_before, _, t_start, t_now) in enumerate(requests):
        z, r = solved[0][:, m], float(solved[1].ravel()[m])
        if ok[i] and r <= RESIDUAL_TOLERANCE and t_start - 1e-9 <= z[-1] <= t_now + 1e-9:
            lock = lock_before.copy()
            lock[j] = 1.0
            events.setdefault(i, []).append((float(z[-1]), z[:-1], lock, f"lock {JOINTS[j]}"))
    return events


def _outputs_together(plans, fns, rows, ok, p, share):
    """Every kept row's outputs in one mapped call; each design's result and summary."""
    from tpsopt.solvers.loading import LoadingResult, summarize

    rank = {"start": 0, "step": 2, "at": 3}
    kept = {i: sorted(design_rows, key=lambda r: (r[0], rank.get(r[3], 1))) for i, design_rows in rows.items() if ok[i]}
    columns = [(i, r) for i, design_rows in kept.items() for r in design_rows]
    y = _mapped(fns.outputs, [r[1] for _, r in columns], [p[:, i] for i, _ in columns], [r[0] for _, r in columns],
                [share[0, i] for i, _ in columns])
    results, start = [None] * len(plans), 0
    for i, design_rows in kept.items():
        block = y[0][:, start:start + len(design_rows)]
        start += len(design_rows)
        if not np.isfinite(block).all():
            continue
        plan = plans[i]
        result = LoadingResult(plan.design, np.array([r[0] for r in design_rows]),
                               np.column_stack([r[1] for r in design_rows]),
                               np.column_stack([r[2] for r in design_rows]).astype(bool),
                               tuple(r[3] for r in design_rows), block, fns.output_names, {}, None)
        result.summary.update(summarize(result, plan.run.layout, plan.target, plan.at, {}))
        results[i] = result
    return results


def _row(plan, result, failure) -> dict:
    """One table row: a design's summary flattened into columns with units in their names."""
    row = {"name": plan.design.name, "converged": failure is None, "failure": failure}
    if result is None or not len(result.tensions_N):
        return row
    s = result.summary
    row.update({f"rof_{tension_key(t)}_deg": s["rof_deg"].get(tension_key(t), math.nan) for t in plan.at})
    row.update({f"lock_{j}_N": s["lock_tension_N"].get(j, math.nan) for j in JOINTS})
    row.update({f"theta_{j}_deg": v for j, v in s["theta_deg"].items()})
    row.update({f"bowstringing_{j}_mm": v for j, v in s["bowstringing_by_joint_mm"].items()})
    row.update(bowstringing_mm=s["bowstringing_mm"], bowstringing_joint=s["bowstringing_joint"])
    row.update({f"stress_{name}_MPa": v for name, v in s["stress_by_pulley_MPa"].items()})
    row.update(pulley_stress_MPa=s["pulley_stress_MPa"], pulley_stress_at=s["pulley_stress_at"])
    return row
