"""CasADi functions of the equilibrium, built once per layout and cached.

They wrap the model (``tpsopt.model.statics``, ``tpsopt.model.outputs``) on SX symbols: a semismooth Newton
solve with the exact Jacobian, the whole incremental loading as one ``mapaccum`` (no Python loop
over steps), the solve for the tension at which a joint reaches its limit, and the named outputs
of any number of states in one call.
"""

from __future__ import annotations

import contextlib
import json
import sys
from functools import lru_cache
from pathlib import Path

import casadi as ca
import numpy as np

from tpsopt.model.contact import end_fractions
from tpsopt.model.friction import corners
from tpsopt.model.geometry import finger_geometry
from tpsopt.model.layout import Layout
from tpsopt.model.outputs import state_outputs
from tpsopt.model.statics import RAD_PER_DEG, evaluate, residual, unloaded_guess
from tpsopt.model.tendon import tendon_path
from tpsopt.names import JOINTS
from tpsopt.settings import current as run_settings
from tpsopt.solvers.cache import build_all, cache_folder, damaged, library_path, recipe_path, used, write_atomic
from tpsopt.solvers.calls import Direct
from tpsopt.solvers.splines import GAUSS_NODES, GAUSS_WEIGHTS, first_rhs, hermite, interior_rhs, last_rhs

# Newton iterations unrolled in one loading step. The extrapolated start is second-order accurate;
# with two iterations 26 of 94 random flexible-pulley designs (tests/random_designs.py, seed 5) had
# a step above 1e-11 (a pulley turning taut), re-solved in Python; with three, none: the loading
# costs 5-10% more and the re-solves, which cost far more, are gone.
STEP_ITERATIONS = 3
SOLVE_ITERATIONS = 6  # from a nearby state; a solve that needs more falls back to damped Newton
LOCK_TOLERANCE_RAD = 1e-9
# Common-subexpression elimination for the hot loading step: the residual, its Jacobian and the
# Newton updates share many terms; it removes a quarter of the instructions for 0.1-0.3 s of build.
STEP_OPTIONS = {"cse": True}


class Symbols:
    """SX symbols of one state: unknowns ``x``, parameters ``p`` (a dict view too), tension, share."""

    def __init__(self, layout: Layout):
        names = layout.parameter_names()
        self.x = ca.SX.sym("x", layout.state_size)
        self.p = ca.SX.sym("p", len(names))
        self.params = {n: self.p[i] for i, n in enumerate(names)}
        self.tension = ca.SX.sym("tension_N")
        self.share = ca.SX.sym("fds_share")
        self.locked = ca.SX.sym("locked", 3)

    @property
    def state(self):
        return [self.x[i] for i in range(self.x.shape[0])]


@lru_cache(maxsize=256)
def residual_function(layout: Layout) -> ca.Function:
    """r(x, p, tension_N, fds_share, locked): the scaled residual of ``tpsopt.model.statics.residual``."""
    s = Symbols(layout)
    r = ca.vertcat(*residual(layout, s.params, s.state, s.tension, s.share, s.locked))
    return ca.Function("residual", [s.x, s.p, s.tension, s.share, s.locked], [r],
                       ["x", "p", "tension_N", "fds_share", "locked"], ["r"])


def admissible(layout: Layout, x):
    """Symbolic test that a state is physical: each flexible pulley's reach within [0, h] and its
    tilt within +-90 deg (Newton can otherwise land on a mirrored bar below its base)."""
    ok = 1
    for k in range(len(layout.flexible)):
        reach, tilt = x[3 + 2 * k], x[4 + 2 * k]
        ok = ca.logic_and(ok, ca.logic_and(reach >= -1e-9, reach <= 1 + 1e-9))
        ok = ca.logic_and(ok, ca.fabs(tilt) <= ca.pi / 2)
    return ok


def _unrolled_newton(layout: Layout, iterations: int):
    """Symbolic x_k after ``iterations`` Newton steps from x0, and the final residual's inf-norm
    (infinite for a state that is not :func:`admissible`, or where a step was not finite)."""
    s = Symbols(layout)
    res, jac = residual_function(layout), jacobian_function(layout)
    x = s.x
    for _ in range(iterations):
        r = res(x, s.p, s.tension, s.share, s.locked)
        x = x - ca.solve(jac(x, s.p, s.tension, s.share, s.locked), r)
    r = res(x, s.p, s.tension, s.share, s.locked)
    finite = ca.sum1(ca.fabs(r) < ca.inf) == r.shape[0]  # norm_inf ignores a NaN (a singular step)
    return s, x, ca.if_else(ca.logic_and(admissible(layout, x), finite), ca.norm_inf(r), ca.inf)


@lru_cache(maxsize=256)
def jacobian_function(layout: Layout) -> ca.Function:
    """J(x, p, tension_N, fds_share, locked): the exact Jacobian of :func:`residual_function` in x."""
    s = Symbols(layout)
    r = ca.vertcat(*residual(layout, s.params, s.state, s.tension, s.share, s.locked))
    return ca.Function("jacobian", [s.x, s.p, s.tension, s.share, s.locked], [ca.jacobian(r, s.x)])


@lru_cache(maxsize=256)
def admissible_function(layout: Layout) -> ca.Function:
    """1 if the state x is :func:`admissible`, else 0."""
    x = ca.SX.sym("x", layout.state_size)
    return ca.Function("admissible", [x], [admissible(layout, x)])


@lru_cache(maxsize=256)
def newton_function(layout: Layout, iterations: int = SOLVE_ITERATIONS) -> ca.Function:
    """x, |r| = newton(x0, p, tension_N, fds_share, locked): ``iterations`` Newton steps."""
    s, x, rnorm = _unrolled_newton(layout, iterations)
    return ca.Function("newton", [s.x, s.p, s.tension, s.share, s.locked], [x, rnorm],
                       ["x0", "p", "tension_N", "fds_share", "locked"], ["x", "residual"])


def _limits(layout: Layout, s: Symbols):
    return ca.vertcat(*[s.params[f"limit_{j}_deg"] * RAD_PER_DEG for j in JOINTS])


@lru_cache(maxsize=256)
def step_function(layout: Layout) -> ca.Function:
    """One loading step: predict from the last two states, Newton-solve, then lock joints at a limit.

    (x_prev, x_before, locked, tension_N, p, fds_share) -> (x, x_prev, locked_new, x, |r|, locked_new,
    pulley gaps at x in mm, one row per joint of ``gap_function``: for the contact check)
    """
    inner = newton_function(layout, STEP_ITERATIONS)
    s = Symbols(layout)
    x_before = ca.SX.sym("x_before", layout.state_size)
    predicted = 2 * s.x - x_before
    x, rnorm = inner(predicted, s.p, s.tension, s.share, s.locked)
    at_limit = x[:3] >= _limits(layout, s) - LOCK_TOLERANCE_RAD
    locked = ca.fmax(s.locked, ca.if_else(at_limit, 1, 0))
    gaps, _ = gap_function(layout)
    return ca.Function("step", [s.x, x_before, s.locked, s.tension, s.p, s.share],
                       [x, s.x, locked, x, rnorm, locked, gaps(x, s.p)], STEP_OPTIONS)


