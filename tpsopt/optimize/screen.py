"""Global screening before the local program: a scrambled Sobol sample of the free values, every
sample loaded from zero in compiled batches (:func:`tpsopt.evaluate`, the numbers ``simulate``
gives), ranked by feasibility and objective. The best feasible and the least infeasible
candidates, distinct by their lock pattern and by distance, become starts of the multi-start.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from tpsopt.design import requirements as catalogue
from tpsopt.design.domain import Design, with_scenario
from tpsopt.design.errors import ConfigError
from tpsopt.design.problem import objective_of
from tpsopt.design.requirements import violations
from tpsopt.names import JOINTS
from tpsopt.optimize.sobol import sobol
from tpsopt.optimize.space import DesignSpace

# 256: on every shipped problem and 20 random ones of benchmarks/bench_global.py (up to 5 free
# values) the solve's verified optimum is that of 1024 samples (to 1e-4 deg), at a quarter of the cost.
DEFAULT_SAMPLES = 256
# With a stiffness band every sample is loaded on each scenario's finger (the nominal and 8 corners).
DEFAULT_SAMPLES_ROBUST = 128
# Two candidates with the same lock pattern are the same start when closer than this RMS distance
# of their free values, each scaled to [0, 1] over its bounds.
DISTINCT_DISTANCE = 0.1
FEASIBLE_STARTS, INFEASIBLE_STARTS = 3, 2


@dataclass
class Candidate:
    """A screened design: its free values (by path), scaled values, metrics (worst over the
    stiffness scenarios), objective, normalised constraint violation and lock pattern."""

    values: dict
    u: np.ndarray
    design: Design
    metrics: dict
    objective: float
    violation: float
    locks: str

    @property
    def feasible(self) -> bool:
        return self.violation == 0.0


@dataclass
class Screen:
    """What the screen saw: sample counts, the best feasible candidate and the chosen starts."""

    samples: int = 0
    valid: int = 0
    loaded: int = 0
    feasible: int = 0
    best: Candidate | None = None
    starts: list[Candidate] = field(default_factory=list)
    seconds: float = 0.0

    def as_dict(self) -> dict:
        return {"samples": self.samples, "valid_designs": self.valid, "loaded": self.loaded,
                "feasible": self.feasible, "best_objective": self.best.objective if self.best else None,
                "best_values": self.best.values if self.best else None, "starts": len(self.starts),
                "seconds": self.seconds}


def sample_count(problem) -> int:
    """The problem's ``starts.screen``, or the default for its kind."""
    default = DEFAULT_SAMPLES_ROBUST if problem.robust else DEFAULT_SAMPLES
    return problem.starts.get("screen", default)


def metrics_of(row, joints, tension_N: float) -> dict | None:
    """The catalogued quantities (ROF, Bw over ``joints``, PS, tension, ...) of one row of
    :func:`tpsopt.evaluate`'s table; None where it did not converge."""
    if not row["converged"]:
        return None
    row = {**row, "tension_N": tension_N}
    if "rof_0.0_deg" in row:
        row["residual_flexion_deg"] = row["rof_0.0_deg"]
    return catalogue.measure(row, joints)


def normalised_violation(bounds: dict, metrics: dict) -> float:
    """The sum of each broken bound's violation over the bound (0 for a feasible design)."""
    return float(sum(v / max(abs(bounds[k]), 1e-9) for k, v in violations(bounds, metrics).items()))


@dataclass
class Sample:
    """A loaded Sobol sample of a problem's free values: every sample that loaded, with its metrics
    (worst over the stiffness scenarios); it ranks for any constraint bounds without loading again."""

    problem: object
    loaded: list  # Candidate, violation not yet set
    valid: int
    samples: int
    seconds: float = 0.0

    def screen(self, bounds=None) -> Screen:
        """The screen at the problem's constraints (with ``bounds`` overriding them)."""
        t0 = time.perf_counter()
        out = Screen(samples=self.samples, valid=self.valid, loaded=len(self.loaded))
        candidates = rank(self.problem, self.loaded, bounds)
        out.feasible = sum(c.feasible for c in candidates)
        out.best = candidates[0] if candidates and candidates[0].feasible else None
        out.starts = distinct([c for c in candidates if c.feasible], FEASIBLE_STARTS)
        out.starts += distinct([c for c in candidates if not c.feasible], INFEASIBLE_STARTS)
        out.seconds = self.seconds + time.perf_counter() - t0
        return out


