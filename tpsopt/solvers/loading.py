"""The paper's incremental loading with joint locking (its Fig. 5): recorded states and a summary.

Tensions rise in equal steps to the target in the more loaded tendon. Each step is a Newton solve
with the exact Jacobian, warm-started by extrapolating the last two states. A joint that reaches
its flexion limit locks and stays locked (the paper drops its equation); for each such joint the
tension at which it reaches the limit is found exactly, in order, and that state is recorded.

From a process's ``RUN_FROM``-th loading of a layout on (``tpsopt.solvers.functions``), one that
needs none of the step-by-step remedies (a step to re-solve, pulleys that meet, two joints locking
in one step) runs as one call of the layout's functions (``Evaluators.run``): the same numbers, bit
for bit, without the Python between a dozen calls.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field
from functools import cached_property, lru_cache

import numpy as np

from tpsopt.control import checkpoint
from tpsopt.design.domain import Design
from tpsopt.design.errors import LIMITS, RANGES, ConfigError, number, show
from tpsopt.model.contact import PHALANX_COUNT, contact_geometry
from tpsopt.model.geometry import finger_geometry
from tpsopt.model.statics import unloaded_guess
from tpsopt.model.tendon import tendon_path
from tpsopt.names import JOINTS, PHALANGES, bowstringing_column, locked_column, stress_column, theta_column
from tpsopt.settings import current as run_settings
from tpsopt.solvers.actuation import actuation_columns, end_values, summary_entries
from tpsopt.solvers.folds import why_stuck
from tpsopt.solvers.functions import (
    LOCK_TOLERANCE_RAD,
    Evaluators,
    admissible_function,
    compile_layout,
    evaluators,
    jacobian_function,
    residual_function,
)
from tpsopt.solvers.grasp import grasp_shares
from tpsopt.solvers.model_inputs import layout_of, parameter_vector, parameters_of
from tpsopt.solvers.newton import crossing

# Scaled residual (rad for joints, dimensionless for pulleys) below which a state is in equilibrium:
# with joint stiffnesses of O(50 N mm/rad) this is below 1e-9 N mm.
RESIDUAL_TOLERANCE = 1e-11
MAX_HALVINGS = 8
# Two pulleys' bars this close across a joint are in contact: the joint can flex no further.
# (Detected on the step states; the bars have no thickness in the model.)
CONTACT_MM = 0.1


@dataclass(frozen=True)
class LoadingResult:
    """A loading run: the recorded states as arrays, a JSON-ready ``summary``, and ``curve``.

    Arrays, one column per recorded state in order of tension: ``tensions_N`` (n,), ``states``
    (state size x n; joint angles in rad, then per flexible pulley reach / height and tilt in rad),
    ``locked`` (3 x n, joints the loading has locked), ``events`` ("start", "step", "lock PIP",
    "at" for the exact states at requested tensions) and ``outputs`` (one row per name in
    ``output_names``, units in the names). ``curve`` is the same as a pandas DataFrame, built on
    first use. ``failure`` is None when every step converged; otherwise it says at which step and
    tension the solver failed, and the arrays hold the states up to there.
    """

    design: object
    tensions_N: np.ndarray
    states: np.ndarray
    locked: np.ndarray
    events: tuple
    outputs: np.ndarray
    output_names: tuple
    summary: dict
    failure: str | None = None
    held: object = None  # the held pinch (``tpsopt.solvers.simulation.simulate``), where reported
    after: object = None  # the release or tension history that followed, where reported
    run: object = field(default=None, repr=False, compare=False)  # the loading's own (``replanned``)

    @property
    def converged(self) -> bool:
        return self.failure is None

    def column(self, name: str) -> np.ndarray:
        """One output over the recorded states (``rof_deg``, ``bowstringing_PIP_mm``, ...)."""
        return self.outputs[self.output_names.index(name)]

    def index_at(self, tension_N: float) -> int:
        """Index of the exact state at a requested tension; LookupError if there is none."""
        index, tensions = self._exact
        hits = np.flatnonzero(np.abs(tensions - tension_N) <= 1e-9 * max(1.0, tension_N))
        if not hits.size:
            exact = ", ".join(f"{t:g}" for t in tensions)
            raise LookupError(f"no exact state at {tension_N:g} N (exact states at: {exact or 'none'} N)")
        return int(index[hits[-1]])

    @cached_property
    def _exact(self) -> tuple[np.ndarray, np.ndarray]:
        """The indices of the exact states (events "at") and their tensions, N (a search reads
        hundreds of rows of one loading)."""
        index = np.array([k for k, e in enumerate(self.events) if e == "at"], dtype=int)
        return index, self.tensions_N[index] if index.size else np.zeros(0)

    def state_at(self, tension_N: float) -> np.ndarray:
        """The model state at a requested tension (one of ``at``), as solved exactly there."""
        return self.states[:, self.index_at(tension_N)].copy()

    def rof_at(self, tension_N: float) -> float:
        """Range of flexion at a requested tension, deg."""
        return float(self.column("rof_deg")[self.index_at(tension_N)])

    def outputs_at(self, tension_N: float) -> dict[str, float]:
        """Every named output at a requested tension, by name, with the lock flags."""
        k = self.index_at(tension_N)
        return _outputs_row(self.output_names, self.outputs[:, k], self.locked[:, k])

    def state_row(self, tension_N: float) -> dict[str, float]:
        """What the requirement catalogue measures (``tpsopt.design.requirements.measure``): the
        named outputs at a requested tension, the tension, the ROF at 0 N where reported, and with
        an extensor its least and greatest tension over the states up to there."""
        path = self.column("extensor_tension_N")[: self.index_at(tension_N) + 1] \
            if "extensor_tension_N" in self.output_names else None
        return _state_row(self.outputs_at(tension_N), tension_N, self.summary.get("residual_flexion_deg"), path)

    def to_json(self) -> dict:
        """The summary, as documented for ``simulate --json`` (tension keys as strings)."""
        return dict(self.summary)

    @cached_property
    def curve(self):
        """The recorded states as a DataFrame: ``tension_N``, ``event``, every output, ``locked_*``."""
        import pandas as pd

        if not len(self.tensions_N):
            return pd.DataFrame()
        data = {"tension_N": self.tensions_N, "event": list(self.events)}
        data.update(zip(self.output_names, self.outputs, strict=True))
        data.update({locked_column(joint): self.locked[j].astype(bool) for j, joint in enumerate(JOINTS)})
        return pd.DataFrame(data)


_LOCKED_COLUMNS = tuple(locked_column(j) for j in JOINTS)


def _outputs_row(names, values, locked) -> dict:
    """One state's named outputs (``values`` in the order of ``names``) and its lock flags."""
    # (tolist: Python floats in one call, twice as fast; a least tension reads thousands of rows)
    out = dict(zip(names, np.asarray(values, dtype=float).tolist(), strict=True))
    mcp, pip, dip = np.asarray(locked).tolist()
    out.update(zip(_LOCKED_COLUMNS, (bool(mcp), bool(pip), bool(dip)), strict=True))
    return out