@lru_cache(maxsize=64)
def loading_function(layout: Layout, steps: int) -> ca.Function:
    """The whole loading in one call: ``steps`` chained :func:`step_function` evaluations.

    (x0, x0, locked0, tensions[1 x steps], p, fds_share) ->
    (.., .., .., states[n x steps], residuals[1 x steps], locked[3 x steps], gaps[k x steps])
    """
    return step_function(layout).mapaccum("loading", steps, 3)


@lru_cache(maxsize=64)
def design_loading_function(layout: Layout, steps: int) -> ca.Function:
    """One design's loading, for mapping over designs: (x0, tensions[1 x steps], p, fds_share) ->
    (states[n x steps], residuals[1 x steps], locked[3 x steps], pulley gaps[k x steps], mm); the
    parameters are held for every step (``loading_function`` takes them per step)."""
    x0 = ca.MX.sym("x0", layout.state_size)
    tensions = ca.MX.sym("tensions_N", 1, steps)
    p = ca.MX.sym("p", len(layout.parameter_names()))
    share = ca.MX.sym("fds_share")
    out = loading_function(layout, steps)(x0, x0, ca.DM.zeros(3), tensions, ca.repmat(p, 1, steps),
                                          ca.repmat(share, 1, steps))
    return ca.Function("design_loading", [x0, tensions, p, share], [out[3], out[4], out[5], out[6]],
                       ["x0", "tensions_N", "p", "fds_share"], ["states", "residuals", "locked", "gaps"])


@lru_cache(maxsize=256)
def lock_function(layout: Layout, iterations: int = 10) -> ca.Function:
    """Tension at which joint ``which`` (one-hot) reaches its limit, other joints as in ``locked``.

    Unknowns: the state and the tension. The joint's row becomes its free equilibrium and an
    extra row pins its angle to the limit. (x0, tension0, p, fds_share, locked, which) ->
    (x, tension_N, |r|)
    """
    s = Symbols(layout)
    which = ca.SX.sym("which", 3)
    z = ca.vertcat(s.x, s.tension)
    st = evaluate(layout, s.params, s.state, s.tension, s.share)
    base = ca.vertcat(*residual(layout, s.params, s.state, s.tension, s.share, s.locked))
    limits = _limits(layout, s)
    rows = []
    for j, joint in enumerate(JOINTS):
        k = s.params[f"stiffness_{joint}_Nmm_per_deg"] / RAD_PER_DEG
        rows.append(which[j] * st.contact_moment_Nmm[j] / k + (1 - which[j]) * base[j])
    rows += [base[i] for i in range(3, layout.state_size)]
    rows.append(ca.dot(which, s.x[:3] - limits))
    args, r = [s.p, s.share, s.locked, which], ca.vertcat(*rows)
    f = ca.Function("lock_residual", [z, *args], [r])
    step = _newton_step("lock", f, ca.jacobian(r, z), z, args)
    zk = ca.SX.sym("z", z.shape[0])
    norm = ca.Function("lock_norm", [zk, *args], [ca.if_else(admissible(layout, zk), ca.norm_inf(f(zk, *args)),
                                                               ca.inf)])
    return _iterated("lock", step, norm, iterations)


@lru_cache(maxsize=256)
def level_function(layout: Layout, iterations: int = 8) -> ca.Function:
    """The equilibrium at which the ROF reaches a level, the tension unknown (the actuator tension
    for 90 and 180 deg and full flexion, ``tpsopt.solvers.loading.rof_levels``).

    Unknowns: the state and the tension. Rows: the equilibrium (:func:`residual_function`) and
    the ROF, ``theta_MCP + theta_PIP + theta_DIP - level`` in rad. (z0 = [x0; T0], p, fds_share,
    locked, level_rad) -> (z, |r|)
    """
    s = Symbols(layout)
    level = ca.SX.sym("level_rad")
    r = ca.vertcat(*residual(layout, s.params, s.state, s.tension, s.share, s.locked), ca.sum1(s.x[:3]) - level)
    return _bordered_newton("level", layout, ca.vertcat(s.x, s.tension), r, [s.p, s.share, s.locked, level],
                            iterations)


def _bordered_newton(name: str, layout: Layout, z, r, args, iterations: int, looped: bool = True) -> ca.Function:
    """(z0, *args) -> (z, |r|): ``iterations`` Newton steps on the rows ``r`` in the unknowns ``z``
    (a state and its tension); the residual's inf-norm infinite for a state that is not
    :func:`admissible` or where a step was not finite. ``looped``: as :func:`_iterated`."""
    f = ca.Function(f"{name}_residual", [z, *args], [r])
    step = _newton_step(name, f, ca.jacobian(r, z), z, args)
    zk = ca.SX.sym("z", z.shape[0])
    rk = f(zk, *args)
    finite = ca.sum1(ca.fabs(rk) < ca.inf) == rk.shape[0]
    rnorm = ca.if_else(ca.logic_and(admissible(layout, zk), finite), ca.norm_inf(rk), ca.inf)
    return _iterated(name, step, ca.Function(f"{name}_norm", [zk, *args], [rnorm]), iterations, looped)


def _newton_step(name: str, f: ca.Function, jacobian, z, args) -> ca.Function:
    """One Newton step on the rows ``f(z, *args)``, whose Jacobian in ``z`` is ``jacobian``:
    (z, *args) -> z - J(z)^-1 f(z)."""
    jac = ca.Function(f"{name}_jacobian", [z, *args], [jacobian])
    zk = ca.SX.sym("z", z.shape[0])
    return ca.Function(f"{name}_step", [zk, *args], [zk - ca.solve(jac(zk, *args), f(zk, *args))])


def _iterated(name: str, step: ca.Function, norm: ca.Function, iterations: int, looped: bool = True) -> ca.Function:
    """(z0, *args) -> (z, |r|): ``step`` applied ``iterations`` times, then ``norm`` of the last
    iterate. ``looped``: as calls of the two (an MX function), the operations of the steps written
    out one after another, in the same order, in a tenth of the C (Table 2 row 3's lock function:
    1.1 against 9.3 s to compile; a call as fast); else written out (an SX function, for a step of a
    loading that other SX functions call)."""
    sym = ca.MX if looped else ca.SX
    inputs = [sym.sym(f"{name}_{k}", step.sparsity_in(k)) for k in range(step.n_in())]
    z = inputs[0]
    for _ in range(iterations):
        z = step(z, *inputs[1:])
    return ca.Function(name, inputs, [z, norm(z, *inputs[1:])])


@lru_cache(maxsize=256)
def stroke_function(layout: Layout, driven: str, iterations: int = 8) -> ca.Function:
    """The equilibrium at a given stroke of the driven tendon, the tension unknown (a
    stroke-controlled loading, ``tpsopt.solvers.stroke``).

    Unknowns: the state and the tension (of the driven tendon, the loading's). Rows: the
    equilibrium (:func:`residual_function`) and the stroke, ``L0 - L(x) + c T - s`` in mm (L the
    driven tendon's path length, L0 at the unloaded state, c the cable's compliance in mm/N).
    (z0 = [x0; T0], p, fds_share, locked, L0, c, s) -> (z, |r|)
    """
    s = Symbols(layout)
    z = ca.vertcat(s.x, s.tension)
    length0, compliance, stroke = ca.SX.sym("L0"), ca.SX.sym("c"), ca.SX.sym("s")
    length = _path_length(next(t for t in layout.tendons if t.name == driven), finger_geometry(layout, s.params,
                                                                                              s.state))
    r = ca.vertcat(*residual(layout, s.params, s.state, s.tension, s.share, s.locked),
                   length0 - length + compliance * s.tension - stroke)
    return _bordered_newton("stroke", layout, z, r, [s.p, s.share, s.locked, length0, compliance, stroke],
                            iterations, looped=False)  # (its steps inside a stroke loading's SX step)


