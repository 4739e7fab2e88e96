"""A hand problem solved (``solve HAND-PROBLEM.yaml``): a differential's ratios, its fingers'
pulley and insertion values, its actuator's spool radius (and with ``minimize: tension`` or
``stroke`` its tension) chosen by IPOPT with CasADi's exact derivatives, then verified by the
hand's loading.

By tension a finger's state depends on its own tendon's tension alone. With ratios r_i (summing
to 1) on the actuator's tension T, finger i's tendon carries r_i T; the program's unknowns are
the r_i (and T), the free layout values (scaled to [0, 1]; each finger's parameters their
expressions), each finger's rest state (its joint angles the loading's unloaded ones) and its
equilibria at the tensions the objective needs (each as the single-finger program's rows,
``tpsopt.optimize.program.equilibrium_constraints``, complementarities relaxed and driven to
1e-9). The objectives (``tpsopt.design.requirements.HAND_OBJECTIVES``):

- ``fingertip_touch_spread``: finger i's fingertip first touches the object at a tension t_i of
  its own (an unknown, with the touch state: the distal phalanx's gap and push both zero); the
  actuator's tension is then t_i / r_i and its stroke S_i = sum_j r_j e_j, e_j finger j's
  excursion at r_j t_i / r_i; the program minimises max S - min S.
- ``tension`` / ``stroke``: the least T, or stroke sum r_i e_i + c T, at which each finger pushes
  on the object at least ``grasp_force_N_min`` (a required bound);
- ``grasp_force``: the most total push at the actuator's limit (its force; with a travel, the
  stroke within it).

The actuator's force and travel are held (a free spool's: torque over radius, 2 pi r turns).
The hand's loading at the optimum verifies it: its values are the reported ones, with every
bound on every finger and the actuator's limits (``violations``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from tpsopt.design import requirements as catalogue
from tpsopt.design.errors import ConfigError
from tpsopt.design.hand import HandProblem, with_layout, with_ratio, with_spool
from tpsopt.design.problem import DEFAULT_IPOPT
from tpsopt.model.contact import PHALANX_COUNT, contact_index
from tpsopt.model.geometry import finger_geometry
from tpsopt.model.statics import evaluate
from tpsopt.model.tendon import path_length, tendon_path
from tpsopt.optimize.program import EPSILONS, SUCCESS, Rows, _relaxed, equilibrium_constraints, state_bounds
from tpsopt.solvers.hand import simulate_hand
from tpsopt.solvers.newton import in_halves

GRASP_KEY = catalogue.by_quantity("grasp_force_N").key
DISTAL = PHALANX_COUNT - 1


@dataclass(frozen=True)
class HandSolution:
    """A solved hand problem: the ratio (and tension), IPOPT's status and iterations, the
    program's objective and the verifying loading (``tpsopt.solvers.hand.HandResult``) with what
    it violates."""

    problem: HandProblem
    ratios: tuple[float, ...]
    tension_N: float
    status: str
    iterations: int
    program_value: float
    verified: object
    violations: tuple[str, ...]
    layout: dict = field(default_factory=dict)  # (finger, path) -> the free layout value, in its key's units

    @property
    def converged(self) -> bool:
        return self.status in SUCCESS

    @property
    def ratio(self) -> float:
        """The first tendon's ratio (with two tendons the second's is 1 less it)."""
        return self.ratios[0]

    @property
    def value(self) -> float:
        """The objective as the verifying loading measures it (mm or N)."""
        return objective_value(self.problem, self.verified)

    @property
    def summary(self) -> dict:
        free, objective = self.problem.free, catalogue.HAND_OBJECTIVES[self.problem.objective]
        return {"name": self.problem.hand.name, "objective": {self.problem.sense: self.problem.objective},
                "unit": objective.unit,
                "ratios": {"actuator": free.actuator, "values": list(self.ratios),
                           "bounds": [list(b) for b in zip(free.low, free.high, strict=True)],
                           "start": list(free.start)},
                "tension_N": self.tension_N,
                "layout": {(f"actuators.{free.actuator}.spool.radius_mm" if key == "spool_radius_mm" else
                            f"fingers.{key[0]}.{key[1]}"): v for key, v in self.layout.items()},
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


def _finger(result, name: str):
    return next(g for g in result.run.fingers if g.name == name)


def _state_at(result, f, tendon: str, tension: float) -> np.ndarray:
    """The finger's equilibrium at its tendon's tension, from the loading's nearest state below."""
    own = result.outputs[f.name][f"tension_{tendon}_N"]
    k = max(int(np.searchsorted(own, tension)) - 1, 0)
    i = result.run.fingers.index(f)
    lock = result.locked[3 * i: 3 * i + 3, k]  # past the loading's last state, in steps (up to 256)
    x, norm = in_halves(lambda z, t: f.run.solve(z, t, lock), result.states[f.start: f.stop, k], float(own[k]),
                        tension, 1e-11)
    if not norm <= 1e-11:
        raise RuntimeError(f"{f.name}: no equilibrium found at {tension:.6g} N (residual {norm:.1e})")
    return x