def _state_row(outputs: dict, tension_N: float, residual_flexion_deg=None, extensor_path=None) -> dict:
    """A state's row for the catalogue (``LoadingResult.state_row``): its ``_outputs_row``, the
    tension (N), the ROF at 0 N where the loading reports one, and the extensor's least and
    greatest tension over ``extensor_path`` (N, the recorded states up to this one). ``outputs``
    is made for it (every caller's ``_outputs_row``) and becomes the row."""
    row = outputs
    row["tension_N"] = float(tension_N)
    if residual_flexion_deg is not None:
        row["residual_flexion_deg"] = residual_flexion_deg
    if extensor_path is not None:
        row.update(extensor_least_tension_N=float(extensor_path.min()),
                   extensor_greatest_tension_N=float(extensor_path.max()))
    return row


@dataclass
class _Run:
    layout: object
    p: np.ndarray
    share: float
    limits_rad: np.ndarray
    contacts: dict = field(default_factory=dict)
    contact_states: dict = field(default_factory=dict)
    functions: Evaluators | None = None  # made on first use: a batch's plans never call them

    @property
    def evaluators(self) -> Evaluators:
        if self.functions is None:
            self.functions = evaluators(self.layout)
        return self.functions

    @evaluators.setter
    def evaluators(self, value: Evaluators) -> None:
        self.functions = value

    def solve(self, x0, tension, locked):
        """Newton from x0; if it does not converge, a damped Newton with backtracking on |r|.

        Returns the state and its residual (inf-norm), to be compared with ``RESIDUAL_TOLERANCE``."""
        x, r = self.evaluators.newton(x0, self.p, tension, self.share, locked)
        x, r = np.asarray(x).ravel(), float(r)
        if r <= RESIDUAL_TOLERANCE:
            return x, r
        return self.damped(np.asarray(x0, dtype=float), tension, locked)

    def relative(self, x, r, tension, locked) -> float:
        """The residual over the scale of the equations at x (the Jacobian's row-sum norm, at
        least 1). Where two corners of the tendon nearly meet, the rows are large and Newton
        stalls just above the absolute tolerance; the last resort before a step is given up."""
        if r <= RESIDUAL_TOLERANCE or not np.isfinite(r) or r > 1e-6:
            return r
        jac = np.asarray(jacobian_function(self.layout)(x, self.p, tension, self.share, locked))
        return r / max(1.0, float(np.abs(jac).sum(axis=1).max()))

    def damped(self, x, tension, locked, iterations=100):
        res, jac = residual_function(self.layout), jacobian_function(self.layout)
        args = (self.p, tension, self.share, locked)
        r = np.asarray(res(x, *args)).ravel()
        for _ in range(iterations):
            if np.abs(r).max() <= RESIDUAL_TOLERANCE:
                break
            try:
                step = np.linalg.solve(np.asarray(jac(x, *args)), r)
            except np.linalg.LinAlgError:
                break
            size = 1.0
            while size > 1e-6:
                trial = x - size * step
                r_trial = np.asarray(res(trial, *args)).ravel()
                if np.linalg.norm(r_trial) < np.linalg.norm(r):
                    x, r = trial, r_trial
                    break
                size /= 2
            else:
                break
        admissible = np.asarray(admissible_function(self.layout)(x)).item() > 0
        return x, float(np.abs(r).max()) if admissible else np.inf

    def contact(self, x):
        """Two pulleys on either side of a joint whose corners have met (the tendon between them
        shorter than ``CONTACT_MM``): (joint index, pulley names, length mm), or None."""
        params = dict(zip(self.layout.parameter_names(), self.p, strict=True))
        geometry = finger_geometry(self.layout, params, x)
        for t in self.layout.tendons:
            path = tendon_path(t, geometry)
            for a, b in zip(path[:-1], path[1:], strict=True):
                if b.body != a.body + 1 or a.pulley is None or b.pulley is None:
                    continue
                length = float(np.hypot(b.position[0] - a.position[0], b.position[1] - a.position[1]))
                if length <= CONTACT_MM:
                    return a.body, (self.layout.pulleys[a.pulley].name, self.layout.pulleys[b.pulley].name), length
        return None

    def lock_at_contact(self, x, locked, tension, j) -> None:
        """Two pulleys have met across joint j: their bars block it, so it locks here, like at its
        limit (this run's limit of the joint becomes the angle reached); the contact is recorded."""
        found = self.contact(x)
        names = list(found[1]) if found and found[0] == j else []
        self.limits_rad = self.limits_rad.copy()
        self.limits_rad[j] = x[j]
        self.p = self.p.copy()
        self.p[self.layout.parameter_names().index(f"limit_{JOINTS[j]}_deg")] = np.degrees(x[j])
        self.contacts[JOINTS[j]] = {"tension_N": float(tension), "pulleys": names, "theta_deg": float(np.degrees(x[j]))}
        lock = np.array(locked, dtype=float)
        lock[j] = 1.0
        self.contact_states[JOINTS[j]] = (float(tension), np.array(x), lock)

    def newly_locked(self, x, locked):
        """The lock flags after state ``x`` (or states, one per column): those of ``locked`` and
        every joint at its limit."""
        limits = self.limits_rad if np.ndim(x) == 1 else self.limits_rad[:, None]
        return np.maximum(locked, (x[:3] >= limits - LOCK_TOLERANCE_RAD).astype(float))


def initial_state(design: Design, layout) -> np.ndarray:
    """Guess of the unloaded state (``tpsopt.model.statics.unloaded_guess``)."""
    return np.array(unloaded_guess(layout, parameters_of(design)), dtype=float)


def unloaded_state(run: _Run, design: Design, continuation_steps: int = 10):
    """The equilibrium at zero tension: Newton from :func:`initial_state`, and where that fails
    (several flexible pulleys side by side, whose guesses ignore each other), continuation from
    a stiff-like finger whose flexible loops are a tenth as long, all taut, to the real loops."""
    layout = run.layout
    x, r = run.solve(np.asarray(run.evaluators.guess(run.p)).ravel(), 0.0, np.zeros(3))  # initial_state's guess
    if r <= RESIDUAL_TOLERANCE or not layout.flexible:
        return x, r
    names = layout.parameter_names()
    heights = [names.index(f"{layout.pulleys[i].name}.height_mm") for i in layout.flexible]

    def solve_with_loops(scale, x_start):
        p = run.p.copy()
        p[heights] = run.p[heights] * scale
        return _Run(layout, p, run.share, run.limits_rad).solve(x_start, 0.0, np.zeros(3))

    taut = np.zeros(layout.state_size)
    taut[:3] = np.radians(design.finger.neutral_deg)
    taut[3: 3 + 2 * len(layout.flexible): 2] = 1.0
    for reached in (0.1, 0.2, 0.05, 0.3):  # loops short enough that all are taut, like stiff pulleys
        x, r = solve_with_loops(reached, taut)
        if r <= RESIDUAL_TOLERANCE:
            break
    step = (1.0 - reached) / continuation_steps
    while r <= RESIDUAL_TOLERANCE and reached < 1.0:
        scale = min(1.0, reached + step)
        trial, r_trial = solve_with_loops(scale, x)
        if r_trial <= RESIDUAL_TOLERANCE:
            x, r, reached = trial, r_trial, scale
        elif step > 1e-3:
            step /= 2
        else:
            r = r_trial
    return x, r


