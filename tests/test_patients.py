"""A patient's finger (issue 23): on a child's spastic two-tendon finger ``solve`` reaches what a
black-box search reaches, its screened or repaired results are the written design's own verified
values, and the least tension a design needs is what its loading from zero says.

References: differential evolution over the same free values, each population loaded by the batch
evaluator with a penalty for broken limits (``benchmarks/bench_global.py``'s ``black_box``, 8,000
designs, seed 0), within 0.01 N / 0.05 deg; the loading from zero (``tpsopt.simulate``).
"""

from __future__ import annotations

import importlib.util
import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.conftest import PROBLEMS, ROOT
from tpsopt.design.problem import load_problem, read_problem
from tpsopt.design.requirements import LIMIT_TOLERANCE, meets
from tpsopt.design.schema import load_design
from tpsopt.solvers.loading import simulate

TOLERANCE = {"tension_N": 0.01, "rof_deg": 0.05}


def _black_box():
    spec = importlib.util.spec_from_file_location("bench_global", ROOT / "benchmarks" / "bench_global.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.black_box


@pytest.mark.slow
@pytest.mark.parametrize("name", ["patient-child-least-tension.yaml", "patient-child-rof.yaml"])
def test_solve_reaches_the_black_box_optimum_on_a_childs_spastic_finger(name, shipped_solve):
    code, summary, out, _ = shipped_solve(name)
    problem = load_problem(PROBLEMS / name)
    box, _, _ = _black_box()(problem, budget=8000, seed=0)
    assert code == 0 and box["value"] is not None
    ours, theirs = summary["objective"]["value"], box["value"]
    sign = 1.0 if problem.objective.sense == "maximize" else -1.0
    assert sign * (ours - theirs) >= -TOLERANCE[problem.objective.quantity], (ours, theirs)
    # the written design reaches what the summary says, loaded from zero
    design = load_design(out / "design.yaml")
    run = simulate(design)
    (rof,) = run.summary["rof_deg"].values()
    assert rof == pytest.approx(summary["rof_deg"], abs=1e-6)
    assert run.summary["bowstringing_mm"] <= problem.constraints["bowstringing_mm_max"] * (1 + 1e-7)
    if problem.objective.quantity == "tension_N":  # and no less tension reaches full flexion
        below = simulate(design.with_values({"tension_N": design.loading.tension_N - 2e-3}))
        assert not meets(list(below.summary["rof_deg"].values())[0], 270.0, upper=False)


FINGERS = st.fixed_dictionaries({
    "neutral": st.lists(st.floats(0.0, 20.0), min_size=3, max_size=3),
    "stiffness": st.lists(st.floats(0.4, 1.4), min_size=3, max_size=3),
    "share": st.floats(0.2, 0.8), "a2": st.floats(5.0, 35.0), "a4": st.floats(4.0, 14.0)})


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(FINGERS)
def test_the_least_tension_for_full_flexion_is_where_the_loading_reaches_it(finger):
    """On random fingers with flexed neutral angles and both tendons: the least tension that the
    repair reports (``least_tension``) is one at which the loading from zero reaches 270 deg, and
    2e-3 N less is one at which it does not; and the program's full-flexion equilibrium there is
    the loading's state (the program's rows hold at it)."""
    from tpsopt.optimize.program import Program
    from tpsopt.optimize.verification import Start, least_tension

    data = {"finger": {"neutral_deg": finger["neutral"], "stiffness_Nmm_per_deg": finger["stiffness"]},
            "pulleys": [{"name": "A2", "phalanx": "proximal", "at": round(finger["a2"], 3)},
                        {"name": "A4", "phalanx": "middle", "at": round(finger["a4"], 3)}],
            "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": "C"}},
                        "FDS": {"insertion": {"phalanx": "middle", "at": 20.0}}},
            "loading": {"tension_N": {"free": [1.0, 30.0], "start": 10.0}, "fds_share": round(finger["share"], 3)},
            "objective": {"minimize": "tension"}, "constraints": {"rof_deg_min": 270.0}}
    program = Program(read_problem(data))
    start = Start("random", {}, values={"loading.tension_N": 10.0})
    start.design = program.space.design(start.values)
    repaired = least_tension(program, start)
    if repaired is None:  # not even 30 N flexes it fully: the loading agrees
        assert list(simulate(start.design.with_values({"tension_N": 30.0})).summary["rof_deg"].values())[0] < 270
        return
    t = repaired.design.loading.tension_N
    assert repaired.is_verified and meets(repaired.verified["rof_deg"], 270.0, upper=False)
    # the loading's fully flexed state there is a point of the program: every row within its
    # bounds, with no relaxation of the complementarities (eps = 0), to what ``meets`` allows a
    # ROF of 270 deg (LIMIT_TOLERANCE relative: the last joint may be 4.7e-7 rad short of its limit)
    run = simulate(repaired.design)
    w = program.initial(program.space.scaled(repaired.values), run.states[:, -1], {"tension_N": t})
    rows = np.asarray(ca.Function("g", [program.w, program.eps, program.bounds_sym], [program.g])(
        w, 0.0, program.bound_values())).ravel()
    slack = math.radians(LIMIT_TOLERANCE * 270.0)
    assert (rows >= program.lbg - slack).all() and (rows <= program.ubg + slack).all()
    if t - 2e-3 > 1.0:
        below = simulate(repaired.design.with_values({"tension_N": t - 2e-3}))
        assert not meets(list(below.summary["rof_deg"].values())[0], 270.0, upper=False)
    assert np.isfinite(t)


@pytest.mark.slow
def test_a_repaired_result_reports_its_own_loading(shipped_solve):
    """Whatever status the best has (here a least tension found by loading, then polished), the
    summary's numbers are those of its design loaded from zero, and one count of verified starts."""
    _, summary, _, result = shipped_solve("patient-child-least-tension.yaml")
    assert result.succeeded
    run = simulate(result.design)
    (rof,) = run.summary["rof_deg"].values()
    assert summary["rof_deg"] == pytest.approx(rof, abs=1e-9)
    assert summary["tension_N"] == result.design.loading.tension_N
    assert summary["verified_starts"] == summary["agreement"]["verified_starts"]
    assert any(s.status in ("least tension by loading", "polished on the loading") for s in result.starts)
