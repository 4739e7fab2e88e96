"""A hand's loading: every finger's equilibrium coupled through the actuators' routings.

The load rises in ``steps`` equal fractions lambda of the actuators' targets (every actuator's
tension, or stroke, lambda times its final one). By tension each finger's tendons carry fixed
multiples of lambda, so each finger is the single-finger loading (``tpsopt.solvers.loading``: its
joint locking, pulley contacts and object contact) at its own tension, step for step. By stroke
the actuators' tensions are unknowns and every finger's equilibrium and every actuator's stroke
are solved together (``tpsopt.solvers.functions.hand_function``) by Newton with the exact
Jacobian (the unrolled iterations in one call, ``hand_newton_function``), step by step with
halving; a joint that reaches its limit locks there (bisected in lambda to 1e-9 of it) and stays
locked, as two pulleys that meet across a joint lock it.

Where each finger, and its fingertip, first touches the object is found to 1e-9 of lambda on the
same equations (``tpsopt.solvers.hand_summary.touch_events``), with the actuators' strokes there.
The object is held by its support: what the fingers push on it and the support's reaction are
reported.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from tpsopt.control import checkpoint
from tpsopt.design.errors import ConfigError
from tpsopt.design.hand import Hand
from tpsopt.model.contact import PHALANX_COUNT
from tpsopt.names import JOINTS, PHALANGES
from tpsopt.settings import current as run_settings
from tpsopt.solvers.functions import (
    LOCK_TOLERANCE_RAD,
    cache_always,
    contact_function,
    hand_function,
    hand_newton_function,
    made_all,
    start_background,
)
from tpsopt.solvers.hand_summary import TOUCH_N, actuator_columns, finger_outputs, summarize_hand
from tpsopt.solvers.loading import (
    CONTACT_MM,
    MAX_HALVINGS,
    RESIDUAL_TOLERANCE,
    object_overlap,
    plan_loading,
    replanned,
    simulate,
    unloaded_state,
)
from tpsopt.solvers.newton import bisect, newton

NEWTON_ITERATIONS = 12
NEAR_LIMIT_RAD = 1e-6  # a joint this close to its limit where the equations fail is locking there


@dataclass
class _Finger:
    """One finger's part of the hand: its single-finger design and loading plan, its slice of the
    hand's unknowns and its parameters and limits (changed where pulleys meet across a joint)."""

    name: str
    design: object
    run: object
    start: int
    base_mm: tuple

    @property
    def layout(self):
        return self.run.layout

    @property
    def stop(self) -> int:
        return self.start + self.layout.state_size


