"""The design optimisation: an IPOPT nonlinear program on the symbolic model, verified by loading.

Unknowns: the free design values (scaled to [0, 1] over their bounds), the equilibrium state at the
loading tension (joint angles, flexible pulleys' reach and tilt) and, for min-max objectives, an
epigraph variable. Constraints: the same equilibrium as ``tpsopt.model.statics`` with its two
complementarities written out (joint limit 0 <= gap _|_ contact moment >= 0; flexible pulley
0 <= 1 - rho/h _|_ mu >= 0), relaxed to ``gap * moment <= eps`` and driven to eps = 1e-9 by
warm-started solves; bowstringing per joint and tendon, stress per pulley (|axial| + |bending|
as four smooth rows), ROF, and the geometric constraints that keep the layout valid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from tpsopt.design.problem import BOUND_KEYS, Problem
from tpsopt.design.schema import PHALANGES, ConfigError, Design, stiffness_band_corners
from tpsopt.model.outputs import pulley_stress_MPa, state_outputs
from tpsopt.model.statics import RAD_PER_DEG, evaluate, stiffness_Nmm_per_rad
from tpsopt.names import JOINTS
from tpsopt.solvers.inputs import layout_of, parameter_vector

EPSILONS = (1e-4, 1e-7, 1e-9)
VERIFY_TOL = {"rof_deg": 0.5, "bowstringing_mm": 0.05, "pulley_stress_MPa": 0.05}
TIE_DEG = 0.1
DEFAULT_IPOPT = {"tol": 1e-9, "acceptable_tol": 1e-6, "max_iter": 400, "print_level": 0, "sb": "yes",
                 "mu_strategy": "adaptive"}


@dataclass(frozen=True)
class Variable:
    """A free design value and how it enters the model: ``target`` is a parameter name, or
    ``tension`` or ``fds_share``; the model value is ``base + gain * value``."""

    path: str
    target: str
    base: float
    gain: float
    low: float
    high: float


def variables_of(problem: Problem) -> list[Variable]:
    """Map each free value of a problem onto the model's parameters."""
    raw = problem.raw
    out = []
    for fv in problem.free:
        parts = fv.path.replace("[", ".").replace("]", "").split(".")
        if parts[0] == "loading":
            out.append(Variable(fv.path, "tension" if parts[1] == "tension_N" else "fds_share",
                                0.0, 1.0, fv.low, fv.high))
            continue
        if parts[0] == "pulleys":
            node = raw["pulleys"][int(parts[1])]
            prefix, key, phalanx = node["name"], parts[2], node["phalanx"]
        else:
            node = raw["tendons"][parts[1]]["insertion"]
            prefix, key, phalanx = f"{parts[1]}.insertion", parts[3], node["phalanx"]
        if key == "offset":
            code = node.get("at")
            if code not in ("P", "D"):
                raise ConfigError(fv.path, "a free offset needs at: P or D")
            length = problem.design.finger.lengths_mm[PHALANGES.index(phalanx)]
            base, gain = (0.0, 1.0) if code == "P" else (length, -1.0)
            out.append(Variable(fv.path, f"{prefix}.at_mm", base, gain, fv.low, fv.high))
        else:
            target = f"{prefix}.{'at_mm' if key == 'at' else key}"
            out.append(Variable(fv.path, target, 0.0, 1.0, fv.low, fv.high))
    return out


@dataclass
class Start:
    """One start of the multi-start and what became of it."""

    label: str
    values: dict
    status: str = "not run"
    iterations: int = 0
    objective: float = math.nan
    program: dict = field(default_factory=dict)
    verified: dict = field(default_factory=dict)
    is_verified: bool = False
    design: Design | None = None
    solution: np.ndarray | None = None
    complementarity: float = math.nan
    note: str = ""
    result: object = None
    scenarios: list = field(default_factory=list)
    design_values: dict = field(default_factory=dict)