def _bent_back(run: _Run, x) -> str:
    """Why an unloaded state failed where the finger bends back past straight (an extensor or
    loads with no stops) and a slack flexible pulley's bar would sit below its base: the tendon
    would rest on the bone there, which the model does not represent (the documentation's known limitations)."""
    below = [run.layout.pulleys[i].name for k, i in enumerate(run.layout.flexible) if x[3 + 2 * k] < -1e-9]
    if not below or not (np.asarray(x[:3]) < 0).any():
        return ""
    angles = ", ".join(f"{j} {math.degrees(a):.1f}" for j, a in zip(JOINTS, x[:3], strict=True))
    return (f": at 0 N the finger bends back past straight ({angles} deg) and {', '.join(below)} would sit below "
            "its base, where the tendon would rest on the bone (not modelled); give finger.extension_limits_deg "
            "(stops, such as [0, 0, 0])")


def simulate(design: Design, tension_N: float | None = None, at=None) -> LoadingResult:
    """Load a design from zero and record its equilibrium states.

    Parameters
    ----------
    design : Design
    tension_N : float, optional
        Final tension of the more loaded tendon, N; default the design's ``loading.tension_N``.
    at : sequence of float, optional
        Tensions (N) at which to report the ROF exactly, besides the final tension (always
        reported). Loading goes on past the final tension if any is higher.

    Returns
    -------
    LoadingResult

    Raises
    ------
    ConfigError
        Where the design's object cuts into the finger at rest (the key ``object``).
    """
    plan = _planned(design, tension_N, at)
    done = _at_once(plan)
    if done is not None:
        return _finished(plan, *done)
    plan, x0 = _started(design, tension_N, at, plan)
    if plan is None:
        return _failed(design, x0)
    return finish_loading(plan, x0, settle(plan.run, x0, plan.tensions))


def _planned(design: Design, tension_N, at) -> LoadingPlan:
    """A loading planned (:func:`plan_loading`); ConfigError where the design's object cuts into the
    finger at rest."""
    checkpoint()
    plan = plan_loading(design, tension_N, at)
    if run_settings().jit:  # (TPSOPT_JIT=1: the loading's functions built before the run, in one build)
        compile_layout(plan.run.layout, len(plan.tensions))
    overlap = object_overlap(plan.run.layout, design)
    if overlap:  # bad input, not a failure of the loading
        raise ConfigError("object", overlap)
    return plan


def _started(design: Design, tension_N, at, plan=None):
    """A loading planned (or ``plan``, :func:`_planned`'s) and its unloaded state: (plan, x0), or
    (None, why) where there is no unloaded equilibrium; ConfigError where the design's object cuts
    into the finger at rest."""
    plan = plan or _planned(design, tension_N, at)
    x0, r0 = unloaded_state(plan.run, design)
    if not r0 <= RESIDUAL_TOLERANCE:
        return None, f"no unloaded equilibrium found (residual {r0:.1e}){_bent_back(plan.run, x0)}"
    return plan, x0


ROF_LEVELS_DEG = (90.0, 180.0)  # besides full flexion: where tension_for_rof_N reports the tension
# A ROF this close to a level reaches it: a design solved for least tension at full flexion ends a
# few 1e-7 deg short of it (the program's limit tolerance).
ROF_REACHED_DEG = 1e-5


def object_overlap(layout, design) -> str | None:
    """Where the object (``design.grasped``) cuts into a phalanx of the finger at its neutral angles
    (a loading could not start there), or None."""
    if not layout.contact:
        return None
    params = parameters_of(design)
    geometry = finger_geometry(layout, params, initial_state(design, layout))
    for i in range(PHALANX_COUNT):
        gap = float(contact_geometry(layout, params, geometry, i)[0])
        if gap < 0:
            return (f"cuts {-gap:.3g} mm into the {PHALANGES[i]} phalanx at rest: move it clear of the "
                    "finger at its neutral angles (a plane extends without end)")
    return None


def unloaded_lengths_mm(design: Design) -> dict[str, float]:
    """Each tendon's path length at the unloaded state (the equilibrium at 0 N), mm: where its
    excursion and stroke start (the exports' cable lengths)."""
    plan = plan_loading(design)
    x0, r0 = unloaded_state(plan.run, design)
    if not r0 <= RESIDUAL_TOLERANCE:
        raise RuntimeError(f"{design.name}: no unloaded equilibrium found (residual {r0:.1e})")
    names = plan.run.evaluators.output_names
    y = np.asarray(plan.run.evaluators.outputs(x0, plan.run.p, 0.0, plan.run.share)).ravel()
    return {t.name: float(y[names.index(f"path_length_{t.name}_mm")]) for t in plan.run.layout.tendons}


def replanned(result: LoadingResult):
    """The loading's run planned again, for solves at tensions it passed: where two pulleys met
    across a joint, that joint's limit is the angle where they met (as in the loading), not its
    flexion limit. The loading's own run where the result holds it."""
    if result.run is not None:
        return result.run
    run = plan_loading(result.design).run
    contacts = result.summary.get("pulley_contacts") or {}
    if contacts:
        run.p, run.limits_rad = run.p.copy(), run.limits_rad.copy()
        for joint, c in contacts.items():
            run.limits_rad[JOINTS.index(joint)] = np.radians(c["theta_deg"])
            run.p[run.layout.parameter_names().index(f"limit_{joint}_deg")] = c["theta_deg"]
    return run


def tension_for_rof(result: LoadingResult, rof_deg: float, run=None) -> float | None:
    """The actuator tension at which a loading first reaches ``rof_deg``, N (of the more loaded
    tendon): :func:`rof_level`'s; None if the loading does not reach it. ``run``: the loading's
    (planned once by the caller)."""
    found = rof_level(result, rof_deg, run)
    return None if found is None else found[0]