class _ProgramFinger:
    """One finger of the program: its parameters (the free layout values' expressions of the
    program's variables), its tendon, and its states as variables in equilibrium."""

    def __init__(self, program: _Program, result, f, tendon: str, targets: dict, eps):
        self.program, self.result, self.f, self.eps = program, result, f, eps
        self.tendon = next(t for t in f.layout.tendons if t.name == tendon)
        self.params = dict(zip(f.layout.parameter_names(), (float(v) for v in f.run.p), strict=True))
        self.params.update(targets)
        rest, _ = self.state(0.0, result.states[f.start: f.stop, 0], fixed=True)
        self.rest_mm = self.length(rest)

    def state(self, tension, start, held: int | None = None, fixed: bool = False):
        """A state of the finger as variables in equilibrium at ``tension`` (symbolic), started at
        ``start``; ``held``: the phalanx whose contact is left to the caller (a touch). ``fixed``:
        the rest state, whose joint angles and (zero) pushes are the loading's unloaded state's (on
        a stop or at its neutral angle with no moment, a relaxed complementarity would let it drift;
        they do not depend on the pulleys), its flexible pulleys' shapes free. Returns the state's
        variables and its statics."""
        f, program = self.f, self.program
        x = ca.SX.sym(f"x_{f.name}", f.layout.state_size)
        low, high, limits = state_bounds(f.layout, f.design.finger.limits_deg)
        low, high = [-np.pi / 2] * 3 + low, [*limits, *high]
        if fixed:
            pinned = [0, 1, 2, *[contact_index(f.layout, i) for i in range(3) if f.layout.contact]]
            for i in pinned:
                low[i] = high[i] = float(start[i])
        program.w.append(x)
        program.low += low
        program.high += high
        program.start += list(start)
        state = [x[i] for i in range(x.shape[0])]
        statics = evaluate(f.layout, self.params, state, tension, f.run.share)
        program.rows.extend(equilibrium_constraints(f.layout, self.params, state, statics, self.eps, held)[0])
        return x, statics

    def length(self, x):
        geometry = finger_geometry(self.f.layout, self.params, [x[i] for i in range(x.shape[0])])
        return path_length(tendon_path(self.tendon, geometry))

    def excursion(self, x):
        return self.rest_mm - self.length(x)

    def push(self, x):
        return sum(x[contact_index(self.f.layout, i)] for i in range(3)) if self.f.layout.contact else 0.0

    def at(self, tension, start_tension: float):
        """The finger in equilibrium at its tendon's ``tension``: (excursion mm, push N)."""
        x, _ = self.state(tension, _state_at(self.result, self.f, self.tendon.name, start_tension))
        return self.excursion(x), self.push(x)

    def touch(self, actuator, branch):
        """Its fingertip's first touch: the tension (a variable, N) at which the distal phalanx
        touches the object with no push yet (gap and push zero), the excursion there (mm) and the
        loading's touch tension (its start, N)."""
        summary = self.result.summary["fingers"][self.f.name].get("fingertip_touch")
        if summary is None:
            raise ConfigError("loading.tension_N", f"the fingertip of {self.f.name} does not touch the object up to "
                              "the loading's tension: raise it")
        t0 = summary["tension_N"][actuator.name] * branch.tension_factor
        t = ca.SX.sym(f"t_{self.f.name}")
        self.program.w.append(t)
        self.program.low.append(1e-3)
        self.program.high.append(1e3)
        self.program.start.append(t0)
        x, statics = self.state(t, _state_at(self.result, self.f, self.tendon.name, t0), held=DISTAL)
        gap = statics.contacts[DISTAL][0]
        self.program.rows.add(ca.vertcat(gap, x[contact_index(self.f.layout, DISTAL)]), 0.0, 0.0)
        return t, self.excursion(x), t0


def _layout_variables(problem: HandProblem, program: _Program) -> tuple[dict, list]:
    """The free layout values as program variables in [0, 1] (one per group): each finger's model
    values as expressions of them, and the variables with the groups they set."""
    targets, out = {}, []
    for group in problem.groups():
        fv0 = group[0][1]
        u = ca.SX.sym(f"u_{fv0.path}")
        program.w.append(u)
        program.low.append(0.0)
        program.high.append(1.0)
        program.start.append(_start_fraction(problem, group))
        for finger, fv in group:
            targets.setdefault(finger, {})[fv.target] = fv.base + fv.gain * (fv.low + (fv.high - fv.low) * u)
        out.append((u, group))
    return targets, out


