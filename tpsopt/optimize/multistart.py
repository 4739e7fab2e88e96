"""``solve``: multi-start IPOPT on a problem's program, each optimum verified by the loading simulation.

The program (``tpsopt.optimize.program``) finds an equilibrium at the loading tension; the simulation then loads
the optimum design from zero. A start counts only if the two agree (ROF 0.5 deg, Bw 0.05 mm,
PS 0.05 MPa) and the verified design meets the constraints; the best verified start wins, and a
tie-break solve picks, among designs within 0.1 deg (0.01 of other objectives' units) of it, the
one with the least pulley stress.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from tpsopt.design.domain import Design, with_stiffness
from tpsopt.design.errors import ConfigError
from tpsopt.design.problem import Problem
from tpsopt.optimize.program import Program
from tpsopt.optimize.space import DesignSpace
from tpsopt.solvers.loading import LoadingResult, simulate

SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
# A start verifies when the program and the loading from zero agree this closely.
VERIFY_TOL = {"rof_deg": 0.5, "bowstringing_mm": 0.05, "pulley_stress_MPa": 0.05}
TIE_DEG = 0.1
CONSTRAINT_SLACK = {"bowstringing_mm_max": 1e-3, "pulley_stress_MPa_max": 1e-3, "rof_deg_min": 1e-3,
                    "tension_N_max": 1e-6}


@dataclass
class Start:
    """One start of the multi-start and what became of it: the IPOPT status and iterations, the
    program's and the verified metrics, the optimum design and its loading from zero."""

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
    result: LoadingResult | None = None
    scenarios: list = field(default_factory=list)
    design_values: dict = field(default_factory=dict)
    start_design: Design | None = None


@dataclass
class SolveResult:
    """What ``solve`` found: the best verified start (or None), every start, the verification run."""

    problem: Problem
    best: Start | None
    starts: list[Start]
    start_result: LoadingResult | None
    best_result: LoadingResult | None
    tie_break: str = ""
    seconds: float = 0.0
    summary: dict = field(default_factory=dict)

    @property
    def succeeded(self) -> bool:
        return self.best is not None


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


def _objective_value(problem: Problem, metrics: dict, tension: float) -> float:
    what = problem.objective[1]
    return {"rof": metrics["rof_deg"], "tension": tension, "bowstringing": metrics["bowstringing_mm"],
            "pulley_stress": metrics["pulley_stress_MPa"]}[what]


def verified_metrics(problem: Problem, result: LoadingResult) -> dict:
    """ROF at the loading tension, Bw over the constrained joints and PS of a loading from zero."""
    s = result.summary
    joints = problem.constraints["bowstringing_joints"]
    bw = max(v for j, v in s["bowstringing_by_joint_mm"].items() if j in joints)
    (rof,) = s["rof_deg"].values()  # simulate(design) reports the loading tension only
    return {"rof_deg": float(rof), "bowstringing_mm": float(bw), "pulley_stress_MPa": float(s["pulley_stress_MPa"])}


def violations(c: dict, metrics: dict, tension: float) -> dict:
    """Constraint violations of verified metrics against the bounds ``c``, by constraint key
    (positive = violated by that much)."""
    out = {}
    checks = {"bowstringing_mm_max": metrics["bowstringing_mm"], "pulley_stress_MPa_max": metrics["pulley_stress_MPa"],
              "tension_N_max": tension}
    for key, value in checks.items():
        if key in c and value > c[key] + CONSTRAINT_SLACK[key]:
            out[key] = value - c[key]
    if "rof_deg_min" in c and metrics["rof_deg"] < c["rof_deg_min"] - CONSTRAINT_SLACK["rof_deg_min"]:
        out["rof_deg_min"] = c["rof_deg_min"] - metrics["rof_deg"]
    return out


def run_start(program: Program, start: Start, bounds=None) -> None:
    """Solve the program from one start (its design loaded from zero gives the initial state),
    then verify the optimum (:func:`verify_start`). The outcome is recorded on ``start``."""
    problem = program.problem
    try:
        design = start.start_design or program.space.design(start.values)
    except ConfigError as exc:
        start.status, start.note = "invalid start", str(exc)
        return
    loaded = simulate(design)
    try:
        x0 = loaded.state_at(design.loading.tension_N)
    except LookupError:
        start.status, start.note = "start not simulated", loaded.failure or "no state at the loading tension"
        return
    m = verified_metrics(problem, loaded)
    w0 = program.initial(program.space.scaled(program.space.values_of(design)), x0, m["rof_deg"],
                         m["bowstringing_mm"], m["pulley_stress_MPa"])
    w, status, iterations = program.solve(w0, bounds)
    verify_start(program, start, w, status, iterations, bounds)