def rof_level(result: LoadingResult, rof_deg: float, run=None):
    """Where a loading first reaches ``rof_deg``: (tension N, the state there or None where it is
    the recorded state ``k``, ``k``), or None if it does not. Exact at a recorded state (within
    ``ROF_REACHED_DEG``: a lock); otherwise the equilibrium in (state, tension) on which the ROF is
    the level, one Newton solve from the secant between the recorded states around it (the locks
    of the one before held), to ``RESIDUAL_TOLERANCE``; where that does not converge inside them,
    Brent's method on the tension (``tpsopt.solvers.newton.crossing``, to 1e-9 of it)."""
    rof = result.column("rof_deg")  # in order of tension, the exact states too
    reached = np.nonzero(rof >= rof_deg - ROF_REACHED_DEG)[0]
    if not len(reached):
        return None
    k = int(reached[0])
    if k == 0 or abs(rof[k] - rof_deg) <= ROF_REACHED_DEG:
        return float(result.tensions_N[k]), None, k
    locked = result.locked[:, k - 1].astype(float)
    run = run or replanned(result)
    low, high = float(result.tensions_N[k - 1]), float(result.tensions_N[k])
    level = np.radians(rof_deg)
    share = (rof_deg - rof[k - 1]) / (rof[k] - rof[k - 1])
    guess = np.append(result.states[:, k - 1] + share * (result.states[:, k] - result.states[:, k - 1]),
                      low + share * (high - low))
    z, r = run.evaluators.level(guess, run.p, run.share, locked, level)
    z = np.asarray(z).ravel()
    if float(r) <= RESIDUAL_TOLERANCE and low <= z[-1] <= high:
        return float(z[-1]), z[:-1], k
    found = crossing(lambda x, t: run.solve(x, t, locked), result.states[:, k - 1], low, high,
                     lambda x: level - x[:3].sum(), RESIDUAL_TOLERANCE)
    return (float(found[0]), found[1], k) if found is not None else (high, None, k)


def stroke_at(result: LoadingResult, tension_N: float, run=None) -> float | None:
    """The driven tendon's stroke (mm) at a tension the loading passed: the equilibrium there,
    solved from the recorded state of highest tension at most it (its locks held); None if no
    equilibrium is found there. ``run``: the loading's (planned once by the caller)."""
    below = np.flatnonzero(result.tensions_N <= tension_N + 1e-12)
    k = int(below[np.argmax(result.tensions_N[below])])
    if abs(result.tensions_N[k] - tension_N) <= 1e-12 * max(1.0, tension_N):
        return float(result.column("stroke_mm")[k])
    run = run or replanned(result)
    x, r = run.solve(result.states[:, k], tension_N, result.locked[:, k].astype(float))
    if not r <= RESIDUAL_TOLERANCE:
        return None
    return float(_strokes(result, run, x[:, None], np.array([tension_N]))[0])


def _strokes(result: LoadingResult, run, x, tensions_N) -> np.ndarray:
    """The driven tendon's stroke (mm) at states ``x`` (one column each) of the loading's finger at
    ``tensions_N``: their outputs in one call, against the unloaded state's."""
    names = run.evaluators.output_names
    y = np.asarray(run.evaluators.outputs(x, run.p, tensions_N[None, :], run.share))
    start = dict(zip(names, result.outputs[: len(names), 0], strict=True))
    final = dict(zip(names, y, strict=True))
    return np.atleast_1d(end_values(run.layout, result.design.compliance_mm_per_N, result.design.loading.fds_share,
                                    start, final)["stroke_mm"])


def rof_levels(result: LoadingResult) -> tuple[dict, dict]:
    """``tension_for_rof_N`` and ``stroke_for_rof_mm``: the actuator tension (N) and the driven
    tendon's stroke (mm) at which the loading first reaches a ROF of 90 and 180 deg and full
    flexion, those it reaches, by the ROF in deg ("90", "180", "270") (:func:`rof_level`)."""
    levels = [*ROF_LEVELS_DEG, float(sum(result.design.finger.limits_deg))]
    run = replanned(result)
    found = {f"{level:g}": rof_level(result, level, run) for level in sorted(set(levels))}
    found = {key: f for key, f in found.items() if f is not None}
    tensions = {key: t for key, (t, _, _) in found.items()}
    strokes = {key: float(result.column("stroke_mm")[k]) for key, (_, x, k) in found.items() if x is None}
    solved = [(key, t, x) for key, (t, x, _) in found.items() if x is not None]
    if solved:
        strokes.update(zip([key for key, _, _ in solved],
                           _strokes(result, run, np.column_stack([x for _, _, x in solved]),
                                    np.array([t for _, t, _ in solved])).tolist(), strict=True))
    return tensions, {key: strokes[key] for key in tensions}


def tensions_for_rof(result: LoadingResult) -> dict:
    """``tension_for_rof_N`` of :func:`rof_levels`."""
    return rof_levels(result)[0]


@dataclass
class LoadingPlan:
    """What a loading needs before it starts: the run (layout, parameters), the final tension,
    the requested tensions (N) and the step tensions."""

    design: Design
    run: _Run
    target: float
    at: list
    tensions: np.ndarray


def loading_arguments(design, tension_N, at) -> tuple[float, list[float]]:
    """The final tension (N; the design's by default) and the sorted exact tensions of a loading,
    checked: a ``Design``, tensions from 0.001 to 1000 N (``at`` from 0), at most 100 of them."""
    if not isinstance(design, Design):
        raise ConfigError("design", f"must be a Design (tpsopt.load_design); got {type(design).__name__}")
    target = design.loading.tension_N if tension_N is None else number(tension_N, "tension_N", within="tension_N")
    given = [] if at is None else at
    if isinstance(given, str) or not hasattr(given, "__iter__") or len(list(given)) > LIMITS["tensions"]:
        raise ConfigError("at", f"must be a list of at most {LIMITS['tensions']} tensions in N; got {show(at)}")
    high = RANGES["tension_N"][1]
    return target, sorted({target, *(number(t, f"at[{k}]", minimum=0.0, maximum=high) for k, t in enumerate(given))})


def plan_loading(design: Design, tension_N: float | None = None, at=None) -> LoadingPlan:
    """The loading of :func:`simulate`, planned: tensions and the model's inputs (each argument
    checked as a file's value is: ConfigError naming it)."""
    target, at = loading_arguments(design, tension_N, at)
    end = max([target, *at])
    layout = layout_of(design)
    run = _Run(layout, parameter_vector(design, layout), design.loading.fds_share,
               np.radians(design.finger.limits_deg))
    steps = design.loading.steps
    return LoadingPlan(design, run, target, at, end * _step_numbers(steps) / steps)


@lru_cache(maxsize=16)
def _step_numbers(steps: int) -> np.ndarray:
    """1, 2, ..., steps (read-only, shared: a batch plans thousands of loadings)."""
    numbers = np.arange(1, steps + 1)
    numbers.flags.writeable = False
    return numbers


