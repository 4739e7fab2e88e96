"""An isometric pinch: the fingertip held where it first touches the object, against tension.

The loading (``tpsopt.solvers.loading``) treats contacts as frictionless: pulled on, a fingertip
on a plane slides over it. With friction it sticks: from the tension at which the distal phalanx
first touches (bisected), its contact point, a material point of the phalanx, stays at the point
of the object it touched, and the object pushes back with whatever force F (N, both components)
the equilibrium needs. Unknowns of a step: the state (with the distal push of the frictionless
model held at 0) and F; equations: the equilibrium with F's joint moments added (every joint free
to reach its limit, the other phalanges' frictionless contacts as before) and the contact point
at its place. The pinch holds while F's tangential part is within the friction cone,
|F_t| <= mu F_n (``object.friction``); it slips or lifts off where not, and the branch stops there
(bisected). A semismooth Newton with exact CasADi Jacobians solves each step from the last.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import casadi as ca
import numpy as np

from tpsopt.model.contact import contact_geometry, contact_index, local_point
from tpsopt.model.geometry import finger_geometry
from tpsopt.model.statics import residual
from tpsopt.names import JOINTS
from tpsopt.solvers.functions import Symbols
from tpsopt.solvers.loading import RESIDUAL_TOLERANCE, plan_loading
from tpsopt.solvers.model_inputs import layout_of, parameter_vector, parameters_of
from tpsopt.solvers.newton import bisect, in_halves, newton

DISTAL = 2
NEWTON_TOL = 1e-10
MAX_ITERATIONS = 40
MAX_HALVINGS = 8
ONSET_TOL = 1e-9  # relative: the bisections of the onset and of where the pinch stops holding
PUSHING_N = 1e-12


@lru_cache(maxsize=32)
def stick_function(layout) -> ca.Function:
    """(rows, d rows / dz) of the held fingertip, z = (state, F), given the parameters, the
    tension, the FDS share, the contact point's place P0 (mm) and its place on the distal phalanx
    (xi, eta in its frame, mm: ``contact.local_point``)."""
    s = Symbols(layout)
    force, place, local = ca.SX.sym("F_N", 2), ca.SX.sym("P0_mm", 2), ca.SX.sym("local_mm", 2)
    point = held_point(finger_geometry(layout, s.params, s.state), (local[0], local[1]))
    rows = residual(layout, s.params, s.state, s.tension, s.share, [0.0, 0.0, 0.0],
                    extra_force=(DISTAL, point, (force[0], force[1])))
    rows[contact_index(layout, DISTAL)] = s.x[contact_index(layout, DISTAL)]  # the held force replaces it
    rows += [point[0] - place[0], point[1] - place[1]]
    z = ca.vertcat(s.x, force)
    f = ca.vertcat(*rows)
    return ca.Function("pinch", [z, s.p, s.tension, s.share, place, local], [f, ca.jacobian(f, z)])


def held_point(geometry, local_mm):
    """World position of the distal phalanx's point at ``local_mm`` (xi, eta in its frame, mm):
    where the fingertip touched, on its edge or its rounded pad."""
    return geometry.frames[DISTAL + 1].to_world(local_mm)


@dataclass
class PinchResult:
    """The held fingertip from its onset: tensions (N), states, the object's force on it (N, world
    frame), its normal and tangential parts (N) and the friction they need; ``summary``."""

    onset_N: float | None
    tensions_N: np.ndarray
    states: np.ndarray
    force_N: np.ndarray
    normal_N: np.ndarray
    tangential_N: np.ndarray
    summary: dict = field(default_factory=dict)

    @property
    def friction_needed(self) -> np.ndarray:
        """|F_t| / F_n at each state."""
        return np.abs(self.tangential_N) / np.maximum(self.normal_N, 1e-300)

    @property
    def held_force_N(self) -> float:
        """The fingertip's normal force at the end if it holds all the way there, else 0, N."""
        return float(self.normal_N[-1]) if self.summary.get("holds") else 0.0

    @property
    def curve(self):
        """The held states as a DataFrame: ``tension_N``, the joint angles (deg), the object's force
        on the fingertip (world frame and normal / tangential, N) and the friction it needs."""
        import pandas as pd

        data = {"tension_N": self.tensions_N}
        data.update({f"theta_{j}_deg": np.degrees(self.states[:, k]) for k, j in enumerate(JOINTS)})
        data.update(force_x_N=self.force_N[:, 0], force_y_N=self.force_N[:, 1], normal_N=self.normal_N,
                    tangential_N=self.tangential_N, friction_needed=self.friction_needed)
        return pd.DataFrame(data)