@lru_cache(maxsize=64)
def branch_function(layout: Layout, driven: str) -> ca.Function:
    """The equilibrium path as a curve in (state, tension, excursion) with neither fixed, for
    following it round a fold (``tpsopt.solvers.folds``).

    Unknowns w = [x; T; e]: the state, the driven tendon's tension (N) and its excursion (mm, from
    an origin where its path length is 0: ``e = -L(x)``). Rows: the equilibrium and ``-L(x) - e``;
    with a cylinder, each phalanx's ``tpsopt.model.contact.end_fractions`` as further outputs.
    (w, p, fds_share, locked) -> (r, dr/dw, ends, dends/dw)
    """
    s = Symbols(layout)
    w = ca.vertcat(s.x, s.tension, ca.SX.sym("e"))
    geometry = finger_geometry(layout, s.params, s.state)
    length = _path_length(next(t for t in layout.tendons if t.name == driven), geometry)
    r = ca.vertcat(*residual(layout, s.params, s.state, s.tension, s.share, s.locked), -length - w[-1])
    ends = ca.vertcat(*end_fractions(layout, s.params, geometry)) if layout.contact == "cylinder" else ca.SX(0, 1)
    return ca.Function("branch", [w, s.p, s.share, s.locked], [r, ca.jacobian(r, w), ends, ca.jacobian(ends, w)])


def _path_length(tendon, geometry):
    """A tendon's path length (mm) from the ground pulley to its insertion, symbolic."""
    path = tendon_path(tendon, geometry)
    return sum(ca.norm_2(ca.vertcat(*b.position) - ca.vertcat(*a.position)) for a, b in zip(path[:-1], path[1:],
                                                                                             strict=True))


@lru_cache(maxsize=32)
def hand_function(layouts: tuple, drives: tuple, actuators: int, control: str) -> ca.Function:
    """The equilibrium of a hand's fingers coupled through its actuators (``tpsopt.solvers.hand``).

    Unknowns z: every finger's state in turn, then each actuator's tension (N). ``drives``: per
    finger, per tendon of its layout, (actuator index, tension factor, stroke weight) or None (a
    slack tendon). Rows: each finger's equilibrium (:func:`residual_function`) at its tendons'
    tensions, then per actuator, with control ``tension``, ``T - u`` (N), with ``stroke``,
    ``sum w (L0 - L(x)) + c T - u`` (mm; the routing's weighted stroke).
    (z, p, locked, u, L0, c) -> (r, dr/dz); p and locked the fingers' in turn, L0 per driven
    tendon slot (every finger's tendons in turn).
    """
    sizes = [layout.state_size for layout in layouts]
    z = ca.SX.sym("z", sum(sizes) + actuators)
    p = ca.SX.sym("p", sum(len(layout.parameter_names()) for layout in layouts))
    locked = ca.SX.sym("locked", 3 * len(layouts))
    u, c = ca.SX.sym("u", actuators), ca.SX.sym("c", actuators)
    length0 = ca.SX.sym("L0", sum(len(layout.tendons) for layout in layouts))
    tensions = z[sum(sizes):]
    rows, strokes = [], [c[a] * tensions[a] - u[a] for a in range(actuators)]
    at_x, at_p, slot = 0, 0, 0
    for f, layout in enumerate(layouts):
        names = layout.parameter_names()
        params = {n: p[at_p + i] for i, n in enumerate(names)}
        state = [z[at_x + i] for i in range(layout.state_size)]
        pulls = {t.name: d[1] * tensions[d[0]] for t, d in zip(layout.tendons, drives[f], strict=True) if d}
        tension, share = _finger_tension(layout, drives[f], pulls)
        rows += residual(layout, params, state, tension, share, locked[3 * f: 3 * f + 3])
        geometry = finger_geometry(layout, params, state)
        for k, (t, d) in enumerate(zip(layout.tendons, drives[f], strict=True)):
            if d:
                strokes[d[0]] = strokes[d[0]] + d[2] * (length0[slot + k] - _path_length(t, geometry))
        at_x, at_p, slot = at_x + layout.state_size, at_p + len(names), slot + len(layout.tendons)
    own = [tensions[a] - u[a] for a in range(actuators)] if control == "tension" else strokes
    r = ca.vertcat(*rows, *own)
    return ca.Function("hand", [z, p, locked, u, length0, c], [r, ca.jacobian(r, z)],
                       ["z", "p", "locked", "u", "L0", "c"], ["r", "J"])


@lru_cache(maxsize=32)
def hand_newton_function(layouts: tuple, drives: tuple, actuators: int, control: str,
                         iterations: int = SOLVE_ITERATIONS) -> ca.Function:
    """(z0, p, locked, u, L0, c) -> (z, |r|): ``iterations`` Newton steps on :func:`hand_function`
    in one call (infinite |r| where a step was not finite or a finger's state is not
    :func:`admissible`), like :func:`newton_function`."""
    fn = hand_function(layouts, drives, actuators, control)
    z0 = ca.SX.sym("z0", fn.size1_in(0))
    args = [ca.SX.sym(fn.name_in(i), fn.size1_in(i)) for i in range(1, 6)]
    z = z0
    for _ in range(iterations):
        r, jac = fn(z, *args)
        z = z - ca.solve(jac, r)
    r, _ = fn(z, *args)
    ok, at = ca.sum1(ca.fabs(r) < ca.inf) == r.shape[0], 0
    for layout in layouts:
        ok = ca.logic_and(ok, admissible(layout, z[at: at + layout.state_size]))
        at += layout.state_size
    return ca.Function("hand_newton", [z0, *args], [z, ca.if_else(ok, ca.norm_inf(r), ca.inf)])


def _finger_tension(layout, drive, pulls):
    """The loading tension and FDS share (``tpsopt.model.statics.evaluate``) that give a finger's
    tendons the tensions ``pulls`` (by name; a tendon no actuator drives is slack)."""
    names = [t.name for t in layout.tendons]
    if len(names) == 1:
        return pulls[names[0]], 1.0 if names == ["FDS"] else 0.0
    if len(pulls) == 1:
        return next(iter(pulls.values())), 1.0 if "FDS" in pulls else 0.0
    fdp, fds = pulls["FDP"], pulls["FDS"]
    by = dict(zip(names, drive, strict=True))
    if by["FDP"][0] == by["FDS"][0]:  # one actuator: a fixed share
        return ca.fmax(fdp, fds), by["FDS"][1] / (by["FDP"][1] + by["FDS"][1])
    return ca.fmax(fdp, fds), fds / ca.fmax(fdp + fds, 1e-12)


