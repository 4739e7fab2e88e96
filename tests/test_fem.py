"""The nonlinear FEM (co-rotational beams) on exact solutions, its tangent, its mesh, and against the PRBM."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pandas as pd
import pytest

from tests.conftest import PROBLEMS
from tpsopt import load_design
from tpsopt.cli import main
from tpsopt.names import JOINTS
from tpsopt.solvers.fem import BeamStructure, compare, fem_loading, finger_mesh, newton_loading, tendon_length

PROTOTYPE = PROBLEMS / "validation" / "prototype-fdp.yaml"
E, W, T, L = 9.0, 11.6, 2.1, 5.0  # the prototype's neoprene strip: MPa, mm
EI, EA = E * W * T**3 / 12, E * W * T


def _cantilever(n=20):
    nodes = np.column_stack([np.linspace(0, L, n + 1), np.zeros(n + 1)])
    return BeamStructure(nodes, [(k, k + 1, EA, EI) for k in range(n)], [0, 1, 2]), n


def _tip_load(frame, n, dof):
    def external(load):
        f = ca.SX.zeros(3 * (n + 1))
        f[3 * n + dof] = load
        return f

    return frame.functions(external)


@pytest.mark.parametrize("rotation_deg", [10.0, 45.0, 90.0])
def test_pure_end_moment_gives_the_elastica(rotation_deg):
    """Tip rotation = M L / (E I), exact for the elastica (a circular arc), to 1e-6 relative."""
    frame, n = _cantilever()
    residual, tangent = _tip_load(frame, n, 2)
    moment = EI / L * math.radians(rotation_deg)
    states, _ = newton_loading(frame, residual, tangent, list(np.linspace(0, moment, 6)[1:]))
    tip = states[-1][1][3 * n + 2]
    assert tip == pytest.approx(moment * L / EI, rel=1e-6)


def test_small_transverse_tip_load_matches_linear_beam_theory():
    frame, n = _cantilever()
    residual, tangent = _tip_load(frame, n, 1)
    force = 1e-5 * 3 * EI / L**3  # a tip deflection of 1e-5 mm: geometric nonlinearity is O(1e-12)
    states, _ = newton_loading(frame, residual, tangent, [force])
    u = states[-1][1]
    assert u[3 * n + 1] == pytest.approx(force * L**3 / (3 * EI), rel=1e-6)
    assert u[3 * n + 2] == pytest.approx(force * L**2 / (2 * EI), rel=1e-6)


def test_flexure_stiffness_of_the_prototype_strip():
    """K = E I / L: 0.281 N mm/deg for the paper's neoprene strip, which states about 0.27."""
    design = load_design(PROTOTYPE)
    assert design.finger.stiffness_Nmm_per_deg == pytest.approx((0.2812,) * 3, abs=5e-4)


def test_tangent_matches_finite_differences_of_the_residual():
    """The tangent, follower-load term included, against central differences at random states."""
    design = load_design(PROTOTYPE)
    mesh = finger_mesh(design, 6)
    frame = mesh.frame

    def external(load):
        return -ca.gradient(load * tendon_length(mesh, "FDP", frame.u), frame.u)

    residual, tangent = frame.functions(external)
    rng = np.random.default_rng(7)
    free = frame.free
    for _ in range(3):
        u = np.zeros(3 * len(frame.nodes))
        u[free] = rng.normal(scale=0.05, size=len(free))
        u[free[2::3]] = rng.uniform(-1.0, 0.2, size=len(free[2::3]))  # large rotations
        k = np.asarray(ca.DM(tangent(u, 1.5)).full())
        fd = np.zeros_like(k)
        for c, d in enumerate(free):
            h = 1e-6
            up, down = u.copy(), u.copy()
            up[d] += h
            down[d] -= h
            fd[:, c] = (np.asarray(residual(up, 1.5)).ravel() - np.asarray(residual(down, 1.5)).ravel()) / (2 * h)
        scale = np.abs(k).max()
        assert np.abs(k - fd).max() < 1e-6 * scale
        # the follower term is there: the load changes the tangent
        assert np.abs(k - np.asarray(ca.DM(tangent(u, 0.0)).full())).max() > 1e-3


