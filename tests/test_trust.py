"""A solve a designer can trust (issue 13): the screen, agreement between solve, check and
pareto, reports that say what binds, deterministic ties.

References: scipy's own Sobol sampler (bit for bit, unscrambled); the limits' single tolerance
(``tpsopt.design.requirements.LIMIT_TOLERANCE``); the tie tolerances (the catalogue's objectives).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tests.conftest import PROBLEMS
from tpsopt.design import requirements as catalogue
from tpsopt.design.errors import ConfigError
from tpsopt.design.problem import load_problem, read_problem
from tpsopt.design.requirements import LIMIT_TOLERANCE, OBJECTIVES, meets
from tpsopt.design.spec import Spec, load_spec
from tpsopt.optimize.multistart import solve
from tpsopt.optimize.pareto import front_tolerances, non_dominated, pareto
from tpsopt.optimize.sobol import sobol
from tpsopt.output.text import format_check, format_solve
from tpsopt.specs.check import check
from tpsopt.studies.paper import best_design

SHIPPED = sorted(p.name for p in PROBLEMS.glob("*.yaml"))
ORTHOSIS = {"pulleys": [{"name": "A2", "phalanx": "proximal", "at": {"free": [2.5, 39.5], "start": "C"}},
                        {"name": "A4", "phalanx": "middle", "at": {"free": [2.5, 24.5], "start": "C"}}],
            "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": {"free": [2.5, 17.0], "start": "C"}}}},
            "loading": {"tension_N": 8.0}, "objective": {"maximize": "rof"}}


@pytest.mark.parametrize("dimension", [1, 2, 3, 7, 12])
def test_sobol_points_are_scipys(dimension):
    """Unscrambled, the points equal scipy.stats.qmc.Sobol's exactly (scipy is the reference)."""
    from scipy.stats import qmc

    ours = sobol(dimension, 512, scramble=False)
    assert np.array_equal(ours, qmc.Sobol(dimension, scramble=False).random(512))


def test_scrambled_sobol_points_keep_their_balance():
    """Scrambled, the first 2^10 points still fill each dimension's 1024 bins once, and each
    pair of dimensions' 32 x 32 cells once (a (0, m, 2)-net in base 2 for the first two)."""
    x = sobol(4, 1024, seed=7)
    for j in range(4):
        assert len(np.unique(np.floor(x[:, j] * 1024))) == 1024
    cells = {(int(a * 32), int(b * 32)) for a, b in x[:, :2]}
    assert len(cells) == 1024
    assert not np.array_equal(x, sobol(4, 1024, seed=8))


@pytest.mark.slow
@pytest.mark.parametrize("name", SHIPPED)
def test_a_solved_design_passes_check_against_the_limits_it_was_solved_for(name, shipped_solve):
    """One tolerance for both: each shipped problem's verified optimum (the design file ``solve``
    wrote) passes ``check`` of the constraints it was solved for, worst case over its stiffness
    band (the release from the stepped release, the pinch from the held fingertip's simulation)."""
    from tpsopt import load_design

    problem = load_problem(PROBLEMS / name)
    code, summary, out, _ = shipped_solve(name)
    assert code == 0 and summary["verified"], name
    design = load_design(out / "design.yaml")
    c = problem.constraints
    requirements = {k: c[k] for k in (*catalogue.spec_keys(), "posture") if k in c}
    if "bowstringing_mm_max" in c:
        requirements["bowstringing_joints"] = list(c["bowstringing_joints"])
    if not requirements:
        pytest.skip(f"{name} has no limit a spec can state")
    spec = Spec(f"{name} limits", design.loading.tension_N, requirements)
    checked = check(spec, design, problem.robust.get("stiffness_band"), suggest=False)
    assert checked.passed, format_check(checked)
    # and the summary's margins are never past the tolerance
    for key, row in summary["binding"]["constraints"].items():
        assert row["margin"] >= -LIMIT_TOLERANCE * max(abs(row["limit"]), 1.0), key


def test_meets_uses_one_relative_tolerance():
    assert meets(9.0 + 0.5e-7 * 9, 9.0, upper=True)
    assert not meets(9.0 + 2e-7 * 9, 9.0, upper=True)
    assert meets(270.0 - 1e-5, 270.0, upper=False) and not meets(269.99, 270.0, upper=False)