def _start_fraction(problem: HandProblem, group) -> float:
    """Where the group's first free value starts, as a fraction of its bounds (a P, C or D start
    read from the finger's design)."""
    finger, fv = group[0]
    model = problem.hand.finger(finger).design.values()[fv.target]
    value = (model - fv.base) / fv.gain
    return float(np.clip((value - fv.low) / (fv.high - fv.low), 0.0, 1.0))


def _build(problem: HandProblem, start, eps):
    """The program of the problem's objective: the ratios r (one per tendon, summing to 1), the
    actuator's tension (symbolic where free), the layout variables and the spool's radius (a
    variable where free, else None)."""
    free = problem.free
    actuator = next(a for a in problem.hand.actuators if a.name == free.actuator)
    r = ca.SX.sym("r", len(free.start))
    program = _Program([r], list(free.low), list(free.high), list(free.start), None, Rows())
    program.rows.add(ca.sum1(r) - 1, 0.0, 0.0)
    targets, layout = _layout_variables(problem, program)
    fingers = [_ProgramFinger(program, start, _finger(start, br.finger), br.tendon, targets.get(br.finger, {}), eps)
               for br in actuator.branches]
    if problem.objective == "fingertip_touch_spread":
        _spread(program, fingers, actuator, r, free.start)
        return program, problem.hand.targets[free.actuator], layout, None
    tension, radius = _grasp(problem, program, fingers, actuator, r)
    return program, tension, layout, radius


def _spread(program: _Program, fingers, actuator, r, r0) -> None:
    """The touch spread's rows and objective: finger i's fingertip touches at its own tension
    t_i, the actuator's then t_i / r_i; there the actuator's stroke is S_i = sum_j r_j e_j, e_j
    finger j's excursion at r_j t_i / r_i (its touch's, e_i, for j = i). The spread max S - min S
    is minimised as an epigraph (``high`` and ``low`` bounds on every S_i)."""
    touches = [f.touch(actuator, br) for f, br in zip(fingers, actuator.branches, strict=True)]
    high, low = ca.SX.sym("S_high"), ca.SX.sym("S_low")
    program.w += [high, low]
    program.low += [-np.inf, -np.inf]
    program.high += [np.inf, np.inf]
    program.start += [0.0, 0.0]
    for i, (t_i, e_i, start_i) in enumerate(touches):
        stroke = r[i] * e_i
        for j, f in enumerate(fingers):
            if j != i:
                excursion, _ = f.at(r[j] * t_i / r[i], r0[j] * start_i / r0[i])
                stroke = stroke + r[j] * excursion
        program.rows.add(high - stroke, 0.0, ca.inf)
        program.rows.add(stroke - low, 0.0, ca.inf)
    program.objective = high - low


def _grasp(problem: HandProblem, program: _Program, fingers, actuator, r):
    """The grasp objectives' rows and objective: the least tension or stroke at which every finger
    pushes the grasp bound, or the most push at the actuator's limit; the actuator's force and
    travel held. Returns the tension (an expression) and the spool radius variable (or None)."""
    r0, target = problem.free.start, problem.hand.targets[actuator.name]
    force, travel, radius = _limits(problem, actuator, program)
    for_grasp = problem.objective in ("tension", "stroke")
    tension = ca.SX.sym("T") if for_grasp else (target if force is None else force)
    start_tension = target if force is None or for_grasp else (
        actuator.cable.spool_torque_Nmm / problem.spool[2] if radius is not None else force)
    if for_grasp:
        program.w.append(tension)
        program.low.append(1e-3)
        program.high.append(1e3)
        program.start.append(target)
    at = [f.at(r[i] * tension, r0[i] * start_tension) for i, f in enumerate(fingers)]
    stroke = sum(r[i] * excursion for i, (excursion, _) in enumerate(at)) + actuator.compliance_mm_per_N * tension
    pushes = [push for _, push in at]
    _actuator_rows(problem, program, force if for_grasp else None, travel, tension, stroke)
    if for_grasp:
        least = problem.constraints[GRASP_KEY] * (1 + catalogue.BACKOFF)
        program.rows.add(ca.vertcat(*pushes) - least, 0.0, ca.inf)
        program.objective = tension / target if problem.objective == "tension" else stroke / 10.0
    else:
        program.objective = -sum(pushes) / max(1.0, target)
    return tension, radius


