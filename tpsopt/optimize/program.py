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

import itertools
import math
from dataclasses import dataclass, field
from types import SimpleNamespace

import casadi as ca
import numpy as np

from tpsopt.control import checkpoint, solver_output_to_stderr
from tpsopt.design import requirements as catalogue
from tpsopt.design.problem import DEFAULT_IPOPT, Problem, scenarios_of
from tpsopt.design.requirements import BACKOFF
from tpsopt.model.contact import FORCE_SCALE_N, contact_geometry, contact_index, contact_pairs, local_point
from tpsopt.model.geometry import finger_geometry
from tpsopt.model.outputs import pulley_stress_MPa, state_outputs
from tpsopt.model.statics import (
    RAD_PER_DEG,
    equilibrium_rows,
    evaluate,
    release_capacity_Nmm_per_N,
    stiffness_Nmm_per_rad,
)
from tpsopt.names import JOINTS, PHALANGES, scales_with_size, stiffness_parameter
from tpsopt.optimize.space import DesignSpace
from tpsopt.solvers.actuation import end_values
from tpsopt.solvers.model_inputs import layout_of, parameter_vector
from tpsopt.solvers.pinch import DISTAL, held_point

EPSILONS = (1e-4, 1e-7, 1e-9)
SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
# Iterations of the exact-Hessian solve per relaxation stage before a stalled start is solved
# again with a quasi-Newton Hessian (``Program.solve``); typical starts need 20-120.
EXACT_ITERATIONS = 150
# Iterations of that quasi-Newton retry per stage: where it converges on these programs it takes
# 37-117 (both-tendons, all 14 starts); on the child's spastic finger (patient-child-least-tension)
# none of its seven retries converged in 400, whose result is dropped for the exact solve's anyway.
RETRY_ITERATIONS = 150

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


def state_bounds(layout, limits_deg) -> tuple[list, list, list]:
    """A state's bounds beyond its joint angles (each flexible pulley's reach in [0, 1] and tilt
    within +-90 deg, each phalanx's push from the object in [0, CONTACT_FORCE_MAX_N]), and the
    joints' flexion limits in rad: (low, high, limits)."""
    nf = len(layout.flexible)
    low, high = [0.0, -math.pi / 2] * nf, [1.0, math.pi / 2] * nf
    if layout.contact:  # the object's push on each phalanx, N
        low, high = low + [0.0] * 3, high + [CONTACT_FORCE_MAX_N] * 3
    return low, high, [math.radians(a) for a in limits_deg]


def equilibrium_constraints(layout, params, state, statics, eps, held: int | None = None) -> tuple[Rows, list]:
    """The equilibrium with relaxed complementarities: per pair force >= 0, gap >= 0,
    gap * force <= eps; the bar balances == 0. Returns the rows and the products gap * force.
    A ``held`` phalanx's contact is its held point's (``tpsopt.solvers.pinch``), not a gap's: it
    sticks where it touched, and its pad is not rolled over the object, so its gap is left free."""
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
    for k, (gap, force) in enumerate(contact_pairs(statics.contacts)):  # the object's push (its bound: >= 0)
        if k == held:
            continue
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


def requirement_rows(entries, bounds: dict, context) -> Rows:
    """The rows of each catalogued requirement (``tpsopt.design.requirements``) of one program
    stage: each term of its NLP expression against its bound (a program parameter), scaled by the
    bound and kept ``BACKOFF`` inside it, so that the verified value meets the limit."""
    rows = Rows()
    for entry in entries:
        for term in entry.nlp(context):
            rows.add(*entry.nlp_row(term, bounds[entry.key], context))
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
    return exprs + _insertion_clearances(layout, free, at, width)


def _insertion_clearances(layout, free, at, width) -> list:
    """Expressions >= 0: each insertion clear of the pulleys on its phalanx that its tendon passes,
    and distal to those it does not (where either is free)."""
    exprs = []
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
    """The spec requirements of a problem's constraints as loading cases: full flexion at the
    catalogue's case bound (less ``BACKOFF``, so the lock tensions meet it), a posture."""
    cases = [LoadingCase("full", constraints[k] * (1 - BACKOFF)) for k in catalogue.case_keys() if k in constraints]
    if "posture" in constraints:
        posture = constraints["posture"]
        cases.append(LoadingCase("posture", posture["tension_N"], tuple(posture["theta_deg_min"].items())))
    return cases