class HandRun:
    """The coupled equations of one hand: its fingers, the drives of their tendons and the
    actuators' targets (N or mm), with :meth:`solve` the equilibrium at a fraction lambda of them."""

    def __init__(self, hand: Hand):
        self.hand = hand
        self.actuators = [a.name for a in hand.actuators]
        self.fingers, start = [], 0
        for f in hand.fingers:
            design = hand.finger_design(f)
            plan = plan_loading(design)
            overlap = object_overlap(plan.run.layout, design)
            if overlap:
                raise ConfigError("object", f"{overlap.split(':')[0]} of the finger {f.name} (its base at "
                                  f"{list(f.base_mm)} mm): move the object clear of the fingers at rest")
            self.fingers.append(_Finger(f.name, design, plan.run, start, f.base_mm))
            start += plan.run.layout.state_size
        self.size = start + len(self.actuators)
        self.drives = tuple(self._drives(f) for f in self.fingers)
        self.targets = np.array([hand.targets[a] for a in self.actuators])
        self.compliance = np.array([a.compliance_mm_per_N for a in hand.actuators])
        self.length0 = np.zeros(sum(len(f.layout.tendons) for f in self.fingers))
        self.pinches = {}  # finger -> its held pinch's summary (by tension, with friction)

    @cached_property
    def _coupled(self):
        """The coupled equations and their Newton in one call (by stroke only; by tension the
        fingers are apart), compiled where the disk cache has them."""
        key = (tuple(f.layout for f in self.fingers), self.drives, len(self.actuators), self.hand.control)
        (coupled, _), (newton, _) = made_all([  # (looked up by how they are made: no serialization)
            ("hand", f"hand {key!r}", lambda: (hand_function(*key), None), cache_always),
            ("hand_newton", f"hand_newton {key!r}", lambda: (hand_newton_function(*key), None), cache_always)],
            run_settings().jit)
        start_background()
        return coupled, newton

    def _drives(self, finger: _Finger) -> tuple:
        by = {b.tendon: (self.actuators.index(a.name), b.tension_factor, b.stroke_weight)
              for a, b in self.hand.branches_of(finger.name)}
        return tuple(by.get(t.name) for t in finger.layout.tendons)

    @property
    def p(self) -> np.ndarray:
        return np.concatenate([f.run.p for f in self.fingers])

    def unloaded(self) -> np.ndarray:
        """The hand at rest: each finger's unloaded equilibrium, the actuators slack."""
        z = np.zeros(self.size)
        for f in self.fingers:
            x0, r0 = unloaded_state(f.run, f.design)
            if not r0 <= RESIDUAL_TOLERANCE:
                raise HandFailure(f"the finger {f.name}: no unloaded equilibrium found (residual {r0:.1e})")
            z[f.start: f.stop] = x0
        return self.at_rest(z)

    def at_rest(self, z) -> np.ndarray:
        """Take ``z`` as the hand at rest: the tendons' excursions start from its path lengths."""
        self.length0 = np.concatenate([self._lengths(f, z) for f in self.fingers])
        return z

    def finger_lengths0(self, f: _Finger) -> np.ndarray:
        """The finger's tendons' path lengths at rest (mm), where their excursions start."""
        start = sum(len(g.layout.tendons) for g in self.fingers[: self.fingers.index(f)])
        return self.length0[start: start + len(f.layout.tendons)]

    def _lengths(self, f: _Finger, z) -> np.ndarray:
        names = f.run.evaluators.output_names
        y = np.asarray(f.run.evaluators.outputs(z[f.start: f.stop], f.run.p, 0.0, f.run.share)).ravel()
        return np.array([y[names.index(f"path_length_{t.name}_mm")] for t in f.layout.tendons])

    def solve(self, z0, lam: float, lock) -> tuple[np.ndarray, float]:
        """The equilibrium at ``lam`` of the targets from ``z0`` (joints ``lock``ed, 3 per finger):
        the state and its residual's max-norm (infinite where a finger's state is not physical).
        By tension the fingers are apart: each is the single-finger solve at its own tension."""
        if self.hand.control == "tension":
            z, norm = np.array(z0, dtype=float), 0.0
            for i, f in enumerate(self.fingers):
                x, r = f.run.solve(z[f.start: f.stop], lam * f.design.loading.tension_N, lock[3 * i: 3 * i + 3])
                z[f.start: f.stop], norm = x, max(norm, r)
            z[self.size - len(self.actuators):] = lam * self.targets
            return z, norm
        fn, unrolled = self._coupled
        args = (self.p, lock, lam * self.targets, self.length0, self.compliance)
        z, norm = (np.asarray(a, dtype=float).ravel() for a in unrolled(z0, *args))  # in one call
        norm = float(norm.item())
        if norm <= RESIDUAL_TOLERANCE:
            return z, norm
        z, norm = newton(lambda v: fn(v, *args), np.asarray(z0, dtype=float), RESIDUAL_TOLERANCE,
                         NEWTON_ITERATIONS)  # else with backtracking, from the start
        if norm <= RESIDUAL_TOLERANCE and not self._admissible(z):
            return z, np.inf
        return z, norm

    def _admissible(self, z) -> bool:
        from tpsopt.solvers.functions import admissible_function

        return all(np.asarray(admissible_function(f.layout)(z[f.start: f.stop])).item() > 0 for f in self.fingers)

    def limits_rad(self) -> np.ndarray:
        """Every finger's joint limits in turn (rad), as its run has them (where pulleys met, that angle)."""
        return np.concatenate([f.run.limits_rad for f in self.fingers])

    def angles(self, z) -> np.ndarray:
        return np.concatenate([z[f.start: f.start + 3] for f in self.fingers])

    def newly_locked(self, z, lock) -> np.ndarray:
        return np.maximum(lock, (self.angles(z) >= self.limits_rad() - LOCK_TOLERANCE_RAD).astype(float))

    def tensions(self, z) -> np.ndarray:
        return z[self.size - len(self.actuators):]


