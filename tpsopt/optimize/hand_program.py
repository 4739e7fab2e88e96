"""A hand problem solved (``solve HAND-PROBLEM.yaml``): a two-tendon differential's ratio (and
with ``minimize: tension`` its actuator's tension) chosen by IPOPT with CasADi's exact
derivatives, then verified by the hand's loading.

By tension a finger's state depends on its own tendon's tension alone. With ratios r and 1 - r
on the actuator's tension T, finger a's tendon carries r T and b's (1 - r) T; the program's
unknowns are r (and T), the two fingers' equilibria at those tensions (each as the single-finger
program's rows, ``tpsopt.optimize.program.equilibrium_constraints``, complementarities relaxed
and driven to 1e-9) and, for the touch spread, an epigraph. The objectives
(``tpsopt.design.requirements.HAND_OBJECTIVES``):

- ``fingertip_touch_spread``: finger f's fingertip first touches the object at a tension t_f of
  its own whatever the ratio (found once by the loading), its tendon then shortened by e_f. The
  actuator's strokes at the two touches are S_a = r e_a + (1 - r) (L0_b - L_b(x_b)), x_b the
  equilibrium of b at (1 - r) t_a / r, and S_b = r (L0_a - L_a(x_a)) + (1 - r) e_b, x_a that of a
  at r t_b / (1 - r); the program minimises |S_a - S_b|.
- ``tension``: the least T at which each finger pushes on the object at least ``grasp_force_N_min``
  (a required bound), the equilibria at r T and (1 - r) T; ``stroke``: the least actuator stroke
  r e_a + (1 - r) e_b + c T there (c its cable's compliance);
- ``grasp_force``: the most total push of the two fingers at the actuator's final tension.

The hand's loading at the optimum verifies it: its values are the reported ones, with every
bound on every finger (``violations``).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from tpsopt.design import requirements as catalogue
from tpsopt.design.hand import HandProblem, with_ratio
from tpsopt.design.problem import DEFAULT_IPOPT
from tpsopt.model.contact import contact_index
from tpsopt.model.geometry import finger_geometry
from tpsopt.model.statics import evaluate
from tpsopt.model.tendon import path_length, tendon_path
from tpsopt.optimize.program import EPSILONS, SUCCESS, Rows, _relaxed, equilibrium_constraints, state_bounds
from tpsopt.solvers.hand import simulate_hand

GRASP_KEY = catalogue.by_quantity("grasp_force_N").key


@dataclass(frozen=True)
class HandSolution:
    """A solved hand problem: the ratio (and tension), IPOPT's status and iterations, the
    program's objective and the verifying loading (``tpsopt.solvers.hand.HandResult``) with what
    it violates."""

    problem: HandProblem
    ratio: float
    tension_N: float
    status: str
    iterations: int
    program_value: float
    verified: object
    violations: tuple[str, ...]

    @property
    def converged(self) -> bool:
        return self.status in SUCCESS

    @property
    def value(self) -> float:
        """The objective as the verifying loading measures it (mm or N)."""
        return objective_value(self.problem, self.verified)

    @property
    def summary(self) -> dict:
        free, objective = self.problem.free, catalogue.HAND_OBJECTIVES[self.problem.objective]
        return {"name": self.problem.hand.name, "objective": {self.problem.sense: self.problem.objective},
                "unit": objective.unit,
                "ratio": {"actuator": free.actuator, "value": self.ratio, "bounds": [free.low, free.high],
                          "start": free.start},
                "tension_N": self.tension_N,
                "solver": {"status": self.status, "iterations": self.iterations, "converged": self.converged},
                "program_value": self.program_value, "verified_value": self.value,
                "constraints": dict(self.problem.constraints), "violations": list(self.violations),
                "verified": self.converged and not self.violations and self.verified.converged,
                "hand": self.verified.summary}


def objective_value(problem: HandProblem, result) -> float:
    """The objective on a hand loading: the free actuator's fingertip touch spread (mm), its final
    tension (N), or its fingers' total push on the object at the end (N)."""
    name, actuator = problem.objective, problem.free.actuator
    if name == "fingertip_touch_spread":
        return result.summary.get("fingertip_touch_spread_mm", {}).get(actuator, float("nan"))
    if name in ("tension", "stroke"):
        return result.summary["actuators"][actuator][f"{name}_{'N' if name == 'tension' else 'mm'}"]
    fingers = [b.finger for b in next(a for a in problem.hand.actuators if a.name == actuator).branches]
    return sum(result.summary["fingers"][f]["grasp_force_N"] for f in fingers)