def load_sample(space: DesignSpace, scenarios, count: int | None = None) -> Sample:
    """Load ``count`` Sobol samples of the free values from zero (default :func:`sample_count`)
    on each scenario's finger, in batches; a sample that is not a valid design is left out."""
    from tpsopt.solvers.batch import evaluate_rows

    t0 = time.perf_counter()
    problem = space.problem
    count = sample_count(problem) if count is None else count
    valid = []
    for u in sobol(len(space.variables), count, problem.starts.get("seed", 0)) if count else []:
        values = space.unscaled(u)
        try:
            valid.append((values, u, space.design(values)))
        except ConfigError:
            continue
    at = (0.0,) if problem.design.extensor is not None or problem.design.loads else ()  # the residual flexion
    rows = evaluate_rows([with_scenario(d, m) for _, _, d in valid for m in scenarios], at=at, fallback=False) \
        if valid else []
    return Sample(problem, candidates(problem, valid, rows, len(scenarios)), len(valid), count,
                  time.perf_counter() - t0)


def screen(space: DesignSpace, scenarios, count: int | None = None, bounds=None) -> Screen:
    """Load a Sobol sample of the free values from zero and pick distinct candidate starts.

    Parameters
    ----------
    space : DesignSpace
    scenarios : sequence of (3,) stiffness multipliers
        Each sample is loaded on each of these fingers; its metrics are the worst case.
    count : int, optional
        Sample size (default :func:`sample_count`); 0 screens nothing.
    bounds : dict, optional
        Constraint bounds overriding the problem's (a Pareto point's).

    Returns
    -------
    Screen
    """
    return load_sample(space, scenarios, count).screen(bounds)


def candidates(problem, valid, records: list[dict], per_sample: int) -> list[Candidate]:
    """The samples that loaded (on every scenario's finger) as candidates, with their worst-case
    metrics, objective and lock pattern; their violation is set by :func:`rank`."""
    joints = problem.constraints["bowstringing_joints"]
    out = []
    for k, (values, u, design) in enumerate(valid):
        rows = records[k * per_sample: (k + 1) * per_sample]
        metrics = [metrics_of(r, joints, design.loading.tension_N) for r in rows]
        if any(m is None for m in metrics):
            continue
        worst = catalogue.worst_of(metrics)
        locks = "+".join(j for j in JOINTS if math.isfinite(rows[0].get(f"lock_{j}_N", math.nan))) or "none"
        out.append(Candidate(values, u, design, worst, objective_of(problem, metrics), 0.0, locks))
    return out


def rank(problem, loaded: list[Candidate], bounds=None) -> list[Candidate]:
    """The candidates with their violation of the constraints (``bounds`` overriding them), feasible
    first (best objective first), then by violation."""
    limits = {**problem.constraints, **(bounds or {})}
    out = [replace(c, violation=normalised_violation(limits, c.metrics)) for c in loaded]
    sign = -1.0 if problem.objective.sense == "maximize" else 1.0
    out.sort(key=lambda c: (c.violation, sign * c.objective if c.feasible else 0.0))
    return out


def distinct(candidates: list[Candidate], how_many: int) -> list[Candidate]:
    """The first ``how_many`` candidates (in order) that differ from every one chosen before in
    their lock pattern or by at least ``DISTINCT_DISTANCE``."""
    chosen: list[Candidate] = []
    for c in candidates:
        if len(chosen) == how_many:
            break
        if all(c.locks != o.locks or np.sqrt(np.mean((c.u - o.u) ** 2)) >= DISTINCT_DISTANCE for o in chosen):
            chosen.append(c)
    return chosen


def beats(problem, candidate: Candidate | None, value: float | None, tie: float) -> bool:
    """Whether a screened candidate is better than ``value`` (an optimum's objective) by more than ``tie``."""
    if candidate is None:
        return False
    if value is None:
        return True
    return problem.objective.better(candidate.objective, value) and abs(candidate.objective - value) > tie
