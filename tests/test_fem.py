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


def _cantilever(n=20, ea=EA):
    nodes = np.column_stack([np.linspace(0, L, n + 1), np.zeros(n + 1)])
    return BeamStructure(nodes, [(k, k + 1, ea, EI) for k in range(n)], [0, 1, 2]), n


# The elastica is inextensible: the strip's own E A (a 5 mm by 2.1 mm strip stretches 0.8% under
# these loads) would move the tip by 4e-3 L; 1e4 times stiffer axially leaves 4e-7 L.
INEXTENSIBLE = 1e4 * EA


def _tip_load(frame, n, dof):
    def external(load):
        f = ca.SX.zeros(3 * (n + 1))
        f[3 * n + dof] = load
        return f

    return frame.functions(external)


@pytest.mark.parametrize("rotation_deg", [10.0, 45.0, 90.0, 180.0, 360.0])
def test_pure_end_moment_gives_the_elastica(rotation_deg):
    """Tip rotation = M L / (E I), exact for the elastica (a circular arc of radius E I / M), to
    1e-6 relative, up to a full circle (2 pi: the tip back at the clamp); the tip lies on the arc."""
    frame, n = _cantilever()
    residual, tangent = _tip_load(frame, n, 2)
    moment = EI / L * math.radians(rotation_deg)
    states, _ = newton_loading(frame, residual, tangent, list(np.linspace(0, moment, 13)[1:]))
    u = states[-1][1]
    assert u[3 * n + 2] == pytest.approx(moment * L / EI, rel=1e-6)
    phi, radius = moment * L / EI, EI / moment
    x, y = L + u[3 * n], u[3 * n + 1]
    # the chord of each element is shorter than its arc: O((L/n)^2 / R^2) of the radius
    assert math.hypot(x - radius * math.sin(phi), y - radius * (1 - math.cos(phi))) < 2e-3 * L


def _shoot(load, k0, phi):
    """Integrate the elastica theta'' = -a cos(theta - phi) over s in [0, 1] (lengths over L, a =
    P L^2 / E I, the force perpendicular to the direction phi): (theta, theta', x, y) at s = 1."""
    from scipy.integrate import solve_ivp

    def f(s, z):
        return [z[1], -load * math.cos(z[0] - phi), math.cos(z[0]), math.sin(z[0])]

    return solve_ivp(f, (0.0, 1.0), [0.0, k0, 0.0, 0.0], rtol=1e-12, atol=1e-12).y[:, -1]


def elastica_tip(load: float, follower: bool = False) -> tuple[float, float]:
    """(u/L, v/L) of a cantilever's tip under P L^2 / E I = ``load`` at the tip, perpendicular to
    the undeformed axis (conservative) or to the tip's tangent (follower); by shooting on the
    root curvature (theta'(1) = 0), the follower's direction solved with it (theta(1) = phi), in
    continuation from no load."""
    from scipy.optimize import brentq, root

    if not follower:
        k0 = brentq(lambda k: _shoot(load, k, 0.0)[1], 0.0, load)
        _, _, x, y = _shoot(load, k0, 0.0)
        return 1 - x, y
    z = np.zeros(2)
    for a in np.linspace(0, load, 21)[1:]:
        def equations(v, a=a):
            end = _shoot(a, *v)
            return [end[1], end[0] - v[1]]

        z = root(equations, z + [1e-3, 0.0], tol=1e-13).x
    _, _, x, y = _shoot(load, *z)
    return 1 - x, y


def test_the_shooting_reference_reproduces_the_published_elastica():
    """Bisshopp and Drucker's tip deflections (as the issue lists them), from our own shooting."""
    published = {1: (0.0564, 0.3017), 2: (0.1606, 0.4935), 5: (0.3876, 0.7138), 10: (0.5550, 0.8106)}
    for load, (u, v) in published.items():
        assert elastica_tip(load) == pytest.approx((u, v), abs=6e-5)


