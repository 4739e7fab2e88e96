"""The stroke-controlled loading: the actuator's stroke rises in equal steps and the tension is
what the equilibrium needs there (a position-controlled motor, a spool turned by a servo).

Each step solves the equilibrium and the stroke together, the tension unknown
(``tpsopt.solvers.functions.stroke_function``), from the last two states extrapolated; a step
that fails is halved. Where the tension-controlled path folds (a snap-through: the tension must
fall while the stroke grows) this one goes straight on; each fold is reported with where the
tension-controlled loading would jump to. Joints lock at their limits (or where two pulleys
meet across them) and stay locked, as in the tension-controlled loading; the exact lock states
and the exact states at the requested strokes are recorded.
"""

from __future__ import annotations

import numpy as np

from tpsopt.control import checkpoint
from tpsopt.design.errors import LIMITS, ConfigError, number, show
from tpsopt.names import JOINTS
from tpsopt.solvers.actuation import driven_tendon, summary_entries
from tpsopt.solvers.folds import why_stuck
from tpsopt.solvers.functions import LOCK_TOLERANCE_RAD, stroke_function, stroke_loading_function
from tpsopt.solvers.loading import (
    CONTACT_MM,
    MAX_HALVINGS,
    RESIDUAL_TOLERANCE,
    LoadingResult,
    _failed,
    finger_entry,
    object_overlap,
    plan_loading,
    state_entries,
    unloaded_state,
    with_actuation,
)


def stroke_arguments(design, stroke_mm, path: str) -> list[float]:
    """The sorted strokes (mm) of a stroke-controlled loading: ``stroke_mm`` (a number or a list,
    the last the target) or the design's ``loading.stroke_mm``, each within ``RANGES["stroke_mm"]``."""
    if stroke_mm is None:
        if not design.loading.stroke_mm:
            raise ConfigError("loading.stroke_mm", "is required for a stroke-controlled loading (control: stroke)")
        return sorted(set(design.loading.stroke_mm))
    given = list(stroke_mm) if isinstance(stroke_mm, list | tuple) else [stroke_mm]
    if not 1 <= len(given) <= LIMITS["tensions"]:
        raise ConfigError(path, f"must be a stroke or a list of 1 to {LIMITS['tensions']} strokes in mm; "
                          f"got {show(stroke_mm)}")
    return sorted({number(s, path, within="stroke_mm") for s in given})


class _StrokeRun:
    """One stroke-controlled loading: the loading's run (layout, parameters, limits, contacts) and
    the stroke equation's constants."""

    def __init__(self, plan, x0, design):
        self.run, self.layout = plan.run, plan.run.layout
        self.driven = driven_tendon(self.layout, design.loading.fds_share)
        self.fn = stroke_function(self.layout, self.driven)
        self.compliance = design.compliance_mm_per_N
        names = self.run.evaluators.output_names
        self.length_row = names.index(f"path_length_{self.driven}_mm")
        self.length0 = self.length(x0, 0.0)

    def length(self, x, tension) -> float:
        y = np.asarray(self.run.evaluators.outputs(x, self.run.p, tension, self.run.share))
        return float(y[self.length_row, 0])

    def stroke_of(self, x, tension) -> float:
        return self.length0 - self.length(x, tension) + self.compliance * tension

    def solve(self, z0, locked, stroke):
        z, r = self.fn(z0, self.run.p, self.run.share, locked, self.length0, self.compliance, stroke)
        return np.asarray(z).ravel(), float(r)


def simulate_stroke(design, stroke_mm=None, path: str = "stroke_mm") -> LoadingResult:
    """Load a design by its actuator's stroke from zero and record its equilibrium states.

    Parameters
    ----------
    design : Design
    stroke_mm : float or sequence of float, optional
        The strokes (mm) at which to report exactly; the loading ends at the largest. Default the
        design's ``loading.stroke_mm``.
    path : str
        How the caller names ``stroke_mm`` in an error (``--stroke`` on the command line).

    Returns
    -------
    LoadingResult
        ``tensions_N`` per recorded state (not in order: past a fold the tension falls), events
        ("start", "step", "lock PIP", "at"), the outputs with the actuator's columns; its summary
        has ``control: stroke``, the tension, ROF and state at each requested stroke, and ``folds``.

    Raises
    ------
    ConfigError
        A stroke out of range, or beyond what the tendon can shorten before every joint locks (with
        the greatest reachable stroke); an object that cuts into the finger at rest.
    """
    checkpoint()
    plan = plan_loading(design)  # checks the design first
    strokes = stroke_arguments(design, stroke_mm, path)
    overlap = object_overlap(plan.run.layout, design)
    if overlap:
        raise ConfigError("object", overlap)
    x0, r0 = unloaded_state(plan.run, design)
    if not r0 <= RESIDUAL_TOLERANCE:
        return _failed(design, f"no unloaded equilibrium found (residual {r0:.1e})")
    sr = _StrokeRun(plan, x0, design)
    target = strokes[-1]
    grid = target * np.arange(1, design.loading.steps + 1) / design.loading.steps
    rows, done = _unrolled(sr, x0, grid)
    rows, failure = _march(sr, rows, grid[done:], path, target)
    if not failure:
        exact, missing = _exact_states(sr, rows, strokes)
        rows += exact
        if missing:
            failure = f"no equilibrium found exactly at {', '.join(f'{s:g}' for s in missing)} mm"
    rank = {"start": 0, "step": 2, "at": 3}
    rows.sort(key=lambda r: (r[0], rank.get(r[4], 1)))
    return _result(design, sr, rows, strokes, failure)


