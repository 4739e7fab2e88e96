"""``solve``: global screening, then multi-start IPOPT on a problem's program, each optimum
verified by the loading simulation.

A Sobol sample of the free values is loaded from zero in compiled batches
(``tpsopt.optimize.screen``); its best distinct feasible and least infeasible designs start the
program besides the P/C/D grid and random starts. The simulation then loads each optimum from
zero (``tpsopt.optimize.verification``); a start counts if its loaded design meets every limit,
at its loading's values (whether the program's equilibrium agreed is recorded: ROF 0.5 deg, Bw
0.05 mm, PS 0.05 MPa). For the least tension, a design that did not verify at its tension is
loaded at the least tension that meets its limits instead (``least_tension``). Where the best is
not a program optimum the loading agrees with, a Nelder-Mead polish on the loading moves it
(``tpsopt.optimize.polish``). The starts run in order (given, screened, grid, random) and stop once
three verified starts agree on the best within the tie tolerance (``starts.agree``; 0 runs every
start). The best verified start wins; a tie-break solve then picks, among
designs within the tie tolerance of it (0.01 deg, 1e-3 N, mm or MPa), the least pulley stress.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from tpsopt.design import requirements as catalogue
from tpsopt.design.domain import Design
from tpsopt.design.errors import ConfigError
from tpsopt.design.problem import (
    Problem,
    hand_groups,
    hand_objectives,
    objective_of,
    worse_hands,
    worst_of_objective,
)
from tpsopt.design.requirements import meets
from tpsopt.optimize import screen as screening
from tpsopt.optimize.polish import polish
from tpsopt.optimize.program import Program
from tpsopt.optimize.space import DesignSpace
from tpsopt.optimize.summary import SCREENED, summarize
from tpsopt.optimize.verification import (
    Start,
    judge,
    least_tension,
    load_and_judge,
    load_scenarios,
    pinch_of,
    spec_check,
    verified_metrics,
)
from tpsopt.solvers.loading import LoadingResult, simulate

AGREE = 3  # the multi-start stops once this many verified starts agree on the best (``starts.agree``)
# Two optima this close in every scaled free value (of 0 to 1: 0.04 mm of a 40 mm range) are one
# point, one tie-break from it: the starts that agree on an optimum end this close along its flat
# directions (orthosis: 4e-5 in the insertion), where IPOPT from each goes to the same design.
SAME_POINT = 1e-3
RELEASE_AGREEMENT_N = 1e-4  # the stepped release's onset against the closed form (they agree to 1e-6 N)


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
    multistart: dict = field(default_factory=dict)  # starts planned and run, and whether the early stop ended them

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
    start.objective = objective_of(problem, per_scenario)
    verified = load_scenarios(program, start, design)
    if verified is not None:
        judge(problem, start, per_scenario, verified, bounds)


def repaired_starts(program: Program, starts: list[Start], bounds=None) -> list[Start]:
    """:func:`least_tension` of every start that did not verify or whose program disagreed with
    the loading (least-tension problems only); the repairs that verified."""
    if program.objective.quantity != "tension_N":
        return []
    out = []
    for s in starts:
        if s.design is not None and not (s.is_verified and s.agrees):
            repaired = least_tension(program, s, bounds)
            if repaired is not None and repaired.is_verified:
                out.append(repaired)
    return out


def adopt_screened(program: Program, candidate: screening.Candidate, bounds=None) -> Start:
    """A screened design reported as it is (its loading from zero is its verification), for when
    no program optimum is as good: the program's solution is its start vector."""
    start = Start("screened best", dict(candidate.values), status=SCREENED, values=dict(candidate.values))
    start.design = candidate.design
    load_and_judge(program, start, "the screened sample's best, better than every program optimum", bounds)
    return start


