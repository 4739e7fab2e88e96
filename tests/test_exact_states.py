"""Reading one loading at many tensions (``tpsopt.solvers.loading.ExactStates``), the least
tension found from such readings (``tpsopt.optimize.verification.least_tension_N``) and the
Newton iteration the release, the pinch and the hand share (``tpsopt.solvers.newton.newton``).

References: ``simulate(design, tension, at).state_row(t)``, the loading a design's verification
reads, bit for bit; the least tension by bisection of whole loadings (each judged by its own
verified metrics), to twice the bracket's width; a Newton iteration that evaluates the function
afresh at every iterate, iterate for iterate.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import PROBLEMS
from tests.random_designs import random_designs
from tpsopt import load_problem
from tpsopt.design.domain import with_scenario
from tpsopt.design.problem import scenarios_of
from tpsopt.optimize import verification
from tpsopt.optimize.verification import _bisected, _step_bracket, least_tension_N
from tpsopt.solvers.loading import ExactStates, _outputs_row, _starts_below, simulate
from tpsopt.solvers.newton import SMALLEST_STEP, max_norm, newton

SHIPPED = ("friction-glove", "extensor-return", "spool-extensor", "cylinder-grasp", "thumb-pinch",
           "patient-child-least-tension")
ACTUATOR_COLUMNS = ("excursion_", "stroke_", "work_Nmm", "stored_energy_Nmm", "dissipated_Nmm")


def _designs():
    return [*random_designs(5, seed=8), *(load_problem(PROBLEMS / f"{name}.yaml").design for name in SHIPPED)]


def test_a_loadings_exact_states_are_simulates_rows_without_the_actuator_columns():
    """Read at three sets of random tensions each, a design's one loading gives the numbers of a
    ``simulate`` asked for exactly those tensions: every key it has, bit for bit (the extensor's
    extremes up to each tension too), and it lacks only the actuator's columns."""
    rng = np.random.default_rng(3)
    kinds = set()
    for design in _designs():
        high = design.loading.tension_N
        reader = ExactStates(design, high)
        assert not reader.failed, design.name
        for _ in range(3):
            at = [*rng.uniform(0.05, high, 6).tolist(), high]
            rows, run = reader.rows(at), simulate(design, high, at=at)
            assert run.converged
            for t, row in zip(at, rows, strict=True):
                ref = run.state_row(t)
                assert {k: ref[k] for k in row} == row, (design.name, t)
                assert all(k.startswith(ACTUATOR_COLUMNS) for k in set(ref) - set(row)), set(ref) - set(row)
        kinds.add(tuple(sorted(k for k in rows[0] if k.startswith(("extensor", "residual", "grasp", "release")))))
    assert len(kinds) >= 4  # rows of plain, friction, extensor and object layouts were compared


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.sampled_from([0.0, 0.5, 1.25, 2.0, 2.0 + 1e-13, 3.0]),
                          st.sampled_from(["step", "at", "lock PIP"])), max_size=12),
       st.lists(st.sampled_from([0.0, 0.4, 0.5, 1.25, 2.0, 2.5, 3.0, 9.0]), min_size=1, max_size=6))
def test_each_exact_state_starts_from_the_row_the_rule_names(recorded, tensions):
    """``_starts_below`` (one sort, then bisection) picks, at each tension, the row the rule it
    replaced picks: the greatest (tension to 1e-12 N, not a step) over the rows at or below it,
    the first of equals (the same object)."""
    rows = [(0.0, None, None, "start"), *((t, k, None, e) for k, (t, e) in enumerate(recorded))]
    picked = _starts_below(rows, tensions)
    for t, row in zip(tensions, picked, strict=True):
        assert row is max((r for r in rows if r[0] <= t + 1e-12), key=lambda r: (r[0], r[3] != "step"))


def test_a_row_holds_python_numbers():
    """A state's row (the catalogue reads it, JSON writes it): Python floats and bools, the values
    exactly, its lock flags named per joint."""
    values, locked = np.array([0.1, 2.0 / 3.0, -5e-300]), np.array([1.0, 0.0, 1.0])
    row = _outputs_row(("a", "b", "c"), values, locked)
    assert row == {"a": 0.1, "b": 2.0 / 3.0, "c": -5e-300, "locked_MCP": True, "locked_PIP": False,
                   "locked_DIP": True}
    assert all(type(v) is float for v in list(row.values())[:3])
    assert all(type(v) is bool for v in list(row.values())[3:])


