"""The design optimisation: an IPOPT nonlinear program on the symbolic model, verified by loading.

Unknowns: the free design values (scaled to [0, 1] over their bounds, ``tpsopt.optimize.space``),
the equilibrium state at the loading tension (joint angles, flexible pulleys' reach and tilt) per
stiffness scenario and, for min-max objectives, an epigraph variable. Constraints: the equilibrium
rows of ``tpsopt.model.statics.equilibrium_rows`` with each complementarity pair (gap, force)
written out as gap >= 0, force >= 0, ``gap * force <= eps``, eps driven to 1e-9 by warm-started
solves; bowstringing per joint and tendon, stress per pulley (|axial| + |bending| as four smooth
rows), ROF, and the geometric constraints that keep the layout valid.

The program is assembled from small row builders: :func:`equilibrium_constraints`,
:func:`requirement_constraints`, :func:`geometry_constraints` and the objective.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from tpsopt.control import checkpoint, solver_output_to_stderr
from tpsopt.design.domain import stiffness_band_corners
from tpsopt.design.problem import BOUND_KEYS, Problem
from tpsopt.model.contact import FORCE_SCALE_N, along_phalanx, contact_geometry, contact_index, contact_pairs
from tpsopt.model.geometry import finger_geometry
from tpsopt.model.outputs import pulley_stress_MPa, state_outputs
from tpsopt.model.statics import (
    RAD_PER_DEG,
    equilibrium_rows,
    evaluate,
    release_capacity_Nmm_per_N,
    stiffness_Nmm_per_rad,
)
from tpsopt.names import JOINTS, PHALANGES, bowstringing_column, stiffness_parameter, stress_column
from tpsopt.optimize.limits import BACKOFF, extra_metrics, objective_value
from tpsopt.optimize.space import DesignSpace
from tpsopt.solvers.inputs import layout_of, parameter_vector
from tpsopt.solvers.pinch import DISTAL, held_point

EPSILONS = (1e-4, 1e-7, 1e-9)
SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
# Iterations of the exact-Hessian solve per relaxation stage before a stalled start is solved
# again with a quasi-Newton Hessian (``Program.solve``); typical starts need 20-120.
EXACT_ITERATIONS = 150
DEFAULT_IPOPT = {"tol": 1e-9, "acceptable_tol": 1e-6, "max_iter": 400, "print_level": 0, "sb": "yes",
                 "mu_strategy": "adaptive"}

CONTACT_FORCE_MAX_N = 1e4  # a bound of the program variables, far above any grasp


@dataclass
class Rows:
    """Constraint rows g with bounds lbg <= g <= ubg, collected by the builders."""

    g: list = field(default_factory=list)
    lbg: list = field(default_factory=list)
    ubg: list = field(default_factory=list)

    def add(self, expr, low, high) -> None:
        n = expr.shape[0] if hasattr(expr, "shape") else 1
        self.g.append(expr)
        self.lbg += [low] * n
        self.ubg += [high] * n

    def extend(self, other: Rows) -> None:
        self.g += other.g
        self.lbg += other.lbg
        self.ubg += other.ubg


def equilibrium_constraints(layout, params, state, statics, eps) -> tuple[Rows, list]:
    """The equilibrium with relaxed complementarities: per pair force >= 0, gap >= 0,
    gap * force <= eps; the bar balances == 0. Returns the rows and the products gap * force."""
    rows, products = Rows(), []
    joint_pairs, pulley_rows = equilibrium_rows(layout, params, state, statics)
    for gap, moment, *stop in joint_pairs:
        if stop:  # a hyperextension stop: the moment's sign is free, each side relaxed like the limit
            rows.add(stop[0], 0.0, ca.inf)
            rows.add(-moment * stop[0] - eps, -ca.inf, 0.0)
            products.append(-moment * stop[0])
        else:
            rows.add(moment, 0.0, ca.inf)
        rows.add(gap, 0.0, ca.inf)
        rows.add(moment * gap - eps, -ca.inf, 0.0)
        products.append(moment * gap)
    for balance, (gap, force) in pulley_rows:
        rows.add(balance, 0.0, 0.0)
        rows.add(force, 0.0, ca.inf)
        rows.add(force * gap - eps, -ca.inf, 0.0)
        products.append(force * gap)
    for gap, force in contact_pairs(statics.contacts):  # the object's push (its bound: >= 0)
        rows.add(gap, 0.0, ca.inf)
        rows.add(force * gap - eps, -ca.inf, 0.0)
        products.append(force * gap)
    return rows, products


def bowstringing_terms(layout, outputs, joints) -> list:
    """Bowstringing per tendon at each constrained joint, mm."""
    return [outputs[f"bowstringing_{t.name}_{joint}_mm"] for t in layout.tendons for joint in joints
            if f"bowstringing_{t.name}_{joint}_mm" in outputs]


def stress_terms(layout, statics, params) -> list:
    """Pulley stress as four smooth rows per pulley, +-axial +-bending, MPa (their max is |a| + |b|)."""
    terms = []
    for i in range(len(layout.pulleys)):
        axial, bending, _ = pulley_stress_MPa(layout, statics, params, i)
        terms += [s1 * axial + s2 * bending for s1 in (1, -1) for s2 in (1, -1)]
    return terms


def release_margins(layout, params, statics, fds_share, extends_N):
    """Per joint, how far its spring moment is past what the released tendon can still hold at
    ``extends_N``, over the joint's stiffness, rad: the finger starts to extend above that tension
    (``tpsopt.model.statics.release_onset_N`` >= it) if any joint's margin is >= 0."""
    capacity = release_capacity_Nmm_per_N(layout, params, statics, fds_share)
    return [(statics.spring_moment_Nmm[j] - extends_N * capacity[j]) / stiffness_Nmm_per_rad(params, j)
            if capacity[j] is not None else -1.0 for j in range(3)]  # a joint no tendon spans never extends first