def test_a_problem_that_names_a_spec_is_solved_for_it_and_its_optimum_passes_it():
    """``constraints: {spec: ...}``: the spec's requirements (a posture too) are the problem's
    constraints, and ``check`` with that spec passes the optimum."""
    problem = load_problem(PROBLEMS / "orthosis-grasp.yaml")
    spec = load_spec(PROBLEMS / "specs" / "orthosis-grasp.yaml")
    assert problem.constraints["posture"] == spec.requirements["posture"]
    assert problem.constraints["pulley_stress_MPa_max"] == spec.requirements["pulley_stress_MPa_max"]
    result = solve(problem)
    assert result.succeeded
    assert check(spec, result.design, suggest=False).passed
    names = [r["requirement"] for r in result.summary["spec_requirements"]]
    assert names == [["MCP angle at 5 N", "deg)"][0], "PIP angle at 5 N"]


def test_a_posture_constraint_is_met_or_reported_unreachable():
    """With Bw <= 10 mm the best design's PIP reaches 83.2 deg at 5 N: asked for 80 deg the
    optimum passes ``check`` of the posture; asked for 84 deg no design verifies (the posture and
    the bowstringing limit cannot both be met) and the least infeasible point is reported."""
    def posture_problem(pip):
        posture = {"tension_N": 5.0, "theta_deg_min": {"PIP": pip}}
        return read_problem({**ORTHOSIS, "constraints": {"bowstringing_mm_max": 10.0, "posture": posture}},
                            name=f"pip-{pip:g}"), posture

    problem, posture = posture_problem(80.0)
    result = solve(problem)
    assert result.succeeded
    assert check(Spec("pip", 8.0, {"posture": posture}), result.design, suggest=False).passed
    assert result.summary["spec_requirements"][0]["value"] >= 80.0
    problem, _ = posture_problem(84.0)
    result = solve(problem)
    assert not result.succeeded and result.summary["least_infeasible"]


def test_full_flexion_tension_is_a_constraint():
    """``full_flexion_tension_N_max``: every joint locked by that tension, checked by ``check``."""
    problem = read_problem({**ORTHOSIS, "constraints": {"bowstringing_mm_max": 10.0,
                                                        "full_flexion_tension_N_max": 12.0}}, name="full")
    result = solve(problem)
    assert result.succeeded
    spec = Spec("full", 8.0, {"full_flexion_tension_N_max": 12.0})
    assert check(spec, result.design, suggest=False).passed


@pytest.mark.parametrize("bad, message", [
    ({"spec": 3}, "must be the path of a spec file"),
    ({"spec": "nowhere.yaml"}, "no spec file"),
])
def test_a_bad_spec_reference_names_the_key(tmp_path, bad, message):
    with pytest.raises(ConfigError, match=message):
        read_problem({**ORTHOSIS, "constraints": bad}, name="bad", source=str(tmp_path / "p.yaml"))


def test_a_spec_at_another_tension_is_refused(tmp_path):
    (tmp_path / "spec.yaml").write_text("tension_N: 6.0\nrequirements: {rof_deg_min: 200.0}\n")
    with pytest.raises(ConfigError, match="loading.tension_N: must be the spec's tension_N"):
        read_problem({**ORTHOSIS, "constraints": {"spec": "spec.yaml"}}, name="t", source=str(tmp_path / "p.yaml"))


def test_check_suggestions_are_rechecked_and_say_when_the_linearisation_is_off():
    """Literature case (iii): the linearised ROF gain is far from the simulated one, so the
    simulated effect is shown; every requirement is re-checked with the change made."""
    spec = load_spec(PROBLEMS / "literature" / "spec-9mm.yaml")
    from tpsopt import load_design

    result = check(spec, load_design(PROBLEMS / "literature" / "iii-PD-PD-C-jung-xu.yaml"))
    rof = next(r for r in result.requirements if r.name.startswith("ROF"))
    s = rof.suggestion
    assert s["parameter"] and "rechecked" in s and "breaks" in s
    predicted, simulated = s["predicted"]["rof_deg"], s["simulated"]["rof_deg"]
    assert abs(predicted - simulated) > 0.5 * abs(simulated)
    assert f"{simulated:+.1f} deg ROF (simulated" in s["change"]
    assert set(s["rechecked"]) == {r.name for r in result.requirements}
    assert "suggestion:" in format_check(result)


def test_a_suggestion_that_breaks_another_requirement_says_so():
    """Lowering C3 for bowstringing costs ROF past a limit that passed: the cost is shown, re-checked,
    and the change is not offered as a fix."""
    from tpsopt import load_design

    design = load_design(PROBLEMS / "literature" / "iii-PD-PD-C-jung-xu.yaml")
    spec = Spec("tight", 8.0, {"rof_deg_min": 174.0, "bowstringing_mm_max": 5.0,
                               "bowstringing_joints": ("MCP", "PIP", "DIP")})
    result = check(spec, design)
    rof, bw = result.requirements
    assert rof.passed and not bw.passed and bw.suggestion.get("parameter")
    after = bw.suggestion["rechecked"]
    assert not meets(after[rof.name], rof.limit, upper=False)  # re-simulated: it breaks the ROF
    assert [b.split(":")[0] for b in bw.suggestion["breaks"]] == [rof.name]
    assert not bw.suggestion["fixes"] and "fixes it" not in format_check(result)
    assert "but it breaks ROF at 8 N" in format_check(result)