def worst_case(problem: Problem, metrics: list[dict]) -> dict:
    """The worst over stiffness scenarios: least ROF, most bowstringing and pulley stress."""
    return {"rof_deg": min(m["rof_deg"] for m in metrics),
            "bowstringing_mm": max(m["bowstringing_mm"] for m in metrics),
            "pulley_stress_MPa": max(m["pulley_stress_MPa"] for m in metrics)}


def verify_start(program: Program, start: Start, w, status: str, iterations: int, bounds=None) -> None:
    """Record a program solution on ``start`` and verify it: the optimum design is loaded from zero
    on every stiffness scenario's finger, and counts only if program and loading agree
    (``VERIFY_TOL``) and the loaded design meets the constraints (at ``bounds`` if given)."""
    problem = program.problem
    u, _ = program.split(w)
    start.status, start.iterations, start.solution = status, iterations, w
    per_scenario = program.program_metrics(w)
    start.program = worst_case(problem, per_scenario)
    start.complementarity = float(program.comp_fn(u, w[program.nu: program.nu + program.nx * program.ns]))
    try:
        design = program.space.design(program.space.unscaled(u))
    except ConfigError as exc:
        start.note = f"optimum not a valid design: {exc}"
        return
    start.design = design
    start.design_values = program.model_values(u)
    tension = design.loading.tension_N
    start.objective = _objective_value(problem, start.program, tension)
    results = [simulate(with_stiffness(design, m)) for m in program.scenarios]
    start.result = results[0]
    failed = [r.failure for r in results if r.failure]
    if failed:
        start.note = f"verification failed: {failed[0]}"
        return
    verified = [verified_metrics(problem, r) for r in results]
    start.verified = worst_case(problem, verified)
    start.verified["objective"] = _objective_value(problem, start.verified, tension)
    if len(results) > 1:
        start.scenarios = [{"stiffness_multipliers": list(m), **v}
                           for m, v in zip(program.scenarios, verified, strict=True)]
    disagree = [f"{k} {p[k]:.2f} vs {v[k]:.2f}" for p, v in zip(per_scenario, verified, strict=True)
                for k, tol in VERIFY_TOL.items() if abs(v[k] - p[k]) > tol]
    limits = {**problem.constraints, **(bounds or {})}
    broken = violations(limits, start.verified, tension)
    start.is_verified = status in SUCCESS and not disagree and not broken
    if status in SUCCESS and disagree:
        start.note = f"loading from zero reaches another equilibrium ({', '.join(disagree[:3])})"
    elif broken:
        start.note = "verified design violates " + ", ".join(f"{k} by {v:.3g}" for k, v in broken.items())


def _better(problem: Problem, a: float, b: float) -> bool:
    return a > b if problem.objective[0] == "maximize" else a < b


def start_specs(space: DesignSpace) -> list[Start]:
    """The multi-start: the P/C/D grid of coded positions (or the file's start), then random starts."""
    problem = space.problem
    specs = [Start(f"grid {'-'.join(g.values())}", g) for g in grid_starts(problem)] or [Start("start", {})]
    specs += [Start(f"random {k + 1}", values, start_design=design)
              for k, (values, design) in enumerate(random_starts(space))]
    return specs


def best_verified(problem: Problem, starts: list[Start]) -> Start | None:
    best = None
    for s in starts:
        if s.is_verified and (best is None or _better(problem, s.verified["objective"], best.verified["objective"])):
            best = s
    return best


def multistart(program: Program, bounds=None, progress=None) -> list[Start]:
    """Every start of the multi-start, solved and verified, at the given constraint bounds."""
    starts = start_specs(program.space)
    for i, start in enumerate(starts):
        run_start(program, start, bounds)
        if progress:
            progress(i + 1, len(starts), start)
    return starts