def _list(x) -> list:
    return [x[i] for i in range(x.shape[0])]


def _scaled_stiffness(params: dict, scenario) -> dict:
    """Parameters in one scenario (``stiffness_band_corners``): each joint's stiffness times its
    multiplier, and every length of the finger times the size (``tpsopt.names.scales_with_size``)."""
    scaled = dict(params)
    for j, joint in enumerate(JOINTS):
        scaled[stiffness_parameter(joint)] = params[stiffness_parameter(joint)] * scenario[j]
    for name, value in params.items():
        if scales_with_size(name):
            scaled[name] = value * scenario[3]
    return scaled


class Blocks:
    """The program's variable vector in named blocks, so that no code slices it by offsets: each
    block is a CasADi symbol with its lower and upper bounds; ``pack`` and ``unpack`` go between
    a dict of arrays by block name and one vector."""

    def __init__(self):
        self.symbols: dict[str, ca.SX] = {}
        self.low: dict[str, np.ndarray] = {}
        self.high: dict[str, np.ndarray] = {}

    def add(self, name: str, symbol, low, high):
        """Append a block (its bounds may depend on the bounds of a Pareto point: see ``Program``)."""
        self.symbols[name] = symbol
        self.low[name], self.high[name] = low, high
        return symbol

    def size(self, name: str) -> int:
        return int(self.symbols[name].shape[0])

    def vector(self):
        return ca.vertcat(*self.symbols.values())

    def pack(self, values: dict) -> np.ndarray:
        """One vector from arrays by block name (each of its block's size)."""
        parts = [np.ravel(np.asarray(values[n], dtype=float)) for n in self.symbols]
        for n, p in zip(self.symbols, parts, strict=True):
            if p.size != self.size(n):
                raise ValueError(f"block {n}: {p.size} values for {self.size(n)} variables")
        return np.concatenate(parts) if parts else np.zeros(0)

    def unpack(self, w) -> dict[str, np.ndarray]:
        """Arrays by block name of one vector."""
        w, out, k = np.asarray(w, dtype=float).ravel(), {}, 0
        for n in self.symbols:
            out[n] = w[k: k + self.size(n)]
            k += self.size(n)
        return out

    def bounds(self, overrides: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) of the whole vector, with some blocks' bounds replaced."""
        low = {**self.low, **{n: b[0] for n, b in (overrides or {}).items()}}
        high = {**self.high, **{n: b[1] for n, b in (overrides or {}).items()}}
        return self.pack(low), self.pack(high)