def _actuator_rows(problem: HandProblem, program: _Program, force, travel, tension, stroke) -> None:
    """No more tension than the actuator delivers (``force``, where the tension is free), no more
    stroke than it travels, and the catalogue's bounds on its tension and stroke."""
    if force is not None:
        program.rows.add(force / tension - 1, 0.0, ca.inf)
    if travel is not None:
        program.rows.add(travel - stroke, 0.0, ca.inf)
    for key, value in (("tension_N", tension), ("stroke_mm", stroke)):
        bound = problem.constraints.get(catalogue.by_quantity(key).key)
        if bound is not None:
            program.rows.add(value / bound - 1, -ca.inf, -catalogue.BACKOFF)


def _limits(problem: HandProblem, actuator, program: _Program):
    """The actuator's force (N) and travel (mm) as expressions (None where it states none), and
    its spool radius as a variable where it is free (else None): a spool's force is its torque over
    its radius, its travel its turns times its circumference."""
    cable = actuator.cable
    if problem.spool is None:
        return cable.force_N, cable.travel_mm, None
    low, high, start = problem.spool
    radius = ca.SX.sym("spool_radius_mm")
    program.w.append(radius)
    program.low.append(low)
    program.high.append(high)
    program.start.append(start)
    return cable.spool_torque_Nmm / radius, 2 * np.pi * radius * cable.spool_turns, radius


def solve_hand_problem(problem: HandProblem, ipopt: dict | None = None) -> HandSolution:
    """Solve a hand problem: its differential's ratio, its fingers' free layout values, and the
    actuator's tension where that is minimised; the optimum verified by the hand's loading."""
    start = simulate_hand(problem.hand)
    eps = ca.SX.sym("eps")
    program, tension, layout, radius = _build(problem, start, eps)
    w = ca.vertcat(*program.w)
    options = {"ipopt": {**DEFAULT_IPOPT, **(ipopt or {})}, "print_time": False, "error_on_fail": False}
    solver = ca.nlpsol("tpsopt_hand", "ipopt", {"x": w, "p": eps, "f": program.objective,
                                                "g": ca.vertcat(*program.rows.g)}, options)
    sol, status, iterations = _relaxed(solver, np.array(program.start, dtype=float), program.low, program.high,
                                       program.rows.lbg, program.rows.ubg, lambda e: [e], EPSILONS)
    value_of = ca.Function("values", [w], [ca.vertcat(_expression(tension), program.objective,
                                                      _expression(radius if radius is not None else 0.0),
                                                      *[u for u, _ in layout])])
    values = np.asarray(value_of(sol)).ravel()
    ratios = tuple(float(v) for v in sol[: len(problem.free.start)])
    tension_N, objective = float(values[0]), float(values[1])
    chosen, model = ({"spool_radius_mm": float(values[2])} if radius is not None else {}), {}
    for (_, group), u in zip(layout, values[3:], strict=True):
        for finger, fv in group:
            value = fv.low + (fv.high - fv.low) * float(u)
            chosen[(finger, fv.path)] = value
            model.setdefault(finger, {})[fv.target] = fv.base + fv.gain * value
    hand = with_layout(with_ratio(problem.hand, problem.free, ratios), model)
    if radius is not None:
        hand = with_spool(hand, problem.free.actuator, chosen["spool_radius_mm"])
    hand = replace(hand, targets={**hand.targets, problem.free.actuator: tension_N})
    verified = simulate_hand(hand)
    return HandSolution(problem, ratios, tension_N, status, iterations, objective, verified,
                        tuple(violations(problem, verified)), chosen)


def _expression(value):
    """A value as an expression (a number where it is not one)."""
    return value if isinstance(value, ca.SX) else ca.SX(value)


def violations(problem: HandProblem, verified) -> list[str]:
    """What the verifying loading violates: the hand's spread bound, every finger's catalogued
    bounds at its final state (``tpsopt.design.requirements``), an actuator's force or stroke
    beyond what it delivers, and a failed loading."""
    out = [] if verified.converged else [f"the loading failed: {verified.failure}"]
    for name, a in verified.summary.get("actuators", {}).items():
        out += [f"the actuator {name}: {short}" for short in a.get("limits", {}).get("short_of", [])]
    row = {"fingertip_touch_spread_mm": verified.summary.get("fingertip_touch_spread_mm", {}).get(
        problem.free.actuator)}
    actuator = verified.summary.get("actuators", {}).get(problem.free.actuator, {})
    for key, bound in problem.constraints.items():
        if key in catalogue.HAND_REQUIREMENTS:
            out += _violation(catalogue.HAND_REQUIREMENTS[key], row, bound, "the hand")
            continue
        if key in catalogue.HAND_ACTUATOR_REQUIREMENTS:
            values = {q: actuator.get(q) for q in ("tension_N", "stroke_mm")}
            out += _violation(catalogue.requirement(key), values, bound, f"the actuator {problem.free.actuator}")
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