def solve(problem: Problem, progress=None) -> SolveResult:
    """Optimise a problem: multi-start IPOPT, every optimum verified by loading it from zero, then a
    tie-break for the least pulley stress among designs as good as the best.

    Parameters
    ----------
    problem : Problem
        From :func:`tpsopt.load_problem`.
    progress : callable, optional
        ``progress(i, n, start)``, called after each start.

    Returns
    -------
    SolveResult
        ``best`` (the verified optimum's start, or None), every start, the verified loading
        (``best_result``) and the JSON-ready ``summary`` (objective and constraints in their units).
    """
    t0 = time.perf_counter()
    program = Program(problem)
    starts = multistart(program, progress=progress)
    best, tie_note = best_verified(problem, starts), ""
    if best is not None:
        best, tie_note = _tie_break(program, problem, best, starts)
    start_result = simulate(problem.design)
    best_result = best.result if best else None
    result = SolveResult(problem, best, starts, start_result, best_result, tie_note, time.perf_counter() - t0)
    result.summary = summarize(result)
    return result


def _tie_break(program: Program, problem: Problem, best: Start, starts: list[Start]):
    what = problem.objective[1]
    if what == "pulley_stress" or not program.layout.pulleys:
        return best, ""
    tol = TIE_DEG if what == "rof" else 0.01
    bound = best.verified["objective"] - tol if problem.objective[0] == "maximize" else best.verified["objective"] + tol
    w, status, iterations = program.solve_tie_break(best.solution, bound)
    tie = Start("tie-break", dict(best.values))
    verify_start(program, tie, w, status, iterations)
    starts.append(tie)
    held = (tie.is_verified and abs(tie.verified["objective"] - best.verified["objective"]) <= tol + 1e-6)
    if held and tie.verified["pulley_stress_MPa"] < best.verified["pulley_stress_MPa"] - 1e-4:
        unit = "deg" if what == "rof" else {"tension": "N", "bowstringing": "mm"}[what]
        return tie, (f"a tie-break chose it: among designs within {tol:g} {unit} of the best objective, the least "
                     f"pulley stress ({tie.verified['pulley_stress_MPa']:.2f} vs "
                     f"{best.verified['pulley_stress_MPa']:.2f} MPa)")
    return best, ""


def summarize(result: SolveResult) -> dict:
    problem, best = result.problem, result.best
    summary = {
        "name": problem.name,
        "status": "verified optimum" if best else "failed",
        "objective": {"sense": problem.objective[0], "quantity": problem.objective[1],
                      "value": best.verified["objective"] if best else None},
        "rof_deg": best.verified["rof_deg"] if best else None,
        "bowstringing_mm": best.verified["bowstringing_mm"] if best else None,
        "pulley_stress_MPa": best.verified["pulley_stress_MPa"] if best else None,
        "tension_N": best.design.loading.tension_N if best else None,
        "verified": bool(best),
        "design": best.design_values if best else {},
        "constraints": {k: v for k, v in problem.constraints.items()},
        "margins": margins(problem, best) if best else {},
        "ipopt_status": best.status if best else None,
        "iterations": best.iterations if best else None,
        "complementarity_residual": best.complementarity if best else None,
        "tie_break": result.tie_break,
        "starts": len(result.starts),
        "verified_starts": sum(s.is_verified for s in result.starts),
        "solve_seconds": result.seconds,
    }
    if problem.robust:
        summary["robust"] = {"stiffness_band": list(problem.robust["stiffness_band"]),
                             "worst_case": "objective, ROF, Bw and PS above are the worst over the scenarios",
                             "scenarios": best.scenarios if best else []}
    if not best:
        summary["least_infeasible"] = least_infeasible(result)
    return summary


def margins(problem: Problem, start: Start) -> dict:
    c, m = problem.constraints, start.verified
    out = {}
    if "bowstringing_mm_max" in c:
        out["bowstringing_mm"] = c["bowstringing_mm_max"] - m["bowstringing_mm"]
    if "pulley_stress_MPa_max" in c:
        out["pulley_stress_MPa"] = c["pulley_stress_MPa_max"] - m["pulley_stress_MPa"]
    if "rof_deg_min" in c:
        out["rof_deg"] = m["rof_deg"] - c["rof_deg_min"]
    if "tension_N_max" in c:
        out["tension_N"] = c["tension_N_max"] - start.design.loading.tension_N
    return out


def least_infeasible(result: SolveResult) -> dict | None:
    """Among the starts whose optimum loading verified, the one that violates its constraints least."""
    best, worst_sum = None, math.inf
    for s in result.starts:
        if not s.verified or s.design is None:
            continue
        broken = violations(result.problem.constraints, s.verified, s.design.loading.tension_N)
        total = sum(broken.values())
        if total < worst_sum:
            best, worst_sum = (s, broken), total
    if best is None:
        return None
    s, broken = best
    return {"start": s.label, "violations": broken, **s.verified}