@lru_cache(maxsize=64)
def stroke_loading_function(layout: Layout, driven: str, steps: int) -> ca.Function:
    """A stroke-controlled loading's steps in one call (as :func:`loading_function` for tension):
    each predicts [x; T] from the last two, runs :func:`stroke_function`'s Newton
    (``STEP_ITERATIONS``) and locks joints at their limits.

    (z0, strokes[1 x steps], p, fds_share, L0, c) -> (z[n+1 x steps], residuals[1 x steps], locked[3 x steps])
    """
    inner = stroke_function(layout, driven, STEP_ITERATIONS)
    s = Symbols(layout)
    z_prev, z_before = ca.SX.sym("z_prev", layout.state_size + 1), ca.SX.sym("z_before", layout.state_size + 1)
    length0, compliance, stroke = ca.SX.sym("L0"), ca.SX.sym("c"), ca.SX.sym("s")
    z, rnorm = inner(2 * z_prev - z_before, s.p, s.share, s.locked, length0, compliance, stroke)
    at_limit = z[:3] >= _limits(layout, s) - LOCK_TOLERANCE_RAD
    locked = ca.fmax(s.locked, ca.if_else(at_limit, 1, 0))
    step = ca.Function("stroke_step", [z_prev, z_before, s.locked, stroke, s.p, s.share, length0, compliance],
                       [z, z_prev, locked, z, rnorm, locked], STEP_OPTIONS)
    steps_fn = step.mapaccum("stroke_loading", steps, 3)
    z0 = ca.MX.sym("z0", layout.state_size + 1)
    strokes = ca.MX.sym("strokes_mm", 1, steps)
    p = ca.MX.sym("p", len(layout.parameter_names()))
    share, l0, c = ca.MX.sym("fds_share"), ca.MX.sym("L0"), ca.MX.sym("c")
    out = steps_fn(z0, z0, ca.DM.zeros(3), strokes, ca.repmat(p, 1, steps), ca.repmat(share, 1, steps),
                   ca.repmat(l0, 1, steps), ca.repmat(c, 1, steps))
    return ca.Function("stroke_loading", [z0, strokes, p, share, l0, c], [out[3], out[4], out[5]])


@lru_cache(maxsize=256)
def outputs_function(layout: Layout, ratios: bool = False) -> tuple[ca.Function, tuple[str, ...]]:
    """Named outputs of a state (``tpsopt.model.outputs.state_outputs``): (x, p, tension_N, fds_share) -> y,
    with ``ratios`` (x, p, tension_N, fds_share, rho) -> y: each corner's log tension ratio given,
    tendon after tendon (a state of a release, ``tpsopt.solvers.release``).

    Returns the function and the output names; call it with N columns to evaluate N states.
    """
    s = Symbols(layout)
    rho = ca.SX.sym("rho", sum(corners(t) for t in layout.tendons) if ratios else 0)
    by_tendon, k = {}, 0
    for t in layout.tendons if ratios else ():
        by_tendon[t.name] = [rho[k + i] for i in range(corners(t))]
        k += corners(t)
    out = state_outputs(layout, s.params, s.state, s.tension, s.share, by_tendon if ratios else None)
    names = tuple(out)
    inputs = [s.x, s.p, s.tension, s.share, *([rho] if ratios else [])]
    return ca.Function("outputs", inputs, [ca.vertcat(*out.values())]), names


@lru_cache(maxsize=256)
def gap_function(layout: Layout) -> tuple[ca.Function, tuple[int, ...]]:
    """(x, p) -> the tendon's length between pulleys across each joint, mm (``pulley_gap_*_mm`` of
    ``tpsopt.model.outputs``, alone: geometry only), and the joints (0-2) it has rows for."""
    from tpsopt.model.outputs import pulley_gaps

    s = Symbols(layout)
    geometry = finger_geometry(layout, s.params, s.state)
    gaps = pulley_gaps(layout, {t.name: tendon_path(t, geometry) for t in layout.tendons})
    joints = tuple(JOINTS.index(name.split("_")[2]) for name in gaps)
    return ca.Function("gaps", [s.x, s.p], [ca.vertcat(*gaps.values()) if gaps else ca.SX(0, 1)]), joints


@lru_cache(maxsize=256)
def segments_function(layout: Layout) -> ca.Function:
    """(x, p) -> each segment's length (mm) and its tension per unit actuator tension while the
    tendon is pulled (``tpsopt.model.friction.segment_factors``), tendon after tendon: the power the
    tendon gives the bones is sum T_seg (-d length_seg) (``tpsopt.solvers.actuation``)."""
    from tpsopt.model.friction import segment_factors

    s = Symbols(layout)
    geometry = finger_geometry(layout, s.params, s.state)
    lengths, factors = [], []
    for t in layout.tendons:
        path = tendon_path(t, geometry)
        lengths += [ca.norm_2(ca.vertcat(*b.position) - ca.vertcat(*a.position))
                    for a, b in zip(path[:-1], path[1:], strict=True)]
        factors += segment_factors(path, layout, s.params)
    return ca.Function("segments", [s.x, s.p], [ca.vertcat(*lengths), ca.vertcat(*factors)])


@lru_cache(maxsize=256)
def contact_function(layout: Layout) -> ca.Function:
    """(x, p) -> per phalanx its gap to the object (mm), its contact point (x, y, mm) and the unit
    push on the finger (``tpsopt.model.contact.contact_geometry``): 5 rows per phalanx; call it
    with N columns for N states."""
    from tpsopt.model.contact import PHALANX_COUNT, contact_geometry

    s = Symbols(layout)
    geometry = finger_geometry(layout, s.params, s.state)
    rows = []
    for i in range(PHALANX_COUNT):
        gap, point, push = contact_geometry(layout, s.params, geometry, i)
        rows += [gap, point[0], point[1], push[0], push[1]]
    return ca.Function("contacts", [s.x, s.p], [ca.vertcat(*rows)])


@lru_cache(maxsize=256)
def guess_function(layout: Layout) -> ca.Function:
    """p -> x: the guess of the unloaded state (``tpsopt.model.statics.unloaded_guess``)."""
    s = Symbols(layout)
    return ca.Function("guess", [s.p], [ca.vertcat(*unloaded_guess(layout, s.params))], ["p"], ["x"])


@lru_cache(maxsize=16)
def quadrature_function(capacity: int) -> ca.Function:
    """The path integral of ``tpsopt.solvers.actuation.PathQuadrature`` for one pair (f, g), in one
    call: (x, first, last, f, g) [capacity each] -> the integral of f dg from the first knot at
    every knot. The knots are runs laid end to end (a run's last knot and the next run's first
    are one state, given twice), each at least 4 knots long, ``first`` and ``last`` 1 at each
    run's ends; on each run the not-a-knot cubic splines of f and g through its knots (de Boor's
    system; Thomas's algorithm on the block-tridiagonal whole, whose runs' first rows have no
    lower entry and last rows no upper one) and 4-point Gauss-Legendre on each interval; along a
    run the sum from its first knot, which starts where the run before ended. The numpy path's
    operations in its order, row by row (``map``) and along the knots (``mapaccum``)."""
    n = capacity
    columns = [ca.MX.sym(name, n) for name in ("x", "first", "last", "f", "g")]  # (flat arrays: columns)
    x, first, last, f, g = (c.T for c in columns)  # rows, as ``map`` lays its calls side by side

    def shifted(v, by):  # v[k + by] at column k (an end's own value past it: masked by the flags)
        if by < 0:
            return ca.horzcat(*[v[:, 0]] * -by, v[:, : n + by])
        return ca.horzcat(v[:, by:], *[v[:, n - 1]] * by) if by else v

    def slopes(y):
        lower, diag, upper, rhs = _spline_row().map(n)(*(shifted(x, b) for b in range(-2, 3)),
                                                     *(shifted(y, b) for b in range(-2, 3)), first, last)
        ratio, v = _thomas_forward().mapaccum(n)(ca.DM.zeros(2, 1), lower, diag, upper, rhs)[1:]
        back = list(range(n - 1, -1, -1))
        return _thomas_backward().mapaccum(n)(0, ratio[:, back], v[:, back])[1][:, back]

    sf, sg = slopes(f), slopes(g)
    parts = _gauss_interval().map(n - 1)(*(v[:, end] for v in (x, f, sf, g, sg) for end in (slice(0, n - 1),
                                                                                          slice(1, n))))
    total = _run_sum().mapaccum(n - 1)(ca.DM.zeros(3, 1), first[:, 1:], parts)[1]
    # (not expanded to one straight-line SX function: its C takes six times as long to compile
    # and runs slower, 106 against 80 microseconds for 224 knots; the loops stay in the cache)
    return ca.Function("quadrature", columns, [ca.horzcat(0, total).T], ["x", "first", "last", "f", "g"],
                       ["integral"])