def finish_loading(plan: LoadingPlan, x0, settled, steps_recorded: bool = True) -> LoadingResult:
    """From the unloaded state and the settled steps (states, locks, tensions, failure): the lock
    events, the exact states at the requested tensions, the outputs and the summary. A batch
    that wants the summary only passes ``steps_recorded=False``: the result then holds the
    unloaded, lock and exact states, not every step (the summary's values are the same)."""
    run, target, at = plan.run, plan.target, plan.at
    states, locks, tensions, failure = settled
    rows = _recorded_states(run, x0, tensions, states, locks)
    if not failure:
        wanted = sorted({*at, target})
        exact, missing = _exact_states(run, rows + _steps_below(tensions, states, locks, wanted), wanted)
        rows += exact
        if missing:
            failure = f"no equilibrium found exactly at {', '.join(f'{t:g}' for t in missing)} N"
    tensions_N, x, locked, events = _merged(tensions, states, locks, rows)
    y = np.asarray(run.evaluators.outputs(x, run.p, tensions_N[None, :], run.share))
    return _finished(plan, tensions_N, x, locked, events, y, failure, steps_recorded)


def _finished(plan: LoadingPlan, tensions_N, x, locked, events, y, failure=None, steps_recorded=True):
    """The result of the recorded states in order of tension (tensions N, states, locks, events)
    and their outputs ``y`` (the names of ``outputs_function``): the actuator's columns, the summary;
    ``failure`` (None: every step converged) as :func:`finish_loading`'s."""
    design, run, target, at = plan.design, plan.run, plan.target, plan.at
    layout, names = run.layout, run.evaluators.output_names
    bad = ~np.isfinite(y).all(axis=0)
    if bad.any():  # never a non-finite number as a result: a solver failure from there on
        first = int(np.argmax(bad))
        if not first:
            return _failed(design, f"a non-finite result at {tensions_N[0]:.4g} N (the design's numbers overflow)")
        failure = failure or f"a non-finite result at {tensions_N[first]:.4g} N (the design's numbers overflow)"
        tensions_N, x, locked, events, y = tensions_N[:first], x[:, :first], locked[:, :first], events[:first], \
            y[:, :first]
    names, y = with_actuation(layout, design, names, y, tensions_N, events, x, run.p)
    if not steps_recorded:  # the summary's values need the steps (the work), not the caller
        keep = [k for k, e in enumerate(events) if e != "step"] or [0]
        tensions_N, x, locked, y = tensions_N[keep], x[:, keep], locked[:, keep], y[:, keep]
        events = tuple(events[k] for k in keep)
    if failure:
        failure = f"{failure}; the curve stops at {tensions_N.max():.4g} N"
    result = LoadingResult(design, tensions_N, x, locked, events, y, names, {}, failure, run=run)
    result.summary.update(summarize(result, layout, target, at, run.contacts))
    if layout.contact and len(tensions_N):  # what each tendon contributes to the grasp at the end
        final = exact_index(events, tensions_N, target)
        result.summary["grasp_share_N"] = grasp_shares(layout, parameters_of(design), x[:, final],
                                                       float(tensions_N[final]), design.loading.fds_share)
    return result


def _at_once(plan: LoadingPlan):
    """The loading as one call (``Evaluators.run``), as :func:`finish_loading` records it: (tensions
    N, states, locks, events, outputs) in order of tension; None where the design needs what only
    the step-by-step path does (``tpsopt.solvers.functions.loading_graph``'s ``ok``; otherwise the
    same numbers, bit for bit) or the process has not yet made the call (``RUN_FROM``)."""
    run, steps, m = plan.run, len(plan.tensions), len(plan.at)
    fn = run.evaluators.run(steps, m, RESIDUAL_TOLERANCE, CONTACT_MM)
    if fn is None:  # (not yet: ``tpsopt.solvers.functions.RUN_FROM``)
        return None
    ok, lock_step, tensions, x, locked, y = fn(run.p, run.share, plan.tensions[None, :], np.array([plan.at]))
    if not ok:
        return None
    exact = 1 + steps + len(JOINTS)  # (the first exact state's column: after x0, the steps, the lock events)
    locked[:, exact:] = run.newly_locked(x[:, exact:], locked[:, exact:])  # the exact states' own
    keep, rank, names = _run_columns(steps, m, tuple(sorted((int(k), j) for j, k in enumerate(lock_step[0]) if k >= 0)))
    order = np.lexsort((rank, tensions[0, keep]))
    columns = keep[order]
    events = tuple(map(names.__getitem__, order.tolist()))
    return tensions[0, columns], x[:, columns], locked[:, columns] > 0.5, events, y[:, columns]


@lru_cache(maxsize=64)
def _run_columns(steps: int, m: int, locks: tuple):
    """The columns of ``Evaluators.run``'s states a loading records (the unloaded state, the steps,
    the lock events found, ``locks`` as (step, joint) in order of step, the exact states), their
    ``_RANK`` (the step-by-step path's order of equal tensions) and events."""
    exact = 1 + steps + len(JOINTS)
    keep = np.array([*range(1 + steps), *[1 + steps + j for _, j in locks], *range(exact, exact + m)])
    rank = np.array([_RANK["start"], *[_RANK["step"]] * steps, *[_RANK["lock"]] * len(locks), *[_RANK["at"]] * m])
    keep.flags.writeable = rank.flags.writeable = False
    return keep, rank, ["start", *["step"] * steps, *[f"lock {JOINTS[j]}" for _, j in locks], *["at"] * m]


class ExactStates:
    """A design's loading from zero to ``tension_N`` (N), read exactly at any tensions up to it:
    ``rows(at)`` is ``[simulate(design, tension_N, at).state_row(t) for t in at]``, the same
    numbers, without the actuator's columns (excursion, stroke, work: a requirement on them,
    ``actuator`` in the catalogue, is not in these rows) or the summary. The loading is done once,
    for searches that read one design at many tensions (the least tension's brackets); ``failed``
    where it fails (``simulate``'s failure: a step, or a non-finite output), and ``rows`` is then
    None, as where an exact state is not found."""

    def __init__(self, design: Design, tension_N: float):
        plan, x0 = _started(design, tension_N, None)
        self.failed = plan is None
        if self.failed:
            return
        run = self.run = plan.run
        states, locks, tensions, failure = settle(run, x0, plan.tensions)
        self.target, self.steps = plan.target, (tensions, states, locks)
        self.recorded = _recorded_states(run, x0, tensions, states, locks)
        self.tensions_N, x, self.locked, self.events = _merged(tensions, states, locks, self.recorded)
        self.names = run.evaluators.output_names
        self.y = np.asarray(run.evaluators.outputs(x, run.p, self.tensions_N[None, :], run.share))
        self.failed = bool(failure) or not np.isfinite(self.y).all()
        self.residual = float(self.y[self.names.index("rof_deg"), 0]) if reports_residual_flexion(run.layout) else None
        self.extensor = self.names.index("extensor_tension_N") if "extensor_tension_N" in self.names else None

    def recorded_row(self, k: int) -> dict:
        """The row of the loading's own ``k``-th state in order of tension (``tensions_N[k]``, N:
        the unloaded state, a step or a lock event, each an equilibrium at its tension), as
        ``rows`` makes a row."""
        t = self.tensions_N[k]
        path = None if self.extensor is None else self.y[self.extensor, self.tensions_N <= t]
        return _state_row(_outputs_row(self.names, self.y[:, k], self.locked[:, k]), t, self.residual, path)

    def rows(self, at) -> list[dict] | None:
        """The state rows at the tensions ``at`` (N, up to the loading's), in their order."""
        if self.failed:
            return None
        wanted = sorted(set(at))
        if wanted and wanted[-1] > self.target * (1 + 1e-12):
            raise ValueError(f"{wanted[-1]:g} N is past the loading's {self.target:g} N")
        exact, missing = _exact_states(self.run, self.recorded + _steps_below(*self.steps, wanted), wanted)
        if missing:
            return None
        run, names = self.run, self.names
        tensions = np.array([r[0] for r in exact])
        y = np.asarray(run.evaluators.outputs(np.column_stack([r[1] for r in exact]), run.p, tensions[None, :],
                                              run.share)).reshape(len(names), len(exact))
        if not np.isfinite(y).all():
            return None
        found = {}
        for k, (t, _, lock, _) in enumerate(exact):
            path = None if self.extensor is None else \
                np.r_[self.y[self.extensor, self.tensions_N <= t], y[self.extensor, tensions <= t]]  # up to t
            found[t] = _state_row(_outputs_row(names, y[:, k], lock), t, self.residual, path)
        return [found[t] for t in at]


