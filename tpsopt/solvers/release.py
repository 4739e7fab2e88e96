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

from tpsopt.model.friction import corners, pulling_ratios, slip_rows
from tpsopt.model.geometry import finger_geometry
from tpsopt.model.statics import RAD_PER_DEG, residual
from tpsopt.model.tendon import path_length, tendon_path
from tpsopt.names import JOINTS, locked_column
from tpsopt.settings import current as run_settings
from tpsopt.solvers.calls import Direct
from tpsopt.solvers.functions import Symbols, made, outputs_function, start_background
from tpsopt.solvers.model_inputs import layout_of, parameter_vector, parameters_of
from tpsopt.solvers.newton import bisect, in_halves, newton

# rad (joint rows) and mm (corner rows); at 1e-10 a step where a locked joint lets go can stall at 3e-10
NEWTON_TOL = 1e-9
MAX_ITERATIONS = 60
MAX_HALVINGS = 8
MOVED_RAD = 1e-8  # a joint angle this far from the loading's end: the finger extends
AT_LIMIT_RAD = 1e-9  # a joint this close to its limit is at it (reported as locked)
ONSET_TOL = 1e-9  # relative: where the bisection of the tension at which the finger starts to extend stops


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


def release_functions(layout) -> tuple[Direct, Direct, tuple[str, ...]]:
    """The release step's (F, dF/dz) and the outputs with each corner's ratios, and their names,
    compiled where the disk cache has them (built in the background otherwise, as a loading's):
    a release makes thousands of Newton evaluations."""
    return _release_functions(layout, run_settings().jit)


@lru_cache(maxsize=64)
def _release_functions(layout, compiled):
    step, _ = made("release_step", f"release_step {layout!r}", lambda: (release_function(layout), None), compiled)
    outputs, names = made("outputs", f"outputs with ratios {layout!r}", lambda: outputs_function(layout, ratios=True),
                          compiled)
    start_background()
    return Direct(step), Direct(outputs), tuple(names)


@dataclass
class ReleaseResult:
    """What follows a loading (a release, or a tension history): actuator tensions (N) in the
    order the actuator went through them, states, every named output (``outputs`` by
    ``output_names``, with each corner's ratios: the stress and moments of a sticking tendon),
    and the hysteresis against the loading in ``summary``."""

    tensions_N: np.ndarray
    states: np.ndarray
    locked: np.ndarray  # 3 x n: each joint at its limit
    outputs: np.ndarray
    output_names: tuple
    summary: dict = field(default_factory=dict)
    failure: str | None = None

    def column(self, name: str) -> np.ndarray:
        """One output over the states (``rof_deg``, ``tension_FDP_insertion_N``, ...)."""
        return self.outputs[self.output_names.index(name)]

    @property
    def rof_deg(self) -> np.ndarray:
        return self.column("rof_deg")

    @property
    def curve(self):
        """The states as a DataFrame: ``tension_N``, ``event`` ("release" where the tension falls,
        "reload" where it rises again), then every output."""
        import pandas as pd

        steps = np.diff(self.tensions_N)
        rising = np.r_[steps[:1] > 0, steps > 0]  # the first state: as the first step goes
        data = {"tension_N": self.tensions_N, "event": np.where(rising, "reload", "release")}
        data.update(zip(self.output_names, self.outputs, strict=True))
        data.update({locked_column(joint): self.locked[j] for j, joint in enumerate(JOINTS)})
        return pd.DataFrame(data)


def loading_ratios(layout, params, state) -> dict:
    """Each corner's log tension ratio at the end of a loading (sliding on): -mu phi."""
    geometry = finger_geometry(layout, params, state)
    return {t.name: pulling_ratios(tendon_path(t, geometry), layout, params) for t in layout.tendons}


def _solver(fn, p, share):
    """``solve_at(z, tension)``: one release step's Newton from z, the friction law against z's state."""
    size = fn.fn.size1_in(1)

    def solve_at(z, tension):
        previous = z[:size].copy()
        return newton(lambda y: fn(y, previous, p, tension, share), z, NEWTON_TOL, MAX_ITERATIONS,
                      least_squares=True)  # a corner that sticks at a locked joint has no one ratio:
        # the minimum-norm step leaves it where it was

    return solve_at


def release(loading, steps: int | None = None) -> ReleaseResult:
    """Release a loading's tendon from its final tension back to zero: :func:`follow` to 0 N."""
    return follow(loading, (0.0,), steps)