def requirement_constraints(bound: dict, rof, bw_terms, ps_terms, full_flexion_deg: float = math.inf) -> Rows:
    """Bowstringing, stress and ROF limits, each scaled by its bound (a program parameter) and
    kept ``BACKOFF`` inside it, so that the verified value meets the limit."""
    rows = Rows()
    if "bowstringing_mm_max" in bound:
        for b in bw_terms:
            rows.add(b / bound["bowstringing_mm_max"] - 1, -ca.inf, -BACKOFF)
    if "pulley_stress_MPa_max" in bound:
        for sv in ps_terms:
            rows.add(sv / bound["pulley_stress_MPa_max"] - 1, -ca.inf, -BACKOFF)
    if "rof_deg_min" in bound:
        # inside the limit, but never past full flexion (where the loading's ROF is exact)
        aim = ca.fmin(bound["rof_deg_min"] * (1 + BACKOFF), full_flexion_deg)
        rows.add(1 - rof / aim, -ca.inf, 0.0)
    return rows


def geometry_constraints(layout, params, free_targets) -> list:
    """Expressions >= 0 that keep every free pulley and insertion on bone, in order, bars apart,
    and each insertion clear of the pulleys its tendon passes (and distal to the others)."""
    lf = params["flexure_length_mm"]
    lengths = [params[f"length_{p}_mm"] for p in PHALANGES]
    items = [(p.phalanx, f"{p.name}.", i) for i, p in enumerate(layout.pulleys)]
    items += [(t.insertion_phalanx, f"{t.name}.insertion.", None) for t in layout.tendons]

    def free(prefix):
        return any(target.startswith(prefix) for target in free_targets)

    def at(prefix):
        return params[f"{prefix}at_mm"]

    def width(prefix):
        return params[f"{prefix}width_mm"]

    exprs = []
    for phalanx, prefix, _ in items:
        if free(prefix):
            exprs += [at(prefix) - lf / 2, lengths[phalanx] - lf / 2 - at(prefix)]
    pulleys = [it for it in items if it[2] is not None]
    for (pa, a, _), (pb, b, _) in zip(pulleys[:-1], pulleys[1:], strict=True):
        if pa == pb and (free(a) or free(b)):
            exprs.append(at(b) - at(a) - (width(a) + width(b)) / 2)
    for t in layout.tendons:
        ins = f"{t.name}.insertion."
        for i, p in enumerate(layout.pulleys):
            if p.phalanx == t.insertion_phalanx and (free(ins) or free(f"{p.name}.")):
                if i in t.pulleys:
                    exprs.append(at(ins) - width(ins) / 2 - at(f"{p.name}.") - width(f"{p.name}.") / 2)
                else:
                    exprs.append(at(f"{p.name}.") - at(ins))
    return exprs


@dataclass(frozen=True)
class LoadingCase:
    """A further equilibrium a spec asks for: ``full`` flexion (every joint at its limit) at
    ``tension_N``, or a ``posture`` (least joint angles, deg) at ``tension_N``."""

    kind: str
    tension_N: float
    theta_deg_min: tuple = ()

    def angles_low_rad(self, limits_rad) -> list[float]:
        """Lower bounds of the joint angles in this case, rad (kept ``BACKOFF`` inside a posture's)."""
        if self.kind == "full":
            return list(limits_rad)
        least = dict(self.theta_deg_min)
        return [math.radians(least[j]) + BACKOFF if j in least else -math.pi / 2 for j in JOINTS]