@lru_cache(maxsize=1)
def _spline_row() -> ca.Function:
    """Row k of the not-a-knot system (lower, diag, upper, rhs) from the knots and values k-2..k+2
    and whether k begins or ends its run (``tpsopt.solvers.actuation._Knots``'s rows)."""
    xs, ys = ca.SX.sym("x", 5), ca.SX.sym("y", 5)
    first, last = ca.SX.sym("first"), ca.SX.sym("last")
    h_prev, h_next = xs[2] - xs[1], xs[3] - xs[2]
    s_prev, s_next = (ys[2] - ys[1]) / h_prev, (ys[3] - ys[2]) / h_next
    h1, d = xs[4] - xs[3], xs[4] - xs[2]  # a first row's
    s1 = (ys[4] - ys[3]) / h1
    h2, e = xs[1] - xs[0], xs[2] - xs[0]  # a last row's
    s2 = (ys[1] - ys[0]) / h2
    rows = [ca.if_else(first, 0, ca.if_else(last, e, h_next)),
            ca.if_else(first, h1, ca.if_else(last, h2, 2 * (h_prev + h_next))),
            ca.if_else(last, 0, ca.if_else(first, d, h_prev)),
            ca.if_else(first, first_rhs(h_next, h1, d, s_next, s1),
                       ca.if_else(last, last_rhs(h2, h_prev, e, s2, s_prev),
                                  interior_rhs(h_prev, h_next, s_prev, s_next)))]
    return ca.Function("spline_row", [*ca.vertsplit(xs), *ca.vertsplit(ys), first, last], rows)


@lru_cache(maxsize=1)
def _thomas_forward() -> ca.Function:
    """One row of Thomas's forward sweep: (ratio, v) of the row before -> this row's (the first
    row's from zeros: the same numbers as starting it apart)."""
    carry, lower, diag, upper, rhs = ca.SX.sym("carry", 2), *(ca.SX.sym(n) for n in ("l", "d", "u", "r"))
    pivot = diag - lower * carry[0]
    ratio = upper / pivot
    v = (rhs - lower * carry[1]) / pivot
    return ca.Function("thomas_forward", [carry, lower, diag, upper, rhs], [ca.vertcat(ratio, v), ratio, v])


@lru_cache(maxsize=1)
def _thomas_backward() -> ca.Function:
    """One row of the back substitution, from the last row up: v - ratio * (the row after's)."""
    after, ratio, v = ca.SX.sym("after"), ca.SX.sym("ratio"), ca.SX.sym("v")
    w = v - ratio * after
    return ca.Function("thomas_backward", [after, ratio, v], [w, w])


@lru_cache(maxsize=1)
def _gauss_interval() -> ca.Function:
    """One interval's integral of f dg on the two splines, 4-point Gauss-Legendre (the numpy
    path's sum, in its order)."""
    x0, x1, f0, f1, sf0, sf1, g0, g1, sg0, sg1 = (ca.SX.sym(n) for n in
                                                  ("x0", "x1", "f0", "f1", "sf0", "sf1", "g0", "g1", "sg0", "sg1"))
    h = x1 - x0
    part = 0
    for j, (t, w) in enumerate(zip(GAUSS_NODES, GAUSS_WEIGHTS, strict=True)):
        point = h * float(t)
        term = hermite(f0, (f1 - f0) / h, sf0, sf1, h, point, False) * \
            hermite(g0, (g1 - g0) / h, sg0, sg1, h, point, True) * float(w)
        part = term if j == 0 else part + term
    return ca.Function("gauss_interval", [x0, x1, f0, f1, sf0, sf1, g0, g1, sg0, sg1], [part * h])


@lru_cache(maxsize=1)
def _run_sum() -> ca.Function:
    """Along the knots: (the run's start value, the sum along it, the last total) -> the next
    knot's, which begins a run (``first``) at the total before it."""
    carry, first, part = ca.SX.sym("carry", 3), ca.SX.sym("first"), ca.SX.sym("part")
    start = ca.if_else(first, carry[2], carry[0])
    along = ca.if_else(first, 0, carry[1] + part)
    total = start + along
    return ca.Function("run_sum", [carry, first, part], [ca.vertcat(start, along, total), total])


def clear_caches() -> None:
    """Forget every built function (for benchmarks that time the first call)."""
    for fn in (residual_function, jacobian_function, admissible_function, newton_function, step_function,
               loading_function, lock_function, level_function, outputs_function, sensitivity_function, guess_function,
               segments_function, stroke_function, stroke_loading_function, design_loading_function, gap_function,
               contact_function, hand_function, hand_newton_function, quadrature_function, _evaluators):
        fn.cache_clear()
    _MADE.clear()
    _LAID_OUT.clear()


@lru_cache(maxsize=256)
def sensitivity_function(layout: Layout) -> tuple[ca.Function, tuple[str, ...]]:
    """dy/dp of every named output at an equilibrium, by the implicit function theorem.

    With r(x, p) = 0 the equilibrium residual for the joints locked in ``locked`` (its active branches
    fixed by the state), dx/dp = -(dr/dx)^-1 dr/dp and dy/dp = dy/dx dx/dp + dy/dp|_x.
    (x, p, tension_N, fds_share, locked) -> (dy/dp [outputs x parameters])
    """
    s = Symbols(layout)
    r = ca.vertcat(*residual(layout, s.params, s.state, s.tension, s.share, s.locked))
    out = state_outputs(layout, s.params, s.state, s.tension, s.share)
    y = ca.vertcat(*out.values())
    dx_dp = -ca.solve(ca.jacobian(r, s.x), ca.jacobian(r, s.p))
    dy_dp = ca.mtimes(ca.jacobian(y, s.x), dx_dp) + ca.jacobian(y, s.p)
    return ca.Function("sensitivity", [s.x, s.p, s.tension, s.share, s.locked], [dy_dp]), tuple(out)


_COMPILED: dict = {}