class HandFailure(Exception):
    """The hand's loading cannot go on (the message says where and why)."""


@dataclass(frozen=True)
class HandResult:
    """A hand's loading: lambda (the fraction of the targets) at each recorded state, the hand's
    states (columns), the lock masks, the events, and per finger its outputs; ``summary`` is
    JSON-ready and ``curve`` the states as a table. ``failure`` is None when every step converged."""

    hand: Hand
    run: HandRun
    lam: np.ndarray
    states: np.ndarray
    locked: np.ndarray
    events: tuple
    outputs: dict  # finger -> {output name: array over the states}
    actuators: dict  # actuator -> {"tension_N", "stroke_mm", "work_Nmm"}: arrays
    object_forces: dict  # "force_N", "moment_Nmm" (3 x n), "grasp_force_N" (n), "contacts" (``contact_forces``)
    summary: dict
    failure: str | None = None

    @property
    def converged(self) -> bool:
        return self.failure is None

    @cached_property
    def curve(self):
        """The recorded states as a DataFrame, one column per quantity (``index.rof_deg``,
        ``motor.stroke_mm``, ``object.force_x_N``...)."""
        import pandas as pd

        data = {"load_fraction": self.lam, "event": list(self.events)}
        for a, columns in self.actuators.items():
            data.update({f"{a}.{k}": v for k, v in columns.items()})
        for f, columns in self.outputs.items():
            data.update({f"{f}.{k}": v for k, v in columns.items()})
        for k, axis in enumerate("xyz"):
            data[f"object.force_{axis}_N"] = self.object_forces["force_N"][k]
        data["object.grasp_force_N"] = self.object_forces["grasp_force_N"]
        return pd.DataFrame(data)

    def to_json(self) -> dict:
        return dict(self.summary)


def simulate_hand(hand: Hand) -> HandResult:
    """Load a hand from rest to its actuators' targets and record the coupled equilibria.

    Parameters
    ----------
    hand : Hand
        From :func:`tpsopt.design.hand.load_hand`; ``loading.control`` tension or stroke.

    Returns
    -------
    HandResult

    Raises
    ------
    ConfigError
        Where the object cuts into a finger at rest (the key ``object``).
    """
    checkpoint()
    run = HandRun(hand)
    try:
        loaded = _by_tension(run) if hand.control == "tension" else _by_stroke(run, run.unloaded())
    except HandFailure as exc:
        return _empty(hand, run, str(exc))
    return _result(run, *loaded)


def _by_tension(run: HandRun):
    """Each finger's single-finger loading at its own tension, step for step (lambda = k / steps);
    the hand at rest is their unloaded states."""
    steps = run.hand.steps
    tracks, count, failure, locking = _finger_loadings(run)
    if not count:  # a finger without an unloaded equilibrium
        raise HandFailure(failure)
    lam = np.arange(count) / steps
    states = np.zeros((run.size, count))
    locks = np.zeros((3 * len(run.fingers), count))
    for i, (f, (result, keep)) in enumerate(zip(run.fingers, tracks, strict=True)):
        states[f.start: f.stop] = result.states[:, keep[:count]]
        locks[3 * i: 3 * i + 3] = result.locked[:, keep[:count]]
        if result.summary.get("pulley_contacts"):  # pulleys met across a joint: it locked there
            again = replanned(result)
            f.run.p, f.run.limits_rad = again.p, again.limits_rad
    states[run.size - len(run.actuators):] = run.targets[:, None] * lam[None, :]
    run.at_rest(states[:, 0])
    rows = [(lam[k], states[:, k], locks[:, k], "step" if k else "start") for k in range(count)]
    rows += _lock_rows(run, lam, states, locks, locking)
    rows.sort(key=lambda r: (r[0], r[3] == "step"))
    return (np.array([r[0] for r in rows]), np.column_stack([r[1] for r in rows]),
            np.column_stack([r[2] for r in rows]), tuple(r[3] for r in rows), failure)


