"""The ``arc`` joint model (``finger.joint_model``): flexures bending at constant curvature.

References: the co-rotational FEM of the flexures (``tpsopt.solvers.fem``, checked against the
elastica in ``tests/test_fem.py``) for the prototypes; central differences of the tendon length
for the moment arms; the pin model (the paper's) on the straight finger.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import PROBLEMS
from tpsopt import load_design, simulate
from tpsopt.design.domain import with_joint_model
from tpsopt.design.errors import ConfigError
from tpsopt.design.schema import read_design
from tpsopt.model.geometry import SMALL_ANGLE, _arc_ratios, finger_geometry
from tpsopt.model.tendon import moment_arm, path_length, tendon_path
from tpsopt.solvers.model_inputs import layout_of, parameters_of

FDP = PROBLEMS / "validation" / "prototype-fdp.yaml"
FDS = PROBLEMS / "validation" / "prototype-fds.yaml"
# The arc model against the FEM, up to 120 deg of FEM ROF (the tolerance).
ARC_FEM_TOL_DEG = 0.5


def _arc(path):
    return with_joint_model(load_design(path), "arc")


def test_the_arc_and_the_pin_agree_on_the_straight_finger():
    arc, pin = _arc(FDP), load_design(FDP)
    ga = finger_geometry(layout_of(arc), parameters_of(arc), np.zeros(3))
    gp = finger_geometry(layout_of(pin), parameters_of(pin), np.zeros(3))
    assert np.allclose(np.array(ga.joints), np.array(gp.joints), atol=1e-12)
    assert np.allclose(np.array(ga.pivots), np.array(gp.joints), atol=1e-12)
    assert np.allclose([f.origin for f in ga.frames], [f.origin for f in gp.frames], atol=1e-12)


@settings(max_examples=25, deadline=None)
@given(st.lists(st.floats(-0.5, 1.6), min_size=3, max_size=3))
def test_moment_arms_about_the_pivots_are_minus_dL_dtheta(theta):
    """For both joint models, the moment arm about each joint's instantaneous pivot equals
    -dL/dtheta_j of the tendon's path length (central differences, h = 1e-6 rad)."""
    for design in (load_design(FDP), _arc(FDP)):
        layout, params = layout_of(design), parameters_of(design)
        tendon = layout.tendons[0]
        x = np.array(theta)
        geometry = finger_geometry(layout, params, x)
        for j in range(3):
            arm = moment_arm(tendon_path(tendon, geometry), geometry.pivots[j], j)
            h = 1e-6
            up, down = x.copy(), x.copy()
            up[j] += h
            down[j] -= h
            lengths = [path_length(tendon_path(tendon, finger_geometry(layout, params, v))) for v in (up, down)]
            assert arm == pytest.approx(-(lengths[0] - lengths[1]) / (2 * h), abs=1e-6)


@pytest.mark.parametrize("theta", [0.0, 0.5 * SMALL_ANGLE, SMALL_ANGLE * (1 - 1e-9), SMALL_ANGLE * (1 + 1e-9),
                                   0.3, 1.5])
def test_the_arc_ratios_are_continuous_and_equal_on_both_backends(theta):
    """The Taylor branch below SMALL_ANGLE meets the exact one to 1e-12, and CasADi gives the
    same numbers as numpy."""
    t = np.longdouble(theta)  # the exact forms cancel near 0: 80-bit floats keep 1e-12 there
    exact = [float(v) for v in (np.sin(t) / t, (1 - np.cos(t)) / t, (t * np.cos(t) - np.sin(t)) / t**2,
                                (t * np.sin(t) - 1 + np.cos(t)) / t**2)] if theta else [1.0, 0.0, 0.0, 0.5]
    ours = [float(v) for v in _arc_ratios(theta)]
    assert ours == pytest.approx(exact, abs=1e-10)
    symbol = ca.SX.sym("t")
    fn = ca.Function("ratios", [symbol], list(_arc_ratios(symbol)))
    assert [float(v) for v in fn(theta)] == pytest.approx(ours, abs=1e-14)


@pytest.mark.parametrize("path", [FDP, FDS], ids=["FDP", "FDS"])
def test_the_arc_model_matches_the_fem_up_to_120_deg(path):
    """Within 0.5 deg of the FEM's ROF up to 120 deg of FEM ROF (measured: 0.08 deg FDP, 0.14 deg
    FDS), where the paper's pin model runs 8-9 deg ahead (shown side by side in results/validation)."""
    from tpsopt.solvers.fem import compare

    table, _ = compare(_arc(path), 1.6, 16, 20)
    part = table[table["fem_rof_deg"] <= 120]
    assert len(part) >= 8
    assert part["difference_rof_deg"].abs().max() < ARC_FEM_TOL_DEG
    pin, _ = compare(load_design(path), 1.6, 16, 20)
    assert pin[pin["fem_rof_deg"] <= 120]["difference_rof_deg"].max() > 5.0


def test_the_pin_model_stays_the_default_and_the_arc_flexes_less():
    pin, arc = load_design(FDP), _arc(FDP)
    assert pin.finger.joint_model == "pin"
    assert simulate(arc, tension_N=1.0).rof_at(1.0) < simulate(pin, tension_N=1.0).rof_at(1.0) - 5.0


def test_the_joint_model_is_read_checked_and_written_back(tmp_path):
    data = load_design(FDP).to_dict()
    data["finger"]["joint_model"] = "arc"
    design = read_design(data)
    assert design.finger.joint_model == "arc" and layout_of(design).joint_model == "arc"
    assert design.to_dict()["finger"]["joint_model"] == "arc"
    assert "joint_model" not in load_design(FDP).to_dict()["finger"]
    data["finger"]["joint_model"] = "hinge"
    with pytest.raises(ConfigError, match="finger.joint_model"):
        read_design(data)


def test_a_problem_with_arc_joints_solves():
    """The NLP builds on the same geometry (both backends): the orthosis with arc joints."""
    from tpsopt.design.problem import load_problem
    from tpsopt.optimize.multistart import solve

    problem = load_problem(PROBLEMS / "orthosis.yaml")
    problem = dataclasses.replace(problem, design=with_joint_model(problem.design, "arc"),
                                  starts={**problem.starts, "count": 2, "grid": False, "screen": 64})
    result = solve(problem)
    assert result.succeeded and result.best.design.finger.joint_model == "arc"
    assert result.summary["bowstringing_mm"] <= 9.0 + 1e-6


def test_export_of_arc_joints_says_it_writes_the_pin_equivalent():
    from tpsopt.output.mjcf import to_mjcf

    text, note = to_mjcf(_arc(FDP))
    assert "pin equivalent" in note and "pin equivalent" in text
    assert to_mjcf(load_design(FDP))[1] == ""


def test_a_flexure_design_round_trips_through_its_yaml(tmp_path):
    """``Design.to_yaml`` of a design with flexures (three equal strips) writes no YAML aliases,
    which tpsopt's loader refuses: the arc prototype reads back equal."""
    design = _arc(FDP)
    design.to_yaml(tmp_path / "d.yaml")
    assert "*id" not in (tmp_path / "d.yaml").read_text()
    assert load_design(tmp_path / "d.yaml") == design