def compiled_function(fn: ca.Function, log=None, recipe: str | None = None) -> ca.Function:
    """``fn`` as machine code: C generated by CasADi, built with ``cc`` and cached on disk under
    a key of the function's own serialization, tpsopt's cache version, CasADi's version and the
    compiler's, so that later calls and processes load it without compiling. A cached library is
    loaded only if it is whole: the SHA-256 digest written beside it after its build matches (a
    truncated or overwritten file would crash the process when loaded) and it loads; anything else
    is built again, with a one-line notice. Builds go to a temporary name and are renamed, so
    processes that build the same function at once each leave a whole file. Where no C compiler
    works, ``fn`` itself (CasADi's virtual machine), with a one-line notice. A ``recipe`` keys it
    by how it was made instead (``tpsopt.solvers.cache.library_path``). The notices go to ``log``
    (default: ``sys.stderr`` as it is at the call)."""
    return compiled_functions([(fn, recipe)], log)[0]


def compiled_functions(items, log=None) -> list[ca.Function]:
    """:func:`compiled_function` of each ``(fn, recipe)``, those the cache lacks built at once
    (``tpsopt.solvers.cache.build_all``: a compiler per core)."""
    log = log or sys.stderr
    out, missing = [], []
    for fn, recipe in items:
        if _loaded_here(fn):
            out.append(_COMPILED[id(fn)][1])
            continue
        library = library_path(fn, recipe)
        out.append(_load(fn, library, log, "building it again"))
        if out[-1] is None:
            missing.append((len(out) - 1, fn, library))
    if not missing:
        return out
    try:
        failed = build_all([(fn, library) for _, fn, library in missing], cache_folder(), log)
    except OSError as exc:  # (the cache cannot be written: nothing built)
        failed = {library: exc for _, _, library in missing}
    for k, fn, library in missing:
        error = failed.get(library)  # (the compiler failed, ran too long or is missing; or no cache)
        if error is not None:
            print(f"note: cannot compile {fn.name()} ({type(error).__name__}); evaluating it in CasADi's "
                  "virtual machine", file=log)
        out[k] = fn if error is not None else _load(fn, library, log, "") or fn
    return out


def cached_or_background(fn: ca.Function, log=None, recipe: str | None = None) -> ca.Function:
    """``fn`` compiled where the cache has it whole; otherwise ``fn`` itself (CasADi's virtual
    machine, at once) with its build handed to a background process (``tpsopt.solvers.background``)
    so that the next run finds it: the default path, which never waits for a compiler. ``recipe``
    as for :func:`compiled_function`."""
    if _loaded_here(fn):
        return _COMPILED[id(fn)][1]
    library = library_path(fn, recipe)
    loaded = _load(fn, library, log or sys.stderr, "compiling it again in the background")
    if loaded is not None:
        return loaded
    from tpsopt.solvers.background import schedule

    schedule(fn, library)
    return fn


def _loaded_here(fn: ca.Function) -> bool:
    """Whether this process has loaded ``fn``'s library already."""
    return id(fn) in _COMPILED and _COMPILED[id(fn)][0] is fn


def _load(fn: ca.Function, library: Path, log, then: str) -> ca.Function | None:
    """The cached library of ``fn`` loaded (and kept for this process), or None where it is missing
    or cannot be trusted; a damaged one (truncated, overwritten, without its digest, or one that does
    not load: another architecture) is named in a one-line notice ending ``then``."""
    why = damaged(library)
    if not why:
        try:
            _COMPILED[id(fn)] = (fn, ca.external(fn.name(), str(library)))
            used(library)
            return _COMPILED[id(fn)][1]
        except RuntimeError:
            why = "not loadable (another architecture or a foreign file)"
            library.with_suffix(".sha256").unlink(missing_ok=True)  # so that no build takes it as whole
    if why != "missing" and then:
        print(f"note: the cached {library.name} is {why}; {then}", file=log)
    return None


def cache_always(extra) -> bool:
    """A spec's ``cache_if`` for a function always worth compiling."""
    return True


def made(name: str, recipe: str, make, compiled: bool | None, cache_if=cache_always):
    """A cached function looked up by how it is made before it is made: ``make()`` returns the
    function (called ``name``) and what comes with it (its output names, say, JSON-ready). Where
    the disk cache has its library whole and, beside it, what came with it (``.json``), that
    library and that, and ``make`` is not called (building a loading's functions costs about 0.2 s
    of a process); otherwise ``make()``, compiled now (``compiled`` True), the virtual machine while
    it builds in the background (None) or the virtual machine (False), what
    came with it written beside its library (unless ``cache_if(it)`` is false: a function not worth
    compiling, such as one with no rows, stays in the virtual machine). Returns (function, what
    came with it)."""
    return made_all([(name, recipe, make, cache_if)], compiled)[0]


def made_all(specs, compiled: bool | None) -> list[tuple]:
    """:func:`made` of each ``(name, recipe, make, cache_if)``; those to compile now (``compiled``
    True) built at once (:func:`compiled_functions`)."""
    if compiled is False:
        return [make() for _, _, make, _ in specs]
    out, new = [], []
    for name, recipe, make, cache_if in specs:
        found = _MADE.get(recipe) or _cached(name, recipe)
        if found is None:
            fn, extra = found = make()
            if fn.name() != name:
                raise ValueError(f"{recipe!r} makes {fn.name()!r}, not {name!r}")
            if cache_if(extra):
                with contextlib.suppress(OSError):  # a cache that cannot be written: its functions made each run
                    write_atomic(recipe_path(name, recipe).with_suffix(".json"), json.dumps(extra))
                new.append((len(out), recipe))
        out.append(found)
    runnable = compiled_functions([(out[k][0], recipe) for k, recipe in new]) if compiled else \
        [cached_or_background(out[k][0], recipe=recipe) for k, recipe in new]
    for (k, recipe), fn in zip(new, runnable, strict=True):
        out[k] = _MADE[recipe] = fn, out[k][1]
    return out


def _cached(name: str, recipe: str) -> tuple | None:
    """The disk cache's library made by ``recipe`` and what came with it, loaded and kept; None
    where either is missing or not whole."""
    library = recipe_path(name, recipe)
    if damaged(library):
        return None
    try:
        loaded = ca.external(name, str(library)), json.loads(library.with_suffix(".json").read_text())
    except (OSError, ValueError, RuntimeError):  # not whole after all: made again
        return None
    _COMPILED[("made", recipe)] = (None, loaded[0])
    _MADE[recipe] = loaded
    used(library)
    return loaded


_MADE: dict = {}

# A process's loadings of one layout (with its step count and count of requested tensions) go step
# by step until this many: making the one call (``Evaluators.run``) costs 25-55 ms of CasADi's
# symbolic work on this project's machine and saves 0.3-0.5 ms a loading, so a one-off command or
# a solve's few verifications would pay for it and never get it back.
RUN_FROM = 16


