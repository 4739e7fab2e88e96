"""``pareto``: every point is verified by loading, the front is non-dominated, and on the orthosis
design space it lies above the paper's P/C/D grid."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from tests.conftest import PROBLEMS
from tpsopt.cli import main
from tpsopt.design.problem import load_problem
from tpsopt.optimize.pareto import dominates, non_dominated, pareto
from tpsopt.solvers.loading import simulate

FRONT = PROBLEMS / "pareto" / "orthosis-front.yaml"


@pytest.fixture(scope="module")
def front():
    problem = load_problem(FRONT)
    return problem, pareto(problem, {"bowstringing_mm_max": (6.0, 10.0, 5)})


def test_every_front_point_is_verified_by_a_fresh_loading(front):
    problem, result = front
    kept = [s for (_, s), keep in zip(result.points, result.table["non_dominated"], strict=True) if keep]
    assert kept and all(s.is_verified for s in kept)
    for s in kept:
        again = simulate(s.design).summary
        assert again["rof_deg"]["8.0"] == pytest.approx(s.verified["rof_deg"], abs=1e-9)
        assert again["bowstringing_mm"] <= 10.0 + 1e-3


def test_front_is_non_dominated_and_keeps_its_bounds(front):
    _, result = front
    t = result.table[result.table["non_dominated"]]
    senses = {"rof_deg": False, "bowstringing_mm": True}
    points = [{"rof_deg": r.verified_rof_deg, "bowstringing_mm": r.verified_bowstringing_mm} for r in t.itertuples()]
    for a in points:
        assert not any(dominates(b, a, senses) for b in points if b is not a)
    assert (t["verified_bowstringing_mm"] <= t["bound_bowstringing_mm_max"] + 1e-3).all()
    assert t.sort_values("bound_bowstringing_mm_max")["verified_rof_deg"].is_monotonic_increasing


def test_front_lies_above_the_papers_grid(front):
    _, result = front
    grid = result.grid
    assert len(grid) == 27
    for r in result.table[result.table["non_dominated"]].itertuples():
        within = grid[grid["bowstringing_mm"] <= r.bound_bowstringing_mm_max]
        if len(within):
            assert r.verified_rof_deg >= within["rof_deg"].max() - 1e-6


def test_non_dominated_filter():
    senses = {"f": False, "g": True}
    pts = [{"f": 1, "g": 1}, {"f": 2, "g": 2}, {"f": 1, "g": 2}, {"f": 2, "g": 2}]
    assert non_dominated(pts, senses) == [True, True, False, True]


@pytest.mark.slow
def test_cli_writes_the_front_two_bounds(tmp_path, capsys):
    out = tmp_path / "front"
    code = main(["pareto", str(PROBLEMS / "orthosis.yaml"), "--vary", "bowstringing_mm_max=7:9:2",
                 "--vary", "pulley_stress_MPa_max=2.5:4:2", "--out", str(out)])
    assert code == 0
    table = pd.read_csv(out / "pareto.csv")
    assert len(table) == 4 and table["verified"].any()
    assert (out / "front.png").stat().st_size > 0 and (out / "gallery.png").stat().st_size > 0
    assert "on the front" in capsys.readouterr().out


def test_cli_bad_vary(capsys):
    assert main(["pareto", str(FRONT), "--vary", "bowstringing=7:9"]) == 2
    assert "must be BOUND=first:last:points" in capsys.readouterr().err
    assert main(["pareto", str(FRONT), "--vary", "width_mm=1:2:3"]) == 2
    err = capsys.readouterr().err
    assert "--vary.width_mm: must be " in err and "bowstringing_mm_max" in err and "tension_N_max" in err


def test_robust_optimum_worst_case_is_the_worst_scenario(tmp_path, capsys):
    assert main(["solve", str(PROBLEMS / "robust-orthosis.yaml"), "--out", str(tmp_path / "r"), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    scenarios = s["robust"]["scenarios"]
    assert len(scenarios) == 9
    assert s["rof_deg"] == pytest.approx(min(x["rof_deg"] for x in scenarios))
    # the nominal optimum of the same problem does no better in its own worst case
    problem = load_problem(PROBLEMS / "robust-orthosis.yaml")
    nominal = problem.design
    worst_nominal = min(simulate(_scaled(nominal, m)).summary["rof_deg"]["8.0"]
                        for m in [(0.85,) * 3, (1.15,) * 3])
    assert s["rof_deg"] >= worst_nominal - 1e-6


def _scaled(design, m):
    from tpsopt.design.domain import with_stiffness

    return with_stiffness(design, m)