class Program:
    """The NLP of one problem, built once (CasADi functions and the IPOPT solver) and solved per start.

    The constraint bounds are NLP parameters, so one program serves every point of a Pareto sweep.
    With a stiffness band, each stiffness scenario has its own equilibrium state and the objective
    and constraints hold for all of them (worst case). Each catalogued requirement
    (``tpsopt.design.requirements``) the problem bounds adds its rows at its stage of the assembly.

    Variable blocks (``self.blocks``): ``u`` (free values scaled to [0, 1]), ``x`` (the state of each
    scenario), ``cases`` (each scenario's state of each loading case), ``onsets`` (each scenario's
    first touch of a held fingertip), ``epigraph``, ``pick`` (release simplex weights) and ``pinch``
    (per scenario: first touch tension, the object's force).

    ``objective_scenarios`` (indices into ``scenarios``; default all) are the scenarios whose
    values the objective takes the worst of; the requirements hold on every scenario.
    """

    def __init__(self, problem: Problem, extra_bounds=(), objective_scenarios=None):
        self.problem = problem
        self.objective = problem.objective
        self.space = DesignSpace(problem)
        self.layout = layout_of(problem.design)
        # the nominal finger, plus the corners of the robust.stiffness_band box when there is one
        self.scenarios = scenarios_of(problem)
        self.objective_scenarios = objective_scenarios
        self.active = [k for k in catalogue.bound_keys() if k in problem.constraints or k in extra_bounds]
        self.entries = [catalogue.requirement(k) for k in self.active]
        self.nu, self.nx, self.ns = len(self.space.variables), self.layout.state_size, len(self.scenarios)
        self.eps = ca.SX.sym("eps")
        self.bounds_sym = ca.SX.sym("bounds", len(self.active))
        self.cases = loading_cases(problem.constraints)
        if self._stage("released") or self._unloaded():  # the finger let go: the equilibrium at 0 N
            self.cases.append(LoadingCase("released", 0.0))
        self.blocks = self._variables()
        u = self.blocks.symbols["u"]
        params, tension, share = self._model_inputs(u)
        scenario = self._scenario_function(u, params, tension, share)
        equilibrium = self._equilibrium_function(u, params, share)  # at a given tension: cases, first touches
        rows, comps = Rows(), []
        held = self._pinch_rows(u, params, tension, equilibrium, rows, comps)
        xs = ca.vertsplit(self.blocks.symbols["x"], self.nx)
        contexts = self._scenario_rows(scenario, u, xs, held, rows, comps)
        self._case_rows(u, equilibrium, rows, comps, xs, contexts)
        program = self._program_context(tension, xs)
        rows.extend(requirement_rows(self._stage("program"), self._bound_symbols(), program))
        geometry = geometry_constraints(self.layout, params, {v.target for v in self.space.variables})
        if geometry:
            rows.add(ca.vertcat(*geometry), 0.0, ca.inf)
        f, user, objective_rows = self._objective(contexts, program)
        rows.extend(objective_rows)
        self.w = self.blocks.vector()
        self.comp_fn = ca.Function("complementarity", [self.w], [ca.mmax(ca.vertcat(*comps))])
        self.pinch_force_fn = ca.Function("pinch_force", [self.w], [ca.vertcat(*[h[4] for h in held])]) if held \
            else None
        self.objective_fn = ca.Function("objective", [self.w], [user])
        self.g = ca.vertcat(*rows.g)
        self.lbg, self.ubg = np.array(rows.lbg, dtype=float), np.array(rows.ubg, dtype=float)
        self.stress_all = ca.vertcat(*[t for c in contexts for t in c.stress_terms])
        self.bw_all = ca.vertcat(*[t for c in contexts for t in c.bowstringing_terms])
        self._build_solvers(f)

    # builders

    def _build_solvers(self, f) -> None:
        """The IPOPT solver of the program (the exact Hessian, capped per stage unless the problem
        sets the cap or the Hessian); the quasi-Newton and tie-break solvers are built when needed."""
        solver = self.problem.solver
        self.options = {"ipopt": {**DEFAULT_IPOPT, **solver}, "print_time": False, "error_on_fail": False}
        self._user_hessian_or_cap = bool({"max_iter", "hessian_approximation"} & set(solver))
        exact = dict(self.options["ipopt"]) if self._user_hessian_or_cap else \
            {**self.options["ipopt"], "max_iter": EXACT_ITERATIONS}
        self.solver = ca.nlpsol("tpsopt", "ipopt", {"x": self.w, "p": ca.vertcat(self.eps, self.bounds_sym),
                                                    "f": f, "g": self.g}, {**self.options, "ipopt": exact})
        self._f, self._quasi_newton_solver = f, None
        self._tie = {}

    def _scenario_rows(self, scenario, u, xs, held, rows: Rows, comps: list) -> list:
        """Each stiffness scenario's rows (its equilibrium at the loading tension, its scenario-stage
        requirements, the release's simplex weights); returns each scenario's context for the
        objective (ROF, bowstringing and stress terms)."""
        # where the released finger starts to extend, at least ``extends`` (the bound, or the
        # objective's epigraph variable): max over joints of a margin >= 0, exactly, with a weight
        # per joint on the simplex and sum(weight * margin) >= 0 (its largest value over the simplex)
        extends = self._release_target()
        picks = ca.vertsplit(self.blocks.symbols["pick"], 3) if self._releases() else []
        contexts = []
        for s, m in enumerate(self.scenarios):
            force, local, place = held[s][:3] if held else (ca.DM.zeros(2), ca.DM.zeros(2), ca.DM.zeros(2))
            extends_s = 0.0 if extends is None else extends
            g_s, rof_s, bw_s, ps_s, comp_s, release_s = scenario(u, xs[s], ca.DM(m), self.eps, self.bounds_sym,
                                                                 extends_s, force, local, place)
            rows.extend(Rows([g_s], self._scenario_lbg, self._scenario_ubg))
            if picks:
                rows.add(ca.sum1(picks[s]) - 1, 0.0, 0.0)
                rows.add(ca.dot(picks[s], release_s), 0.0, ca.inf)
            contexts.append(SimpleNamespace(rof_deg=rof_s, bowstringing_terms=_list(bw_s), stress_terms=_list(ps_s)))
            comps.append(comp_s)
        return contexts

    def _program_context(self, tension, xs):
        """The program-stage context of the catalogue's NLP expressions (see ``tpsopt.design.requirements``)."""
        high = max((v.high for v in self.space.variables if v.target == "tension_N"), default=1.0)
        return SimpleNamespace(tension_N=tension, contact_forces_N=self._contact_forces(xs), tension_high_N=high)

    def _stage(self, stage: str) -> list:
        """The active requirements whose rows are built at one stage of the assembly."""
        return [e for e in self.entries if e.stage == stage]

    def _bound_symbols(self) -> dict:
        return {k: self.bounds_sym[i] for i, k in enumerate(self.active)}

    def _variables(self) -> Blocks:
        """The variable blocks and their bounds (the state's joint angles are set per solve: see
        :meth:`_variable_bounds`)."""
        self._state_bounds = state_bounds(self.layout, self.problem.design.finger.limits_deg)
        pulleys_low, pulleys_high, limits = self._state_bounds
        n_held = self.ns if self._stage("pinch") else 0
        blocks = Blocks()
        blocks.add("u", ca.SX.sym("u", self.nu), np.zeros(self.nu), np.ones(self.nu))
        blocks.add("x", ca.SX.sym("x", self.nx * self.ns), np.tile([-math.pi / 2] * 3 + pulleys_low, self.ns),
                   np.tile(limits + pulleys_high, self.ns))
        blocks.add("cases", ca.SX.sym("x_cases", self.nx * self.ns * len(self.cases)),
                   np.concatenate([case.angles_low_rad(limits) + pulleys_low for case in self.cases] * self.ns)
                   if self.cases else np.zeros(0), np.tile(limits + pulleys_high, self.ns * len(self.cases)))
        blocks.add("onsets", ca.SX.sym("x_onset", self.nx * n_held), np.tile([-math.pi / 2] * 3 + pulleys_low, n_held),
                   np.tile(limits + pulleys_high, n_held))
        n_epi = 1 if self._uses_epigraph() else 0
        blocks.add("epigraph", ca.SX.sym("t", n_epi), np.zeros(n_epi), np.full(n_epi, np.inf))
        n_pick = 3 * self.ns if self._releases() else 0
        blocks.add("pick", ca.SX.sym("pick", n_pick), np.zeros(n_pick), np.ones(n_pick))
        blocks.add("pinch", ca.SX.sym("pinch", 3 * n_held), np.tile([0.0, -CONTACT_FORCE_MAX_N, -CONTACT_FORCE_MAX_N],
                                                                    n_held),
                   np.tile([np.inf, CONTACT_FORCE_MAX_N, CONTACT_FORCE_MAX_N], n_held))
        return blocks

    def _releases(self) -> bool:
        """Whether the program holds where the released finger starts to extend (a bound or the objective)."""
        return self.objective.epigraph == "release" or bool(self._stage("release"))

    def _uses_epigraph(self) -> bool:
        o = self.objective
        several = self.ns > 1
        return o.epigraph in ("always", "release") or (o.epigraph == "several" and several)

    def _case_rows(self, u, equilibrium, rows: Rows, comps: list, xs, contexts) -> None:
        """A spec's full flexion and posture, and the finger let go: one more equilibrium per case
        and scenario, at its tension (its state in the ``cases`` block, its rows in ``rows``); from
        the one let go, each scenario's stroke and work (set on its context for the objective)."""
        states = ca.vertsplit(self.blocks.symbols["cases"], self.nx) if self.cases else []
        bounds = self._bound_symbols()
        for k, (m, case) in enumerate(itertools.product(self.scenarios, self.cases)):
            x = states[k]
            g_c, comp_c = equilibrium(u, x, ca.DM(m), case.tension_N, self.eps)
            rows.extend(Rows([g_c], self._equilibrium_lbg, self._equilibrium_ubg))
            comps.append(comp_c)
            if case.kind == "released":
                rows.extend(requirement_rows(self._stage("released"), bounds,
                                             SimpleNamespace(rof_deg=(x[0] + x[1] + x[2]) / RAD_PER_DEG)))
            if case.kind == "released" and self._unloaded():
                s = k // len(self.cases)
                values = self.actuation(u, x, xs[s], ca.DM(m))
                contexts[s].stroke_mm, contexts[s].work_Nmm = values["stroke_mm"], values.get("work_Nmm")
                rows.extend(requirement_rows(self._stage("unloaded"), bounds, SimpleNamespace(**values)))

    def _unloaded(self) -> bool:
        """Whether the program measures a state against the finger at 0 N (a stroke or work bound or objective)."""
        return bool(self._stage("unloaded")) or catalogue.by_quantity(self.objective.quantity).stage == "unloaded"

    def actuation(self, u, x_unloaded, x, multipliers) -> dict:
        """Excursion, stroke, stored energy and (without friction) work of state x against the
        state at 0 N (``tpsopt.solvers.actuation.end_values``), numbers or symbols."""
        def named(state):
            return dict(zip(self.output_names, ca.vertsplit(self.outputs_fn(u, state, multipliers)), strict=True))

        design = self.problem.design
        start, end = named(x_unloaded), named(x)
        out = end_values(self.layout, design.compliance_mm_per_N, design.loading.fds_share, start, end)
        if "extensor_tension_N" in end:
            out["extensor_tension_terms"] = [start["extensor_tension_N"], end["extensor_tension_N"]]
        return out

    def _pinch_rows(self, u, params, tension, equilibrium, rows: Rows, comps: list) -> list:
        """A fingertip held where it first touched (``tpsopt.solvers.pinch``), per scenario: the
        first touch, an equilibrium at a tension T_on <= T with the distal gap and push zero; the
        state at T (the scenario's own) is then the held one, with the object's force F at the
        touched point (``_scenario_function``); F's normal part at least the bound and within the
        friction cone. Returns per scenario (F, the touched point's place along the distal phalanx
        mm, its place mm, the first touch's state, F_n); empty without a held fingertip."""
        if not self._stage("pinch"):
            return []
        out, bounds = [], self._bound_symbols()
        onsets = ca.vertsplit(self.blocks.symbols["onsets"], self.nx)
        extra = ca.vertsplit(self.blocks.symbols["pinch"], 3)
        for s, m in enumerate(self.scenarios):
            scaled = _scaled_stiffness(params, ca.DM(m))
            onset, t_on, force = onsets[s], extra[s][0], extra[s][1:3]
            g, comp = equilibrium(u, onset, ca.DM(m), t_on, self.eps)
            rows.extend(Rows([g], self._equilibrium_lbg, self._equilibrium_ubg))
            comps.append(comp)
            geometry = finger_geometry(self.layout, scaled, _list(onset))
            gap, place, normal = contact_geometry(self.layout, scaled, geometry, DISTAL)
            local = ca.vertcat(*local_point(geometry, DISTAL, place))
            rows.add(ca.vertcat(onset[contact_index(self.layout, DISTAL)], gap), 0.0, 0.0)  # it touches, no push
            rows.add(tension - t_on, 0.0, ca.inf)
            f_n = force[0] * normal[0] + force[1] * normal[1]
            f_t = -force[0] * normal[1] + force[1] * normal[0]
            mu = scaled["object.friction"]
            rows.add(ca.vertcat(mu * f_n - f_t, mu * f_n + f_t), 0.0, ca.inf)
            rows.extend(requirement_rows(self._stage("pinch"), bounds, SimpleNamespace(normal_force_N=f_n)))
            out.append((force, local, ca.vertcat(place[0], place[1]), onset, f_n))
        return out

    def _contact_forces(self, xs) -> list:
        """The object's pushes on the three phalanges of each scenario's state, N (empty without an object)."""
        if not self.layout.contact:
            return []
        return [[x[contact_index(self.layout, i)] * FORCE_SCALE_N for i in range(3)] for x in xs]

    def _release_target(self):
        """The tension the released finger must start to extend above (the objective's epigraph
        variable when it maximises that tension, the bound, or None without a release)."""
        if self.objective.epigraph == "release":
            return self.blocks.symbols["epigraph"][0]
        release = self._stage("release")
        if release:
            return self._bound_symbols()[release[0].key] * (1 + BACKOFF)
        return None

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
        a function of (u, x, scenario (stiffness multipliers, size), eps, bounds); also builds ``outputs_fn``."""
        multipliers = ca.SX.sym("scenario", 4)
        scaled = _scaled_stiffness(params, multipliers)
        x = ca.SX.sym("x", self.nx)
        state = [x[i] for i in range(self.nx)]
        pinch = bool(self._stage("pinch"))
        # a held fingertip (``_pinch_rows``): the object's force F at the touched point, which stays put
        held_force, held_local, held_place = ca.SX.sym("F_N", 2), ca.SX.sym("local_mm", 2), ca.SX.sym("place_mm", 2)
        point = held_point(finger_geometry(self.layout, scaled, state), (held_local[0], held_local[1])) if pinch \
            else None
        st = evaluate(self.layout, scaled, state, tension, share,
                      extra_force=(DISTAL, point, (held_force[0], held_force[1])) if pinch else None)
        outputs = state_outputs(self.layout, scaled, state, tension, share)
        self.output_names = tuple(outputs)
        self.outputs_fn = ca.Function("outputs", [u, x, multipliers], [ca.vertcat(*outputs.values())])
        rows, products = equilibrium_constraints(self.layout, scaled, state, st, self.eps, DISTAL if pinch else None)
        if pinch:  # F replaces the frictionless push of the distal phalanx
            rows.add(x[contact_index(self.layout, DISTAL)], 0.0, 0.0)
            rows.add(ca.vertcat(point[0] - held_place[0], point[1] - held_place[1]), 0.0, 0.0)
        joints = self.problem.constraints["bowstringing_joints"]
        context = SimpleNamespace(
            outputs=outputs, rof_deg=(x[0] + x[1] + x[2]) / RAD_PER_DEG, fmin=ca.fmin,
            bowstringing_terms=bowstringing_terms(self.layout, outputs, joints),
            stress_terms=stress_terms(self.layout, st, scaled),
            full_flexion_deg=sum(self.problem.design.finger.limits_deg))
        bounds = {k: self.bounds_sym[i] for i, k in enumerate(self.active)}
        rows.extend(requirement_rows(self._stage("scenario"), bounds, context))
        extends = ca.SX.sym("extends_N")
        release = release_margins(self.layout, scaled, st, share, extends) if self.layout.friction else [0.0] * 3
        self._scenario_lbg, self._scenario_ubg = rows.lbg, rows.ubg
        return ca.Function("scenario", [u, x, multipliers, self.eps, self.bounds_sym, extends, held_force, held_local,
                                        held_place],
                           [ca.vertcat(*rows.g), context.rof_deg, ca.vertcat(*context.bowstringing_terms),
                            ca.vertcat(*context.stress_terms), ca.mmax(ca.vertcat(*products)),
                            ca.vertcat(*release)])

    def _equilibrium_function(self, u, params, share) -> ca.Function:
        """The equilibrium rows and complementarity at a given tension, as a function of
        (u, x, scenario, tension, eps): a spec's loading case."""
        multipliers, tension = ca.SX.sym("scenario", 4), ca.SX.sym("tension_N")
        scaled = _scaled_stiffness(params, multipliers)
        x = ca.SX.sym("x", self.nx)
        state = [x[i] for i in range(self.nx)]
        st = evaluate(self.layout, scaled, state, tension, share)
        rows, products = equilibrium_constraints(self.layout, scaled, state, st, self.eps)
        self._equilibrium_lbg, self._equilibrium_ubg = rows.lbg, rows.ubg
        return ca.Function("case", [u, x, multipliers, tension, self.eps],
                           [ca.vertcat(*rows.g), ca.mmax(ca.vertcat(*products))])

    def _objective(self, scenarios: list, program):
        """(scaled objective f, objective in user units, epigraph rows) of the catalogue's objective:
        its terms (one per scenario, or per joint and pulley) bounded by the epigraph variable where
        there are several (a min-max), or the one term itself."""
        o, rows = self.objective, Rows()
        maximize = o.sense == "maximize"
        epi = self.blocks.symbols["epigraph"]
        if o.epigraph == "release":
            release = self._stage("release")
            if release:
                rows.add(epi[0] / self._bound_symbols()[release[0].key] - 1, BACKOFF, ca.inf)
            user = epi[0]
        else:
            chosen = self.objective_scenarios
            terms = o.terms(scenarios if chosen is None else [scenarios[i] for i in chosen], program)
            for t in terms if epi.shape[0] else ():
                rows.add(t - epi[0] if maximize else epi[0] - t, 0.0, ca.inf)
            user = epi[0] if epi.shape[0] else terms[0]
        scale = o.scale(program) if callable(o.scale) else o.scale
        return (-user if maximize else user) / scale, user, rows

    def _variable_bounds(self, bounds=None):
        """Bounds of the program's variables. Where the ROF bound asks for full flexion, every
        joint angle is fixed at its limit: the state is then known, and the joint pairs (gap 0,
        reaction >= 0) are no longer complementarities; at the least tension for full flexion the
        last joint locks with no reaction, a degenerate pair the relaxation converges to slowly."""
        rof_key = catalogue.by_quantity("rof_deg").key
        rof_min = {**self.problem.constraints, **(bounds or {})}.get(rof_key, -math.inf)
        if rof_min < sum(self.problem.design.finger.limits_deg) * (1 - 1e-12):
            return self.blocks.bounds()
        pulleys_low, _, limits = self._state_bounds
        return self.blocks.bounds({"x": (np.tile(limits + pulleys_low, self.ns), self.blocks.high["x"])})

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
        n_held = self.blocks.size("onsets") // self.nx
        cases = [case_states[k] if k < len(case_states) else x0 for k in range(len(self.cases))]
        t_on, onset, held, force = pinch_start or (metrics["tension_N"] / 2, x0, x0, np.zeros(2))
        if pinch_start is not None:  # the scenarios' states are the held ones
            x0 = held
        epi = [metrics[self.objective.quantity]] * self.blocks.size("epigraph")
        return self.blocks.pack({
            "u": u0, "x": np.tile(x0, self.ns), "cases": np.concatenate(cases * self.ns) if cases else [],
            "onsets": np.tile(onset, n_held), "epigraph": epi, "pick": np.full(self.blocks.size("pick"), 1 / 3),
            "pinch": np.tile([t_on, *force], n_held)})

    def complementarity(self, w) -> float:
        """The largest complementarity product (gap * force) over every state of a program vector."""
        return float(self.comp_fn(w))

    def case_state(self, w, scenario: int, kind: str) -> np.ndarray:
        """The state of one loading case (``full``, ``posture``, ``released``) of one scenario."""
        c = next(k for k, case in enumerate(self.cases) if case.kind == kind)
        states = self.blocks.unpack(w)["cases"].reshape(-1, self.nx)
        return states[scenario * len(self.cases) + c].copy()

    def split(self, w):
        """(u, [x per scenario]) of a program vector."""
        blocks = self.blocks.unpack(w)
        return blocks["u"], list(blocks["x"].reshape(self.ns, self.nx))

    def program_metrics(self, w) -> list[dict]:
        """The program's catalogued quantities (``tpsopt.design.requirements.measure``: ROF, Bw over
        the constrained joints, PS, ...), per stiffness scenario."""
        u, xs = self.split(w)
        joints = self.problem.constraints["bowstringing_joints"]
        tension = float(np.asarray(self.params_fn(u)[1]).ravel()[0])
        out = []
        for s, (x, m) in enumerate(zip(xs, self.scenarios, strict=True)):
            y = dict(zip(self.output_names, np.asarray(self.outputs_fn(u, x, m)).ravel(), strict=True))
            y["tension_N"] = tension
            if any(c.kind == "released" for c in self.cases):
                y["residual_flexion_deg"] = float(np.degrees(self.case_state(w, s, "released")[:3].sum()))
            if self._unloaded():
                ends = self.actuation(u, self.case_state(w, s, "released"), x, ca.DM(m))
                terms = [float(t) for t in ends.pop("extensor_tension_terms", ())]
                y.update({k: float(v) for k, v in ends.items()})
                if terms:
                    y.update(extensor_least_tension_N=min(terms), extensor_greatest_tension_N=max(terms))
            if self.pinch_force_fn is not None:
                y["pinch_force_N"] = float(np.asarray(self.pinch_force_fn(w)).ravel()[s])
            out.append(catalogue.measure(y, joints))
        return out

    def solve(self, w0, bounds=None):
        """The main program from w0, along the relaxation; returns (w, status, iterations).

        With the exact Hessian first, for at most ``EXACT_ITERATIONS`` per relaxation stage (unless
        the problem sets ``max_iter`` or the Hessian). The products gap * force make the exact
        Hessian indefinite, and from some starts IPOPT then stalls at a feasible point with a dual
        infeasibility of 1e-2 until its cap (both-tendons: 5 of 14 starts hit 400); such a start
        is solved again from w0 with a quasi-Newton (L-BFGS) Hessian of the same exact gradients,
        up to ``RETRY_ITERATIONS``. ``iterations`` counts both."""
        b = self.bound_values(bounds)
        lbw, ubw = self._variable_bounds(bounds)
        w, status, iterations = _relaxed(self.solver, w0, lbw, ubw, self.lbg, self.ubg, lambda eps: [eps, *b])
        if status != "Maximum_Iterations_Exceeded" or self._user_hessian_or_cap:
            return w, status, iterations
        w2, status2, iterations2 = _relaxed(self._quasi_newton(), w0, lbw, ubw, self.lbg, self.ubg,
                                            lambda eps: [eps, *b])
        if status2 in SUCCESS:
            return w2, status2, iterations + iterations2
        return w, status, iterations + iterations2

    def _quasi_newton(self):
        if self._quasi_newton_solver is None:
            options = {**self.options, "ipopt": {**self.options["ipopt"], "hessian_approximation": "limited-memory",
                                                 "max_iter": RETRY_ITERATIONS}}
            self._quasi_newton_solver = ca.nlpsol("tpsopt_lbfgs", "ipopt", {
                "x": self.w, "p": ca.vertcat(self.eps, self.bounds_sym), "f": self._f, "g": self.g}, options)
        return self._quasi_newton_solver

    def solve_tie_break(self, w0, held, bounds=None, least="pulley_stress"):
        """The least pulley stress (``least="pulley_stress"``, then a little more bowstringing
        margin) or the least bowstringing (``least="bowstringing"``) with the objective held at
        ``held`` (its user units: at least that ROF, at most that tension or bowstringing)."""
        if least not in self._tie:
            t, limit = ca.SX.sym("t_tie"), ca.SX.sym("held")
            sense = 1.0 if self.objective.sense == "maximize" else -1.0
            terms = self.stress_all if least == "pulley_stress" else self.bw_all
            g = ca.vertcat(self.g, sense * (self.objective_fn(self.w) - limit), t - terms)
            lbg = np.r_[self.lbg, 0.0, np.zeros(terms.shape[0])]
            ubg = np.r_[self.ubg, np.inf, np.full(terms.shape[0], np.inf)]
            scale = self.problem.constraints.get(catalogue.by_quantity("bowstringing_mm").key, 10.0)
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