def _unrolled(sr: _StrokeRun, x0, grid):
    """The steps in one call (``stroke_loading_function``), kept up to the first that did not
    converge, needs a push, or brings two pulleys together (the step-by-step march goes on from
    there); the exact lock states between them. Returns the rows and how many steps they hold."""
    run = sr.run
    fn = stroke_loading_function(sr.layout, sr.driven, len(grid))
    z, residuals, locks = (np.asarray(a) for a in fn(np.append(x0, 0.0), grid[None, :], run.p, run.share,
                                                     sr.length0, sr.compliance))
    good = (residuals.ravel() <= RESIDUAL_TOLERANCE) & (z[-1] >= -1e-9)
    if run.evaluators.gap_joints and len(grid):
        gaps = np.asarray(run.evaluators.gaps(z[:-1], run.p))
        for row, j in enumerate(run.evaluators.gap_joints):
            good &= (gaps[row] > CONTACT_MM) | (locks[j] > 0.5)
    done = int(np.argmin(good)) if not good.all() else len(grid)
    rows, last, lock = [(0.0, x0, 0.0, np.zeros(3), "start")], (0.0, np.append(x0, 0.0)), np.zeros(3)
    for k in range(done):
        if (locks[:, k] > lock).any():
            events = _lock_events(sr, last, z[:, k], lock, last[0], grid[k])
            rows += events
            if len({e[4] for e in events}) < int((locks[:, k] > lock).sum()):  # a lock not resolved: redo stepwise
                return rows[: len(rows) - len(events)], k
        lock = locks[:, k].copy()
        rows.append((float(grid[k]), z[:-1, k], float(z[-1, k]), lock.copy(), "step"))
        last = (float(grid[k]), z[:, k])
    return rows, done


def _march(sr: _StrokeRun, rows, strokes, path, target):
    """Rows (stroke, state, tension, locks, event) on from the last of ``rows`` through each stroke,
    step by step with halving, and a failure message or None."""
    run = sr.run
    steps = [r for r in rows if r[4] in ("start", "step")]
    lock = rows[-1][3].copy()
    history = [(r[0], np.append(r[1], r[2])) for r in steps[-2:]]  # (stroke, [x; T]), for the prediction
    for s in strokes:
        reached, ds, halvings = history[-1][0], s - history[-1][0], 0
        while reached < s - 1e-12:
            checkpoint()
            step = min(ds, s - reached)
            _reachable(sr, history[-1], lock, target, path)
            guess = _predict(history, reached + step)
            z, r = sr.solve(guess, lock, reached + step)
            if not r <= RESIDUAL_TOLERANCE:
                # a joint about to lock within the step (the stroke row turns singular once every
                # joint is at its limit): go to its exact lock state instead
                events = _lock_events(sr, history[-1], np.maximum(guess, z) if np.isfinite(z).all() else guess,
                                      lock, reached, reached + step)
                if events:
                    rows += events
                    lock = events[-1][3].copy()
                    reached = events[-1][0]
                    history.append((reached, np.append(events[-1][1], events[-1][2])))
                    continue
                halvings += 1
                if halvings > MAX_HALVINGS:
                    last = history[-1][1]
                    why = why_stuck(run, last[:-1], last[-1], lock, RESIDUAL_TOLERANCE, sr.compliance)
                    return rows, (f"no equilibrium found next to the last state beyond {reached:.4g} mm of stroke "
                                  f"(residual {r:.1e}, even with steps {2 ** MAX_HALVINGS} times smaller)"
                                  + (f": {why}" if why else ""))
                ds = step / 2
                continue
            if z[-1] < -1e-9:
                return rows, (f"past {reached:.4g} mm of stroke the tendon would have to push (tension "
                              f"{z[-1]:.3g} N): the finger moves ahead of the actuator there")
            events = _lock_events(sr, history[-1], z, lock, reached, reached + step)
            rows += events
            lock = events[-1][3].copy() if events else lock
            lock = np.maximum(lock, (z[:3] >= run.limits_rad - LOCK_TOLERANCE_RAD).astype(float))
            lock = _contact_lock(sr, z, lock, reached + step, rows)
            reached = reached + step
            history.append((reached, z))
        rows.append((s, history[-1][1][:-1], float(history[-1][1][-1]), lock.copy(), "step"))
    return rows, None