@dataclass
class _Program:
    """The NLP's pieces: variables, their bounds and start, objective, constraint rows."""

    w: list
    low: list
    high: list
    start: list
    objective: object
    rows: Rows


def _touch(result, actuator, k: int) -> tuple[float, float]:
    """The branch's finger's tendon tension (N) and excursion (mm) at its fingertip's first touch."""
    branch = actuator.branches[k]
    touch = result.summary["fingers"][branch.finger].get("fingertip_touch")
    if touch is None:
        raise ValueError(f"the fingertip of {branch.finger} does not touch the object up to the loading's tension: "
                         "raise loading.tension_N")
    tension = touch["tension_N"][actuator.name] * branch.tension_factor
    f = _finger(result, branch.finger)
    return tension, _excursion(result, f, branch.tendon, _state_at(result, f, branch.tendon, tension))


def _finger(result, name: str):
    return next(g for g in result.run.fingers if g.name == name)


def _excursion(result, f, tendon: str, x) -> float:
    """How much the tendon has shortened from rest at the finger's state x, mm."""
    from tpsopt.solvers.model_inputs import parameters_of

    geometry = finger_geometry(f.layout, parameters_of(f.design), list(x))
    t = next(t for t in f.layout.tendons if t.name == tendon)
    rest = result.run.finger_lengths0(f)[f.layout.tendons.index(t)]
    return float(rest - path_length(tendon_path(t, geometry)))


def _state_at(result, f, tendon: str, tension: float) -> np.ndarray:
    """The finger's equilibrium at its tendon's tension, from the loading's nearest state below."""
    own = result.outputs[f.name][f"tension_{tendon}_N"]
    k = max(int(np.searchsorted(own, tension)) - 1, 0)
    i = result.run.fingers.index(f)
    x, norm = f.run.solve(result.states[f.start: f.stop, k], tension, result.locked[3 * i: 3 * i + 3, k])
    if not norm <= 1e-11:
        raise RuntimeError(f"{f.name}: no equilibrium found at {tension:.6g} N (residual {norm:.1e})")
    return x


def _equilibrium(program: _Program, result, f, tendon: str, tension, start_tension: float, eps):
    """A finger's state as variables in equilibrium at ``tension`` (symbolic); returns the state,
    its excursion (mm) and its total push on the object (N), symbolic."""
    x = ca.SX.sym(f"x_{f.name}", f.layout.state_size)
    low, high, limits = state_bounds(f.layout, f.design.finger.limits_deg)
    program.w.append(x)
    program.low += [-np.pi / 2] * 3 + low
    program.high += [*limits, *high]
    program.start += list(_state_at(result, f, tendon, start_tension))
    params = dict(zip(f.layout.parameter_names(), (float(v) for v in f.run.p), strict=True))
    state = [x[i] for i in range(x.shape[0])]
    statics = evaluate(f.layout, params, state, tension, f.run.share)
    program.rows.extend(equilibrium_constraints(f.layout, params, state, statics, eps)[0])
    t = next(t for t in f.layout.tendons if t.name == tendon)
    rest = float(result.run.finger_lengths0(f)[f.layout.tendons.index(t)])
    push = sum(x[contact_index(f.layout, i)] for i in range(3)) if f.layout.contact else 0.0
    return rest - path_length(tendon_path(t, statics.geometry)), push