def follow(loading, targets=None, steps: int | None = None) -> ReleaseResult:
    """From a loading's final state, take the actuator tension to each of ``targets`` in turn.

    Parameters
    ----------
    loading : LoadingResult
        From :func:`tpsopt.simulate`, converged; its design's friction decides the hysteresis
        (without friction the release retraces the loading).
    targets : sequence of float, optional
        Tensions, N (default the design's ``loading.then_tensions_N``, else 0: a release).
    steps : int, optional
        Equal tension steps over a change as large as the loading's (default ``loading.steps``;
        smaller changes get proportionally fewer, at least one).

    Returns
    -------
    ReleaseResult
        The branch and ``summary``: ``hysteresis_deg`` (largest ROF above the loading's at equal
        tension), ``extends_below_N`` (the actuator tension below which the finger starts to extend
        again, bisected), ``residual_flexion_deg`` (the ROF at the end, if that is 0 N).
    """
    design = loading.design
    layout = layout_of(design)
    p, params = parameter_vector(design, layout), parameters_of(design)
    top = float(loading.tensions_N.max())
    targets = tuple(targets if targets is not None else design.loading.then_tensions_N or (0.0,))
    x = np.asarray(loading.state_at(top), dtype=float)
    ratios = loading_ratios(layout, params, x)
    z = np.concatenate([x, *[np.asarray(ratios[t.name], dtype=float) for t in layout.tendons]])
    fn, _, _ = release_functions(layout)
    solve_at = _solver(fn, p, design.loading.fds_share)
    steps = steps or design.loading.steps
    tensions, states, rho_rows = [top], [x.copy()], [z[layout.state_size:].copy()]
    share, failure, first_leg = design.loading.fds_share, None, None
    for goal in targets:
        start = tensions[-1]
        count = max(1, round(steps * abs(goal - start) / top))
        for target in start + (goal - start) * np.arange(1, count + 1) / count:
            z_new, norm = in_halves(solve_at, z, tensions[-1], float(target), NEWTON_TOL, MAX_HALVINGS)
            if not norm <= NEWTON_TOL:
                failure = f"no equilibrium found from {tensions[-1]:.4g} N toward {goal:g} N (residual {norm:.1e})"
                break
            z = z_new
            tensions.append(float(target))
            states.append(z[: layout.state_size].copy())
            rho_rows.append(z[layout.state_size:].copy())
        first_leg = first_leg or len(tensions)
        if failure:
            break
    result = _result(layout, params, p, share, np.array(tensions), np.array(states), rho_rows, failure)
    falling = targets[0] < top  # the first leg is a release: where does the finger start to extend?
    onset = _onset(solve_at, tensions[:first_leg], states[:first_leg], rho_rows[:first_leg]) if falling else None
    result.summary = {"then_tensions_N": list(targets), **hysteresis(loading, result, onset)}
    return result


def _moved(x, top) -> bool:
    return float(np.abs(np.asarray(x[:3]) - top[:3]).max()) > MOVED_RAD


def _onset(solve_at, tensions, states, rho_rows) -> float | None:
    """The tension below which the finger starts to extend, N: bisected (to ``ONSET_TOL``) between
    the last step that held the loading's posture and the first that did not; None if none moved."""
    top = states[0]
    moving = [k for k, x in enumerate(states) if _moved(x, top)]
    if not moving:
        return None
    k = moving[0]
    held = np.concatenate([states[k - 1], rho_rows[k - 1]])
    before, _, _ = bisect(lambda z, a, b: in_halves(solve_at, z, a, b, NEWTON_TOL, MAX_HALVINGS), held,
                          tensions[k - 1], tensions[k], lambda z: _moved(z, top), NEWTON_TOL, ONSET_TOL)
    return float(before)


def _result(layout, params, p, share, tensions, states, rho_rows, failure) -> ReleaseResult:
    _, fn, names = release_functions(layout)
    outputs = np.asarray(fn(states.T, p, tensions[None, :], share, np.array(rho_rows).T)).reshape(len(names), -1)
    limits = np.array([params[f"limit_{j}_deg"] for j in JOINTS]) * RAD_PER_DEG
    locked = (states[:, :3] >= limits - AT_LIMIT_RAD).T
    return ReleaseResult(tensions, states, locked, outputs, names, failure=failure)


def hysteresis(loading, branch: ReleaseResult, extends_below_N: float | None) -> dict:
    """The branch against the loading: the largest ROF above the loading's at equal tension (deg,
    where the loading reached that tension), the tension below which the finger extends again
    (N, given), the ROF left at the end if the branch ends at 0 N (deg)."""
    curve = loading.curve
    rows = curve[curve["event"] != "at"].sort_values("tension_N")
    within = branch.tensions_N <= rows["tension_N"].max()
    on_loading = np.interp(branch.tensions_N[within], rows["tension_N"].to_numpy(), rows["rof_deg"].to_numpy())
    ends_unloaded = branch.failure is None and branch.tensions_N[-1] == 0.0
    return {"hysteresis_deg": float((branch.rof_deg[within] - on_loading).max()),
            "extends_below_N": extends_below_N,
            "residual_flexion_deg": float(branch.rof_deg[-1]) if ends_unloaded else None,
            "release_failure": branch.failure}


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