def _predict(history, stroke):
    """[x; T] at ``stroke`` extrapolated from the last two accepted states (the last alone at first)."""
    if len(history) < 2:
        return history[-1][1]
    (s1, z1), (s2, z2) = history[-2], history[-1]
    return z2 + (z2 - z1) * (stroke - s2) / (s2 - s1)


def _reachable(sr: _StrokeRun, last, lock, target, path) -> None:
    """With every joint locked and a rigid cable the stroke can grow no more: a target beyond it
    is bad input (say so, with the greatest reachable stroke)."""
    if lock.min() < 0.5 or sr.compliance > 0:
        return
    greatest = last[0]
    if target > greatest + 1e-9:
        raise ConfigError(path, f"{target:g} mm is beyond what the tendon can shorten before every joint locks: "
                          f"at most {greatest:.4g} mm for this design (its stroke at full flexion; a cable "
                          "stiffness, actuator.stiffness_N_per_mm, would let it stretch further)")


def _lock_events(sr: _StrokeRun, last, z, lock, s_prev, s_now) -> list:
    """Exact states at which joints newly at their limits in (s_prev, s_now] reached them, in order
    of stroke (the loading's lock solve for the tension there, from the last accepted state)."""
    run = sr.run
    pending = [j for j in range(3) if lock[j] < 0.5 and z[j] >= run.limits_rad[j] - LOCK_TOLERANCE_RAD]
    events, lock, start = [], lock.copy(), last[1]
    while pending:
        found = []
        for j in pending:
            span = z[j] - start[j]
            share = 0.5 if span <= 0 else min(1.0, max(0.0, (run.limits_rad[j] - start[j]) / span))
            guess = start[-1] + share * (z[-1] - start[-1])
            zl, r = run.evaluators.lock(np.append(start[:-1], guess), run.p, run.share, lock, np.eye(3)[j])
            zl = np.asarray(zl).ravel()
            if float(r) <= RESIDUAL_TOLERANCE:
                s = sr.stroke_of(zl[:-1], zl[-1])
                if s_prev - 1e-9 <= s <= s_now + 1e-9:
                    found.append((s, j, zl))
        if not found:
            break  # the step state stays exact; the lock's own state is not recorded
        s, j, zl = min(found, key=lambda f: f[0])
        lock = lock.copy()
        lock[j] = 1.0
        events.append((float(s), zl[:-1], float(zl[-1]), lock.copy(), f"lock {JOINTS[j]}"))
        pending.remove(j)
        start = zl
    return events


def _contact_lock(sr: _StrokeRun, z, lock, stroke, rows):
    """Two pulleys met across a joint that is not locked (their tendon shorter than ``CONTACT_MM``):
    the joint locks there, as in the tension-controlled loading; the state is recorded."""
    run = sr.run
    joints = run.evaluators.gap_joints
    if not joints:
        return lock
    gaps = np.asarray(run.evaluators.gaps(z[:-1], run.p)).ravel()
    for row, j in enumerate(joints):
        if gaps[row] <= CONTACT_MM and lock[j] < 0.5:
            run.lock_at_contact(z[:-1], lock, z[-1], j)
            lock = lock.copy()
            lock[j] = 1.0
            rows.append((float(stroke), z[:-1], float(z[-1]), lock.copy(), f"lock {JOINTS[j]}"))
    return lock


def _exact_states(sr: _StrokeRun, rows, strokes):
    """Equilibria exactly at the requested strokes, each from the recorded state of greatest stroke
    at most it. Returns the rows found and the strokes at which none was found."""
    out, missing = [], []
    for s in strokes:
        below = [r for r in rows if r[0] <= s + 1e-12]
        s0, x, t, lock, _ = max(below, key=lambda r: (r[0], r[4] != "step"))
        z, r = sr.solve(np.append(x, t), lock, s)
        if r <= RESIDUAL_TOLERANCE:
            out.append((s, z[:-1], float(z[-1]), lock.copy(), "at"))
        else:
            missing.append(s)
    return out, missing