def test_robust_summary_reports_nominal_and_worst_case_and_the_worst_corner(shipped_solve):
    result = shipped_solve("robust-orthosis.yaml")[3]
    r = result.summary["robust"]
    assert r["worst_case"]["rof_deg"] == pytest.approx(result.summary["rof_deg"])
    assert r["nominal"]["rof_deg"] > r["worst_case"]["rof_deg"] + 1.0
    corner = r["worst_stiffness_multipliers"]["rof_deg"]
    worst = min(result.best.scenarios, key=lambda s: s["rof_deg"])
    assert corner == worst["stiffness_multipliers"] and corner != [1.0, 1.0, 1.0]
    text = format_solve(result.summary)
    assert "nominal / worst case" in text and f"{r['nominal']['rof_deg']:.2f}" in text
    # the tie-break held the worst case within the band and cut the stress (the 1.566 MPa design)
    t = result.summary["tie_break"]
    assert t and t["gave_up"] <= OBJECTIVES["rof"].tie and t["stress_MPa"] < 0.7 * t["best_stress_MPa"]


def test_the_solve_report_says_what_binds_and_how_sure_it_is(shipped_solve):
    result = shipped_solve("orthosis.yaml")[3]
    s = result.summary
    bw = s["binding"]["constraints"]["bowstringing_mm_max"]
    assert bw["active"] and 0 <= bw["margin"] < 1e-4
    assert s["loading"]["lock_tension_N"] and s["loading"]["bowstringing_joint"] in ("MCP", "PIP", "DIP")
    a = s["agreement"]
    assert a["starts_at_best"] >= 2 and a["best"] - s["objective"]["value"] <= OBJECTIVES["rof"].tie
    assert s["screen"]["samples"] == 256 and s["screen"]["feasible"] > 0
    assert s["objective"]["value"] >= 255.78  # the best start's 255.789 less at most the tie
    assert result.values.keys() == {fv.path for fv in result.problem.free}
    assert all(isinstance(v, float) for v in result.values.values())
    assert result.loading is result.best_result and result.design is result.best.design
    text = format_solve(result.summary)
    for phrase in ("locked", "critical", "active", "starts:", "screen:", "tie-break"):
        assert phrase in text
    json.dumps(s, allow_nan=False, default=list)


def test_a_lone_best_start_is_warned_about():
    from tpsopt.optimize.multistart import SolveResult
    from tpsopt.optimize.summary import agreement
    from tpsopt.optimize.verification import Start

    problem = load_problem(PROBLEMS / "orthosis.yaml")
    starts = []
    for k, value in enumerate((232.1, 163.7, 163.7, 163.8)):
        s = Start(f"s{k}", {}, is_verified=True)
        s.verified = {"objective": value}
        starts.append(s)
    a = agreement(SolveResult(problem, starts[0], starts, None, None))
    assert a["starts_at_best"] == 1
    assert any("only 1 of 4" in w for w in a["warnings"]) and any("disagree" in w for w in a["warnings"])


def test_ties_between_designs_are_broken_by_the_stated_rule():
    """Equal ROF to 1e-6 deg: the lower Bw wins, then the lower PS, then the name."""
    s = {"DPC": {"rof_deg": {"8.0": 225.0 + 1e-12}, "bowstringing_mm": 14.2, "pulley_stress_MPa": 1.0},
         "DPD": {"rof_deg": {"8.0": 225.0}, "bowstringing_mm": 10.07, "pulley_stress_MPa": 2.0},
         "CCC": {"rof_deg": {"8.0": 224.0}, "bowstringing_mm": 5.0, "pulley_stress_MPa": 0.1}}
    assert best_design(s) == "DPD"
    s["DPD"]["bowstringing_mm"] = 14.2
    assert best_design(s) == "DPC"
    s["DPD"]["pulley_stress_MPa"] = 1.0
    assert best_design(s) == "DPC"  # by name