def with_actuation(layout, design, names, y, control, events, x, p):
    """The outputs with the actuator's columns appended (``tpsopt.solvers.actuation``)."""
    extra = actuation_columns(layout, design, names, y, control, events, x, p)
    return (*names, *extra), np.vstack([y, *[v[None, :] for v in extra.values()]])


def _recorded_states(run: _Run, x0, tensions, states, locks) -> list:
    """Rows (tension, state, locks, event) of the unloaded state and of the exact states at which
    joints locked (at their limits or where pulleys met); the steps stay arrays (:func:`_merged`)."""
    rows = [(0.0, x0, np.zeros(3), "start")]
    before = np.hstack([np.zeros((3, 1)), locks[:, :-1]]) if locks.size else locks
    for k in np.flatnonzero((locks > before).any(axis=0)):  # steps in which joints locked
        x_prev = x0 if k == 0 else states[:, k - 1]
        rows += _lock_events(run, x_prev, before[:, k], tensions[k - 1] if k else 0.0, locks[:, k], tensions[k])
    recorded = {r[3] for r in rows}
    rows += [(t, x, lock, f"lock {joint}") for joint, (t, x, lock) in run.contact_states.items()
             if f"lock {joint}" not in recorded]
    return rows


def _steps_below(tensions, states, locks, wanted) -> list:
    """Rows of the steps of highest tension at most each wanted tension (where an exact state there
    starts from, with the rows of :func:`_recorded_states`)."""
    ks = sorted({int(k) - 1 for k in np.searchsorted(tensions, np.asarray(wanted) + 1e-12, side="right")} - {-1})
    return [(tensions[k], states[:, k], locks[:, k], "step") for k in ks]


# At one tension: the unloaded state, then lock events, then the step, then an exact state.
_RANK = {"start": 0, "lock": 1, "step": 2, "at": 3}  # ("lock": every "lock JOINT" event)


def _merged(tensions, states, locks, rows):
    """The recorded states as arrays in order of tension (the start, the steps, then the other
    rows: ``_RANK`` orders equal tensions, a stable sort the rest): tensions (n,), states,
    locks (3 x n, bool) and the events."""
    n = states.shape[1]
    head, tail = rows[:1], rows[1:]
    events = [r[3] for r in head] + ["step"] * n + [r[3] for r in tail]
    t = np.concatenate([[r[0] for r in head], tensions[:n], [r[0] for r in tail]]).astype(float)
    x = np.column_stack([r[1] for r in head] + [states] + [r[1] for r in tail])
    locked = np.column_stack([r[2] for r in head] + [locks] + [r[2] for r in tail])
    rank = np.full(len(events), _RANK["step"])  # (the rows' ranks only: the steps are most of them)
    rank[:len(head)] = [_RANK.get(r[3], _RANK["lock"]) for r in head]
    rank[len(head) + n:] = [_RANK.get(r[3], _RANK["lock"]) for r in tail]
    order = np.lexsort((rank, t))
    return t[order], x[:, order], locked[:, order].astype(bool), tuple(map(events.__getitem__, order.tolist()))


def settle(run: _Run, x0, tensions):
    """The loading's step states: all steps in one call, the unconverged ones re-solved, and
    where two pulleys meet across a joint, that joint locked there and the rest redone."""
    states, locks, residuals, gaps = _load(run, x0, tensions)
    unconverged = ~(residuals <= RESIDUAL_TOLERANCE)  # a NaN (a diverged Newton) is not converged
    converged = int(np.argmax(unconverged)) if unconverged.any() else len(tensions)
    hit = _first_contact(run, states[:, :converged], locks, gaps)  # the gaps the loading computed
    if hit is None:
        if converged == len(tensions):  # every step converged and none met a contact: done
            return states, locks, tensions, None
        states, locks, done, failure = _polish(run, x0, tensions, states, locks, residuals)
        hit = _first_contact(run, states[:, converged:], locks[:, converged:])
        if hit is None:
            return states, locks, done, failure
        hit = (hit[0] + converged, hit[1])
    for _ in range(3):  # at most one contact per joint
        k, j = hit
        x, lock = states[:, k], locks[:, k].copy()
        run.lock_at_contact(x, lock, tensions[k], j)
        lock[j] = 1.0
        tail, tail_locks, failure = _stepwise(run, x, lock, tensions[k], tensions[k + 1:], first_step=k + 2,
                                              steps=len(tensions))
        states = np.hstack([states[:, :k + 1], tail])
        locks = np.hstack([locks[:, :k], lock[:, None], tail_locks])
        hit = _first_contact(run, states, locks)
        if hit is None:
            break
    return states, locks, tensions[: states.shape[1]], failure


def _first_contact(run: _Run, states, locks, gaps=None):
    """(step, joint) of the first step state in which two pulleys meet across a joint that is
    not locked (``pulley_gap_*_mm`` at most ``CONTACT_MM``; ``gaps`` computed already, or from
    the states), or None."""
    joints = run.evaluators.gap_joints
    if not joints or not states.shape[1]:
        return None
    y = np.asarray(run.evaluators.gaps(states, run.p)) if gaps is None else gaps[:, : states.shape[1]]
    hits = [(int(np.flatnonzero(met)[0]), j) for row, j in enumerate(joints)
            for met in [(y[row] <= CONTACT_MM) & (locks[j, : states.shape[1]] < 0.5)] if met.any()]
    return min(hits) if hits else None


def _load(run: _Run, x0, tensions):
    """All steps in one call: states, locks, residuals and the pulley gaps at each step."""
    states, residuals, locks, gaps = run.evaluators.loading(len(tensions))(x0, tensions[None, :], run.p, run.share)
    return np.asarray(states), np.asarray(locks), np.asarray(residuals).ravel(), np.asarray(gaps)