def _tip_force(frame, n, follower):
    """A transverse tip force (+y), fixed in direction or following the tip's rotation."""
    def external(load):
        f = ca.SX.zeros(3 * (n + 1))
        th = frame.u[3 * n + 2] if follower else 0.0
        f[3 * n] = -load * ca.sin(th)
        f[3 * n + 1] = load * ca.cos(th)
        return f

    return frame.functions(external)


@pytest.mark.parametrize("follower, load", [(False, 1.0), (False, 2.0), (False, 5.0), (False, 10.0),
                                            (True, 1.0), (True, 2.0), (True, 5.0)])
def test_large_tip_loads_against_the_elastica(follower, load):
    """Tip deflections under P L^2 / E I up to 10 (conservative) and 5 (follower: the tip turns
    120 deg), 40 elements, against the shooting solution: within 2e-4 L (5e-4 L for the follower,
    whose curvature is higher; the discretisation error is second order, see below)."""
    frame, n = _cantilever(40, INEXTENSIBLE)
    residual, tangent = _tip_force(frame, n, follower)
    force = load * EI / L**2
    states, log = newton_loading(frame, residual, tangent, list(np.linspace(0, force, 21)[1:]))
    u = states[-1][1]
    want_u, want_v = elastica_tip(load, follower)
    tol = 5e-4 if follower else 2e-4
    assert -u[3 * n] / L == pytest.approx(want_u, abs=tol)
    assert u[3 * n + 1] / L == pytest.approx(want_v, abs=tol)
    assert not any(s["cut"] for s in log.steps)


def test_the_tip_deflection_converges_at_second_order_with_the_mesh():
    """Errors against the elastica at P L^2 / E I = 2 for 4, 8, 16 elements: each halving of the
    element length divides the error by 4 (observed order 2 +- 0.3)."""
    want_u, want_v = elastica_tip(2.0)
    errors = []
    for n in (4, 8, 16):
        frame, _ = _cantilever(n, INEXTENSIBLE)
        residual, tangent = _tip_force(frame, n, False)
        states, _ = newton_loading(frame, residual, tangent, list(np.linspace(0, 2.0 * EI / L**2, 11)[1:]))
        u = states[-1][1]
        errors.append(math.hypot(-u[3 * n] / L - want_u, u[3 * n + 1] / L - want_v))
    orders = [math.log2(a / b) for a, b in zip(errors[:-1], errors[1:], strict=True)]
    assert all(abs(order - 2.0) < 0.3 for order in orders), orders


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
    0.12-0.26. The flexures bend at nearly constant curvature (5-7% variation along each at 1 N),
    but a constant-curvature arc is not a pin: its bending centre moves toward the tendon, so the
    pin's kinematics (not the bending) are what make the error grow with flexion; 6% of ROF up to
    60 deg is the tolerance taken for "moderate flexion". Measured: 3.9% at 60 deg, 6.9% at 116
    deg (results/validation/).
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


def test_a_strip_width_band_changes_every_flexure_and_its_stiffness():
    """``flexure_width_mm`` (the ``--width-band`` of ``fem``): K = E I / L scales with the width."""
    design = load_design(PROTOTYPE)
    wider = design.with_values({"flexure_width_mm": 11.8})
    assert all(f.width_mm == 11.8 for f in wider.finger.flexures)
    ratio = np.array(wider.finger.stiffness_Nmm_per_deg) / np.array(design.finger.stiffness_Nmm_per_deg)
    assert ratio == pytest.approx(np.full(3, 11.8 / W))


def test_fem_cli_runs_the_width_band(tmp_path, capsys):
    out = tmp_path / "fem"
    assert main(["fem", str(PROTOTYPE), "--tension", "0.3", "--steps", "3", "--elements", "6",
                 "--width-band", "11.4:11.8", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "strip 11.4 mm wide" in text and "strip 11.8 mm wide" in text
    assert (out / "fem_vs_prbm_w11.4.csv").is_file() and (out / "fem_vs_prbm_w11.8.csv").is_file()
