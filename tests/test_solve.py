"""``solve``: the shipped problems, verification, the orthosis against a brute-force search,
infeasible problems and bad problem files."""

from __future__ import annotations

import itertools
import json
import shutil

import numpy as np
import pytest
import yaml

from tests.conftest import PROBLEMS
from tpsopt.cli import main
from tpsopt.design.errors import ConfigError
from tpsopt.design.problem import load_problem, read_problem
from tpsopt.design.schema import load_design, read_design
from tpsopt.optimize.multistart import solve
from tpsopt.optimize.space import DesignSpace
from tpsopt.solvers.loading import simulate

ORTHOSIS = PROBLEMS / "orthosis.yaml"
ROW10 = PROBLEMS / "paper" / "table2" / "row10.yaml"
PROBLEM_FILES = sorted(p for p in PROBLEMS.glob("*.yaml"))


@pytest.fixture(scope="module")
def orthosis(shipped_solve):
    return shipped_solve(ORTHOSIS.name)[3]


def test_orthosis_is_verified(orthosis):
    s = orthosis.summary
    assert s["verified"] and s["status"] == "verified optimum"
    # the verified numbers are those of a fresh loading of the reported design
    again = simulate(orthosis.best.design).summary
    assert again["rof_deg"]["8.0"] == pytest.approx(s["rof_deg"], abs=1e-9)
    assert max(again["bowstringing_by_joint_mm"].values()) <= 9.0 + 1e-3
    assert s["complementarity_residual"] < 1e-6


def test_orthosis_beats_a_brute_force_search(orthosis):
    """A coarse grid over the same three positions (A2, A4, TAP), each design loaded from zero.

    Reference: the paper's best P/C/D design for Bw <= 9 mm reaches 210 deg (Bw read to 0.1 mm);
    the continuous optimum must match or beat a 9 x 6 x 5 grid of the same positions with Bw <= 9 mm.
    """
    best = -np.inf
    for a2, a4, tap in itertools.product(np.linspace(3.0, 39.0, 9), np.linspace(3.0, 24.0, 6),
                                         np.linspace(3.0, 17.0, 5)):
        design = read_design({"pulleys": [{"name": "A2", "phalanx": "proximal", "at": float(a2)},
                                          {"name": "A4", "phalanx": "middle", "at": float(a4)}],
                              "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": float(tap)}}}})
        s = simulate(design).summary
        if s["bowstringing_mm"] <= 9.0:
            best = max(best, s["rof_deg"]["8.0"])
    assert orthosis.summary["rof_deg"] >= best - 0.1
    assert orthosis.summary["rof_deg"] > 210 + 30  # far above the paper's grid


def test_the_multistart_stops_at_the_first_start_where_three_agree(orthosis):
    """The early stop's rule (``multistart.agreed``): the starts run in order (screened first) and
    stop at the first at which 3 verified starts are within the tie tolerance of the best; the
    summary says how many of the planned ran."""
    from tpsopt.optimize.multistart import AGREE, agreed

    planned = orthosis.summary["multistart"]
    assert planned == {"planned": 36, "run": planned["run"], "agree": AGREE, "stopped_early": True}
    run = orthosis.starts[: planned["run"]]
    assert run[0].label.startswith("screen") and all(s.status != "not run" for s in run)
    assert agreed(orthosis.problem, run, AGREE) and not agreed(orthosis.problem, run[:-1], AGREE)
    assert all(s.label == "tie-break" for s in orthosis.starts[planned["run"]:])


def test_the_tie_break_is_solved_once_per_distinct_optimum(orthosis):
    """The three starts that agree on the orthosis's optimum end within ``SAME_POINT`` of each other
    (along the insertion, which the ROF hardly sees): one tie-break is solved, and solved from each
    of the other two it ends at the same design (0.01 mm) and stress (1e-4 MPa)."""
    from tpsopt.optimize.multistart import AGREE, SAME_POINT, _at_best, best_verified, verify_start
    from tpsopt.optimize.program import Program
    from tpsopt.optimize.verification import Start

    problem = orthosis.problem
    space = DesignSpace(problem)
    best = best_verified(problem, [s for s in orthosis.starts if s.label != "tie-break"])
    sources = _at_best(best, orthosis.starts, problem.objective.tie)[:AGREE]
    assert len(sources) == AGREE
    u = [space.scaled(s.values) for s in sources]
    assert max(np.abs(v - u[0]).max() for v in u) <= SAME_POINT
    assert sum(s.label == "tie-break" for s in orthosis.starts) == 1
    program, chosen = Program(problem), orthosis.best
    aim = best.verified["objective"] - problem.objective.tie / 2
    for source in sources[1:]:
        tie = Start("tie-break", dict(source.values))
        verify_start(program, tie, *program.solve_tie_break(source.solution, aim))
        assert tie.verified["pulley_stress_MPa"] == pytest.approx(chosen.verified["pulley_stress_MPa"], abs=1e-4)
        for key, value in chosen.values.items():
            assert tie.values[key] == pytest.approx(value, abs=0.01), key