def _polish(run: _Run, x0, tensions, states, locks, residuals):
    """Finish the steps the unrolled Newton left unconverged (usually a pulley turning taut).

    A step is re-solved in place from its own estimate; if that fails, or changes which joints
    are locked, the loading is redone step by step from there with smaller steps where needed.
    """
    for k in np.flatnonzero(~(residuals <= RESIDUAL_TOLERANCE)):
        lock_before = np.zeros(3) if k == 0 else locks[:, k - 1]
        x, r = run.solve(states[:, k], tensions[k], lock_before)
        lock = run.newly_locked(x, lock_before)
        if r <= RESIDUAL_TOLERANCE and np.array_equal(lock, locks[:, k]):
            states[:, k] = x
            continue
        previous = x0 if k == 0 else states[:, k - 1]
        tail, tail_locks, failure = _stepwise(run, previous, lock_before, tensions[k - 1] if k else 0.0,
                                              tensions[k:], first_step=k + 1, steps=len(tensions))
        states = np.hstack([states[:, :k], tail])
        locks = np.hstack([locks[:, :k], tail_locks])
        return states, locks, tensions[: states.shape[1]], failure
    return states, locks, tensions, None


def _stepwise(run: _Run, x, lock, t_prev, tensions, first_step=1, steps=None):
    """Step by step with more Newton iterations, halving a step that fails.

    Returns the states and lock masks reached, and a failure message or None.
    """
    states, locks = [], []
    for t in tensions:
        reached, dt, halvings = t_prev, t - t_prev, 0
        while reached < t - 1e-12:
            step = min(dt, t - reached)
            trial, r = run.solve(x, reached + step, lock)
            if not r <= RESIDUAL_TOLERANCE and halvings == MAX_HALVINGS:
                r = run.relative(trial, r, reached + step, lock)
            if not r <= RESIDUAL_TOLERANCE:
                halvings += 1
                if halvings > MAX_HALVINGS:
                    shape = (run.layout.state_size, len(states))
                    return (np.array(states).T.reshape(shape), np.array(locks).T.reshape(3, len(locks)),
                            f"step {first_step + len(states)} of {steps or len(tensions)}: "
                            f"no equilibrium found next to the last state beyond {reached:.4g} N "
                            f"(Newton residual {r:.1e} at {reached + step:.4g} N, even with steps "
                            f"{2 ** MAX_HALVINGS} times smaller): {_why_stuck(run, x, reached, lock)}")
                dt = step / 2
                continue
            reached, x = reached + step, trial
            lock = run.newly_locked(trial, lock)
        states.append(x)
        locks.append(lock)
        t_prev = t
    n = len(states)
    return np.array(states).T.reshape(run.layout.state_size, n), np.array(locks).T.reshape(3, n), None


def _why_stuck(run: _Run, x, tension, lock) -> str:
    found = run.contact(x)
    if found is None:
        return why_stuck(run, x, tension, lock, RESIDUAL_TOLERANCE) or "the equilibrium path may fold there"
    j, (a, b), length = found
    return (f"pulleys {a} and {b} meet across the {JOINTS[j]} (the tendon between them is {length:.2f} mm long); "
            "the model has no contact between pulley bars, so the loading stops there")


def _lock_events(run: _Run, x_prev, lock_prev, t_prev, lock_now, t_now):
    """States at which joints newly locked in (t_prev, t_now] reach their limits, in order of tension."""
    events = []
    lock = lock_prev.copy()
    pending = [j for j in range(3) if lock_now[j] > lock_prev[j]]
    x_start, t_start = x_prev, t_prev
    while pending:
        found = []
        for j in pending:
            which = np.eye(3)[j]
            gap = (run.limits_rad[j] - x_start[j])
            guess = t_start + (t_now - t_start) * 0.5 if gap > 0 else t_start
            z, r = run.evaluators.lock(np.append(x_start, guess), run.p, run.share, lock, which)
            z = np.asarray(z).ravel()
            if float(r) <= RESIDUAL_TOLERANCE and t_start - 1e-9 <= z[-1] <= t_now + 1e-9:
                found.append((z[-1], j, z[:-1]))
        if not found:
            break  # the exact lock states could not be resolved; the step states remain exact
        t_lock, j, x_lock = min(found)
        lock = lock.copy()
        lock[j] = 1.0
        events.append((float(t_lock), x_lock, lock.copy(), f"lock {JOINTS[j]}"))
        pending.remove(j)
        x_start, t_start = x_lock, t_lock
    return events


def _exact_states(run: _Run, rows, tensions):
    """Equilibria exactly at the requested tensions, each from the recorded state of highest
    tension below it (rows are not in order of tension: lock events come after the steps).
    Returns the rows found and the tensions at which none was found."""
    starts = _starts_below(rows, tensions)
    if not starts:
        return [], []
    # Newton from every start in one call (a block of columns each: the same doubles as one call
    # each); a state it leaves unconverged is solved again alone, damped where it must be
    x = np.column_stack([r[1] for r in starts])
    locks = np.column_stack([r[2] for r in starts])
    found, residuals = run.evaluators.newton(x, run.p, np.asarray(tensions, dtype=float)[None, :],
                                             np.full((1, len(starts)), run.share), locks)
    found, residuals = np.asarray(found).reshape(x.shape), np.atleast_2d(residuals)
    newly = run.newly_locked(found, locks)  # (every column at once: the same numbers as one by one)
    out, missing = [], []
    for k, (t, (_, x0, lock, _)) in enumerate(zip(tensions, starts, strict=True)):
        x_t, r, lock_t = found[:, k], float(residuals[0, k]), newly[:, k].copy()
        if not r <= RESIDUAL_TOLERANCE:
            x_t, r = run.solve(x0, t, lock)
            lock_t = run.newly_locked(x_t, lock)
        if r <= RESIDUAL_TOLERANCE:
            out.append((t, x_t, lock_t, "at"))
        else:
            missing.append(t)
    return out, missing


def _starts_below(rows, tensions) -> list:
    """The row :func:`_exact_states` starts from at each tension t: of highest tension at most t
    (to 1e-12 N), a recorded state (a lock event, the unloaded state) before a step at the same
    tension, the first of equals; from one sort of the rows (a least tension reads 24 at a time)."""
    order = sorted(range(len(rows)), key=lambda i: (rows[i][0], rows[i][3] != "step", -i))
    below = [rows[i][0] for i in order]
    out = []
    for t in tensions:
        k = bisect.bisect_right(below, t + 1e-12)
        if not k:
            raise ValueError(f"no recorded state at or below {t:g} N")
        out.append(rows[order[k - 1]])
    return out


def exact_index(events, tensions_N, target: float) -> int:
    """The recorded state at ``target`` (the exact one if solved there), else the last."""
    for k in range(len(events) - 1, -1, -1):  # (from the end: the last such state)
        if events[k] == "at" and tensions_N[k] == target:
            return k
    return len(tensions_N) - 1


