"""``solve`` against a black-box global search, in one run (python benchmarks/bench_global.py [--quick]).

For every shipped problem and 20 seeded random problems (free positions and sizes of two annular
pulleys and the insertion, random bowstringing and stress limits), ``solve`` (screen + multi-start
IPOPT, verified) against scipy's differential evolution over the same free values, each
population evaluated by the batch evaluator (``evaluate_rows``, the numbers ``simulate`` gives,
worst case over a stiffness band and a population's hand sizes, as the screen loads them), with
a penalty for broken constraints. DE's budget is about 4,000 designs (per scenario). Reported
per problem: the best verified objective of each, the difference (positive: solve is better),
the seconds each needs, and when DE's best feasible value first came within 0.1 deg (0.01 N,
mm, MPa) of solve's. Each problem is solved once before it is timed, its functions compiled
then (a layout's first run on a machine evaluates in the virtual machine while they compile in
the background; every later run finds them compiled).

Spec requirements beyond the bounds (a posture, full flexion) are not in DE's penalty; DE's best is
then checked against them afterwards (``spec`` column).
"""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
from scipy.optimize import differential_evolution  # noqa: E402

from tpsopt.design import requirements as catalogue  # noqa: E402
from tpsopt.design.domain import with_scenario  # noqa: E402
from tpsopt.design.errors import ConfigError  # noqa: E402
from tpsopt.design.problem import load_problem, read_problem  # noqa: E402
from tpsopt.optimize.multistart import solve  # noqa: E402
from tpsopt.optimize.program import Program  # noqa: E402
from tpsopt.optimize.screen import candidates, rank  # noqa: E402
from tpsopt.optimize.space import DesignSpace  # noqa: E402
from tpsopt.optimize.verification import spec_failures  # noqa: E402
from tpsopt.solvers.batch import evaluate_rows  # noqa: E402

BUDGET = 4000
CLOSE = {"rof": 0.1}  # deg; any other objective (N, mm, MPa): 0.01


def random_problem(seed: int):
    """Two annular pulleys and the insertion with free positions, widths and heights; random limits."""
    rng = np.random.default_rng(seed)
    data = {
        "name": f"random-{seed}",
        "pulleys": [
            {"name": "A2", "phalanx": "proximal", "at": {"free": [2.5, 39.5], "start": "C"},
             "width_mm": {"free": [1.0, 5.0], "start": 2.0}, "height_mm": {"free": [0.5, 3.0], "start": 1.0}},
            {"name": "A4", "phalanx": "middle", "at": {"free": [2.5, 24.5], "start": "C"},
             "width_mm": {"free": [1.0, 5.0], "start": 2.0}},
        ],
        "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": {"free": [2.5, 17.0], "start": "C"}}}},
        "loading": {"tension_N": float(rng.choice([6.0, 8.0, 10.0]))},
        "objective": {"maximize": "rof"},
        "constraints": {"bowstringing_mm_max": round(float(rng.uniform(6.0, 10.0)), 2),
                        "pulley_stress_MPa_max": round(float(rng.uniform(0.3, 3.0)), 2)},
    }
    return read_problem(data, name=data["name"])