def _result(design, sr: _StrokeRun, rows, strokes, failure) -> LoadingResult:
    run, layout = sr.run, sr.layout
    control = np.array([r[0] for r in rows])
    x = np.column_stack([r[1] for r in rows])
    tensions = np.array([r[2] for r in rows])
    locked = np.column_stack([r[3] for r in rows]).astype(bool)
    events = tuple(r[4] for r in rows)
    y = np.asarray(run.evaluators.outputs(x, run.p, tensions[None, :], run.share))
    names, y = with_actuation(layout, design, run.evaluators.output_names, y, control, events, x, run.p)
    if failure:
        failure = f"{failure}; the curve stops at {control.max():.4g} mm"
    result = LoadingResult(design, tensions, x, locked, events, y, names, {}, failure)
    result.summary.update(summarize_stroke(result, layout, strokes, run.contacts, control))
    return result


def stroke_key(s: float) -> str:
    return f"{s:g}"


def summarize_stroke(result: LoadingResult, layout, strokes, contacts, control) -> dict:
    """The JSON-ready summary of a stroke-controlled loading (``simulate --stroke``)."""
    design, events = result.design, result.events
    exact = {float(control[i]): i for i, e in enumerate(events) if e == "at"}
    final = exact.get(strokes[-1], len(events) - 1)
    names = result.output_names

    def value(name):
        return float(result.outputs[names.index(name), final])

    rof = result.column("rof_deg")
    at = {stroke_key(s): exact[s] for s in strokes if s in exact}
    locks = [(e.split()[1], k) for k, e in enumerate(events) if e.startswith("lock")]
    out = {
        "name": design.name,
        "control": "stroke",
        "stroke_target_mm": strokes[-1],
        "fds_share": design.loading.fds_share,
        "driven_tendon": driven_tendon(layout, design.loading.fds_share),
        "finger": finger_entry(design.finger),
        "tension_N": float(result.tensions_N[final]),
        "tensions_N": {t.name: value(f"tension_{t.name}_N") for t in layout.tendons},
        "peak_tension_N": float(result.tensions_N.max()),
        "rof_deg": {key: float(rof[k]) for key, k in at.items()},
        "tension_at_stroke_N": {key: float(result.tensions_N[k]) for key, k in at.items()},
        "lock_stroke_mm": {j: float(control[k]) for j, k in locks},
        "lock_tension_N": {j: float(result.tensions_N[k]) for j, k in locks},
        "folds": folds(control, result.tensions_N, rof, events),
        **state_entries(result, layout, value, contacts),
        **summary_entries(result, layout, final, {}),
    }
    return out


def folds(stroke, tension, rof, events) -> list[dict]:
    """Where the tension-controlled path folds: each local peak of the tension along the stroke
    (not at a lock, where the tension rises on), refined by the parabola through its neighbours,
    with the stroke and ROF the tension-controlled loading would jump to (the first later state
    that needs more tension; None if none does)."""
    out = []
    steps = [k for k, e in enumerate(events) if e in ("step", "start")]
    for a, k, b in zip(steps[:-2], steps[1:-1], steps[2:], strict=True):
        if not (tension[k] > tension[a] and tension[k] >= tension[b]):
            continue
        if any(str(events[i]).startswith("lock") for i in range(a, b + 1)):
            continue
        s3, t3 = stroke[[a, k, b]], tension[[a, k, b]]
        c2, c1, c0 = np.polyfit(s3, t3, 2)
        s_peak = float(-c1 / (2 * c2)) if c2 < 0 else float(stroke[k])
        t_peak = float(np.polyval([c2, c1, c0], s_peak)) if c2 < 0 else float(tension[k])
        jump = _jump(stroke, tension, rof, b, t_peak)
        out.append({"tension_N": t_peak, "stroke_mm": s_peak, "rof_deg": float(rof[k]),
                    "jumps_to_stroke_mm": jump[0], "jumps_to_rof_deg": jump[1]})
    return out


def _jump(stroke, tension, rof, start: int, t_peak: float) -> tuple:
    """(stroke mm, ROF deg) where the path first needs ``t_peak`` again after ``start``, linearly
    between the states around it: where a tension-controlled loading lands; (None, None) if never."""
    later = [i for i in range(start, len(stroke)) if tension[i] >= t_peak]
    if not later:
        return None, None
    i = later[0]
    f = (t_peak - tension[i - 1]) / (tension[i] - tension[i - 1]) if tension[i] != tension[i - 1] else 1.0
    return float(stroke[i - 1] + f * (stroke[i] - stroke[i - 1])), float(rof[i - 1] + f * (rof[i] - rof[i - 1]))