def start_specs(space: DesignSpace, screened: screening.Screen | None = None) -> list[Start]:
    """The multi-start in the order it runs: the given starts (``starts.values``), the screen's
    candidates (the best sampled designs: the likeliest to reach the best, so that the early stop
    of :func:`multistart` comes soon), the P/C/D grid of coded positions (or the file's start),
    then random starts."""
    problem = space.problem
    specs = [Start(f"given {k + 1}", dict(v)) for k, v in enumerate(problem.starts.get("values", ()))]
    for k, c in enumerate(screened.starts if screened else []):
        kind = "feasible" if c.feasible else "least infeasible"
        specs.append(Start(f"screen {k + 1} ({kind})", dict(c.values), start_design=c.design))
    specs += [Start(f"grid {'-'.join(g.values())}", g) for g in grid_starts(problem)] or [Start("start", {})]
    specs += [Start(f"random {k + 1}", values, start_design=design)
              for k, (values, design) in enumerate(random_starts(space))]
    return specs


def best_verified(problem: Problem, starts: list[Start]) -> Start | None:
    """The verified start with the best objective; the first such start of equals."""
    best = None
    for s in starts:
        if s.is_verified and (best is None or problem.objective.better(s.verified["objective"],
                                                                       best.verified["objective"])):
            best = s
    return best


def agreed(problem: Problem, starts: list[Start], count: int) -> bool:
    """The early stop's rule: ``count`` verified starts have reached the best verified objective
    so far within the problem's tie tolerance (0.01 deg, 1e-3 N, mm or MPa)."""
    best = best_verified(problem, starts)
    return best is not None and len(_at_best(best, starts, problem.objective.tie)) >= count


def multistart(program: Program, bounds=None, progress=None, screened=None, record=None) -> list[Start]:
    """The starts of the multi-start, each solved and verified at the given constraint bounds, in
    :func:`start_specs`'s order, until ``starts.agree`` of them (default ``AGREE``; 0: every start)
    agree on the best (:func:`agreed`); the starts run. ``record``, a dict, gets how many were
    planned and whether the rule stopped them."""
    starts = start_specs(program.space, screened)
    count = program.problem.starts.get("agree", AGREE)
    done = []
    for i, start in enumerate(starts):
        run_start(program, start, bounds)
        done.append(start)
        if progress:
            progress(i + 1, len(starts), start)
        if count and len(done) < len(starts) and agreed(program.problem, done, count):
            break
    if record is not None:
        record.update(planned=len(starts), run=len(done), agree=count, stopped_early=len(done) < len(starts))
    return done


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
    planned: dict = {}
    starts = multistart(program, progress=progress, screened=screened, record=planned)
    starts += repaired_starts(program, starts)
    best, warnings = _screen_or_program(program, screened, starts)
    best = _polished(program, best, starts)
    best, left_out = _percentile_steps(program, best, starts)
    tie_break = {}
    if best is not None and best.status != SCREENED and not left_out:  # (its program's objective is the worst)
        best, tie_break = _tie_break(program, problem, best, starts)
    start_result = simulate(problem.design)
    result = SolveResult(problem, best, starts, start_result, best.result if best else None, tie_break,
                         time.perf_counter() - t0, screen=screened, multistart=planned)
    if best is not None:
        warnings += _checks_of(program, result)
    result.warnings = warnings
    result.summary = summarize(result)
    result.warnings = result.summary["warnings"]  # with the agreement's
    return result


def _polished(program: Program, best: Start | None, starts: list[Start]) -> Start | None:
    """Where the best is not a program optimum the loading agrees with (the program does not see
    this finger truly), the polish on the loading, if it is better."""
    if best is None or best.agrees or best.status == SCREENED:  # a screened design is reported as it is
        return best
    polished = polish(program, best)
    if polished is None or not program.objective.better(polished.verified["objective"], best.verified["objective"]):
        return best
    starts.append(polished)
    return polished