def _finger_loadings(run: HandRun):
    """Each finger's single-finger loading (with friction on the object, its held pinch too): the
    loadings and their step states' indices, how many steps all reached, the first failure, and
    each lock (lambda, finger, joint)."""
    count, failure, tracks, locking = run.hand.steps + 1, None, [], []
    for f in run.fingers:
        result = simulate(f.design)
        if f.design.grasped is not None and f.design.grasped.friction > 0 and not result.failure:
            from tpsopt.solvers.pinch import pinch  # the fingertip held where it touched, by friction

            run.pinches[f.name] = pinch(result).summary
        keep = [k for k, e in enumerate(result.events) if e in ("start", "step")]
        tracks.append((result, keep))
        if len(keep) < count:
            count, failure = len(keep), f"the finger {f.name}: {result.failure}"
        locking += [(t / f.design.loading.tension_N, f, joint) for joint, t in result.summary.get(
            "lock_tension_N", {}).items()]
    return tracks, count, failure, locking


def _lock_rows(run: HandRun, lam, states, locks, locking) -> list:
    """The hand at each finger's exact lock (lambda, finger, joint), from the step state below it."""
    rows, held = [], {}  # step -> the joints locked so far within it
    for at, f, joint in sorted(locking, key=lambda e: e[0]):
        k = int(np.searchsorted(lam, at, side="right")) - 1
        if k + 1 >= len(lam):
            continue
        lock = held.setdefault(k, locks[:, k].copy())
        z, norm = run.solve(states[:, k], at, lock)  # the joint still free: at its limit exactly there
        lock[3 * run.fingers.index(f) + JOINTS.index(joint)] = 1.0
        if norm <= RESIDUAL_TOLERANCE:
            rows.append((at, z, lock.copy(), f"lock {f.name} {joint}"))
    return rows


def _by_stroke(run: HandRun, z0):
    """Step by step in lambda, each step Newton on the coupled equations, halved where it fails;
    a joint that reaches its limit locks at its bisected lambda (an event)."""
    steps = run.hand.steps
    lam, states, locks, events = [0.0], [z0], [np.zeros(3 * len(run.fingers))], ["start"]
    history = [(0.0, z0)]
    lock = locks[0].copy()
    for k in range(1, steps + 1):
        target, reached, step, halvings = k / steps, history[-1][0], 1.0 / steps, 0
        while reached < target - 1e-12:
            checkpoint()
            trial_lam = min(target, reached + step)
            z, norm = run.solve(_predict(history, trial_lam, len(run.actuators)), trial_lam, lock)
            if not norm <= RESIDUAL_TOLERANCE:
                event = _lock_event(run, history[-1], lock, trial_lam, failure_crosses=True)
                if event is not None and event[2] > reached:
                    z, lock, reached, name = event
                    lam.append(reached)
                    states.append(z)
                    locks.append(lock.copy())
                    events.append(name)
                    history.append((reached, z))
                    continue
                halvings += 1
                if halvings > MAX_HALVINGS:
                    return _arrays(lam, states, locks, events, _stuck(run, history[-1], reached, norm))
                step /= 2
                continue
            if (run.tensions(z) < -1e-9).any():
                a = run.actuators[int(np.argmin(run.tensions(z)))]
                return _arrays(lam, states, locks, events,
                               f"past {reached:.4g} of the strokes the actuator {a} would have to push: the fingers "
                               "move ahead of it there")
            crossing = run.newly_locked(z, lock)
            event = _lock_event(run, history[-1], lock, trial_lam) if (crossing > lock).any() else None
            if event is not None:
                z, lock, trial_lam, name = event
                lam.append(trial_lam)
                states.append(z)
                locks.append(lock.copy())
                events.append(name)
            lock = np.maximum(lock, crossing) if event is None else lock
            lock = _pulleys_met(run, z, lock)
            reached = trial_lam
            history.append((reached, z))
        lam.append(target)
        states.append(history[-1][1])
        locks.append(lock.copy())
        events.append("step")
    return _arrays(lam, states, locks, events, None)