def black_box(problem, budget=BUDGET, seed=0):
    """Differential evolution over the scaled free values; returns (best feasible objective or None,
    seconds, seconds to within CLOSE of ``target`` set later, history)."""
    space = DesignSpace(problem)
    scenarios = Program(problem).scenarios
    sense = problem.objective.sense
    sign = -1.0 if sense == "maximize" else 1.0
    history = []  # (seconds, best feasible objective so far)
    best = {"value": None, "values": None}
    t0 = time.perf_counter()

    def cost(population):
        population = np.atleast_2d(population.T if population.ndim == 2 else population)
        valid, index = [], []
        for k, u in enumerate(population):
            values = space.unscaled(u)
            try:
                valid.append((values, u, space.design(values)))
                index.append(k)
            except ConfigError:
                pass
        rows = evaluate_rows([with_scenario(d, m) for _, _, d in valid for m in scenarios], fallback=False)
        out = np.full(len(population), 1e6)
        scored = rank(problem, candidates(problem, valid, rows, len(scenarios)))
        by_u = {tuple(c.u): c for c in scored}
        for k, (_, u, _) in zip(index, valid, strict=True):
            c = by_u.get(tuple(u))
            if c is None:
                continue
            out[k] = sign * c.objective + 1e3 * c.violation
            if c.feasible and (best["value"] is None or sign * c.objective < sign * best["value"]):
                best.update(value=c.objective, values=c.values)
        history.append((time.perf_counter() - t0, best["value"]))
        return out

    d = len(space.variables)
    popsize = 15
    maxiter = max(1, budget // (popsize * d) - 1)
    differential_evolution(cost, [(0.0, 1.0)] * d, popsize=popsize, maxiter=maxiter, seed=seed, tol=0,
                           vectorized=True, updating="deferred", polish=False)
    return best, time.perf_counter() - t0, history


def warm(problem) -> None:
    """One solve before timing, compiling what the cache lacks (``TPSOPT_JIT=1``), so that the
    timed runs find every function compiled, as any run after a layout's first does."""
    os.environ["TPSOPT_JIT"] = "1"
    try:
        solve(problem)
        black_box(problem, budget=100)
    finally:
        os.environ.pop("TPSOPT_JIT")


def compare(problem):
    warm(problem)
    t0 = time.perf_counter()
    result = solve(problem)
    solve_s = time.perf_counter() - t0
    ours = result.best.verified["objective"] if result.best else None
    box, box_s, history = black_box(problem)
    what = problem.objective.name
    sign = 1.0 if problem.objective.sense == "maximize" else -1.0
    close = None
    if ours is not None:
        close = next((t for t, v in history if v is not None and sign * (ours - v) <= CLOSE.get(what, 0.01)), None)
    spec = "-"
    if box["values"] is not None and any(k in problem.constraints for k in ("posture", *catalogue.case_keys())):
        spec = "fails" if spec_failures(problem, DesignSpace(problem).design(box["values"])) else "passes"
    ahead = None if ours is None or box["value"] is None else sign * (ours - box["value"])
    return {"problem": problem.name, "quantity": problem.objective.quantity, "solve": ours, "de": box["value"],
            "solve_ahead": ahead, "solve_s": solve_s, "de_s": box_s, "de_close_s": close, "spec": spec,
            "tie": problem.objective.tie}


def fmt(v) -> str:
    return "none" if v is None else f"{v:.3f}"


def main(quick=False, only=(), random_only=False):
    """Every shipped problem and 20 random ones (5 with ``--quick``); ``--only NAME ...``: those
    shipped problems alone (their file names without .yaml); ``--random``: the random ones alone."""
    problems = [] if random_only else [load_problem(p) for p in sorted((ROOT / "problems").glob("*.yaml"))
                                       if not only or p.stem in only]
    problems += [] if only else [random_problem(seed) for seed in range(5 if quick else 20)]
    print("| problem | objective | solve | DE (4,000 designs) | solve ahead by | solve (s) | DE (s) | "
          "DE within 0.1 deg / 0.01 N of solve after (s) | DE's best vs spec |")
    print("|---|---|---|---|---|---|---|---|---|")
    worst = math.inf
    rows = []
    for problem in problems:
        r = compare(problem)
        rows.append(r)
        close = "never" if r["de_close_s"] is None else f"{r['de_close_s']:.1f}"
        print(f"| {r['problem']} | {r['quantity']} | {fmt(r['solve'])} | {fmt(r['de'])} | {fmt(r['solve_ahead'])} | "
              f"{r['solve_s']:.2f} | {r['de_s']:.2f} | {close} | {r['spec']} |", flush=True)
        if r["solve_ahead"] is not None:
            worst = min(worst, r["solve_ahead"])
    faster = sum(1 for r in rows if r["de_close_s"] is None or r["solve_s"] < r["de_close_s"])
    print(f"\nsolve's worst lead over DE: {worst:+.4f} (negative: DE better); solve faster than DE reaches it on "
          f"{faster} of {len(rows)} problems")


if __name__ == "__main__":
    names = sys.argv[sys.argv.index("--only") + 1:] if "--only" in sys.argv else ()
    main("--quick" in sys.argv, tuple(names), "--random" in sys.argv)
