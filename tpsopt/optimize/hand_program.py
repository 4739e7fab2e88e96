"""A hand problem solved (``solve HAND-PROBLEM.yaml``): a two-tendon differential's ratio chosen
so that its fingertips touch the object together, by IPOPT with CasADi's exact derivatives, then
verified by the hand's loading.

By tension a finger's state depends on its own tendon's tension alone, so finger f first touches
the object with its fingertip at a tension t_f of its own (found once by the loading's bisection)
whatever the ratio, its tendon then shortened by e_f. With ratios r and 1 - r the actuator's
tension there is t_a / r (finger a) or t_b / (1 - r) (finger b), and the actuator's strokes at the
two touches are

    S_a = r e_a + (1 - r) (L0_b - L_b(x_b)),   x_b the equilibrium of b at (1 - r) t_a / r,
    S_b = r (L0_a - L_a(x_a)) + (1 - r) e_b,   x_a the equilibrium of a at r t_b / (1 - r).

The program: unknowns r, x_a, x_b and an epigraph s; each equilibrium as the single-finger
program's rows (``tpsopt.optimize.program.equilibrium_constraints``, the complementarities relaxed
and driven to 1e-9); -s <= S_a - S_b <= s; minimise s. The loading at the optimum verifies it: its
own spread (bisected touches) is the reported value, with the requirements on every finger.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from tpsopt.design import requirements as catalogue
from tpsopt.design.hand import HandProblem, with_ratio
from tpsopt.design.problem import DEFAULT_IPOPT
from tpsopt.model.geometry import finger_geometry
from tpsopt.model.statics import evaluate
from tpsopt.model.tendon import path_length, tendon_path
from tpsopt.optimize.program import EPSILONS, SUCCESS, Rows, _relaxed, equilibrium_constraints, state_bounds
from tpsopt.solvers.hand import simulate_hand


@dataclass(frozen=True)
class HandSolution:
    """A solved hand problem: the ratio, IPOPT's status and iterations, the program's spread and
    the verifying loading (``tpsopt.solvers.hand.HandResult``) with what it violates."""

    problem: HandProblem
    ratio: float
    status: str
    iterations: int
    program_spread_mm: float
    verified: object
    violations: tuple[str, ...]

    @property
    def converged(self) -> bool:
        return self.status in SUCCESS

    @property
    def spread_mm(self) -> float:
        return self.verified.summary["fingertip_touch_spread_mm"][self.problem.free.actuator]

    @property
    def summary(self) -> dict:
        return {"name": self.problem.hand.name, "objective": {self.problem.sense: self.problem.objective},
                "ratio": {"actuator": self.problem.free.actuator, "value": self.ratio,
                          "bounds": [self.problem.free.low, self.problem.free.high], "start": self.problem.free.start},
                "solver": {"status": self.status, "iterations": self.iterations, "converged": self.converged},
                "program_spread_mm": self.program_spread_mm, "verified_spread_mm": self.spread_mm,
                "constraints": dict(self.problem.constraints), "violations": list(self.violations),
                "verified": self.converged and not self.violations and self.verified.converged,
                "hand": self.verified.summary}


def _touch(result, actuator, k: int) -> tuple[float, float]:
    """The branch's finger's tendon tension (N) and excursion (mm) at its fingertip's first touch."""
    branch = actuator.branches[k]
    touch = result.summary["fingers"][branch.finger].get("fingertip_touch")
    if touch is None:
        raise ValueError(f"the fingertip of {branch.finger} does not touch the object up to the loading's tension: "
                         "raise loading.tension_N")
    tension = touch["tension_N"][actuator.name] * branch.tension_factor
    f = next(g for g in result.run.fingers if g.name == branch.finger)
    return tension, _excursion(result, f, branch.tendon, _state_at(result, f, branch.tendon, tension))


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


def solve_hand_problem(problem: HandProblem, ipopt: dict | None = None) -> HandSolution:
    """Choose the free differential's ratio to minimise the spread of its fingertips' touches."""
    free = problem.free
    start = simulate_hand(problem.hand)
    actuator = next(a for a in problem.hand.actuators if a.name == free.actuator)
    (t_a, e_a), (t_b, e_b) = _touch(start, actuator, 0), _touch(start, actuator, 1)
    (fa, ta), (fb, tb) = ((next(f for f in start.run.fingers if f.name == br.finger), br.tendon)
                          for br in actuator.branches)
    r, s, eps = ca.SX.sym("r"), ca.SX.sym("s"), ca.SX.sym("eps")
    xa, xb = ca.SX.sym("xa", fa.layout.state_size), ca.SX.sym("xb", fb.layout.state_size)
    rows, excursion = Rows(), {}
    for f, tendon, x, tension in ((fa, ta, xa, r * t_b / (1 - r)), (fb, tb, xb, (1 - r) * t_a / r)):
        params = dict(zip(f.layout.parameter_names(), (float(v) for v in f.run.p), strict=True))
        state = [x[i] for i in range(x.shape[0])]
        statics = evaluate(f.layout, params, state, tension, f.run.share)
        rows.extend(equilibrium_constraints(f.layout, params, state, statics, eps)[0])
        t = next(t for t in f.layout.tendons if t.name == tendon)
        rest = float(start.run.finger_lengths0(f)[f.layout.tendons.index(t)])
        excursion[f.name] = rest - path_length(tendon_path(t, statics.geometry))
    s_a = r * e_a + (1 - r) * excursion[fb.name]  # the actuator's stroke at a's touch
    s_b = r * excursion[fa.name] + (1 - r) * e_b  # and at b's
    rows.add(s_a - s_b - s, -ca.inf, 0.0)
    rows.add(s_a - s_b + s, 0.0, ca.inf)
    w = ca.vertcat(r, s, xa, xb)
    options = {"ipopt": {**DEFAULT_IPOPT, **(ipopt or {})}, "print_time": False, "error_on_fail": False}
    solver = ca.nlpsol("tpsopt_hand", "ipopt", {"x": w, "p": eps, "f": s, "g": ca.vertcat(*rows.g)}, options)
    x0 = np.concatenate([[free.start, 1.0], _state_at(start, fa, ta, free.start * t_b / (1 - free.start)),
                         _state_at(start, fb, tb, (1 - free.start) * t_a / free.start)])
    bounds = [state_bounds(f.layout, f.design.finger.limits_deg) for f in (fa, fb)]
    lbw = np.concatenate([[free.low, 0.0], *[[-np.pi / 2] * 3 + low for low, _, _ in bounds]])
    ubw = np.concatenate([[free.high, np.inf], *[limits + high for _, high, limits in bounds]])
    sol, status, iterations = _relaxed(solver, x0, lbw, ubw, rows.lbg, rows.ubg, lambda e: [e], EPSILONS)
    ratio = float(sol[0])
    verified = simulate_hand(with_ratio(problem.hand, free, ratio))
    return HandSolution(problem, ratio, status, iterations, float(sol[1]), verified,
                        tuple(violations(problem, verified)))


def violations(problem: HandProblem, verified) -> list[str]:
    """What the verifying loading violates: the hand's spread bound, every finger's catalogued
    bounds at its final state (``tpsopt.design.requirements``), and a failed loading."""
    out = [] if verified.converged else [f"the loading failed: {verified.failure}"]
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