def _build(problem: HandProblem, start, eps) -> tuple[_Program, object]:
    """The program of the problem's objective, and the symbolic tension of the actuator."""
    free = problem.free
    actuator = next(a for a in problem.hand.actuators if a.name == free.actuator)
    (fa, ta), (fb, tb) = ((_finger(start, b.finger), b.tendon) for b in actuator.branches)
    r = ca.SX.sym("r")
    program = _Program([r], [free.low], [free.high], [free.start], None, Rows())
    r0, target = free.start, problem.hand.targets[free.actuator]
    if problem.objective == "fingertip_touch_spread":
        (t_a, e_a), (t_b, e_b) = _touch(start, actuator, 0), _touch(start, actuator, 1)
        s = ca.SX.sym("s")
        program.w.append(s)
        program.low.append(0.0)
        program.high.append(np.inf)
        program.start.append(1.0)
        excursion_a, _ = _equilibrium(program, start, fa, ta, r * t_b / (1 - r), r0 * t_b / (1 - r0), eps)
        excursion_b, _ = _equilibrium(program, start, fb, tb, (1 - r) * t_a / r, (1 - r0) * t_a / r0, eps)
        difference = (r * e_a + (1 - r) * excursion_b) - (r * excursion_a + (1 - r) * e_b)
        program.rows.add(difference - s, -ca.inf, 0.0)
        program.rows.add(difference + s, 0.0, ca.inf)
        program.objective = s
        return program, target
    for_grasp = problem.objective in ("tension", "stroke")
    tension = ca.SX.sym("T") if for_grasp else target
    if for_grasp:
        program.w.append(tension)
        program.low.append(1e-3)
        program.high.append(1e3)
        program.start.append(target)
    excursion_a, push_a = _equilibrium(program, start, fa, ta, r * tension, r0 * target, eps)
    excursion_b, push_b = _equilibrium(program, start, fb, tb, (1 - r) * tension, (1 - r0) * target, eps)
    if for_grasp:
        least = problem.constraints[GRASP_KEY] * (1 + catalogue.BACKOFF)
        program.rows.add(ca.vertcat(push_a, push_b) - least, 0.0, ca.inf)
        stroke = r * excursion_a + (1 - r) * excursion_b + actuator.compliance_mm_per_N * tension
        program.objective = tension / target if problem.objective == "tension" else stroke / 10.0
    else:
        program.objective = -(push_a + push_b) / max(1.0, target)
    return program, tension


def solve_hand_problem(problem: HandProblem, ipopt: dict | None = None) -> HandSolution:
    """Solve a hand problem (its free differential ratio, and the tension where it is minimised)."""
    start = simulate_hand(problem.hand)
    eps = ca.SX.sym("eps")
    program, tension = _build(problem, start, eps)
    w = ca.vertcat(*program.w)
    options = {"ipopt": {**DEFAULT_IPOPT, **(ipopt or {})}, "print_time": False, "error_on_fail": False}
    solver = ca.nlpsol("tpsopt_hand", "ipopt", {"x": w, "p": eps, "f": program.objective,
                                                "g": ca.vertcat(*program.rows.g)}, options)
    sol, status, iterations = _relaxed(solver, np.array(program.start, dtype=float), program.low, program.high,
                                       program.rows.lbg, program.rows.ubg, lambda e: [e], EPSILONS)
    ratio = float(sol[0])
    tension_N = float(ca.Function("tension", [w], [tension])(sol)) if isinstance(tension, ca.SX) else float(tension)
    hand = with_ratio(problem.hand, problem.free, ratio)
    if problem.objective in ("tension", "stroke"):
        hand = replace(hand, targets={**hand.targets, problem.free.actuator: tension_N})
    value = float(ca.Function("f", [w], [program.objective])(sol))
    verified = simulate_hand(hand)
    return HandSolution(problem, ratio, tension_N, status, iterations, value, verified,
                        tuple(violations(problem, verified)))


def violations(problem: HandProblem, verified) -> list[str]:
    """What the verifying loading violates: the hand's spread bound, every finger's catalogued
    bounds at its final state (``tpsopt.design.requirements``), an actuator's force or stroke
    beyond what it delivers, and a failed loading."""
    out = [] if verified.converged else [f"the loading failed: {verified.failure}"]
    for name, a in verified.summary.get("actuators", {}).items():
        out += [f"the actuator {name}: {short}" for short in a.get("limits", {}).get("short_of", [])]
    row = {"fingertip_touch_spread_mm": verified.summary.get("fingertip_touch_spread_mm", {}).get(
        problem.free.actuator)}
    for key, bound in problem.constraints.items():
        if key in catalogue.HAND_REQUIREMENTS:
            out += _violation(catalogue.HAND_REQUIREMENTS[key], row, bound, "the hand")
            continue
        for f in verified.run.fingers:
            outputs = {n: float(v[-1]) for n, v in verified.outputs[f.name].items()}
            out += _violation(catalogue.requirement(key), outputs, bound, f"the finger {f.name}")
    return out


def _violation(entry, row, bound, who) -> list[str]:
    value = entry.measure(row, ("MCP", "PIP", "DIP"))
    if value is None:
        return [f"{who}: {entry.label} not measured"]
    past = value > bound * (1 + catalogue.LIMIT_TOLERANCE) if entry.upper else value < bound * (
        1 - catalogue.LIMIT_TOLERANCE)
    return [f"{who}: {entry.label} {value:.6g} {entry.unit} {'>' if entry.upper else '<'} {bound:g}"] if past else []
