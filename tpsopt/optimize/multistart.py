"""``solve``: global screening, then multi-start IPOPT on a problem's program, each optimum
verified by the loading simulation.

A Sobol sample of the free values is loaded from zero in compiled batches
(``tpsopt.optimize.screen``); its best distinct feasible and least infeasible designs start the
program besides the P/C/D grid and random starts. The simulation then loads each optimum from
zero; a start counts only if the two agree (ROF 0.5 deg, Bw 0.05 mm, PS 0.05 MPa) and the
verified design meets the constraints (``tpsopt.optimize.limits``). The best verified start
wins; a tie-break solve then picks, among designs within the tie tolerance of it (0.01 deg,
1e-3 N, mm or MPa), the one with the least pulley stress.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from tpsopt.design import requirements as catalogue
from tpsopt.design.domain import Design, with_stiffness
from tpsopt.design.errors import ConfigError
from tpsopt.design.problem import Problem
from tpsopt.design.requirements import meets, violations
from tpsopt.design.spec import Spec
from tpsopt.optimize import screen as screening
from tpsopt.optimize.program import SUCCESS, Program
from tpsopt.optimize.space import DesignSpace
from tpsopt.optimize.summary import SCREENED, summarize
from tpsopt.solvers.loading import LoadingResult, simulate
from tpsopt.specs.check import check

# A start verifies when the program and the loading from zero agree this closely.
RELEASE_AGREEMENT_N = 1e-4  # the stepped release's onset against the closed form (they agree to 1e-6 N)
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

    def __repr__(self) -> str:
        value = self.verified.get("objective")
        shown = f"{value:.4g}" if value is not None else "none"
        return (f"Start({self.label!r}, {self.status}, {self.iterations} iterations, verified objective {shown}"
                f"{'' if self.is_verified else ', not verified'})")


@dataclass
class SolveResult:
    """What ``solve`` found: the best verified start (or None), every start, the screen, the
    verification runs and the JSON-ready ``summary``."""

    problem: Problem
    best: Start | None
    starts: list[Start]
    start_result: LoadingResult | None
    best_result: LoadingResult | None
    tie_break: dict = field(default_factory=dict)
    seconds: float = 0.0
    summary: dict = field(default_factory=dict)
    screen: screening.Screen | None = None
    warnings: list = field(default_factory=list)
    spec_check: object = None  # CheckResult of the spec requirements, when the problem has them
    release: dict | None = None  # the optimum released step by step, when the problem bounds its release

    @property
    def succeeded(self) -> bool:
        return self.best is not None

    @property
    def values(self) -> dict:
        """The optimum's free values by key path, in their units (empty when none verified)."""
        return dict(self.best.values) if self.best else {}

    @property
    def design(self) -> Design | None:
        """The optimum as a design (None when none verified)."""
        return self.best.design if self.best else None

    @property
    def loading(self) -> LoadingResult | None:
        """The optimum's verified loading from zero (the nominal finger)."""
        return self.best_result

    def __repr__(self) -> str:
        value = self.summary.get("objective", {}).get("value") if self.summary else None
        shown = "no verified optimum" if value is None else f"{self.problem.objective.name} = {value:.6g}"
        return f"SolveResult({self.problem.name!r}, {shown}; tpsopt.output.text.format_solve reports it)"


def grid_starts(problem: Problem) -> list[dict]:
    """P/C/D combinations of the free positions (``at``) whose start is a placement code."""
    coded = [fv for fv in problem.free if fv.path.endswith(".at") and isinstance(fv.start, str)]
    if not coded or not problem.starts.get("grid", True):
        return []
    return [dict(zip([fv.path for fv in coded], combo, strict=True))
            for combo in itertools.product("PCD", repeat=len(coded))]


def random_starts(space: DesignSpace, tries: int = 50) -> list[tuple[dict, Design | None]]:
    """Seeded uniform samples of the free values, redrawn (up to ``tries`` times) until valid; each
    with its design (None if no valid draw was found)."""
    problem = space.problem
    rng = np.random.default_rng(problem.starts.get("seed", 0))
    out = []
    for _ in range(problem.starts.get("count", 4)):
        design = None
        for _ in range(tries):
            values = {fv.path: float(rng.uniform(fv.low, fv.high)) for fv in problem.free}
            try:
                design = space.design(values)
            except ConfigError:
                continue
            break
        out.append((values, design))
    return out


def holds_pinch(problem: Problem) -> bool:
    """Whether a problem bounds (or sweeps) a catalogued quantity of the held fingertip."""
    keys = {*problem.constraints, *problem.pareto.get("vary", {})}
    return any(k in catalogue.CATALOGUE and catalogue.requirement(k).stage == "pinch" for k in keys)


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