def test_agree_0_runs_every_start_and_the_early_stop_changes_nothing(orthosis):
    """``starts.agree: 0``: all 27 grid and 4 random starts run; the same verified optimum as the
    early-stopped solve (objective 1e-6 deg, design the golden tests' 0.05 mm)."""
    import dataclasses

    problem = orthosis.problem
    every = solve(dataclasses.replace(problem, starts={**problem.starts, "agree": 0}))
    labels = [s.label for s in every.starts]
    assert sum(label.startswith("grid") for label in labels) == 27
    assert sum(label.startswith("random") for label in labels) == 4
    assert every.summary["multistart"]["stopped_early"] is False
    assert every.summary["objective"]["value"] == pytest.approx(orthosis.summary["objective"]["value"], abs=1e-6)
    for key, value in every.summary["design"].items():
        assert orthosis.summary["design"][key] == pytest.approx(value, abs=0.05), key


@pytest.mark.slow
@pytest.mark.parametrize("path", PROBLEM_FILES, ids=[p.stem for p in PROBLEM_FILES])
def test_every_shipped_problem_solves(path, shipped_solve):
    code, s, out, _ = shipped_solve(path.name)
    assert code == 0
    for key in ("status", "objective", "rof_deg", "bowstringing_mm", "pulley_stress_MPa", "tension_N", "verified",
                "design", "starts", "solve_seconds"):
        assert key in s
    assert s["verified"]
    for name in ("design.yaml", "summary.json", "starts.csv", "finger.png", "flexion.png"):
        assert (out / name).stat().st_size > 0
    # the optimum design file loads and simulates back to the verified result
    design = load_design(out / "design.yaml")
    again = simulate(design).summary
    (rof,) = again["rof_deg"].values()
    if "pinch_force_N_min" in s["constraints"]:  # the state at the loading tension is the held fingertip's
        from tpsopt.solvers.pinch import pinch

        rof = float(np.degrees(pinch(simulate(design)).states[-1][:3].sum()))
    # with a stiffness band the reported ROF is the worst scenario's; the file's finger is the nominal one
    nominal = s["robust"]["scenarios"][0]["rof_deg"] if "robust" in s else s["rof_deg"]
    assert rof == pytest.approx(nominal, abs=1e-6)


@pytest.mark.slow
def test_min_tension_for_full_flexion_beats_the_paper(shipped_solve):
    s = shipped_solve("min-tension-full-flexion.yaml")[3].summary
    assert s["verified"] and s["rof_deg"] >= 270 - 1e-3
    assert s["tension_N"] < 10.1  # the paper's CD~-CD~-C needs 10.1 N
    assert s["bowstringing_mm"] <= 9.0 + 1e-3


def test_infeasible_problem_exits_3_and_keeps_earlier_results(tmp_path, capsys):
    data = yaml.safe_load(ORTHOSIS.read_text())
    data["constraints"] = {"bowstringing_mm_max": 3.0}
    data["starts"] = {"count": 1, "grid": False}
    problem = tmp_path / "tight.yaml"
    problem.write_text(yaml.safe_dump(data))
    out = tmp_path / "results"
    out.mkdir()
    (out / "summary.json").write_text("{\"earlier\": true}")
    assert main(["solve", str(problem), "--out", str(out)]) == 3
    captured = capsys.readouterr()
    assert "no verified optimum" in captured.out and "least infeasible" in captured.out
    assert "bowstringing_mm_max by" in captured.out
    assert json.loads((out / "summary.json").read_text()) == {"earlier": True}
    assert sorted(p.name for p in out.iterdir()) == ["summary.json"]


BAD = [
    ({"finger": {"bone_width_mm": {"free": [5, 9]}}}, "finger.bone_width_mm: cannot be free"),
    ({"objective": {"maximize": "speed"}}, "objective.maximize: must be one of rof"),
    ({"objective": {"minimize": "tension"}}, "loading.tension_N: must be free"),
    ({"pulleys": [{"name": "A2", "phalanx": "proximal", "at": {"free": [30, 10]}}]},
     "pulleys[0].at.free: needs low < high"),
    ({"pulleys": [{"name": "A2", "phalanx": "proximal", "at": {"free": [5, 30], "start": 40}}]},
     "pulleys[0].at.start: must be at most 30"),
    ({"constraints": {"bowstringing_joints": ["PIP", "knee"]}}, "constraints.bowstringing_joints: must be a list"),
    ({"constraints": {"bowstring_mm_max": 9}}, "constraints.bowstring_mm_max: unknown key"),
    ({"starts": {"count": -1}}, "starts.count: must be a whole number"),
    ({"starts": {"agree": -1}}, "starts.agree: must be a whole number"),
]


