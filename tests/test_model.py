"""The model's geometry and flexible pulleys against hand calculations."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from tests.conftest import PROBLEMS, fdp_design
from tpsopt import load_design, simulate
from tpsopt.design.schema import read_design
from tpsopt.model import backend as bk
from tpsopt.model.geometry import finger_geometry
from tpsopt.model.outputs import pulley_angles
from tpsopt.model.tendon import moment_arm, tendon_path
from tpsopt.names import JOINTS
from tpsopt.solvers.model_inputs import layout_of, parameters_of


def _geometry(design, theta_deg, flexible=()):
    layout = layout_of(design)
    state = np.array([*np.radians(theta_deg), *flexible], dtype=float)
    return layout, finger_geometry(layout, parameters_of(design), state)


def test_straight_finger_moment_arms_by_hand():
    """C-C-C straight: MCP's arm is the distance from the origin to the line G -> A2's Q corner."""
    layout, g = _geometry(read_design(fdp_design()), [0, 0, 0])
    path = tendon_path(layout.tendons[0], g)
    ground, q_a2 = np.array([-7.5, -5.0]), np.array([21.0 - 0.5, -(3.5 + 0.5)])
    d = q_a2 - ground
    expected = abs(d[0] * ground[1] - d[1] * ground[0]) / np.hypot(*d)
    assert moment_arm(path, g.joints[0], 0) == pytest.approx(expected, abs=1e-12)
    # PIP and DIP: the tendon runs parallel to the bone at b + h = 4 mm
    assert moment_arm(path, g.joints[1], 1) == pytest.approx(4.0, abs=1e-12)
    assert moment_arm(path, g.joints[2], 2) == pytest.approx(4.0, abs=1e-12)


def test_joint_centres_and_flexion_direction():
    layout, g = _geometry(read_design(fdp_design()), [90, 0, 0])
    # flexion turns the finger toward the palm (-y): PIP goes to (0, -42)
    assert g.joints[1][0] == pytest.approx(0.0, abs=1e-12)
    assert g.joints[1][1] == pytest.approx(-42.0)
    assert g.joints[2][1] == pytest.approx(-69.0)


@pytest.fixture(scope="module")
def row4():
    design = load_design(PROBLEMS / "paper" / "table2" / "row04.yaml")
    return design, simulate(design, at=[0.2, 8.0])


def _state_at(result, tension):
    row = result.curve[(result.curve["event"] == "at") & np.isclose(result.curve["tension_N"], tension)].iloc[0]
    theta = [row[f"theta_{j}_deg"] for j in JOINTS]
    flex = []
    for p in result.design.pulleys:
        if p.flexible:
            flex += [row[f"reach_{p.name}_mm"] / p.height_mm, math.radians(row[f"tilt_{p.name}_deg"])]
    return row, theta, flex


def test_taut_flexible_pulley_bisects_its_tendon(row4):
    """At 8 N C1 and C3 are taut: phi1 = phi2 (the paper's Delta phi = 0) and the reach is h."""
    design, result = row4
    row, theta, flex = _state_at(result, 8.0)
    layout, g = _geometry(design, theta, flex)
    path = tendon_path(layout.tendons[0], g)
    for i in layout.flexible:
        name = layout.pulleys[i].name
        assert row[f"taut_{name}"] == 1.0
        assert row[f"reach_{name}_mm"] == pytest.approx(design.pulleys[i].height_mm, abs=1e-12)
        phi1, phi2 = pulley_angles(path, i, g.pulleys[i].direction)
        assert phi1 == pytest.approx(phi2, abs=1e-9)


def test_slack_flexible_pulley_lies_on_the_straight_tendon(row4):
    """At 0.2 N C1 is slack: its corners lie on the line from A2's S to A4's Q, within its height."""
    design, result = row4
    row, theta, flex = _state_at(result, 0.2)
    layout, g = _geometry(design, theta, flex)
    c1 = next(i for i in layout.flexible if layout.pulleys[i].name == "C1")
    assert row["taut_C1"] == 0.0 and row["reach_C1_mm"] < design.pulleys[c1].height_mm
    a2, a4 = g.pulleys[c1 - 1], g.pulleys[c1 + 1]
    line = bk.unit(bk.sub(a4.q, a2.s))
    for corner in (g.pulleys[c1].q, g.pulleys[c1].s):
        assert abs(bk.cross(line, bk.sub(corner, a2.s))) < 1e-9


@pytest.mark.slow
def test_compiled_loading_step_gives_the_same_curve(tmp_path):
    """TPSOPT_JIT=1 compiles the loading step with the C compiler; the curve must not change (1e-10)."""
    design = PROBLEMS / "paper" / "table2" / "row04.yaml"
    curves = {}
    for jit in ("0", "1"):
        out = tmp_path / jit
        subprocess.run([sys.executable, "-m", "tpsopt", "simulate", str(design), "--out", str(out)], check=True,
                       env={**os.environ, "TPSOPT_JIT": jit}, capture_output=True)
        curves[jit] = pd.read_csv(out / "curve.csv")
    plain, compiled = curves["0"], curves["1"]
    numeric = [c for c in plain if plain[c].dtype.kind == "f"]
    np.testing.assert_allclose(compiled[numeric].to_numpy(), plain[numeric].to_numpy(), rtol=1e-10, atol=1e-10)


def test_pulleys_that_meet_across_a_joint_lock_it():
    """tests/data/pulleys-that-meet.yaml: P1 (end of the proximal phalanx) and M0 (start of the
    middle one) meet across the PIP near 8.4 N. The PIP locks there, like at a limit, at the angle
    reached (below its 100 deg limit); the tendon between the two stays at most CONTACT_MM long and
    does not collapse (P1's loop still tilts a little as the MCP flexes: 0.0928 to 0.0926 mm), and
    the loading reaches its final tension."""
    from tests.conftest import DATA
    from tpsopt.solvers.loading import CONTACT_MM

    result = simulate(load_design(DATA / "pulleys-that-meet.yaml"))
    s = result.summary
    assert s["converged"] and s["rof_deg"]
    contact = s["pulley_contacts"]["PIP"]
    assert contact["pulleys"] == ["P1", "M0"] and 8.3 < contact["tension_N"] < 8.6
    assert s["lock_tension_N"]["PIP"] == pytest.approx(contact["tension_N"], abs=1e-12)
    pip = result.column("theta_PIP_deg")
    after = result.tensions_N >= contact["tension_N"]
    np.testing.assert_allclose(pip[after], contact["theta_deg"], atol=1e-9)
    assert contact["theta_deg"] < 100.0
    gap = result.column("pulley_gap_PIP_mm")
    assert gap[after].max() <= CONTACT_MM and gap[after].min() > 0.9 * gap[after].max()
    assert s["max_residual_Nmm"] < 1e-9
