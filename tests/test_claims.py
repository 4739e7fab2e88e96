"""Claims in the paper's text that the same model can check (listed in the paper's README).

Tolerances: ROF within 1.5 deg and bowstringing within 0.15 mm of the paper's rounded numbers, as
for Table 2; stiff-pulley stress within 0.1 MPa.
"""

from __future__ import annotations

import itertools

import pytest

from tests.conftest import fdp_design
from tpsopt.design.schema import read_design
from tpsopt.solvers.loading import simulate

ROF_TOL_DEG = 1.5
BW_TOL_MM = 0.15
PS_TOL_MPA = 0.1


@pytest.fixture(scope="module")
def grid():
    """The 27 one-pulley-per-phalanx FDP designs (A2, A4, TAP at P, C or D; e = 4 mm) at 8 N."""
    return {
        a2 + a4 + tap: simulate(read_design(fdp_design(a2, a4, tap)), at=[8.0]).summary
        for a2, a4, tap in itertools.product("PCD", repeat=3)
    }


def test_ccc_and_ccd_give_the_highest_rof_of_the_27(grid):
    rof = {k: s["rof_deg"]["8.0"] for k, s in grid.items()}
    best = max(rof.values())
    assert abs(best - 256) <= ROF_TOL_DEG
    assert sorted(k for k, v in rof.items() if v > best - 0.1) == ["CCC", "CCD"]


def _rounded_bw(summary, skip_mcp=False):
    # The paper reads bowstringing to 0.1 mm.
    values = [v for j, v in summary["bowstringing_by_joint_mm"].items() if not (skip_mcp and j == "MCP")]
    return round(max(values), 1)


def test_orthosis_best_rof_with_bowstringing_at_most_9_mm(grid):
    """Discussion: "for small bowstringing (Bw <= 9 mm) the highest ROF attainable is 210 deg".

    It holds with Bw read to 0.1 mm as the paper does: MCP bowstringing is 9.01 mm whenever A2 is
    central or distal, and D-P-P (210.7 deg) is the best design at 9.0 mm.
    """
    feasible = {k: s["rof_deg"]["8.0"] for k, s in grid.items() if _rounded_bw(s) <= 9.0}
    assert abs(max(feasible.values()) - 210) <= ROF_TOL_DEG


def test_orthosis_best_rof_with_bowstringing_at_most_10_mm(grid):
    """Discussion: "225 deg if the Bw limit is increased to 10 mm". tpsopt does not reproduce it.

    The 225 deg designs (D-P-C, D-P-D) have 10.07 and 14.2 mm of DIP bowstringing; within 10 mm
    the best is D-C-C at 220.8 deg. Both numbers are asserted, so a change to either shows.
    """
    feasible = {k: s["rof_deg"]["8.0"] for k, s in grid.items() if _rounded_bw(s) <= 10.0}
    best = max(feasible, key=feasible.get)
    assert best in ("DCC", "DCD") and abs(feasible[best] - 220.8) < 0.1
    assert abs(grid["DPC"]["rof_deg"]["8.0"] - 225) <= ROF_TOL_DEG
    assert 10.0 < grid["DPC"]["bowstringing_mm"] < 10.1


def _c_pulleys(kind, height_mm, offset=None):
    extra = {"offset": offset} if offset else {}
    return [
        {"name": "C1", "phalanx": "proximal", "at": "D", "kind": kind, "height_mm": height_mm, **extra},
        {"name": "C3", "phalanx": "middle", "at": "D", "kind": kind, "height_mm": height_mm, **extra},
    ]


@pytest.mark.parametrize(
    ("kind", "height_mm", "rof", "bw", "ps"),
    [("annular", 2.0, 222, 6.5, 6.3), ("annular", 4.5, 235, 8.7, 14.3),
     ("flexible", 2.0, 238, None, None), ("flexible", 4.5, 256, None, None)],
)
def test_stiff_and_flexible_c_pulleys(kind, height_mm, rof, bw, ps):
    """CD-CD-C with e = 4 mm: stiff C-pulleys 222/235 deg, flexible ones 238/256 deg (Bw without MCP)."""
    s = simulate(read_design(fdp_design(extra=_c_pulleys(kind, height_mm))), at=[8.0]).summary
    assert abs(s["rof_deg"]["8.0"] - rof) <= ROF_TOL_DEG
    if bw is not None:
        assert abs(_rounded_bw(s, skip_mcp=True) - bw) <= BW_TOL_MM
        assert abs(s["pulley_stress_MPa"] - ps) <= PS_TOL_MPA


def _cd_cd_c(both_tendons: bool) -> dict:
    design = fdp_design(width_mm=2.0, extra=_c_pulleys("flexible", 2.0, "10%"))
    if both_tendons:
        design["tendons"]["FDS"] = {"insertion": {"phalanx": "middle", "at": "C"}}
        design["loading"] = {"fds_share": 0.5}
    return design


def test_full_flexion_at_10_1_N_with_fdp_alone():
    s = simulate(read_design(_cd_cd_c(False)), tension_N=12.0).summary
    assert set(s["lock_tension_N"]) == {"MCP", "PIP", "DIP"}
    assert abs(max(s["lock_tension_N"].values()) - 10.1) <= 0.05


def test_full_flexion_at_6_4_N_in_each_tendon():
    s = simulate(read_design(_cd_cd_c(True)), tension_N=8.0).summary
    assert set(s["lock_tension_N"]) == {"MCP", "PIP", "DIP"}
    assert abs(max(s["lock_tension_N"].values()) - 6.4) <= 0.05


def test_literature_ccc_wide_pulleys_bowstring_3_2_mm_above_the_limit():
    s = simulate(read_design(fdp_design(width_mm=4.0))).summary
    assert abs(s["bowstringing_mm"] - 9.0 - 3.2) <= BW_TOL_MM


def test_literature_ddc_reaches_about_225_deg_at_10_N():
    s = simulate(read_design(fdp_design("D", "D", "C", width_mm=2.0)), tension_N=10.0).summary
    assert abs(s["rof_deg"]["10.0"] - 225) <= 3.0  # "about 225 deg"; tpsopt gives 227.4