class Program:
    """The NLP of one problem, built once (CasADi functions and the IPOPT solver) and solved per start.

    The constraint bounds are NLP parameters, so one program serves every point of a Pareto sweep.
    With a stiffness band, each stiffness scenario has its own equilibrium state and the objective
    and constraints hold for all of them (worst case).
    """

    def __init__(self, problem: Problem, extra_bounds=()):
        self.problem = problem
        design = problem.design
        self.layout = layout_of(design)
        self.variables = variables_of(problem)
        # the nominal finger, plus the corners of the robust.stiffness_band box when there is one
        self.scenarios = stiffness_band_corners(problem.robust.get("stiffness_band"))
        self.active = [k for k in BOUND_KEYS if k in problem.constraints or k in extra_bounds]
        self.p0 = parameter_vector(design, self.layout)
        names = self.layout.parameter_names()
        nu, nx = len(self.variables), self.layout.state_size
        u = ca.SX.sym("u", nu)
        eps = ca.SX.sym("eps")
        bounds = ca.SX.sym("bounds", len(self.active))
        bound = {k: bounds[i] for i, k in enumerate(self.active)}
        p = ca.SX(self.p0)
        tension = ca.SX(design.loading.tension_N)
        share = ca.SX(design.loading.fds_share)
        for k, v in enumerate(self.variables):
            value = v.low + (v.high - v.low) * u[k]
            if v.target == "tension":
                tension = value
            elif v.target == "fds_share":
                share = value
            else:
                p[names.index(v.target)] = v.base + v.gain * value
        self.params_fn = ca.Function("params", [u], [p, tension, share])
        multipliers = ca.SX.sym("stiffness_multipliers", 3)
        p_scaled = ca.SX(p)
        for j, joint in enumerate(JOINTS):
            i = names.index(f"stiffness_{joint}_Nmm_per_deg")
            p_scaled[i] = p[i] * multipliers[j]
        x = ca.SX.sym("x", nx)
        params = {n: p_scaled[i] for i, n in enumerate(names)}
        state = [x[i] for i in range(nx)]
        st = evaluate(self.layout, params, state, tension, share)
        outputs = state_outputs(self.layout, params, state, tension, share)
        self.output_names = tuple(outputs)
        self.outputs_fn = ca.Function("outputs", [u, x, multipliers], [ca.vertcat(*outputs.values())])

        rows = []  # (expression, low, high)
        comp = []
        for j, joint in enumerate(JOINTS):
            limit = params[f"limit_{joint}_deg"] * RAD_PER_DEG
            moment = st.contact_moment_Nmm[j] / stiffness_Nmm_per_rad(params, j)
            gap = limit - x[j]
            rows += [(moment, 0.0, ca.inf), (gap, 0.0, ca.inf), (moment * gap - eps, -ca.inf, 0.0)]
            comp.append(moment * gap)
        for k, i in enumerate(self.layout.flexible):
            name = self.layout.pulleys[i].name
            dL_dtilt, mu = st.flexible[k]
            size = params[f"{name}.height_mm"] + params[f"{name}.width_mm"] / 2
            rows += [(dL_dtilt / size, 0.0, 0.0), (mu, 0.0, ca.inf), (mu * (1 - x[3 + 2 * k]) - eps, -ca.inf, 0.0)]
            comp.append(mu * (1 - x[3 + 2 * k]))
        cons = problem.constraints
        joints = cons["bowstringing_joints"]
        rof = (x[0] + x[1] + x[2]) / RAD_PER_DEG
        bw_terms = [outputs[f"bowstringing_{t.name}_{joint}_mm"] for t in self.layout.tendons
                    for joint in joints if f"bowstringing_{t.name}_{joint}_mm" in outputs]
        stress_terms = []
        for i in range(len(self.layout.pulleys)):
            axial, bending, _ = pulley_stress_MPa(self.layout, st, params, i)
            stress_terms += [s1 * axial + s2 * bending for s1 in (1, -1) for s2 in (1, -1)]
        if "bowstringing_mm_max" in bound:
            rows += [(b / bound["bowstringing_mm_max"] - 1, -ca.inf, 0.0) for b in bw_terms]
        if "pulley_stress_MPa_max" in bound:
            rows += [(sv / bound["pulley_stress_MPa_max"] - 1, -ca.inf, 0.0) for sv in stress_terms]
        if "rof_deg_min" in bound:
            rows.append((1 - rof / bound["rof_deg_min"], -ca.inf, 0.0))
        # One scenario's rows as a function, evaluated once per stiffness scenario below.
        scenario = ca.Function("scenario", [u, x, multipliers, eps, bounds],
                               [ca.vertcat(*[r[0] for r in rows]), rof, ca.vertcat(*bw_terms),
                                ca.vertcat(*stress_terms), ca.mmax(ca.vertcat(*comp))])
        scenario_lbg = [r[1] for r in rows]
        scenario_ubg = [r[2] for r in rows]

        xs = [ca.SX.sym(f"x{s}", nx) for s in range(len(self.scenarios))]
        g, lbg, ubg, rofs, bws, stresses, comps = [], [], [], [], [], [], []
        for s, m in enumerate(self.scenarios):
            g_s, rof_s, bw_s, ps_s, comp_s = scenario(u, xs[s], ca.DM(m), eps, bounds)
            g.append(g_s)
            lbg += scenario_lbg
            ubg += scenario_ubg
            rofs.append(rof_s)
            bws.append(bw_s)
            stresses.append(ps_s)
            comps.append(comp_s)
        if "tension_N_max" in bound:
            g.append(tension / bound["tension_N_max"] - 1)
            lbg.append(-ca.inf)
            ubg.append(0.0)
        geometry = self._geometry({n: p[i] for i, n in enumerate(names)}, design)
        if geometry:
            g.append(ca.vertcat(*geometry))
            lbg += [0.0] * len(geometry)
            ubg += [ca.inf] * len(geometry)
        X = ca.vertcat(*xs)
        self.comp_fn = ca.Function("complementarity", [u, X], [ca.mmax(ca.vertcat(*comps))])
        sense, what = problem.objective
        robust_rof = what == "rof" and len(self.scenarios) > 1
        epi = ca.SX.sym("t", 1 if what in ("bowstringing", "pulley_stress") or robust_rof else 0)
        if what == "rof":
            user = epi[0] if robust_rof else rofs[0]
            f = -user * RAD_PER_DEG
            if robust_rof:
                g += [r - epi[0] for r in rofs]
                lbg += [0.0] * len(rofs)
                ubg += [ca.inf] * len(rofs)
        elif what == "tension":
            user = tension
            f = tension / max(v.high for v in self.variables if v.target == "tension")
        else:
            user = epi[0]
            f = epi[0] / (10 if what == "bowstringing" else 1)
            terms = bws if what == "bowstringing" else stresses
            for t in terms:
                g.append(epi[0] - t)
                lbg += [0.0] * t.shape[0]
                ubg += [ca.inf] * t.shape[0]
        self.n_epi = epi.shape[0]
        self.nu, self.nx, self.ns = nu, nx, len(self.scenarios)
        w = ca.vertcat(u, X, epi)
        self.objective_fn = ca.Function("objective", [w], [user])
        self.w, self.eps, self.bounds_sym = w, eps, bounds
        self.g = ca.vertcat(*g)
        self.lbg, self.ubg = np.array(lbg, dtype=float), np.array(ubg, dtype=float)
        self.stress_all = ca.vertcat(*stresses)
        self.bw_all = ca.vertcat(*bws)
        limits = [math.radians(a) for a in design.finger.limits_deg]
        x_low = [-math.pi / 2] * 3 + [0.0, -math.pi / 2] * len(self.layout.flexible)
        x_high = limits + [1.0, math.pi / 2] * len(self.layout.flexible)
        self.lbw = np.r_[np.zeros(nu), x_low * self.ns, [0.0] * self.n_epi]
        self.ubw = np.r_[np.ones(nu), x_high * self.ns, [np.inf] * self.n_epi]
        self.options = {"ipopt": {**DEFAULT_IPOPT, **problem.solver}, "print_time": False, "error_on_fail": False}
        self.solver = ca.nlpsol("tpsopt", "ipopt", {"x": w, "p": ca.vertcat(eps, bounds), "f": f, "g": self.g},
                                self.options)
        self._tie = None

    def bound_values(self, overrides=None) -> list[float]:
        """The constraint bounds in the order of the program's parameters."""
        values = {**self.problem.constraints, **(overrides or {})}
        return [float(values[k]) for k in self.active]

    def _geometry(self, params, design):
        """Expressions >= 0 that keep every pulley and insertion on bone, in order, and bars apart."""
        exprs = []
        lf = params["flexure_length_mm"]
        lengths = [params[f"length_{p}_mm"] for p in PHALANGES]
        free_targets = {v.target for v in self.variables}
        items = []
        for i, p in enumerate(self.layout.pulleys):
            items.append((p.phalanx, params[f"{p.name}.at_mm"], params[f"{p.name}.width_mm"], f"{p.name}.", i))
        for t in self.layout.tendons:
            items.append((t.insertion_phalanx, params[f"{t.name}.insertion.at_mm"],
                          params[f"{t.name}.insertion.width_mm"], f"{t.name}.insertion.", None))

        def free(prefix):
            return any(target.startswith(prefix) for target in free_targets)

        for ph, at, _, prefix, _ in items:
            if free(prefix):
                exprs += [at - lf / 2, lengths[ph] - lf / 2 - at]
        pulleys = [it for it in items if it[4] is not None]
        for a, b in zip(pulleys[:-1], pulleys[1:], strict=True):
            if a[0] == b[0] and (free(a[3]) or free(b[3])):
                exprs.append(b[1] - a[1] - (a[2] + b[2]) / 2)
        for t in self.layout.tendons:
            ins = next(it for it in items if it[3] == f"{t.name}.insertion.")
            for i, p in enumerate(self.layout.pulleys):
                if p.phalanx != t.insertion_phalanx or not (free(ins[3]) or free(f"{p.name}.")):
                    continue
                at, width = params[f"{p.name}.at_mm"], params[f"{p.name}.width_mm"]
                if i in t.pulleys:
                    exprs.append(ins[1] - ins[2] / 2 - at - width / 2)
                else:
                    exprs.append(at - ins[1])
        return exprs

    # values and designs

    def u_of(self, values: dict) -> np.ndarray:
        return np.array([(values[v.path] - v.low) / (v.high - v.low) for v in self.variables])

    def values_of(self, u) -> dict:
        return {v.path: float(v.low + (v.high - v.low) * np.clip(u[k], 0, 1)) for k, v in enumerate(self.variables)}

    def model_values(self, u) -> dict:
        """Design values by label, in the model's units (positions as mm from the proximal joint)."""
        p, tension, share = (np.asarray(a).ravel() for a in self.params_fn(u))
        names = self.layout.parameter_names()
        out = {}
        for v in self.variables:
            if v.target == "tension":
                out["tension_N"] = float(tension[0])
            elif v.target == "fds_share":
                out["fds_share"] = float(share[0])
            else:
                out[v.target] = float(p[names.index(v.target)])
        return out

    def initial(self, u0, x0, rof_deg, bw_mm, ps_MPa) -> np.ndarray:
        """A program vector from design values u0 and one equilibrium state x0 (every scenario)."""
        epi = []
        if self.n_epi:
            epi = [{"rof": rof_deg, "bowstringing": bw_mm, "pulley_stress": ps_MPa}[self.problem.objective[1]]]
        return np.r_[u0, np.tile(x0, self.ns), epi]

    def split(self, w):
        """(u, [x per scenario]) of a program vector."""
        u = w[: self.nu]
        xs = [w[self.nu + s * self.nx: self.nu + (s + 1) * self.nx] for s in range(self.ns)]
        return u, xs

    def program_metrics(self, w) -> list[dict]:
        """The program's ROF, Bw (over the constrained joints) and PS, per stiffness scenario."""
        u, xs = self.split(w)
        joints = self.problem.constraints["bowstringing_joints"]
        out = []
        for x, m in zip(xs, self.scenarios, strict=True):
            y = dict(zip(self.output_names, np.asarray(self.outputs_fn(u, x, m)).ravel(), strict=True))
            bw = [y[f"bowstringing_{j}_mm"] for j in joints if f"bowstringing_{j}_mm" in y]
            ps = [y[f"stress_{p.name}_MPa"] for p in self.layout.pulleys]
            out.append({"rof_deg": float(y["rof_deg"]), "bowstringing_mm": float(max(bw)),
                        "pulley_stress_MPa": float(max(ps)) if ps else 0.0})
        return out

    def solve(self, w0, bounds=None):
        """The main program from w0, along the relaxation; returns (w, status, iterations)."""
        b = self.bound_values(bounds)
        return _relaxed(self.solver, w0, self.lbw, self.ubw, self.lbg, self.ubg, lambda eps: [eps, *b])

    def solve_tie_break(self, w0, held, bounds=None):
        """Least pulley stress (then a little more bowstringing margin) with the objective held at
        ``held`` (its user units: at least that ROF, at most that tension or bowstringing)."""
        if self._tie is None:
            t, limit = ca.SX.sym("t_tie"), ca.SX.sym("held")
            sense = 1.0 if self.problem.objective[0] == "maximize" else -1.0
            stress = self.stress_all
            g = ca.vertcat(self.g, sense * (self.objective_fn(self.w) - limit), t - stress)
            lbg = np.r_[self.lbg, 0.0, np.zeros(stress.shape[0])]
            ubg = np.r_[self.ubg, np.inf, np.full(stress.shape[0], np.inf)]
            scale = self.problem.constraints.get("bowstringing_mm_max", 10.0)
            margin = 1e-3 * ca.sum1(self.bw_all) / scale
            solver = ca.nlpsol("tpsopt_tie", "ipopt", {"x": ca.vertcat(self.w, t),
                                                       "p": ca.vertcat(self.eps, self.bounds_sym, limit),
                                                       "f": t + margin, "g": g}, self.options)
            self._tie = (solver, lbg, ubg)
        solver, lbg, ubg = self._tie
        b = self.bound_values(bounds)
        w0 = np.r_[w0, 2 * max(1.0, float(np.max(np.abs(w0))))]
        lbw, ubw = np.r_[self.lbw, 0.0], np.r_[self.ubw, np.inf]
        w, status, iterations = _relaxed(solver, w0, lbw, ubw, lbg, ubg, lambda eps: [eps, *b, held])
        return w[:-1], status, iterations


def _relaxed(solver, w0, lbw, ubw, lbg, ubg, parameters, epsilons=EPSILONS):
    """Solve with the complementarity relaxation eps driven down, each solve warm-started."""
    w, lam_x, lam_g, iterations, status = np.asarray(w0, float), 0.0, 0.0, 0, "not run"
    for eps in epsilons:
        sol = solver(x0=w, p=parameters(eps), lbx=lbw, ubx=ubw, lbg=lbg, ubg=ubg, lam_x0=lam_x, lam_g0=lam_g)
        stats = solver.stats()
        iterations += int(stats.get("iter_count", 0))
        status = stats.get("return_status", "unknown")
        w, lam_x, lam_g = np.asarray(sol["x"]).ravel(), sol["lam_x"], sol["lam_g"]
        if status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
            break
    return w, status, iterations