def loading_cases(constraints: dict) -> list[LoadingCase]:
    """The spec requirements of a problem's constraints as loading cases: full flexion at
    ``full_flexion_tension_N_max`` (less ``BACKOFF``, so the lock tensions meet it), a posture."""
    cases = []
    if "full_flexion_tension_N_max" in constraints:
        cases.append(LoadingCase("full", constraints["full_flexion_tension_N_max"] * (1 - BACKOFF)))
    if "posture" in constraints:
        posture = constraints["posture"]
        cases.append(LoadingCase("posture", posture["tension_N"], tuple(posture["theta_deg_min"].items())))
    return cases


def state_metrics(layout, outputs: dict, joints) -> dict:
    """ROF, Bw (over ``joints``) and PS of one state's named outputs (``state_outputs``)."""
    bw = [outputs[bowstringing_column(j)] for j in joints if bowstringing_column(j) in outputs]
    ps = [outputs[stress_column(p.name)] for p in layout.pulleys]
    return {"rof_deg": float(outputs["rof_deg"]), "bowstringing_mm": float(max(bw)),
            "pulley_stress_MPa": float(max(ps)) if ps else 0.0}


def _list(x) -> list:
    return [x[i] for i in range(x.shape[0])]


def _scaled_stiffness(params: dict, multipliers) -> dict:
    """Parameters with each joint's stiffness scaled by its multiplier (a stiffness scenario)."""
    scaled = dict(params)
    for j, joint in enumerate(JOINTS):
        scaled[stiffness_parameter(joint)] = params[stiffness_parameter(joint)] * multipliers[j]
    return scaled