class Evaluators:
    """The functions a loading calls for one layout, in CasADi's virtual machine or compiled to
    machine code (``compiled_function``, cached on disk): ``newton``, ``lock``, ``level``, ``outputs`` (with
    ``output_names``), ``gaps`` (with ``gap_joints``), ``guess`` (the unloaded state's), ``loading(steps)``
    and ``run`` (all of a single loading in one call)."""

    def __init__(self, layout: Layout, compiled: bool | None):
        (newton, _), (lock, _), (level, _), (outputs, names), (gaps, joints), (guess, _) = \
            made_all(layout_specs(layout), compiled)
        # called through their buffers (``tpsopt.solvers.calls``): a tenth of a plain call's overhead
        self.newton, self.lock, self.level = (Direct(f, numbers=(1,)) for f in (newton, lock, level))  # (x, |r|)
        self.outputs, self.gaps, self.guess = map(Direct, (outputs, gaps, guess))
        self.output_names, self.gap_joints = tuple(names), tuple(joints)
        self._compiled = compiled
        self._loading, self._runs, self._asked = {}, {}, {}
        self.layout = layout
        # whether every function runs as machine code (False: some in the virtual machine, for
        # want of a compiler or, by default, while the background build of a new layout runs)
        self.compiled = all(is_compiled(f) for f in (newton, lock, level, outputs))
        start_background()

    def loading(self, steps: int) -> Direct:
        if steps not in self._loading:
            (fn, _), = made_all([loading_spec(self.layout, steps)], self._compiled)
            self._loading[steps] = Direct(fn)
            start_background()
        return self._loading[steps]

    def run(self, steps: int, tensions_requested: int, tolerance: float, contact_mm: float) -> Direct | None:
        """A single design's whole loading as one call (:func:`run_function`) of these functions, for
        ``steps`` and that many requested tensions, nothing compiled; None until it is asked for the
        ``RUN_FROM``-th time (then made, once)."""
        key = (steps, tensions_requested, tolerance, contact_mm)
        if key not in self._runs:
            self._asked[key] = self._asked.get(key, 0) + 1
            if self._asked[key] < RUN_FROM:
                return None
            functions = (self.guess.fn, self.newton.fn, self.loading(steps).fn, self.lock.fn)
            self._runs[key] = Direct(run_function(functions, self.outputs.fn, self.layout, self.gap_joints, steps,
                                                  tensions_requested, tolerance, contact_mm), numbers=(0,))
        return self._runs[key]


def layout_specs(layout: Layout) -> list[tuple]:
    """The :func:`made_all` specs of :class:`Evaluators`' functions for ``layout`` (a loading's
    but its steps, :func:`loading_spec`)."""
    return [("newton", f"newton {layout!r}", lambda: (newton_function(layout), None), cache_always),
            ("lock", f"lock {layout!r}", lambda: (lock_function(layout), None), cache_always),
            ("level", f"level {layout!r}", lambda: (level_function(layout), None), cache_always),
            ("outputs", f"outputs {layout!r}", lambda: outputs_function(layout), cache_always),
            ("gaps", f"gaps {layout!r}", lambda: gap_function(layout), bool),
            ("guess", f"guess {layout!r}", lambda: (guess_function(layout), None), cache_always)]


def loading_spec(layout: Layout, steps: int) -> tuple:
    """The :func:`made_all` spec of the loading's steps (``design_loading_function``)."""
    return ("design_loading", f"design_loading {layout!r} {steps}",
            lambda: (design_loading_function(layout=layout, steps=steps), None), cache_always)


def summary_spec(layout: Layout, steps: int, tensions_requested: int, tolerance: float, contact_mm: float) -> tuple:
    """The :func:`made_all` spec of a batch's :func:`summary_function` (with its output names):
    looked up by how it is made, so that a process whose cache has it neither makes it (0.7 s
    for CD~-CD~-C on this project's machine) nor serializes it to find its key (0.2 s, 5 MB)."""
    return ("summary", f"summary {layout!r} {steps} {tensions_requested} {tolerance!r} {contact_mm!r}",
            lambda: summary_function(layout, steps, tensions_requested, tolerance, contact_mm), cache_always)


_LAID_OUT: set = set()  # (layout, steps, summary) that compile_layout built this process


def compile_layout(layout: Layout, steps: int, summary: tuple | None = None) -> Evaluators:
    """A layout's loading functions for ``steps`` compiled now (and the batch's summary, given the
    rest of its :func:`summary_spec` arguments), in one build: a compiler per core. Its
    :class:`Evaluators` (compiled)."""
    if (layout, steps, summary) not in _LAID_OUT:  # (a run that loads many designs of a layout asks each time)
        made_all([*layout_specs(layout), loading_spec(layout, steps),
                  *([summary_spec(layout, steps, *summary)] if summary else [])], True)
        _LAID_OUT.add((layout, steps, summary))
    fns = evaluators(layout, compiled=True)
    fns.loading(steps)
    return fns


def start_background() -> None:
    """Start the builder of what this run handed to the background (``cached_or_background``)."""
    background = sys.modules.get("tpsopt.solvers.background")
    if background is not None:  # (else nothing was handed over: a run whose functions were all cached)
        background.start()


def is_compiled(fn: ca.Function) -> bool:
    return any(fn is loaded for _, loaded in _COMPILED.values())


def evaluators(layout: Layout, compiled: bool | None = None) -> Evaluators:
    """The layout's :class:`Evaluators`: compiled (``True``, built now if the cache lacks them), in
    the virtual machine (``False``), or, by default (``TPSOPT_JIT`` unset), compiled where the disk
    cache has them and otherwise in the virtual machine at once while a background process builds
    them for the next run. ``TPSOPT_JIT=1`` forces the first, ``TPSOPT_JIT=0`` the second."""
    return _evaluators(layout, run_settings().jit if compiled is None else compiled)


@lru_cache(maxsize=256)
def _evaluators(layout: Layout, compiled: bool | None) -> Evaluators:
    return Evaluators(layout, compiled)


def _loading_inputs(layout: Layout, steps: int, tensions_requested: int):
    """MX symbols of a design's loading: parameters, FDS share, step tensions (1 x steps, N) and the
    requested tensions (1 x m, N)."""
    return (ca.MX.sym("p", len(layout.parameter_names())), ca.MX.sym("fds_share"),
            ca.MX.sym("tensions_N", 1, steps), ca.MX.sym("requested_N", 1, tensions_requested))