def pinch_start(held):
    """The program's held-fingertip variables from a start's own pinch (None where it does not hold)."""
    if held is None or held.onset_N is None or len(held.tensions_N) < 2:
        return None
    return held.onset_N, held.states[0], held.states[-1], held.force_N[-1]


def run_start(program: Program, start: Start, bounds=None) -> None:
    """Solve the program from one start (its design loaded from zero gives the initial state),
    then verify the optimum (:func:`verify_start`). The outcome is recorded on ``start``."""
    try:
        design = start.start_design or program.space.design(start.start_values)
    except ConfigError as exc:
        start.status, start.note = "invalid start", str(exc)
        return
    loaded = simulate(design)
    try:
        x0 = loaded.state_at(design.loading.tension_N)
    except LookupError:
        start.status, start.note = "start not simulated", loaded.failure or "no state at the loading tension"
        return
    # once: the start's metrics and its pinch variables
    held = pinch_of(loaded) if program.pinch_force_fn is not None else None
    m = verified_metrics(program.problem, loaded, held)
    w0 = program.initial(program.space.scaled(program.space.values_of(design)), x0, m,
                         case_states(program, design, loaded), pinch_start(held))
    w, status, iterations = program.solve(w0, bounds)
    verify_start(program, start, w, status, iterations, bounds)


def case_states(program: Program, design: Design, loaded: LoadingResult) -> list:
    """Start states of the program's loading cases: the design loaded to each case's tension (at
    0 N the loading's first state; the state at the loading tension where a loading stops short)."""
    x0 = loaded.state_at(design.loading.tension_N)
    tensions = [c.tension_N for c in program.cases if c.tension_N > 0]
    run = simulate(design, tension_N=max(tensions), at=tensions) if tensions else None
    out = []
    for case in program.cases:
        if case.tension_N == 0:
            out.append(loaded.states[:, 0].copy())
            continue
        try:
            out.append(run.state_at(case.tension_N))
        except LookupError:
            out.append(x0)
    return out


def spec_check(problem: Problem, design: Design):
    """``check`` of the design against the problem's spec requirements (full flexion, posture),
    worst case over the stiffness band; None if the problem has none."""
    wanted = {k: problem.constraints[k] for k in (*catalogue.case_keys(), "posture") if k in problem.constraints}
    if not wanted:
        return None
    spec = Spec(f"{problem.name} constraints", design.loading.tension_N, wanted)
    return check(spec, design, problem.robust.get("stiffness_band"), suggest=False)


def spec_failures(problem: Problem, design: Design) -> list[str]:
    """The problem's spec requirements the design fails (see :func:`spec_check`); empty if none."""
    try:
        result = spec_check(problem, design)
    except RuntimeError as exc:
        return [f"check failed: {exc}"]
    if result is None:
        return []
    return [f"{r.name} {r.value:.4g} vs {r.limit:g} {r.unit}" for r in result.requirements if not r.passed]


def _load_scenarios(program: Program, start: Start, design: Design) -> list[dict] | None:
    """Load the design from zero on every scenario's finger; record the nominal loading and the
    verified (worst-case) metrics on ``start``. None (with a note) if a loading fails."""
    problem = program.problem
    results = [simulate(with_stiffness(design, m)) for m in program.scenarios]
    start.result, start.scenario_results = results[0], results
    failed = [r.failure for r in results if r.failure]
    if failed:
        start.note = f"verification failed: {failed[0]}"
        return None
    verified = [verified_metrics(problem, r) for r in results]
    start.verified = catalogue.worst_of(verified)
    start.verified["objective"] = start.verified[problem.objective.quantity]
    if len(results) > 1:
        start.scenarios = [{"stiffness_multipliers": list(m), **v}
                           for m, v in zip(program.scenarios, verified, strict=True)]
    return verified


def verify_start(program: Program, start: Start, w, status: str, iterations: int, bounds=None) -> None:
    """Record a program solution on ``start`` and verify it: the optimum design is loaded from zero
    on every stiffness scenario's finger, and counts only if program and loading agree
    (``VERIFY_TOL``) and the loaded design meets the constraints (at ``bounds`` if given)."""
    problem = program.problem
    u, _ = program.split(w)
    start.status, start.iterations, start.solution = status, iterations, w
    per_scenario = program.program_metrics(w)
    start.program = catalogue.worst_of(per_scenario)
    start.complementarity = program.complementarity(w)
    start.values = program.space.unscaled(u)
    try:
        design = program.space.design(start.values)
    except ConfigError as exc:
        start.note = f"optimum not a valid design: {exc}"
        return
    start.design = design
    start.design_values = program.model_values(u)
    start.objective = start.program[problem.objective.quantity]
    verified = _load_scenarios(program, start, design)
    if verified is not None:
        _judge(problem, start, per_scenario, verified, bounds)


