"""Verification: a design loaded from zero on every stiffness scenario's finger, and judged.

Every optimum of the program, every screened design and every repaired or polished design counts
only through this module: its loading's values (``verified_metrics``, the catalogue's measures)
against the problem's limits and spec requirements (``judge``). ``least_tension`` finds, for a
least-tension problem, the tension at which a design's loading from zero meets its limits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import partial

import numpy as np

from tpsopt.control import checkpoint
from tpsopt.design import requirements as catalogue
from tpsopt.design.domain import Design, with_scenario
from tpsopt.design.problem import Problem, objective_of
from tpsopt.design.requirements import violations
from tpsopt.design.spec import Spec
from tpsopt.optimize.program import SUCCESS, Program
from tpsopt.solvers.loading import ExactStates, LoadingResult, simulate
from tpsopt.specs.check import check

# A start's program and the loading from zero agree when this close.
VERIFY_TOL = {"rof_deg": 0.5, "bowstringing_mm": 0.05, "pulley_stress_MPa": 0.05}


@dataclass
class Start:
    """One start of the multi-start and what became of it: where it started (``start_values``),
    the IPOPT status and iterations, the program's and the verified metrics, the optimum's free
    values (``values``, by key path), its design and its loading from zero."""

    label: str
    start_values: dict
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
    result: LoadingResult | None = None
    scenario_results: list = field(default_factory=list)  # the loading on each stiffness scenario's finger
    scenarios: list = field(default_factory=list)
    design_values: dict = field(default_factory=dict)
    start_design: Design | None = None
    values: dict = field(default_factory=dict)
    agrees: bool = True  # the program's equilibrium is the loading's (within VERIFY_TOL), IPOPT converged

    def __repr__(self) -> str:
        value = self.verified.get("objective")
        shown = f"{value:.4g}" if value is not None else "none"
        return (f"Start({self.label!r}, {self.status}, {self.iterations} iterations, verified objective {shown}"
                f"{'' if self.is_verified else ', not verified'})")


def holds_pinch(problem: Problem) -> bool:
    """Whether a problem bounds (or sweeps) a catalogued quantity of the held fingertip."""
    return catalogue.on_pinch({*problem.constraints, *problem.pareto.get("vary", {})})


def verified_metrics(problem: Problem, result: LoadingResult, held=None) -> dict:
    """The catalogued quantities (ROF, Bw over the constrained joints, PS, tension, ...) of a
    loading from zero at its tension; with a pinch bound those of its held fingertip (``held``, the
    loading's pinch, if simulated already)."""
    joints = problem.constraints["bowstringing_joints"]
    out = catalogue.measure(result.state_row(result.design.loading.tension_N), joints)
    if holds_pinch(problem):
        out.update(held_metrics(result, held or pinch_of(result), joints))
    return out


def pinch_of(result: LoadingResult):
    """The loading's fingertip held where it touched (``tpsopt.solvers.pinch``)."""
    from tpsopt.solvers.pinch import pinch

    return pinch(result)


def held_metrics(result: LoadingResult, held, joints) -> dict:
    """With the fingertip held where it touched: the state at the loading tension is the held one,
    so its ROF, Bw and PS, and the fingertip's normal force (N); where it does not touch, or slips
    or lifts off before the loading tension, that force is 0."""
    from tpsopt.solvers.functions import outputs_function
    from tpsopt.solvers.model_inputs import layout_of, parameter_vector

    if not held.summary.get("holds"):
        return {"pinch_force_N": 0.0}
    design = result.design
    layout = layout_of(design)
    fn, names = outputs_function(layout)
    y = dict(zip(names, np.asarray(fn(held.states[-1], parameter_vector(design, layout), held.tensions_N[-1],
                                      design.loading.fds_share)).ravel(), strict=True))
    state = catalogue.measure(y, joints)
    return {**{q: state[q] for q in ("rof_deg", "bowstringing_mm", "pulley_stress_MPa") if q in state},
            "pinch_force_N": held.held_force_N}


def spec_check(problem: Problem, design: Design):
    """``check`` of the design against the problem's spec requirements (full flexion, posture),
    worst case over the stiffness band; None if the problem has none."""
    wanted = {k: problem.constraints[k] for k in (*catalogue.case_keys(), "posture") if k in problem.constraints}
    if not wanted:
        return None
    spec = Spec(f"{problem.name} constraints", design.loading.tension_N, wanted)
    return check(spec, design, problem.robust.get("stiffness_band"), suggest=False,
                 sizes=problem.robust.get("sizes"))


def spec_failures(problem: Problem, design: Design) -> list[str]:
    """The problem's spec requirements the design fails (see :func:`spec_check`); empty if none."""
    try:
        result = spec_check(problem, design)
    except RuntimeError as exc:
        return [f"check failed: {exc}"]
    if result is None:
        return []
    return [f"{r.name} {r.value:.4g} vs {r.limit:g} {r.unit}" for r in result.requirements if not r.passed]


def load_scenarios(program: Program, start: Start, design: Design) -> list[dict] | None:
    """Load the design from zero on every scenario's finger; record the nominal loading and the
    verified (worst-case) metrics on ``start``. None (with a note) if a loading fails."""
    problem = program.problem
    results = [simulate(with_scenario(design, m)) for m in program.scenarios]
    start.result, start.scenario_results = results[0], results
    failed = [r.failure for r in results if r.failure]
    if failed:
        start.note = f"verification failed: {failed[0]}"
        return None
    verified = [verified_metrics(problem, r) for r in results]
    start.verified = {**catalogue.worst_of(verified), "objective": objective_of(problem, verified)}
    if len(results) > 1:
        start.scenarios = [{"stiffness_multipliers": list(m[:3]), "size": m[3], **v}
                           for m, v in zip(program.scenarios, verified, strict=True)]
    return verified


def worst_loaded(program: Program, design: Design) -> dict | None:
    """The design's verified metrics, worst over the stiffness scenarios, and its ``objective``
    (None if a loading fails): what ``load_scenarios`` records, without a start."""
    runs = [simulate(with_scenario(design, m)) for m in program.scenarios]
    if any(r.failure for r in runs):
        return None
    metrics = [verified_metrics(program.problem, r) for r in runs]
    return {**catalogue.worst_of(metrics), "objective": objective_of(program.problem, metrics)}


def disagreements(program: list[dict], verified: list[dict]) -> list[str]:
    """Where the program's and the loading's values of each scenario differ past ``VERIFY_TOL``."""
    return [f"{k} {p[k]:.2f} vs {v[k]:.2f}" for p, v in zip(program, verified, strict=True)
            for k, tol in VERIFY_TOL.items() if abs(v[k] - p[k]) > tol]


def judge(problem: Problem, start: Start, per_scenario: list, verified: list, bounds, from_program=True) -> None:
    """Whether a loaded optimum counts: its design, loaded from zero, meets the bounds and the
    problem's spec requirements (a design that meets every limit is feasible, whatever the program
    said). Where the program's equilibrium and the loading's differ (``VERIFY_TOL``) or IPOPT did
    not converge, the design still counts at its loading's values, and ``agrees`` says it did not;
    the note says why. A design not from the program (``from_program=False``: screened, repaired,
    polished) never agrees."""
    disagree = disagreements(per_scenario, verified) if from_program else []
    broken = violations({**problem.constraints, **(bounds or {})}, start.verified)
    failing = spec_failures(problem, start.design) if not broken else []
    start.is_verified = not (broken or failing)
    start.agrees = from_program and start.status in SUCCESS and not disagree
    if broken:
        start.note = "verified design violates " + ", ".join(f"{k} by {v:.3g}" for k, v in broken.items())
    elif failing:
        start.note = "verified design fails " + "; ".join(failing)
    elif disagree:
        start.note = (f"loading from zero reaches another equilibrium ({', '.join(disagree[:3])}); the design "
                      "meets every limit and counts at its loading's values")
    elif from_program and not start.agrees:
        start.note = f"IPOPT {start.status}; the design meets every limit and counts at its loading's values"


def load_and_judge(program: Program, start: Start, note: str, bounds=None) -> bool:
    """A design that is not a program optimum (``start.values`` and ``start.design`` set: screened,
    repaired, polished), loaded from zero on every scenario and judged like every start; its
    program vector is its loaded state (a warm start for the tie-break) and its note ``note``,
    then what it breaks. False (with a note) where a loading fails."""
    u = program.space.scaled(start.values)
    start.design_values = program.model_values(u)
    verified = load_scenarios(program, start, start.design)
    if verified is None:
        return False
    start.objective = start.verified["objective"]
    start.solution = program.initial(u, start.result.state_at(start.design.loading.tension_N), start.verified)
    start.note = ""
    judge(program.problem, start, verified, verified, bounds, from_program=False)
    start.note = note + (f"; {start.note}" if start.note else "")
    return True


POLISHED = "polished on the loading"  # the status of a start found by ``tpsopt.optimize.polish``
LEAST_TENSION = "least tension by loading"  # the status of a start repaired by :func:`least_tension`


TENSION_TOL_N = 1e-5  # the least tension's bracket width: far inside the 1e-3 N tie
# A bracket of the least tension is narrowed by one loading that reports this many exact states in it.
BRACKET_STATES = 24


def least_tension_N(problem: Problem, design: Design, scenarios, limits: dict, low: float, high: float,
                    width: float = TENSION_TOL_N) -> float | None:
    """The least tension in [low, high] (to ``width`` N, from above) at which the design's loading
    from zero meets ``limits`` (bounds by key) on every scenario's finger, assumed to hold from
    there up. One loading to ``high`` per scenario: its steps bracket the least tension
    (:func:`_step_bracket`), read then at ``BRACKET_STATES`` exact states across the bracket, then
    across the narrower bracket they leave, and so on (``ExactStates``: three readings from a
    0.1 N step to 1e-5 N, where bisection takes twenty loadings); where a limit needs the
    actuator's columns, a loading per reading across the whole range; where it is on the held
    pinch, which is each loading's own, bisection of whole loadings. None where no tension of the
    range meets them."""
    if catalogue.on_pinch(limits):
        return _bisected(problem, design, scenarios, limits, low, high, width)
    joints = problem.constraints["bowstringing_joints"]
    designs = [with_scenario(design, m) for m in scenarios]
    if not catalogue.on_states(limits):
        return _narrowed([partial(_simulated_rows, d, high) for d in designs], limits, joints, low, high, width)
    states = [ExactStates(d, high) for d in designs]
    readers = [s.rows for s in states]
    bracket = _step_bracket(states, limits, joints, low, high)
    found = None if bracket is None else _narrowed(readers, limits, joints, *bracket, width)
    # the whole range where the steps leave no bracket, or where theirs holds no exact state that
    # meets the limits (a step and the exact state at its tension differ by the equilibrium's
    # tolerance: a limit met to the last digit)
    return found if found is not None else _narrowed(readers, limits, joints, low, high, width)


def _narrowed(readers: list, limits: dict, joints, low: float, high: float, width: float) -> float | None:
    """The least tension in (low, high] (to ``width`` N) at which the rows of every reader
    (``rows(tensions)``) meet ``limits``: ``BRACKET_STATES`` tensions across the bracket, then
    across the narrower one they leave, and so on. None where none meets them or a reading fails."""
    while True:
        checkpoint()
        tensions = [float(t) for t in np.linspace(low, high, BRACKET_STATES + 1)[1:]]
        meets = np.ones(len(tensions), dtype=bool)
        for rows_at in readers:
            rows = rows_at(tensions)
            if rows is None:
                return None
            meets &= [not violations(limits, catalogue.measure(row, joints, limits)) for row in rows]
        if not meets.any():
            return None
        first = int(np.argmax(meets))
        below = low if first == 0 else tensions[first - 1]
        if tensions[first] - below <= width:
            return tensions[first]
        low, high = below, tensions[first]


def _step_bracket(states: list, limits: dict, joints, low: float, high: float) -> tuple | None:
    """The bracket (low, high] (N) of the least tension at which every loading (``ExactStates``)
    meets ``limits``, left by the loadings' steps: per loading, its first step in (low, high] that
    meets them (by bisection over its steps: they hold from there up, as :func:`least_tension_N`
    assumes) and the step before; over the loadings, the greatest of each. The steps are at the
    same tensions on every design (``high`` * k / steps), so the readings that narrow the bracket
    are too, and nearby designs give the same least tension, not one that jitters by the width
    (the polish's Nelder-Mead converges on it). None where a loading failed or its last step
    does not meet them."""
    lows, highs = [low], []
    for s in states:
        if s.failed:
            return None
        t = s.tensions_N
        steps = np.flatnonzero((t > low) & (t <= high) & (np.asarray(s.events) == "step"))

        def meets(k, s=s) -> bool:
            return not violations(limits, catalogue.measure(s.recorded_row(k), joints, limits))

        if not steps.size or not meets(steps[-1]):
            return None
        a, b = 0, len(steps) - 1
        while a < b:  # the first step that meets the limits
            mid = (a + b) // 2
            a, b = (a, mid) if meets(steps[mid]) else (mid + 1, b)
        highs.append(float(t[steps[a]]))
        lows.append(float(t[steps[a - 1]]) if a else low)
    return max(lows), max(highs)


def _simulated_rows(design: Design, high: float, tensions: list) -> list | None:
    """The state rows of the design's loading to ``high`` at ``tensions``, its actuator's columns
    too, or None where it fails."""
    run = simulate(design, high, at=tensions)
    return None if run.failure else [run.state_row(t) for t in tensions]


def _bisected(problem: Problem, design: Design, scenarios, limits: dict, low: float, high: float, width: float):
    """:func:`least_tension_N` by bisection of whole loadings, each judged by its verified
    metrics (its held pinch too)."""
    def meets_at(t) -> bool:
        runs = [simulate(with_scenario(design, m).with_values({"tension_N": t})) for m in scenarios]
        return not any(r.failure for r in runs) and not violations(
            limits, catalogue.worst_of([verified_metrics(problem, r) for r in runs]))

    if not meets_at(high):
        return None
    while high - low > width:
        checkpoint()
        mid = (low + high) / 2
        low, high = (low, mid) if meets_at(mid) else (mid, high)
    return high


def least_tension(program: Program, start: Start, bounds=None) -> Start | None:
    """For a least-tension problem, a start whose design did not verify at its tension, or whose
    program equilibrium is not the loading's (a full flexion the loading from zero never reaches at
    that tension: flexed neutral angles, two tendons sharing the moment): the same design at the
    least tension at which its loading from zero meets the bounds that take tension (a ROF, a
    grasp, a pinch), to ``TENSION_TOL_N`` (:func:`least_tension_N`), then verified against every limit there. None
    where even the tension's upper bound does not meet them."""
    problem, space = program.problem, program.space
    tension = next((v for v in space.variables if v.target == "tension_N"), None)
    limits = {**problem.constraints, **(bounds or {})}
    takes = {k: v for k, v in limits.items() if k in catalogue.CATALOGUE and catalogue.requirement(k).takes_tension
             and catalogue.requirement(k).solve == "bound"}
    if tension is None or not takes or start.design is None:
        return None

    def design_at(t):
        return space.design({**start.values, tension.path: t})

    high = least_tension_N(problem, design_at(tension.high), program.scenarios, takes, tension.low, tension.high)
    if high is None:
        return None
    values = {**start.values, tension.path: high}
    repaired = Start(f"{start.label}, {LEAST_TENSION}", dict(start.start_values), status=LEAST_TENSION, values=values)
    repaired.design = design_at(high)
    note = (f"the least tension at which the loading from zero meets {', '.join(takes)} (to "
            f"{TENSION_TOL_N:g} N), from {start.label}")
    return repaired if load_and_judge(program, repaired, note, bounds) else None