def loading_graph(functions, layout: Layout, gap_joints, p, share, tensions, requested, tolerance: float,
                  contact_mm: float) -> dict:
    """A design's loading on MX symbols, by the rules of ``tpsopt.solvers.loading.simulate`` where
    each step locks at most one joint: the unloaded state (``x0``), the steps (``states``,
    ``locked``; ``first``: 1 where a joint locks), per joint its lock event (found, tension N,
    state, locks after; found only where it locks within a step and the lock solve converges
    inside it), per requested tension its exact state (state, residual, the locks of the recorded
    state it starts from: of highest tension at most it, a lock event before a step of equal
    tension), and ``ok``: 0 where the design needs what only ``simulate``'s step-by-step path
    does (an unloaded state or a step Newton leaves above ``tolerance``, a NaN included; pulleys
    that meet across an unlocked joint, their gap at most ``contact_mm``; two joints locking in one
    step; an exact state plain Newton does not find). ``functions``: the guess, Newton, design
    loading and lock functions (``guess_function``, ``newton_function``, ``design_loading_function``,
    ``lock_function``), symbolic or compiled; ``gap_joints``: the joints of the gaps' rows."""
    guess, newton, loading, lock = functions
    zeros3 = ca.DM.zeros(3)
    x0, r0 = newton(guess(p), p, 0, share, zeros3)
    S, residuals, L, gaps = loading(x0, tensions, p, share)
    S_prev = ca.horzcat(x0, S[:, :-1])
    L_prev = ca.horzcat(zeros3, L[:, :-1])
    T_prev = ca.horzcat(ca.DM(0), tensions[:, :-1])
    first = L - L_prev  # 1 in the step where a joint locks
    # (counts of comparisons, not their maximum: fmax passes over a NaN)
    ok = ca.logic_and(r0 <= tolerance, ca.sum2(residuals <= tolerance) == residuals.shape[1])
    for row, j in enumerate(gap_joints):
        ok = ca.logic_and(ok, ca.mmax(ca.if_else(L[j, :] < 0.5, contact_mm - gaps[row, :], -1)) < 0)
    ok = ca.logic_and(ok, ca.mmax(ca.sum1(first)) <= 1)  # one joint per step
    limits = ca.vertcat(*[p[layout.parameter_names().index(f"limit_{j}_deg")] * RAD_PER_DEG for j in JOINTS])
    events = []  # per joint: (found, tension, state, locks after)
    for j in range(3):
        e = first[j, :].T
        x_start, t_start, t_now = ca.mtimes(S_prev, e), ca.mtimes(T_prev, e), ca.mtimes(tensions, e)
        before = ca.mtimes(L_prev, e)
        guess_t = ca.if_else(limits[j] - x_start[j] > 0, t_start + (t_now - t_start) * 0.5, t_start)
        z, r = lock(ca.vertcat(x_start, guess_t), p, share, before, ca.DM(np.eye(3)[j]))
        found = ca.logic_and(ca.logic_and(ca.sum1(e) > 0.5, r <= tolerance),
                             ca.logic_and(t_start - 1e-9 <= z[-1], z[-1] <= t_now + 1e-9))
        events.append((found, z[-1], z[:-1], before + ca.DM(np.eye(3)[j])))
    exact = []
    for m in range(requested.shape[1]):
        t = requested[m]
        mask = tensions <= t + 1e-12
        last = mask - ca.horzcat(mask[:, 1:], ca.DM(0))
        has_step = ca.sum2(last) > 0.5
        # the recorded state of highest tension up to t, a non-step before a step of equal tension
        best_t, best_x, best_lock, best_step = ca.MX(0), x0, ca.MX(zeros3), ca.MX(0)
        candidates = [(has_step, ca.mtimes(tensions, last.T), ca.mtimes(S, last.T), ca.mtimes(L, last.T), 1)]
        candidates += [(ca.logic_and(f, te <= t + 1e-12), te, xe, le, 0) for f, te, xe, le in events]
        for exists, tc, xc, lc, is_step in candidates:
            better = ca.logic_and(exists, ca.logic_or(tc > best_t, ca.logic_and(tc == best_t,
                                                                                 (1 - is_step) > (1 - best_step))))
            best_t, best_x = ca.if_else(better, tc, best_t), ca.if_else(better, xc, best_x)
            best_lock, best_step = ca.if_else(better, lc, best_lock), ca.if_else(better, is_step, best_step)
        x_t, r_t = newton(best_x, p, t, share, best_lock)
        ok = ca.logic_and(ok, r_t <= tolerance)
        exact.append((x_t, r_t, best_lock))
    return {"x0": x0, "states": S, "locked": L, "first": first, "events": events, "exact": exact, "ok": ok}


RUN_OUTPUTS = ("ok", "lock_step", "state_tensions_N", "states", "locked", "outputs")


def run_function(functions, outputs: ca.Function, layout: Layout, gap_joints, steps: int, tensions_requested: int,
                 tolerance: float, contact_mm: float) -> ca.Function:
    """A single design's whole loading as one call (``tpsopt.solvers.loading.simulate``), made of
    the layout's functions as they are (compiled or not: an MX function calling them, nothing new
    to compile): :func:`loading_graph`, and every state it solved with its tension (N), locks and
    ``outputs``, in the order x0, the steps, the three lock events (meaningful where found), the
    exact states (with the locks they started from).

    (p, fds_share, tensions[1 x steps], requested[1 x m]) -> ``RUN_OUTPUTS``: ``ok`` (as
    :func:`loading_graph`'s), the step in which each joint's lock event was found (1 x 3, -1: none),
    then tensions, states, locks and outputs of all 1 + steps + 3 + m states.
    """
    p, share, tensions, requested = _loading_inputs(layout, steps, tensions_requested)
    g = loading_graph(functions, layout, gap_joints, p, share, tensions, requested, tolerance, contact_mm)
    events, exact = g["events"], g["exact"]
    x = ca.horzcat(g["x0"], g["states"], *[x for _, _, x, _ in events], *[x for x, _, _ in exact])
    t = ca.horzcat(ca.DM(0), tensions, *[t for _, t, _, _ in events], requested)
    locked = ca.horzcat(ca.DM.zeros(3), g["locked"], *[lk for _, _, _, lk in events], *[lk for _, _, lk in exact])
    numbers = ca.DM(np.arange(steps)).T
    step = ca.horzcat(*[ca.if_else(found, ca.mtimes(numbers, g["first"][j, :].T), -1)
                        for j, (found, _, _, _) in enumerate(events)])
    return ca.Function("run", [p, share, tensions, requested],
                       [g["ok"], step, t, x, locked, outputs.map(x.shape[1])(x, p, t, share)],
                       ["p", "fds_share", "tensions_N", "requested_N"], list(RUN_OUTPUTS))


@lru_cache(maxsize=64)
def summary_function(layout: Layout, steps: int, tensions_requested: int, tolerance: float, contact_mm: float):
    """A design's whole loading and its summary as one function, for batches (mapped over the
    designs of a layout, compiled once): the guess and Newton solve of the unloaded state, the
    steps, each joint's exact lock state, the exact states at the requested tensions and the
    outputs, by the same rules as ``tpsopt.solvers.loading.simulate``.

    (p, fds_share, tensions[1 x steps], requested[1 x m], target) ->
    (ok, rof at each requested tension [m], lock tension per joint [3] (NaN: none up to the target),
    outputs at the target and at the unloaded state [the names of ``outputs_function``])

    ``ok`` is 0 where the design needs what only ``simulate`` does (a step to re-solve, pulleys
    that meet, two joints locking in one step, an exact state plain Newton does not find).
    """
    p, share, tensions, requested = _loading_inputs(layout, steps, tensions_requested)
    target = ca.MX.sym("target_N")
    g = loading_graph((guess_function(layout), newton_function(layout), design_loading_function(layout, steps),
                       lock_function(layout)), layout, gap_function(layout)[1], p, share, tensions, requested,
                      tolerance, contact_mm)
    locks = ca.vertcat(*[ca.if_else(ca.logic_and(f, t <= target + 1e-9), t, np.nan) for f, t, _, _ in g["events"]])
    outputs, names = outputs_function(layout)
    rofs, final = [], None
    for m, (x_t, _, _) in enumerate(g["exact"]):
        t = requested[m]
        y = outputs(x_t, p, t, share)
        rofs.append(y[names.index("rof_deg")])
        final = ca.if_else(t == target, y, final) if final is not None else y
    start = outputs(g["x0"], p, 0, share)  # the unloaded state's, for the excursion and the energy stored
    return ca.Function("summary", [p, share, tensions, requested, target],
                       [g["ok"], ca.vertcat(*rofs), locks, final, start],
                       ["p", "fds_share", "tensions_N", "requested_N", "target_N"],
                       ["ok", "rof_deg", "lock_tension_N", "outputs", "start"]), names