def _failed(design, message):
    empty = np.zeros((0, 0))
    return LoadingResult(design, np.zeros(0), empty, empty, (), empty, (), {"name": design.name, "failure": message},
                         message)


def tension_key(t: float) -> str:
    """How a tension names its entry in ``summary["rof_deg"]``: "8.0", "5.5", or "6.3229" past one decimal."""
    return f"{t:.1f}" if abs(t * 10 - round(t * 10)) < 1e-9 else f"{t:g}"


def summarize(result: LoadingResult, layout, target: float, at, contacts=None) -> dict:
    """The JSON-ready summary of a loading: ROF at the requested tensions, lock tensions, and the
    critical bowstringing and pulley stress at the final tension; ``pulley_contacts`` (only when
    two pulleys met across a joint and locked it) gives where and at what tension."""
    design, events, tension = result.design, result.events, result.tensions_N
    recorded = [k for k, e in enumerate(events) if e != "step"]  # (a loading's steps are most of its states)
    exact = {float(tension[i]): i for i in recorded if events[i] == "at"}
    rof = result.column("rof_deg")
    final = exact_index(events, tension, target)
    names = result.output_names

    def value(name):
        return float(result.outputs[names.index(name), final])

    lock_tension = {events[k].split()[1]: float(tension[k]) for k in recorded
                    if events[k].startswith("lock") and tension[k] <= target + 1e-9}
    return {
        "name": design.name,
        "tension_N": target,
        "fds_share": design.loading.fds_share,
        "tensions_N": {t.name: value(f"tension_{t.name}_N") for t in layout.tendons},
        "stiffness_Nmm_per_deg": dict(zip(JOINTS, design.finger.stiffness_Nmm_per_deg, strict=True)),
        "stiffness_from": "flexures (K = E I / L)" if design.finger.flexures else "finger.stiffness_Nmm_per_deg",
        "finger": finger_entry(design.finger),
        "rof_deg": {tension_key(t): float(rof[exact[t]]) for t in at if t in exact},
        "lock_tension_N": lock_tension,
        **state_entries(result, layout, value, contacts),
        **summary_entries(result, layout, final, {tension_key(t): exact[t] for t in at if t in exact}),
    }


def finger_entry(finger) -> dict:
    """The finger's lengths the loading used (mm), and the hand and digit they came from, if any."""
    out = {"lengths_mm": dict(zip(PHALANGES, finger.lengths_mm, strict=True)),
           "flexure_length_mm": finger.flexure_length_mm, "bone_width_mm": finger.bone_width_mm}
    if finger.hand_length_mm is not None:
        out.update(hand_length_mm=finger.hand_length_mm, digit=finger.digit,
                   lengths_from="Buchholz, Armstrong and Goldstein (1992), shares of hand length")
        if finger.hand_breadth_mm is not None:
            out["hand_breadth_mm"] = finger.hand_breadth_mm
    return out


def state_entries(result: LoadingResult, layout, value, contacts) -> dict:
    """The summary's entries of the final state (``value``: an output there by name) and of the
    run: joint angles, bowstringing and stress, taut pulleys, the states and their residual, the
    failure, pulley contacts and what lies past the paper (friction, extensor, loads, object)."""
    return {
        "theta_deg": {j: value(theta_column(j)) for j in JOINTS},
        **_critical(layout, value, result.output_names),
        "taut": {layout.pulleys[i].name: bool(value(f"taut_{layout.pulleys[i].name}")) for i in layout.flexible},
        "steps": result.design.loading.steps,
        "states": int(len(result.events)),
        "max_residual_Nmm": max_residual_Nmm(result, contacts),
        "converged": result.failure is None,
        "failure": result.failure,
        **({"pulley_contacts": contacts} if contacts else {}),
        **_beyond_the_paper(layout, value, result),
    }


def _critical(layout, value, names) -> dict:
    """Bowstringing per joint and stress per pulley at the final state, each with its critical one."""
    bw = {j: value(bowstringing_column(j)) for j in JOINTS if bowstringing_column(j) in names}
    stress = {p.name: value(stress_column(p.name)) for p in layout.pulleys}
    bw_joint = max(bw, key=bw.get)
    return {"bowstringing_mm": bw[bw_joint], "bowstringing_joint": bw_joint, "bowstringing_by_joint_mm": bw,
            "pulley_stress_MPa": max(stress.values()) if stress else 0.0,
            "pulley_stress_at": max(stress, key=stress.get) if stress else None, "stress_by_pulley_MPa": stress}


def reports_residual_flexion(layout) -> bool:
    """Whether a loading reports the ROF at 0 N (``residual_flexion_deg``): an extensor, loads or
    an object can hold the finger flexed with the tendon let go."""
    return bool(layout.extensor is not None or layout.loads or layout.contact)


def _beyond_the_paper(layout, value, result) -> dict:
    """Summary entries of a model with friction, an extensor or loads (``value``: an output at
    the final state; ``result``: the loading, its first state at 0 N)."""
    out, rof = {}, result.column("rof_deg")
    if layout.friction:
        out["tension_at_insertion_N"] = {t.name: value(f"tension_{t.name}_insertion_N") for t in layout.tendons}
        out["release_extends_N"] = value("release_extends_N")
    if reports_residual_flexion(layout):
        out["residual_flexion_deg"] = float(rof[0])  # the first state: the equilibrium at 0 N
        out["external_moment_Nmm"] = {j: value(f"external_moment_{j}_Nmm") for j in JOINTS}
    if layout.extensor is not None:
        out["extensor_tension_N"] = value("extensor_tension_N")
        path = result.column("extensor_tension_N")  # over the motion: a spooled cable must stay taut
        out["extensor_tension_range_N"] = [float(path.min()), float(path.max())]
    if layout.contact:
        out["grasp_force_N"] = value("grasp_force_N")
        out["fingertip_force_N"] = value("fingertip_force_N")
        out["contacts"] = {p: {"force_N": value(f"contact_force_{p}_N"), "at_mm": value(f"contact_at_{p}_mm"),
                               "gap_mm": value(f"contact_gap_{p}_mm")} for p in PHALANGES}
    return out


def max_residual_Nmm(result: LoadingResult, contacts=None) -> float:
    """Largest equilibrium error over the recorded states at joints off their limits (or off the
    angle where pulleys met across them, or off their hyperextension stop), N mm."""
    worst = 0.0
    stops = result.design.finger.extension_limits_deg
    for j, joint in enumerate(JOINTS):
        theta = result.column(theta_column(joint))
        limit = (contacts or {}).get(joint, {}).get("theta_deg", result.design.finger.limits_deg[j])
        free = theta < limit - 1e-7
        if stops is not None:
            free &= theta > stops[j] + 1e-7
        if free.any():
            worst = max(worst, float(np.abs(result.column(f"contact_moment_{joint}_Nmm")[free]).max()))
    return worst