@pytest.mark.slow
def test_the_shipped_front_is_monotone_non_dominated_and_finds_its_knee():
    """problems/pareto/orthosis-front.yaml: ROF never falls as the Bw bound relaxes (within the
    tie), no verified point is dominated, and the knee (255.906 deg at Bw 9.014 mm, where MCP
    bowstringing stops binding) is a point of the front."""
    problem = load_problem(PROBLEMS / "pareto" / "orthosis-front.yaml")
    result = pareto(problem, problem.pareto["vary"])
    t = result.table.sort_values("bound_bowstringing_mm_max")
    assert t["verified"].all()
    rof = t["objective_rof_deg"].to_numpy()
    assert (np.diff(rof) >= -OBJECTIVES["rof"].tie).all()
    metrics = [{"rof_deg": r.objective_rof_deg, "bowstringing_mm": r.verified_bowstringing_mm}
               for r in t.itertuples()]
    senses = {"rof_deg": False, "bowstringing_mm": True}
    assert all(non_dominated(metrics, senses, front_tolerances(problem)))
    assert t["non_dominated"].all()
    knee = t[(t["bound_bowstringing_mm_max"] > 9.0) & (t["bound_bowstringing_mm_max"] < 9.1)]
    assert len(knee) == 1
    assert knee["objective_rof_deg"].iloc[0] == pytest.approx(255.906, abs=0.01)
    assert knee["bound_bowstringing_mm_max"].iloc[0] == pytest.approx(9.014, abs=0.002)
    assert math.isclose(rof.max(), knee["objective_rof_deg"].iloc[0], abs_tol=OBJECTIVES["rof"].tie)


def test_the_exact_final_state_is_sought_from_the_highest_tension_state():
    """Lock events are recorded after the steps; the state at a requested tension starts from the
    recorded state of highest tension below it, not the last one recorded."""
    from tpsopt.solvers.loading import _exact_states

    seen = []

    class Evaluators:
        @staticmethod
        def newton(x, p, tensions, share, locks):  # every requested tension's start, one column each
            seen.extend(np.asarray(x)[0].tolist())
            return x, np.zeros((1, x.shape[1]))

    class Run:
        p, share, evaluators = np.zeros(1), 0.5, Evaluators

        def newly_locked(self, x, lock):
            return lock

    rows = [(0.0, np.array([0.0]), (0, 0, 0), "start"), (4.0, np.array([4.0]), (0, 0, 0), "step"),
            (8.0, np.array([8.0]), (0, 0, 0), "step"), (3.03, np.array([3.03]), (0, 0, 1), "lock DIP")]
    found, missing = _exact_states(Run(), rows, [8.0])
    assert seen == [8.0] and not missing and found[0][0] == 8.0


def test_a_missing_requested_tension_is_a_failure_not_a_converged_result(monkeypatch):
    """When no equilibrium is found exactly at a requested tension the loading reports a failure."""
    from tpsopt import load_design
    from tpsopt.solvers import loading

    monkeypatch.setattr(loading, "_exact_states", lambda run, rows, tensions: ([], list(tensions)))
    # (the step-by-step path, which solves the exact states there; the one call leaves to it a
    # design whose exact state it does not find: tests/test_single_run.py)
    monkeypatch.setattr(loading, "_at_once", lambda plan: None)
    result = loading.simulate(load_design(PROBLEMS / "paper" / "table2" / "row10.yaml"))
    assert result.failure and "no equilibrium found exactly at 8 N" in result.failure


@pytest.mark.slow
def test_both_tendons_starts_converge_inside_the_iteration_cap(shipped_solve):
    """Issue 13: 2 of 8 both-tendons starts hit IPOPT's 400-iteration cap and the rest used
    383-392. With the exact Hessian capped at 150 per stage and a quasi-Newton retry of a stalled
    start, most starts verify, and the best is reached by several: the ``AGREE`` that end the
    multi-start early."""
    from tpsopt.optimize.multistart import AGREE
    from tpsopt.optimize.program import EXACT_ITERATIONS

    result = shipped_solve("both-tendons.yaml")[3]
    starts = [s for s in result.starts if s.label.startswith(("start", "random", "screen"))]
    verified = [s for s in starts if s.is_verified]
    assert len(verified) >= 0.8 * len(starts)
    assert result.summary["agreement"]["starts_at_best"] >= AGREE and result.summary["multistart"]["stopped_early"]
    assert EXACT_ITERATIONS < 400
    assert result.summary["objective"]["value"] == pytest.approx(6.323, abs=0.002)


def test_the_committed_summary_holds_no_timing(tmp_path, shipped_solve):
    """Timings differ from run to run: none in summary.json (the README's first command leaves the
    clone clean), though the terminal and --json report them."""
    from tpsopt.output.folders import write_solve

    result = shipped_solve("orthosis.yaml")[3]
    assert result.summary["solve_seconds"] > 0 and result.summary["screen"]["seconds"] > 0
    write_solve(result, tmp_path / "out")
    text = (tmp_path / "out" / "summary.json").read_text()

    def keys(node):
        if isinstance(node, dict):
            for k, v in node.items():
                yield k
                yield from keys(v)
        elif isinstance(node, list):
            for v in node:
                yield from keys(v)

    assert not [k for k in keys(json.loads(text)) if "seconds" in k]