class Program:
    """The NLP of one problem, built once (CasADi functions and the IPOPT solver) and solved per start.

    The constraint bounds are NLP parameters, so one program serves every point of a Pareto sweep.
    With a stiffness band, each stiffness scenario has its own equilibrium state and the objective
    and constraints hold for all of them (worst case).
    """

    def __init__(self, problem: Problem, extra_bounds=()):
        self.problem = problem
        self.space = DesignSpace(problem)
        self.layout = layout_of(problem.design)
        # the nominal finger, plus the corners of the robust.stiffness_band box when there is one
        self.scenarios = stiffness_band_corners(problem.robust.get("stiffness_band"))
        self.active = [k for k in BOUND_KEYS if k in problem.constraints or k in extra_bounds]
        self.nu, self.nx, self.ns = len(self.space.variables), self.layout.state_size, len(self.scenarios)
        u = ca.SX.sym("u", self.nu)
        self.eps = ca.SX.sym("eps")
        self.bounds_sym = ca.SX.sym("bounds", len(self.active))
        params, tension, share = self._model_inputs(u)
        self.n_pinch = 3 * self.ns if "pinch_force_N_min" in self.active else 0
        scenario = self._scenario_function(u, params, tension, share)
        xs = [ca.SX.sym(f"x{s}", self.nx) for s in range(self.ns)]
        rows, rofs, bws, stresses, comps = Rows(), [], [], [], []
        # where the released finger starts to extend, at least ``extends`` (the bound, or the
        # objective's epigraph variable): max over joints of a margin >= 0, exactly, with a weight
        # per joint on the simplex and sum(weight * margin) >= 0 (its largest value over the simplex)
        extends, self.release_epi = self._release_target()
        self.n_pick = 3 * self.ns if extends is not None else 0
        pick = ca.SX.sym("pick", self.n_pick)
        pinch_vars = ca.SX.sym("pinch", self.n_pinch)
        equilibrium = self._equilibrium_function(u, params, share)  # at a given tension: cases, first touches
        held = self._pinch_rows(u, params, tension, equilibrium, pinch_vars, rows, comps)
        for s, m in enumerate(self.scenarios):
            force, xi, place = held[s][:3] if held else (ca.DM.zeros(2), 0.0, ca.DM.zeros(2))
            g_s, rof_s, bw_s, ps_s, comp_s, release_s = scenario(u, xs[s], ca.DM(m), self.eps, self.bounds_sym,
                                                                 0.0 if extends is None else extends, force, xi, place)
            rows.extend(Rows([g_s], self._scenario_lbg, self._scenario_ubg))
            if self.n_pick:
                weights = pick[3 * s: 3 * s + 3]
                rows.add(ca.sum1(weights) - 1, 0.0, 0.0)
                rows.add(ca.dot(weights, release_s), 0.0, ca.inf)
            rofs.append(rof_s)
            bws.append(bw_s)
            stresses.append(ps_s)
            comps.append(comp_s)
        self.cases = loading_cases(problem.constraints)
        if "residual_flexion_deg_max" in self.active:  # the finger let go: the equilibrium at 0 N
            self.cases.append(LoadingCase("released", 0.0))
        self._case_rows(u, equilibrium, xs, rows, comps)
        xs += [h[3] for h in held]  # the first touches' states, after the cases'
        pinch_forces = [h[4] for h in held]
        if "tension_N_max" in self.active:
            rows.add(tension / self._bound("tension_N_max") - 1, -ca.inf, -BACKOFF)
        grasps = self._contact_rows(xs[: self.ns], rows)
        geometry = geometry_constraints(self.layout, params, {v.target for v in self.space.variables})
        if geometry:
            rows.add(ca.vertcat(*geometry), 0.0, ca.inf)
        X = ca.vertcat(*xs)
        epi, f, user, objective_rows = self._objective(tension, rofs, bws, stresses, grasps)
        rows.extend(objective_rows)
        self.n_epi = epi.shape[0]
        self.w = ca.vertcat(u, X, epi, pick, pinch_vars)
        self.comp_fn = ca.Function("complementarity", [self.w], [ca.mmax(ca.vertcat(*comps))])
        self.pinch_force_fn = ca.Function("pinch_force", [self.w], [ca.vertcat(*pinch_forces)]) if pinch_forces \
            else None
        self.objective_fn = ca.Function("objective", [self.w], [user])
        self.g = ca.vertcat(*rows.g)
        self.lbg, self.ubg = np.array(rows.lbg, dtype=float), np.array(rows.ubg, dtype=float)
        self.stress_all, self.bw_all = ca.vertcat(*stresses), ca.vertcat(*bws)
        self.options = {"ipopt": {**DEFAULT_IPOPT, **problem.solver}, "print_time": False, "error_on_fail": False}
        self._user_hessian_or_cap = bool({"max_iter", "hessian_approximation"} & set(problem.solver))
        exact = dict(self.options["ipopt"]) if self._user_hessian_or_cap else \
            {**self.options["ipopt"], "max_iter": EXACT_ITERATIONS}
        self.solver = ca.nlpsol("tpsopt", "ipopt", {"x": self.w, "p": ca.vertcat(self.eps, self.bounds_sym),
                                                    "f": f, "g": self.g}, {**self.options, "ipopt": exact})
        self._f, self._quasi_newton_solver, self.quasi_newton_retries = f, None, 0
        self._tie = {}

    # builders

    def _bound(self, key):
        return self.bounds_sym[self.active.index(key)]

    def _case_rows(self, u, equilibrium, xs, rows: Rows, comps: list) -> None:
        """A spec's full flexion and posture, and the finger let go: one more equilibrium per case
        and scenario, at its tension (its state appended to ``xs``, its rows to ``rows``)."""
        for m in self.scenarios:
            for case in self.cases:
                xs.append(ca.SX.sym(f"x_{case.kind}", self.nx))
                g_c, comp_c = equilibrium(u, xs[-1], ca.DM(m), case.tension_N, self.eps)
                rows.extend(Rows([g_c], self._equilibrium_lbg, self._equilibrium_ubg))
                comps.append(comp_c)
                if case.kind == "released":
                    rows.add((xs[-1][0] + xs[-1][1] + xs[-1][2]) / RAD_PER_DEG
                             - self._bound("residual_flexion_deg_max"), -ca.inf, -BACKOFF)

    def _pinch_rows(self, u, params, tension, equilibrium, extra, rows: Rows, comps: list) -> list:
        """A fingertip held where it first touched (``tpsopt.solvers.pinch``), per scenario: the
        first touch, an equilibrium at a tension T_on <= T with the distal gap and push zero; the
        state at T (the scenario's own) is then the held one, with the object's force F at the
        touched point (``_scenario_function``); F's normal part at least the bound and within the
        friction cone. Returns per scenario (F, the touched point's place along the distal phalanx
        mm, its place mm, the first touch's state, F_n); empty without a held fingertip."""
        out = []
        for s, m in enumerate(self.scenarios if self.n_pinch else ()):
            scaled = _scaled_stiffness(params, ca.DM(m))
            onset = ca.SX.sym("x_onset", self.nx)
            t_on, force = extra[3 * s], extra[3 * s + 1: 3 * s + 3]
            g, comp = equilibrium(u, onset, ca.DM(m), t_on, self.eps)
            rows.extend(Rows([g], self._equilibrium_lbg, self._equilibrium_ubg))
            comps.append(comp)
            geometry = finger_geometry(self.layout, scaled, _list(onset))
            gap, place, normal = contact_geometry(self.layout, scaled, geometry, DISTAL)
            xi = along_phalanx(geometry, DISTAL, place)
            rows.add(ca.vertcat(onset[contact_index(self.layout, DISTAL)], gap), 0.0, 0.0)  # it touches, no push
            rows.add(tension - t_on, 0.0, ca.inf)
            f_n = force[0] * normal[0] + force[1] * normal[1]
            f_t = -force[0] * normal[1] + force[1] * normal[0]
            mu = scaled["object.friction"]
            rows.add(ca.vertcat(mu * f_n - f_t, mu * f_n + f_t), 0.0, ca.inf)
            rows.add(f_n / self._bound("pinch_force_N_min") - 1, BACKOFF, ca.inf)
            out.append((force, xi, ca.vertcat(place[0], place[1]), onset, f_n))
        return out

    def _contact_rows(self, xs, rows: Rows) -> list:
        """The grasp force of each scenario's state (N; empty without an object), and the rows of
        the grasp and fingertip force bounds."""
        if not self.layout.contact:
            return []
        forces = [[x[contact_index(self.layout, i)] * FORCE_SCALE_N for i in range(3)] for x in xs]
        for key, pick in (("grasp_force_N_min", sum), ("fingertip_force_N_min", lambda f: f[2])):
            if key in self.active:
                for f in forces:
                    rows.add(pick(f) / self._bound(key) - 1, BACKOFF, ca.inf)
        return [sum(f) for f in forces]

    def _release_target(self):
        """(the tension the released finger must start to extend above, or None; the objective's
        epigraph variable when it maximises that tension, else an empty symbol)."""
        epi = ca.SX.sym("t_release", 1 if self.problem.objective[1] == "release_extends" else 0)
        if epi.shape[0]:
            return epi[0], epi
        if "release_extends_N_min" in self.active:
            return self._bound("release_extends_N_min") * (1 + BACKOFF), epi
        return None, epi

    def _model_inputs(self, u):
        """Parameters (SX, by name), tension and share with the free values set from u."""
        design = self.problem.design
        names = self.layout.parameter_names()
        p0 = parameter_vector(design, self.layout)
        params = {n: ca.SX(p0[i]) for i, n in enumerate(names)}
        params, tension, share = self.space.model_inputs(u, params, ca.SX(design.loading.tension_N),
                                                         ca.SX(design.loading.fds_share))
        self.params_fn = ca.Function("params", [u], [ca.vertcat(*[params[n] for n in names]), tension, share])
        return params, tension, share

    def _scenario_function(self, u, params, tension, share) -> ca.Function:
        """One stiffness scenario's rows, ROF, bowstringing and stress terms and complementarity, as
        a function of (u, x, stiffness multipliers, eps, bounds); also builds ``outputs_fn``."""
        multipliers = ca.SX.sym("stiffness_multipliers", 3)
        scaled = _scaled_stiffness(params, multipliers)
        x = ca.SX.sym("x", self.nx)
        state = [x[i] for i in range(self.nx)]
        # a held fingertip (``_pinch_rows``): the object's force F at the touched point, which stays put
        held_force, held_xi, held_place = ca.SX.sym("F_N", 2), ca.SX.sym("xi_mm"), ca.SX.sym("place_mm", 2)
        point = held_point(finger_geometry(self.layout, scaled, state), scaled, held_xi) if self.n_pinch else None
        st = evaluate(self.layout, scaled, state, tension, share,
                      extra_force=(DISTAL, point, (held_force[0], held_force[1])) if self.n_pinch else None)
        outputs = state_outputs(self.layout, scaled, state, tension, share)
        self.output_names = tuple(outputs)
        self.outputs_fn = ca.Function("outputs", [u, x, multipliers], [ca.vertcat(*outputs.values())])
        rows, products = equilibrium_constraints(self.layout, scaled, state, st, self.eps)
        if self.n_pinch:  # F replaces the frictionless push of the distal phalanx
            rows.add(x[contact_index(self.layout, DISTAL)], 0.0, 0.0)
            rows.add(ca.vertcat(point[0] - held_place[0], point[1] - held_place[1]), 0.0, 0.0)
        rof = (x[0] + x[1] + x[2]) / RAD_PER_DEG
        bw = bowstringing_terms(self.layout, outputs, self.problem.constraints["bowstringing_joints"])
        ps = stress_terms(self.layout, st, scaled)
        bound = {k: self.bounds_sym[i] for i, k in enumerate(self.active)}
        rows.extend(requirement_constraints(bound, rof, bw, ps, sum(self.problem.design.finger.limits_deg)))
        extends = ca.SX.sym("extends_N")
        release = release_margins(self.layout, scaled, st, share, extends) if self.layout.friction else [0.0] * 3
        self._scenario_lbg, self._scenario_ubg = rows.lbg, rows.ubg
        return ca.Function("scenario", [u, x, multipliers, self.eps, self.bounds_sym, extends, held_force, held_xi,
                                        held_place],
                           [ca.vertcat(*rows.g), rof, ca.vertcat(*bw), ca.vertcat(*ps), ca.mmax(ca.vertcat(*products)),
                            ca.vertcat(*release)])

    def _equilibrium_function(self, u, params, share) -> ca.Function:
        """The equilibrium rows and complementarity at a given tension, as a function of
        (u, x, stiffness multipliers, tension, eps): a spec's loading case."""
        multipliers, tension = ca.SX.sym("stiffness_multipliers", 3), ca.SX.sym("tension_N")
        scaled = _scaled_stiffness(params, multipliers)
        x = ca.SX.sym("x", self.nx)
        state = [x[i] for i in range(self.nx)]
        st = evaluate(self.layout, scaled, state, tension, share)
        rows, products = equilibrium_constraints(self.layout, scaled, state, st, self.eps)
        self._equilibrium_lbg, self._equilibrium_ubg = rows.lbg, rows.ubg
        return ca.Function("case", [u, x, multipliers, tension, self.eps],
                           [ca.vertcat(*rows.g), ca.mmax(ca.vertcat(*products))])

    def _objective(self, tension, rofs, bws, stresses, grasps):
        """(epigraph variable, scaled objective f, objective in user units, epigraph rows)."""
        what = self.problem.objective[1]
        if what in ("grasp_force", "release_extends"):
            return self._force_objective(grasps)
        robust_rof = what == "rof" and self.ns > 1
        epi = ca.SX.sym("t", 1 if what in ("bowstringing", "pulley_stress") or robust_rof else 0)
        rows = Rows()
        if what == "rof":
            user = epi[0] if robust_rof else rofs[0]
            if robust_rof:
                for r in rofs:
                    rows.add(r - epi[0], 0.0, ca.inf)
            return epi, -user * RAD_PER_DEG, user, rows
        if what == "tension":
            high = max(v.high for v in self.space.variables if v.target == "tension_N")
            return epi, tension / high, tension, rows
        for t in (bws if what == "bowstringing" else stresses):
            rows.add(epi[0] - t, 0.0, ca.inf)
        return epi, epi[0] / (10 if what == "bowstringing" else 1), epi[0], rows

    def _force_objective(self, grasps):
        """The most grasp force (the least over the scenarios, as the ROF), or the latest tension
        at which the released finger starts to extend (its rows are the scenarios' simplex weights)."""
        if self.problem.objective[1] == "grasp_force":
            epi, rows = ca.SX.sym("t", 1 if self.ns > 1 else 0), Rows()
            for g in grasps if self.ns > 1 else ():
                rows.add(g - epi[0], 0.0, ca.inf)
            user = epi[0] if self.ns > 1 else grasps[0]
            return epi, -user / 10, user, rows
        rows = Rows()
        if "release_extends_N_min" in self.active:
            rows.add(self.release_epi[0] / self._bound("release_extends_N_min") - 1, BACKOFF, ca.inf)
        return self.release_epi, -self.release_epi[0] / 10, self.release_epi[0], rows

    def _variable_bounds(self, bounds=None):
        """Bounds of the program's variables. Where the ROF bound asks for full flexion, every
        joint angle is fixed at its limit: the state is then known, and the joint pairs (gap 0,
        reaction >= 0) are no longer complementarities; at the least tension for full flexion the
        last joint locks with no reaction, a degenerate pair the relaxation converges to slowly."""
        limits = [math.radians(a) for a in self.problem.design.finger.limits_deg]
        nf = len(self.layout.flexible)
        rof_min = {**self.problem.constraints, **(bounds or {})}.get("rof_deg_min", -math.inf)
        full = rof_min >= sum(self.problem.design.finger.limits_deg) * (1 - 1e-12)
        pulleys_low, pulleys_high = [0.0, -math.pi / 2] * nf, [1.0, math.pi / 2] * nf
        if self.layout.contact:  # the object's push on each phalanx, N
            pulleys_low, pulleys_high = pulleys_low + [0.0] * 3, pulleys_high + [CONTACT_FORCE_MAX_N] * 3
        x_low = (limits if full else [-math.pi / 2] * 3) + pulleys_low
        x_high = limits + pulleys_high
        case_low = [case.angles_low_rad(limits) + pulleys_low for case in self.cases] * self.ns
        case_high = [limits + pulleys_high] * len(self.cases) * self.ns
        pinch_low = ([-math.pi / 2] * 3 + pulleys_low) * (self.n_pinch // 3)  # the first touches
        pinch_high = (limits + pulleys_high) * (self.n_pinch // 3)
        force_low, force_high = [0.0, -CONTACT_FORCE_MAX_N, -CONTACT_FORCE_MAX_N], [np.inf, CONTACT_FORCE_MAX_N,
                                                                                     CONTACT_FORCE_MAX_N]
        return (np.r_[np.zeros(self.nu), x_low * self.ns, *case_low, pinch_low, [0.0] * self.n_epi,
                      [0.0] * self.n_pick, force_low * (self.n_pinch // 3)],
                np.r_[np.ones(self.nu), x_high * self.ns, *case_high, pinch_high, [np.inf] * self.n_epi,
                      [1.0] * self.n_pick, force_high * (self.n_pinch // 3)])

    def bound_values(self, overrides=None) -> list[float]:
        """The constraint bounds in the order of the program's parameters."""
        values = {**self.problem.constraints, **(overrides or {})}
        return [float(values[k]) for k in self.active]

    # values and designs

    def model_values(self, u) -> dict:
        """The free design values by model name (positions as mm from the proximal joint)."""
        p, tension, share = (np.asarray(a).ravel() for a in self.params_fn(u))
        names = self.layout.parameter_names()
        loading = {"tension_N": float(tension[0]), "fds_share": float(share[0])}
        return {v.target: loading[v.target] if v.target in loading else float(p[names.index(v.target)])
                for v in self.space.variables}

    def initial(self, u0, x0, metrics: dict, case_states=(), pinch_start=None) -> np.ndarray:
        """A program vector from design values u0, one equilibrium state x0 (every scenario), its
        verified metrics (for the objective's epigraph variable), one state per loading case
        (default x0) and, for a held fingertip, (first touch tension, its state, the held state,
        the force) (default: half the tension, x0, x0, none; the held state replaces x0)."""
        epi = [objective_value(self.problem.objective[1], metrics)] if self.n_epi else []
        cases = [case_states[k] if k < len(case_states) else x0 for k in range(len(self.cases))]
        t_on, onset, held, force = pinch_start or (metrics["tension_N"] / 2, x0, x0, np.zeros(2))
        if pinch_start is not None:  # the scenarios' states are the held ones
            x0 = held
        return np.r_[u0, np.tile(x0, self.ns), *(cases * self.ns), *[onset] * (self.n_pinch // 3), epi,
                     np.full(self.n_pick, 1 / 3), [t_on, *force] * (self.n_pinch // 3)]

    def complementarity(self, w) -> float:
        """The largest complementarity product (gap * force) over every state of a program vector."""
        return float(self.comp_fn(w))

    def case_state(self, w, scenario: int, kind: str) -> np.ndarray:
        """The state of one loading case (``full``, ``posture``, ``released``) of one scenario."""
        c = next(k for k, case in enumerate(self.cases) if case.kind == kind)
        start = self.nu + self.nx * (self.ns + scenario * len(self.cases) + c)
        return np.asarray(w[start: start + self.nx])

    def split(self, w):
        """(u, [x per scenario]) of a program vector."""
        u = w[: self.nu]
        xs = [w[self.nu + s * self.nx: self.nu + (s + 1) * self.nx] for s in range(self.ns)]
        return u, xs

    def program_metrics(self, w) -> list[dict]:
        """The program's ROF, Bw (over the constrained joints) and PS, per stiffness scenario."""
        u, xs = self.split(w)
        joints = self.problem.constraints["bowstringing_joints"]
        tension = float(np.asarray(self.params_fn(u)[1]).ravel()[0])
        out = []
        for s, (x, m) in enumerate(zip(xs, self.scenarios, strict=True)):
            y = dict(zip(self.output_names, np.asarray(self.outputs_fn(u, x, m)).ravel(), strict=True))
            if any(c.kind == "released" for c in self.cases):
                y["residual_flexion_deg"] = float(np.degrees(self.case_state(w, s, "released")[:3].sum()))
            if self.pinch_force_fn is not None:
                y["pinch_force_N"] = float(np.asarray(self.pinch_force_fn(w)).ravel()[s])
            out.append({**state_metrics(self.layout, y, joints), "tension_N": tension, **extra_metrics(y)})
        return out

    def solve(self, w0, bounds=None):
        """The main program from w0, along the relaxation; returns (w, status, iterations).

        With the exact Hessian first, for at most ``EXACT_ITERATIONS`` per relaxation stage (unless
        the problem sets ``max_iter`` or the Hessian). The products gap * force make the exact
        Hessian indefinite, and from some starts IPOPT then stalls at a feasible point with a dual
        infeasibility of 1e-2 until its cap (both-tendons: 5 of 14 starts hit 400); such a start
        is solved again from w0 with a quasi-Newton (L-BFGS) Hessian of the same exact gradients,
        up to the full cap. ``iterations`` counts both; ``quasi_newton_retries`` how often."""
        b = self.bound_values(bounds)
        lbw, ubw = self._variable_bounds(bounds)
        w, status, iterations = _relaxed(self.solver, w0, lbw, ubw, self.lbg, self.ubg, lambda eps: [eps, *b])
        if status != "Maximum_Iterations_Exceeded" or self._user_hessian_or_cap:
            return w, status, iterations
        self.quasi_newton_retries += 1
        w2, status2, iterations2 = _relaxed(self._quasi_newton(), w0, lbw, ubw, self.lbg, self.ubg,
                                            lambda eps: [eps, *b])
        if status2 in SUCCESS:
            return w2, status2, iterations + iterations2
        return w, status, iterations + iterations2

    def _quasi_newton(self):
        if self._quasi_newton_solver is None:
            options = {**self.options, "ipopt": {**self.options["ipopt"], "hessian_approximation": "limited-memory"}}
            self._quasi_newton_solver = ca.nlpsol("tpsopt_lbfgs", "ipopt", {
                "x": self.w, "p": ca.vertcat(self.eps, self.bounds_sym), "f": self._f, "g": self.g}, options)
        return self._quasi_newton_solver

    def solve_tie_break(self, w0, held, bounds=None, least="pulley_stress"):
        """The least pulley stress (``least="pulley_stress"``, then a little more bowstringing
        margin) or the least bowstringing (``least="bowstringing"``) with the objective held at
        ``held`` (its user units: at least that ROF, at most that tension or bowstringing)."""
        if least not in self._tie:
            t, limit = ca.SX.sym("t_tie"), ca.SX.sym("held")
            sense = 1.0 if self.problem.objective[0] == "maximize" else -1.0
            terms = self.stress_all if least == "pulley_stress" else self.bw_all
            g = ca.vertcat(self.g, sense * (self.objective_fn(self.w) - limit), t - terms)
            lbg = np.r_[self.lbg, 0.0, np.zeros(terms.shape[0])]
            ubg = np.r_[self.ubg, np.inf, np.full(terms.shape[0], np.inf)]
            scale = self.problem.constraints.get("bowstringing_mm_max", 10.0)
            f = t + 1e-3 * ca.sum1(self.bw_all) / scale if least == "pulley_stress" else t / scale
            solver = ca.nlpsol(f"tpsopt_least_{least}", "ipopt", {"x": ca.vertcat(self.w, t),
                                                                  "p": ca.vertcat(self.eps, self.bounds_sym, limit),
                                                                  "f": f, "g": g}, self.options)
            self._tie[least] = (solver, lbg, ubg)
        solver, lbg, ubg = self._tie[least]
        b = self.bound_values(bounds)
        w0 = np.r_[w0, 2 * max(1.0, float(np.max(np.abs(w0))))]
        lbw, ubw = self._variable_bounds(bounds)
        lbw, ubw = np.r_[lbw, 0.0], np.r_[ubw, np.inf]
        w, status, iterations = _relaxed(solver, w0, lbw, ubw, lbg, ubg, lambda eps: [eps, *b, held])
        return w[:-1], status, iterations


def _relaxed(solver, w0, lbw, ubw, lbg, ubg, parameters, epsilons=EPSILONS):
    """Solve with the complementarity relaxation eps driven down, each solve warm-started."""
    w, lam_x, lam_g, iterations, status = np.asarray(w0, float), 0.0, 0.0, 0, "not run"
    for eps in epsilons:
        with solver_output_to_stderr():
            sol = solver(x0=w, p=parameters(eps), lbx=lbw, ubx=ubw, lbg=lbg, ubg=ubg, lam_x0=lam_x, lam_g0=lam_g)
        checkpoint()  # IPOPT swallows an interrupt: stop here instead
        stats = solver.stats()
        iterations += int(stats.get("iter_count", 0))
        status = stats.get("return_status", "unknown")
        w, lam_x, lam_g = np.asarray(sol["x"]).ravel(), sol["lam_x"], sol["lam_g"]
        if status not in SUCCESS:
            break
    return w, status, iterations


