"""The command line's numbers against golden outputs recorded before the package was re-laid
(``tests/golden.py`` writes them). A change of shape must leave every number where it was.

Tolerances, named: solve objectives 0.05 deg (ROF), 0.005 N (tension, grasp force) or 0.005 mm/MPa; solved
design values 0.05 mm (positions, sizes), 0.005 N (tension), 0.005 (share); simulations, checks
and Pareto points within 1e-6 (same code paths, same arithmetic up to reordering).
"""

from __future__ import annotations

import json

import pytest

from tests import golden

OBJECTIVE_TOL = {"rof": 0.05, "tension": 0.005, "bowstringing": 0.005, "pulley_stress": 0.005, "grasp_force": 0.005,
                 "stroke": 0.005, "work": 0.005}
DESIGN_TOL = {"tension_N": 0.005, "fds_share": 0.005}
DESIGN_TOL_MM = 0.05
SAME = 1e-6


def _golden(name):
    return json.loads((golden.GOLDEN / f"{name}.json").read_text())


def _close(got, want, tol, where=""):
    if isinstance(want, dict):
        assert set(got) == set(want), where
        for k in want:
            _close(got[k], want[k], tol, f"{where}.{k}")
    elif isinstance(want, list):
        assert len(got) == len(want), where
        for i, (g, w) in enumerate(zip(got, want, strict=True)):
            _close(g, w, tol, f"{where}[{i}]")
    elif isinstance(want, float):
        assert got == pytest.approx(want, abs=tol), where
    else:
        assert got == want, where


SIMULATE = _golden("simulate")


@pytest.mark.parametrize("name", sorted(SIMULATE))
def test_simulate_matches_golden(name):
    _close(golden.simulate_case(golden.PROBLEMS / name), SIMULATE[name], SAME, name)


@pytest.mark.slow
@pytest.mark.parametrize("name", golden.SOLVE_PROBLEMS)
def test_solve_matches_golden(name, shipped_solve):
    want = _golden("solve")[name]
    code, summary, _, _ = shipped_solve(name)
    got = golden.solve_numbers(code, summary)
    assert got["exit"] == want["exit"] and got["quantity"] == want["quantity"]
    assert got["objective"] == pytest.approx(want["objective"], abs=OBJECTIVE_TOL[want["quantity"]])
    assert set(got["design"]) == set(want["design"])
    for key, value in want["design"].items():
        assert got["design"][key] == pytest.approx(value, abs=DESIGN_TOL.get(key, DESIGN_TOL_MM)), key


@pytest.mark.parametrize("case", sorted(_golden("check")))
def test_check_matches_golden(case):
    spec, design = case.split()
    _close(golden.check_case(spec, design), _golden("check")[case], SAME, case)


@pytest.mark.slow
def test_pareto_matches_golden(tmp_path):
    want = _golden("pareto")
    got = golden.pareto_case(tmp_path / "front")
    assert got["exit"] == want["exit"]
    for g, w in zip(got["points"], want["points"], strict=True):
        assert {k: g[k] for k in ("bound_bowstringing_mm_max", "verified", "non_dominated")} == \
               {k: w[k] for k in ("bound_bowstringing_mm_max", "verified", "non_dominated")}
        if w["objective"]:
            assert float(g["objective"]) == pytest.approx(float(w["objective"]), abs=OBJECTIVE_TOL["rof"])