def _percentile_steps(program: Program, best: Start | None, starts: list[Start]) -> tuple[Start | None, int]:
    """With ``population.objective_percentile``, the hands allowed to do worse than the percentile
    are left out of the program's objective one at a time, the best design's worst hand first, each
    program solved from the best design so far (the requirements still hold on every hand): the
    best verified start by the percentile, and how many hands were left out. A greedy search:
    nothing is left out for the worst; otherwise it improves on the worst-case optimum."""
    problem = program.problem
    percentile = problem.robust.get("objective_percentile")
    if best is None or percentile is None:
        return best, 0
    groups, worst = hand_groups(problem), worst_of_objective(problem)
    left_out: list[int] = []
    for _ in range(worse_hands(len(groups), percentile, problem.objective.sense)):
        per_hand = {h: v for h, v in enumerate(hand_objectives(problem, best.scenarios)) if h not in left_out}
        left_out.append(worst(per_hand, key=per_hand.get))
        kept = [i for h, group in enumerate(groups) if h not in left_out for i in group]
        step = Start(f"percentile: {len(left_out)} worst hand{'s' * (len(left_out) > 1)} left out", dict(best.values))
        run_start(Program(problem, objective_scenarios=kept), step)
        starts.append(step)
        if step.is_verified and problem.objective.better(step.verified["objective"], best.verified["objective"]):
            best = step
    return best, len(left_out)


def _checks_of(program: Program, result: SolveResult) -> list[str]:
    """The optimum checked for what the program bounds by another model: the problem's spec
    requirements (``check``) and the release step by step; the warnings they give."""
    problem, best = program.problem, result.best
    if any(k in problem.constraints for k in (*catalogue.case_keys(), "posture")):
        result.spec_check = spec_check(problem, best.design)
    if any(catalogue.requirement(k).stage == "release" for k in program.active) or \
            problem.objective.epigraph == "release":
        result.release, note = release_check(problem, best)
        return [note] if note else []
    return []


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
    the program aims at half the tolerance, from the best and from the next verified starts that
    reached it (``AGREE`` in all: those that stopped the multi-start; a family of optima, such as
    the least tension that A2 alone sets, has designs of every stress and each start reaches
    another; a start at the same point as one taken, ``SAME_POINT``, is not solved again), and a
    result within the whole tolerance with the least stress is kept."""
    if problem.objective.quantity == "pulley_stress_MPa" or not program.layout.pulleys:
        return best, {}
    tol = problem.objective.tie
    value = best.verified["objective"]
    aim = value - tol / 2 if problem.objective.sense == "maximize" else value + tol / 2
    chosen, sources = None, []
    for source in _at_best(best, starts, tol)[:AGREE]:
        u = program.space.scaled(source.values)
        if any(np.abs(u - v).max() <= SAME_POINT for v in sources):
            continue  # the optimum of a source already taken: its tie-break would be that one's
        sources.append(u)
        w, status, iterations = program.solve_tie_break(source.solution, aim)
        tie = Start("tie-break", dict(source.values))
        verify_start(program, tie, w, status, iterations)
        starts.append(tie)
        held = tie.is_verified and abs(tie.verified["objective"] - value) <= tol
        if held and (chosen is None or tie.verified["pulley_stress_MPa"] < chosen.verified["pulley_stress_MPa"]):
            chosen = tie
    saved = best.verified["pulley_stress_MPa"] - (chosen.verified["pulley_stress_MPa"] if chosen else math.inf)
    if not saved > 1e-4:
        return best, {}
    return chosen, {"tolerance": tol, "gave_up": abs(value - chosen.verified["objective"]),
                    "stress_MPa": chosen.verified["pulley_stress_MPa"],
                    "best_stress_MPa": best.verified["pulley_stress_MPa"], "best_objective": value}


def _at_best(best: Start, starts: list[Start], tol: float) -> list[Start]:
    """The best and, in order, the other verified starts within ``tol`` of it (tie-breaks not
    counted): those that agree on it (:func:`agreed`), and the tie-break's sources (the first ``AGREE``)."""
    value = best.verified["objective"]
    return [best, *[s for s in starts if s is not best and s.is_verified and s.solution is not None
                    and s.label != "tie-break" and abs(s.verified["objective"] - value) <= tol]]