def _arrays(lam, states, locks, events, failure):
    return np.array(lam), np.column_stack(states), np.column_stack(locks), tuple(events), failure


# The actuators' tensions in the first step's guess, N: a finger on two actuators has its tendons'
# share T_FDS / (T_FDP + T_FDS) among its unknowns, whose derivatives vanish at zero tension.
FIRST_GUESS_N = 1e-3


def _predict(history, lam, actuators: int = 0):
    """The state at ``lam`` extrapolated from the last two accepted (the first: the unloaded state
    with the actuators' tensions at ``FIRST_GUESS_N``)."""
    if len(history) < 2:
        z = np.array(history[-1][1], dtype=float)
        if actuators:
            z[-actuators:] = np.maximum(z[-actuators:], FIRST_GUESS_N)
        return z
    (l1, z1), (l2, z2) = history[-2], history[-1]
    return z2 + (z2 - z1) * (lam - l2) / (l2 - l1) if l2 > l1 else z2


def _lock_event(run: HandRun, last, lock, after: float, failure_crosses: bool = False):
    """The first joint to reach its limit between ``last`` (lambda, state) and ``after``: bisected
    in lambda to 1e-9 of it, locked there. Returns the state, the new locks, lambda and the event,
    or None where no joint reaches its limit there (``failure_crosses``: a step that failed, which
    may be a joint about to lock that leaves the actuators nothing to move)."""
    limits, free = run.limits_rad(), lock < 0.5

    def past(z):
        return (run.angles(z)[free] >= limits[free] - LOCK_TOLERANCE_RAD).any()

    before, z, after = bisect(lambda z, _, t: run.solve(z, t, lock), last[1], last[0], after, past,
                              RESIDUAL_TOLERANCE, failure_crosses=failure_crosses)
    z_after, norm = run.solve(z, after, lock)
    crossed = norm <= RESIDUAL_TOLERANCE and past(z_after)
    gaps = np.where(free, limits - run.angles(z_after if crossed else z), np.inf)
    j = int(np.argmin(gaps))
    if not crossed and gaps[j] > NEAR_LIMIT_RAD:
        return None
    lock = lock.copy()
    lock[j] = 1.0
    at = after if crossed else before
    z_lock, norm = run.solve(z_after if crossed else z, at, lock)
    if not norm <= RESIDUAL_TOLERANCE:  # every finger now blocked: the state reached is the lock's
        z_lock = z
    return z_lock, lock, float(at), f"lock {run.fingers[j // 3].name} {JOINTS[j % 3]}"


def _pulleys_met(run: HandRun, z, lock):
    """Two pulleys met across a free joint (their tendon between them shorter than ``CONTACT_MM``):
    that joint locks at the angle reached, as in the single-finger loading."""
    for i, f in enumerate(run.fingers):
        ev = f.run.evaluators
        if not ev.gap_joints:
            continue
        gaps = np.asarray(ev.gaps(z[f.start: f.stop], f.run.p)).ravel()
        for row, j in enumerate(ev.gap_joints):
            if gaps[row] <= CONTACT_MM and lock[3 * i + j] < 0.5:
                f.run.lock_at_contact(z[f.start: f.stop], lock[3 * i: 3 * i + 3], 0.0, j)
                lock = lock.copy()
                lock[3 * i + j] = 1.0
    return lock