def disagreements(program: list[dict], verified: list[dict]) -> list[str]:
    """Where the program's and the loading's values of each scenario differ past ``VERIFY_TOL``."""
    return [f"{k} {p[k]:.2f} vs {v[k]:.2f}" for p, v in zip(program, verified, strict=True)
            for k, tol in VERIFY_TOL.items() if abs(v[k] - p[k]) > tol]


def _judge(problem: Problem, start: Start, per_scenario: list, verified: list, bounds) -> None:
    """Whether a loaded optimum counts: the program and the loading agree (``VERIFY_TOL``), the
    verified design meets the bounds and the problem's spec requirements; the note says why not."""
    succeeded = start.status in SUCCESS
    disagree = disagreements(per_scenario, verified)
    broken = violations({**problem.constraints, **(bounds or {})}, start.verified)
    failing = spec_failures(problem, start.design) if succeeded and not (disagree or broken) else []
    start.is_verified = succeeded and not (disagree or broken or failing)
    if succeeded and disagree:
        start.note = f"loading from zero reaches another equilibrium ({', '.join(disagree[:3])})"
    elif broken:
        start.note = "verified design violates " + ", ".join(f"{k} by {v:.3g}" for k, v in broken.items())
    elif failing:
        start.note = "verified design fails " + "; ".join(failing)


def adopt_screened(program: Program, candidate: screening.Candidate, bounds=None) -> Start:
    """A screened design reported as it is (its loading from zero is its verification), for when
    no program optimum is as good: the program's solution is its start vector."""
    start = Start("screened best", dict(candidate.values), status=SCREENED, values=dict(candidate.values))
    start.design = candidate.design
    u = program.space.scaled(candidate.values)
    start.design_values = program.model_values(u)
    if _load_scenarios(program, start, candidate.design) is None:
        return start
    start.objective = start.verified["objective"]
    x0 = start.result.state_at(candidate.design.loading.tension_N)
    start.solution = program.initial(u, x0, start.verified)
    start.is_verified = not violations({**program.problem.constraints, **(bounds or {})}, start.verified) \
        and not spec_failures(program.problem, candidate.design)
    start.note = "the screened sample's best, better than every program optimum"
    return start


def start_specs(space: DesignSpace, screened: screening.Screen | None = None) -> list[Start]:
    """The multi-start: the P/C/D grid of coded positions (or the file's start), random starts,
    then the screen's candidates."""
    problem = space.problem
    specs = [Start(f"grid {'-'.join(g.values())}", g) for g in grid_starts(problem)] or [Start("start", {})]
    specs += [Start(f"random {k + 1}", values, start_design=design)
              for k, (values, design) in enumerate(random_starts(space))]
    for k, c in enumerate(screened.starts if screened else []):
        kind = "feasible" if c.feasible else "least infeasible"
        specs.append(Start(f"screen {k + 1} ({kind})", dict(c.values), start_design=c.design))
    return specs


def best_verified(problem: Problem, starts: list[Start]) -> Start | None:
    """The verified start with the best objective; the first such start of equals."""
    best = None
    for s in starts:
        if s.is_verified and (best is None or problem.objective.better(s.verified["objective"],
                                                                       best.verified["objective"])):
            best = s
    return best


def multistart(program: Program, bounds=None, progress=None, screened=None) -> list[Start]:
    """Every start of the multi-start, solved and verified, at the given constraint bounds."""
    starts = start_specs(program.space, screened)
    for i, start in enumerate(starts):
        run_start(program, start, bounds)
        if progress:
            progress(i + 1, len(starts), start)
    return starts