def test_a_failed_loading_has_no_rows_and_a_tension_past_it_is_refused():
    design = load_problem(PROBLEMS / "cylinder-grasp.yaml").design
    high = 1.3 * design.loading.tension_N  # the grasp's path folds before this
    reader = ExactStates(design, high)
    assert simulate(design, high).failure and reader.failed and reader.rows([1.0]) is None
    reader = ExactStates(design, design.loading.tension_N)
    with pytest.raises(ValueError, match="past the loading"):
        reader.rows([design.loading.tension_N + 0.5])


@pytest.mark.parametrize("limits", [{"rof_deg_min": 270.0}, {"rof_deg_min": 150.0},
                                    {"rof_deg_min": 270.0, "stroke_mm_max": 100.0},  # read with its curve
                                    {"rof_deg_min": 270.0, "bowstringing_mm_max": 3.0}])  # met nowhere
def test_the_least_tension_from_readings_is_the_bisected_one(limits):
    problem = load_problem(PROBLEMS / "patient-child-least-tension.yaml")
    design = problem.design
    scenarios = scenarios_of(problem)
    found = least_tension_N(problem, design, scenarios, limits, 1.0, 20.0)
    bisected = _bisected(problem, design, scenarios, limits, 1.0, 20.0, 1e-5)
    if "bowstringing_mm_max" in limits:
        assert found is None and bisected is None
    else:
        assert found is not None and found == pytest.approx(bisected, abs=2e-5)


def test_a_loadings_own_states_are_its_exact_states_at_their_tensions():
    """A recorded state's row (a step, a lock event) is the row an exact state at its tension has:
    the same equilibrium to 1e-9 deg and mm (the Newton tolerance), the same lock flags."""
    for design in _designs():
        reader = ExactStates(design, design.loading.tension_N)
        picks = np.unique(np.linspace(1, len(reader.tensions_N) - 1, 9).astype(int))
        exact = reader.rows([float(reader.tensions_N[k]) for k in picks])
        for k, ref in zip(picks, exact, strict=True):
            row = reader.recorded_row(int(k))
            assert set(row) == set(ref), design.name
            for key, value in ref.items():
                assert row[key] == pytest.approx(value, abs=1e-9), (design.name, k, key)


@pytest.mark.parametrize("limits", [{"rof_deg_min": 270.0}, {"rof_deg_min": 150.0}])
def test_the_loadings_steps_bracket_the_least_tension(limits, monkeypatch):
    """The bracket the loading's steps leave holds the bisected least tension and is one step of
    the loading wide; where it holds no exact state that meets the limits (forced here),
    the whole range is read instead, to the same least tension."""
    problem = load_problem(PROBLEMS / "patient-child-least-tension.yaml")
    scenarios = scenarios_of(problem)
    bisected = _bisected(problem, problem.design, scenarios, limits, 1.0, 20.0, 1e-5)
    states = [ExactStates(with_scenario(problem.design, m), 20.0) for m in scenarios]
    low, high = _step_bracket(states, limits, problem.constraints["bowstringing_joints"], 1.0, 20.0)
    assert low < bisected <= high + 2e-5 and high - low == pytest.approx(20.0 / problem.design.loading.steps)
    monkeypatch.setattr(verification, "_step_bracket", lambda *a: (1.0, 1.5))  # a bracket below it
    assert least_tension_N(problem, problem.design, scenarios, limits, 1.0, 20.0) == pytest.approx(bisected, abs=2e-5)


def test_newton_evaluates_each_accepted_point_once():
    """A line search's accepted trial is the next iterate: its residual and Jacobian are not
    evaluated again (the release's steps took twice the evaluations)."""
    def fn(z):
        calls.append(z.copy())
        return np.array([z[0] ** 3 - 2.0, z[0] + z[1] ** 3 - 1.0]), np.array([[3 * z[0] ** 2, 0.0],
                                                                              [1.0, 3 * z[1] ** 2]])

    calls = []
    z, norm = newton(fn, np.array([3.0, 2.0]), 1e-12, 50)
    evaluations = len(calls)
    assert norm <= 1e-12 and abs(z[0] ** 3 - 2.0) <= 1e-12
    reference, trials = _afresh(fn, np.array([3.0, 2.0]), 1e-12, 50)
    np.testing.assert_array_equal(z, reference)
    assert trials > 8 and evaluations == trials + 1  # the start, then each trial once


def _afresh(fn, z, tol, iterations):
    """Newton with backtracking as it was: the function evaluated again at every iterate. Returns
    the point and the number of line-search trials."""
    trials = 0
    for _ in range(iterations):
        f, jac = fn(z)
        if max_norm(f) <= tol:
            return z, trials
        dz = np.linalg.solve(jac, -f)
        alpha = 1.0
        while alpha > SMALLEST_STEP:
            trials += 1
            if max_norm(fn(z + alpha * dz)[0]) < max_norm(f):
                break
            alpha /= 2
        z = z + alpha * dz
    return z, trials