def pinch(loading, tension_N: float | None = None, steps: int | None = None) -> PinchResult:
    """Hold the fingertip where it first touches, and pull on to ``tension_N``.

    Parameters
    ----------
    loading : LoadingResult
        A design with an object, loaded (frictionless) at least until its fingertip touches.
    tension_N : float, optional
        Where the pinch ends (default the loading's final tension).
    steps : int, optional
        Tension steps from the onset (default the design's ``loading.steps``).

    Returns
    -------
    PinchResult
        ``summary``: ``onset_N``, at the end ``fingertip_normal_N``, ``fingertip_tangential_N`` and
        ``friction_needed``, ``holds`` (within ``object.friction`` all the way), ``slips_at_N`` or
        ``lifts_off_at_N`` where it stops holding (None if it holds).
    """
    design = loading.design
    layout = layout_of(design)
    p, params = parameter_vector(design, layout), parameters_of(design)
    target = float(tension_N if tension_N is not None else loading.tensions_N.max())
    onset = _onset(loading)
    if onset is None:
        empty = np.zeros((0,))
        result = PinchResult(None, empty, np.zeros((0, layout.state_size)), np.zeros((0, 2)), empty, empty)
        result.summary = {"onset_N": None, "holds": None, "note": "the fingertip does not touch the object"}
        return result
    t0, x0 = onset
    place, local, normal = _contact_place(layout, params, x0)
    fn, share = stick_function(layout), design.loading.fds_share

    def solve_at(z, tension):
        return newton(lambda y: fn(y, p, tension, share, place, local), z, NEWTON_TOL, MAX_ITERATIONS)

    mu = params["object.friction"]
    z = np.concatenate([x0, [0.0, 0.0]])
    tensions, zs = [t0], [z.copy()]
    stop = None
    count = max(1, round((steps or design.loading.steps) * (target - t0) / max(target, 1e-12)))
    for t in t0 + (target - t0) * np.arange(1, count + 1) / count:
        z_new, norm = in_halves(solve_at, z, tensions[-1], float(t), NEWTON_TOL, MAX_HALVINGS)
        if not norm <= NEWTON_TOL:
            stop = ("failure", float(t))
            break
        reason = _broken(z_new[-2:], normal, mu)
        if reason:  # where it stops holding, a failed trial counted as beyond
            before, z_before, _ = bisect(lambda y, _, b: solve_at(y, b), z, tensions[-1], float(t),
                                         lambda y: _broken(y[-2:], normal, mu), NEWTON_TOL, ONSET_TOL,
                                         failure_crosses=True)
            stop = (reason, float(before))
            if before > tensions[-1]:  # the last held state: where it stops holding
                tensions.append(float(before))
                zs.append(z_before.copy())
            break
        z = z_new
        tensions.append(float(t))
        zs.append(z.copy())
    zs = np.array(zs)
    forces = zs[:, -2:]
    tangent = np.array([-normal[1], normal[0]])
    result = PinchResult(t0, np.array(tensions), zs[:, :-2], forces, forces @ normal, forces @ tangent)
    result.summary = _summary(result, mu, stop, target)
    return result


def _summary(result: PinchResult, mu: float, stop, target: float) -> dict:
    needed = result.friction_needed
    out = {"onset_N": result.onset_N, "friction": mu, "end_N": float(result.tensions_N[-1]),
           "fingertip_normal_N": float(result.normal_N[-1]), "fingertip_tangential_N": float(result.tangential_N[-1]),
           "friction_needed": float(needed[-1]) if len(needed) > 1 else 0.0,
           "holds": stop is None, "slips_at_N": None, "lifts_off_at_N": None, "failure": None}
    if stop is not None:
        kind, at = stop
        key = {"slips": "slips_at_N", "lifts off": "lifts_off_at_N", "failure": "failure"}[kind]
        out[key] = at if kind != "failure" else f"no held equilibrium found beyond {result.tensions_N[-1]:.4g} N"
    out["target_N"] = target
    return out


def _onset(loading):
    """(tension, state) where the distal phalanx first pushes on the object, bisected from the
    frictionless loading's recorded states; None if it never does."""
    column = loading.column("contact_force_distal_N")
    rows = [k for k, e in enumerate(loading.events) if e != "at"]
    touching = [k for k in rows if column[k] > PUSHING_N]
    if not touching:
        return None
    k = touching[0]
    before = rows[rows.index(k) - 1] if rows.index(k) else k
    low, high = float(loading.tensions_N[before]), float(loading.tensions_N[k])
    locked = loading.locked[:, before].astype(float)
    run = plan_loading(loading.design).run
    distal = contact_index(run.layout, DISTAL)
    low, x, _ = bisect(lambda y, _, t: run.solve(y, t, locked), loading.states[:, before].copy(), low, high,
                       lambda y: y[distal] > PUSHING_N, RESIDUAL_TOLERANCE, ONSET_TOL)
    return low, x


def _contact_place(layout, params, state):
    """Where the fingertip touches at the onset: the object's point P0 (mm), its place on the
    distal phalanx (xi, eta in its frame, mm) and the object's unit normal there (toward the finger)."""
    geometry = finger_geometry(layout, params, list(state))
    _, point, push = contact_geometry(layout, params, geometry, DISTAL)
    local = np.array([float(v) for v in local_point(geometry, DISTAL, point)])
    return np.array(point, dtype=float), local, np.array(push, dtype=float)


def _broken(force, normal, mu):
    """Why a held fingertip's force is not possible: it would pull ("lifts off") or leave the
    friction cone ("slips"); None if neither."""
    fn = float(force @ normal)
    ft = float(force @ np.array([-normal[1], normal[0]]))
    if fn < 0:
        return "lifts off"
    if abs(ft) > mu * fn:
        return "slips"
    return None