def solve(problem: Problem, progress=None) -> SolveResult:
    """Optimise a problem: a screened Sobol sample, multi-start IPOPT from the grid, random and
    screened starts, every optimum verified by loading it from zero, then a tie-break for the
    least pulley stress among designs as good as the best.

    Parameters
    ----------
    problem : Problem
        From :func:`tpsopt.load_problem`.
    progress : callable, optional
        ``progress(i, n, start)``, called after each start.

    Returns
    -------
    SolveResult
        ``best`` (the verified optimum's start, or None), ``values`` (its free values), ``design``,
        ``loading`` (its verified loading), every start, the screen, the warnings and the
        JSON-ready ``summary`` (what binds, how sure it is, all in their units).
    """
    if not isinstance(problem, Problem):
        raise ConfigError("problem", f"must be a Problem (tpsopt.load_problem); got {type(problem).__name__}")
    t0 = time.perf_counter()
    program = Program(problem)
    screened = screening.screen(program.space, program.scenarios)
    starts = multistart(program, progress=progress, screened=screened)
    best, warnings = _screen_or_program(program, screened, starts)
    tie_break = {}
    if best is not None and best.status != SCREENED:
        best, tie_break = _tie_break(program, problem, best, starts)
    start_result = simulate(problem.design)
    result = SolveResult(problem, best, starts, start_result, best.result if best else None, tie_break,
                         time.perf_counter() - t0, screen=screened)
    if best is not None and any(k in problem.constraints for k in (*catalogue.case_keys(), "posture")):
        result.spec_check = spec_check(problem, best.design)
    if best is not None and (any(catalogue.requirement(k).stage == "release" for k in program.active)
                             or problem.objective.epigraph == "release"):
        result.release, note = release_check(problem, best)
        warnings += [note] if note else []
    result.warnings = warnings
    result.summary = summarize(result)
    result.warnings = result.summary["warnings"]  # with the agreement's
    return result


def _screen_or_program(program: Program, screened, starts: list[Start]):
    """The best verified start, or the screen's best where it beats every program optimum (a
    defect, warned about); returns (best, warnings)."""
    problem = program.problem
    best = best_verified(problem, starts)
    nlp_best = best.verified["objective"] if best else None
    if not screening.beats(problem, screened.best, nlp_best, problem.objective.tie):
        return best, []
    adopted = adopt_screened(program, screened.best)
    starts.append(adopted)
    if not adopted.is_verified:  # (the screen does not rank a spec's posture or full flexion)
        return best, []
    shown = "none verified" if nlp_best is None else f"{nlp_best:.4g}"
    return adopted, [f"defect: the screened sample's best ({screened.best.objective:.4g}) beats every IPOPT optimum "
                     f"({shown}); the screened design is reported"]


def release_check(problem: Problem, best: Start) -> tuple[dict, str | None]:
    """The optimum's release simulated step by step (``tpsopt.solvers.release``, independent of
    the closed form the program and the verification use): its summary, and a warning if it
    misses the bound or disagrees with the closed form by more than ``RELEASE_AGREEMENT_N``."""
    from tpsopt.solvers.release import release

    back = release(best.result).summary
    onset, closed = back["extends_below_N"], best.verified["release_extends_N"]
    if back["release_failure"] or onset is None:
        return back, f"the release simulation of the optimum failed: {back['release_failure'] or 'it never extends'}"
    limit = next((v for k, v in problem.constraints.items()
                  if k in catalogue.CATALOGUE and catalogue.requirement(k).stage == "release"), None)
    if limit is not None and not meets(onset, limit, upper=False):
        return back, (f"released step by step, the optimum extends below {onset:.6g} N, not above "
                      f"{limit:g} N (the closed form gave {closed:.6g} N)")
    if abs(onset - closed) > RELEASE_AGREEMENT_N:
        return back, (f"released step by step, the optimum extends below {onset:.6g} N; the closed form gave "
                      f"{closed:.6g} N")
    return back, None


def _tie_break(program: Program, problem: Problem, best: Start, starts: list[Start]):
    """Among designs within the tie tolerance of the best, the one with the least pulley stress:
    the program aims at half the tolerance, and a result within the whole tolerance is accepted."""
    if problem.objective.quantity == "pulley_stress_MPa" or not program.layout.pulleys:
        return best, {}
    tol = problem.objective.tie
    value = best.verified["objective"]
    aim = value - tol / 2 if problem.objective.sense == "maximize" else value + tol / 2
    w, status, iterations = program.solve_tie_break(best.solution, aim)
    tie = Start("tie-break", dict(best.values))
    verify_start(program, tie, w, status, iterations)
    starts.append(tie)
    held = tie.is_verified and abs(tie.verified["objective"] - value) <= tol
    saved = best.verified["pulley_stress_MPa"] - tie.verified.get("pulley_stress_MPa", math.inf)
    if not (held and saved > 1e-4):
        return best, {}
    return tie, {"tolerance": tol, "gave_up": abs(value - tie.verified["objective"]),
                 "stress_MPa": tie.verified["pulley_stress_MPa"], "best_stress_MPa": best.verified["pulley_stress_MPa"],
                 "best_objective": value}