def _stuck(run: HandRun, last, reached: float, norm: float) -> str:
    column = last[1][:, None]
    strokes = actuator_columns(run, np.zeros(1), column, finger_outputs(run, column), ("start",))
    where = ", ".join(f"{a} {c['stroke_mm'][0]:.6g} mm" for a, c in strokes.items())
    blocked = [f.name for f in run.fingers if _blocked(run, f, last[1])]
    why = (f"; every finger is blocked ({', '.join(blocked)}), so the strokes cannot grow: the greatest reachable "
           f"is about {where}" if len(blocked) == len(run.fingers) else f" (the strokes reached: {where})")
    return (f"no equilibrium found next to the last state beyond {reached:.6g} of the strokes (residual {norm:.1e}, "
            f"even with steps {2 ** MAX_HALVINGS} times smaller){why}")


def _blocked(run: HandRun, f: _Finger, z) -> bool:
    """A finger every joint of which is locked or held by the object."""
    x = z[f.start: f.stop]
    limits = run.limits_rad()[3 * run.fingers.index(f): 3 * run.fingers.index(f) + 3]
    touching = f.layout.contact and (np.asarray(x[-PHALANX_COUNT:]) > TOUCH_N).any()
    return bool((x[:3] >= limits - 1e-6).all() or touching)


def _empty(hand, run, failure):
    empty = np.zeros((0, 0))
    return HandResult(hand, run, np.zeros(0), empty, empty, (), {}, {}, {}, {"name": hand.name, "failure": failure},
                      failure)


def contact_forces(run: HandRun, states, outputs) -> dict:
    """Each phalanx's push on the object (hand frame, N) and where (mm), the total on the object
    and its moment about the object's centre (N mm), at every state. A sphere's normal leans out of
    a finger's plane: of its push the finger's plane takes the in-plane part the model computes,
    the finger's sideways stiffness (not modelled: rigid) the rest.

    Returns ``force_N`` and ``moment_Nmm`` (3 x n), ``grasp_force_N`` (n: the sum of the pushes'
    magnitudes) and per finger ``contacts``: ``force_N`` and ``at_mm`` (phalanx x 3 x n)."""
    n = states.shape[1]
    total, moment, per = np.zeros((3, n)), np.zeros((3, n)), {}
    grasp, centre = np.zeros(n), np.array(run.hand.object_centre_mm)
    for f in run.fingers:
        if not f.layout.contact:
            continue
        g = np.asarray(contact_function(f.layout)(states[f.start: f.stop], f.run.p)).reshape(PHALANX_COUNT, 5, n)
        force = np.array([outputs[f.name][f"contact_force_{p}_N"] for p in PHALANGES])  # phalanx x n
        lateral = (f.base_mm[2] - centre[2]) / (f.design.grasped.diameter_mm / 2) \
            if run.hand.grasped.kind == "sphere" else 0.0
        on_object = -force[:, None, :] * np.concatenate([g[:, 3:5], np.full((PHALANX_COUNT, 1, n), lateral)], axis=1)
        at = np.concatenate([g[:, 1:3] + np.array(f.base_mm[:2])[None, :, None],
                             np.full((PHALANX_COUNT, 1, n), f.base_mm[2])], axis=1)
        total += on_object.sum(axis=0)
        moment += np.cross(at - centre[None, :, None], on_object, axis=1).sum(axis=0)
        grasp += np.linalg.norm(on_object, axis=1).sum(axis=0)
        per[f.name] = {"force_N": on_object, "at_mm": at}
    return {"force_N": total, "moment_Nmm": moment, "grasp_force_N": grasp, "contacts": per}


def _result(run: HandRun, lam, states, locks, events, failure) -> HandResult:
    outputs = finger_outputs(run, states)
    actuators = actuator_columns(run, lam, states, outputs, events)
    forces = contact_forces(run, states, outputs) if run.hand.grasped is not None else {
        "force_N": np.zeros((3, len(lam))), "moment_Nmm": np.zeros((3, len(lam))), "grasp_force_N": np.zeros(len(lam)),
        "contacts": {}}
    result = HandResult(run.hand, run, lam, states, locks, events, outputs, actuators, forces, {}, failure)
    result.summary.update(summarize_hand(result))
    return result