@pytest.mark.parametrize(("change", "message"), BAD, ids=[m.split(":")[0] for _, m in BAD])
def test_bad_problem_names_the_key(change, message, tmp_path, capsys):
    data = yaml.safe_load(ORTHOSIS.read_text())
    data.update(change)
    with pytest.raises(ConfigError) as info:
        read_problem(data)
    assert message in str(info.value)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main(["solve", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err
    assert not (tmp_path / "out").exists()


def test_results_folder_default_is_per_problem(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    shutil.copy(ORTHOSIS, tmp_path / "o.yaml")
    assert main(["solve", "o.yaml"]) == 0
    assert (tmp_path / "results" / "orthosis" / "design.yaml").is_file()
    assert "verified by loading from zero" in capsys.readouterr().out


def _problem(tmp_path, data):
    path = tmp_path / f"{data['name']}.yaml"
    path.write_text(yaml.safe_dump(data))
    return load_problem(path)


POSITIONS = {
    "pulleys": [{"name": "A2", "phalanx": "proximal", "at": {"free": [2.5, 39.5], "start": "C"}},
                {"name": "A4", "phalanx": "middle", "at": {"free": [2.5, 24.5], "start": "C"}}],
    "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": {"free": [2.5, 17.0], "start": "C"}}}},
    "loading": {"tension_N": 8.0},
}


def test_minimize_bowstringing_subject_to_rof(tmp_path):
    problem = _problem(tmp_path, {"name": "min-bw", **POSITIONS, "objective": {"minimize": "bowstringing"},
                                  "constraints": {"rof_deg_min": 230.0, "bowstringing_joints": ["PIP", "DIP"]},
                                  "starts": {"count": 1}})
    s = solve(problem).summary
    assert s["verified"] and s["rof_deg"] >= 230.0 - 1e-3
    space = DesignSpace(problem)
    paths = ("pulleys[0].at", "pulleys[1].at", "tendons.FDP.insertion.at")
    grid = [simulate(space.design(dict(zip(paths, combo, strict=True)))).summary
            for combo in itertools.product("PCD", repeat=3)]
    feasible = [max(g["bowstringing_by_joint_mm"][j] for j in ("PIP", "DIP")) for g in grid
                if g["rof_deg"]["8.0"] >= 230.0]
    assert s["bowstringing_mm"] <= min(feasible) + 1e-6  # at least as good as the best P/C/D design


def test_minimize_pulley_stress_with_free_widths(tmp_path):
    data = {"name": "min-ps", "pulleys": [
        {"name": "A2", "phalanx": "proximal", "at": "C", "width_mm": {"free": [0.5, 4.0], "start": 1.0}},
        {"name": "A4", "phalanx": "middle", "at": {"free": [2.5, 24.5], "start": 13.5},
         "width_mm": {"free": [0.5, 4.0], "start": 1.0}}],
        "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": "C"}}}, "loading": {"tension_N": 8.0},
        "objective": {"minimize": "pulley_stress"}, "constraints": {"rof_deg_min": 240.0}, "starts": {"count": 2}}
    s = solve(_problem(tmp_path, data)).summary
    start = simulate(load_design(ROW10)).summary  # the start design is C-C-C with w = 1 mm: 2.44 MPa
    assert s["verified"] and s["rof_deg"] >= 240.0 - 1e-3
    assert s["pulley_stress_MPa"] < start["pulley_stress_MPa"] / 2
    assert s["design"]["A4.width_mm"] > 1.0  # wider pulleys, as the paper's Fig. 8c says


def test_solver_options_pass_through_to_ipopt(tmp_path):
    data = {"name": "one-iteration", **POSITIONS, "objective": {"maximize": "rof"},
            "constraints": {"bowstringing_mm_max": 9.0}, "solver": {"max_iter": 1}, "starts": {"count": 1,
                                                                                              "grid": False}}
    result = solve(_problem(tmp_path, {**data, "starts": {**data["starts"], "screen": 0}}))
    assert all(s.status == "Maximum_Iterations_Exceeded" and s.iterations <= 3 for s in result.starts)
    assert not result.succeeded


def test_a_screened_design_better_than_every_optimum_is_reported_with_a_warning(tmp_path):
    """When IPOPT cannot move (one iteration allowed), the screen's best feasible design beats
    every program optimum: that is reported as a defect and the screened design is the result,
    verified by its own loading from zero and meeting the constraints."""
    data = {"name": "one-iteration", **POSITIONS, "objective": {"maximize": "rof"},
            "constraints": {"bowstringing_mm_max": 9.0}, "solver": {"max_iter": 1},
            "starts": {"count": 1, "grid": False, "screen": 256}}
    result = solve(_problem(tmp_path, data))
    assert result.succeeded and result.best.status == "screened design"
    assert result.summary["status"] == "verified screened design"
    assert any(w.startswith("defect: the screened sample's best") for w in result.warnings)
    assert result.summary["bowstringing_mm"] <= 9.0
    assert result.summary["objective"]["value"] == pytest.approx(result.screen.best.objective, abs=1e-6)