@pytest.mark.slow
def test_mesh_convergence():
    """ROF at 1 N changes by less than 0.5 deg from 20 to 40 elements per flexure."""
    design = load_design(PROTOTYPE)
    rofs = [fem_loading(design, 1.0, 10, n).curve["rof_deg"].iloc[-1] for n in (20, 40)]
    assert abs(rofs[0] - rofs[1]) < 0.5


def test_fem_and_prbm_agree_at_moderate_flexion():
    """Short flexures (5 mm on 19.5-42 mm phalanges): PRBM and FEM ROF within 6% up to 60 deg.

    The paper's 1R PRBM is the small-length flexural pivot model (Howell and Midha, 1994): a pin at
    the flexure's centre with K = E I / L, exact for a pure end moment (the elastica test above),
    and assumed valid while the flexure is short against the links it joins. Here the ratio is
    0.12-0.26 and the tendon also pushes each flexure sideways, which bends it off the pivot, so
    the error grows with flexion; 6% of ROF up to 60 deg is the tolerance taken for "moderate
    flexion". Measured: 3.9% at 60 deg, 6.9% at 116 deg (results/validation/).
    """
    table, fem = compare(load_design(PROTOTYPE), 0.6, 6, 20)
    moderate = table[(table["fem_rof_deg"] > 5) & (table["fem_rof_deg"] <= 61)]
    assert len(moderate) >= 4
    relative = np.abs(moderate["difference_rof_deg"]) / moderate["fem_rof_deg"]
    assert relative.max() < 0.06
    assert (moderate["difference_rof_deg"] > 0).all()  # the rigid-body pivots flex more
    assert max(s["residual"] for s in fem.log.steps if not s["cut"]) < 1e-7


def test_fem_stops_at_the_first_joint_limit():
    design = load_design(PROTOTYPE)
    result = fem_loading(design, 2.6, 13, 10)
    assert "reaches its limit" in result.stopped
    last = result.curve.iloc[-1]
    limits = dict(zip(JOINTS, design.finger.limits_deg, strict=True))
    assert max(last[f"theta_{j}_deg"] - limits[j] for j in limits) == pytest.approx(0.0, abs=1e-4)


def test_fem_cli(tmp_path, capsys):
    out = tmp_path / "fem"
    assert main(["fem", str(PROTOTYPE), "--tension", "0.5", "--steps", "5", "--elements", "8", "--out", str(out)]) == 0
    assert "largest PRBM - FEM difference" in capsys.readouterr().out
    assert (out / "fem_vs_prbm.csv").stat().st_size > 0 and (out / "fem_vs_prbm.png").stat().st_size > 0
    log = pd.read_csv(out / "fem_newton.csv")
    assert list(log.columns) == ["load", "iterations", "residual", "cut"] and len(log) >= 5
    assert main(["fem", str(PROBLEMS / "paper" / "table2" / "row10.yaml")]) == 2
    assert "finger.flexures: the FEM needs flexure-defined joints" in capsys.readouterr().err


def test_simulate_prints_the_flexure_stiffness(capsys):
    assert main(["simulate", str(PROTOTYPE)]) == 0
    assert "MCP 0.281  PIP 0.281  DIP 0.281 N mm/deg, from the flexures: K = E I / L" in capsys.readouterr().out


@pytest.mark.parametrize("angle_deg", [-250.0, -100.0, 30.0, 179.0, 200.0])
def test_rigid_rotation_of_an_element_costs_no_force(angle_deg):
    """Co-rotational invariance, on numbers (the same function builds the symbolic FEM): turning
    an element rigidly, by more than 180 deg too, leaves its nodal forces zero."""
    from tpsopt.solvers.fem import element_forces

    a = math.radians(angle_deg)
    chord0 = np.array([0.25, 0.0])
    xj = (0.25 * math.cos(a), 0.25 * math.sin(a))
    forces = element_forces(chord0, (0.0, 0.0), xj, a, a, EA, EI)
    assert np.abs(forces).max() < 1e-9
    bent = element_forces(chord0, (0.0, 0.0), xj, a + 0.01, a - 0.01, EA, EI)
    assert abs(bent[2]) == pytest.approx(2 * EI / 0.25 * 0.01, rel=1e-9)  # M1 = 2EI/L (2 t1 + t2)
