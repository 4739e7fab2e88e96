"""tpsopt against MuJoCo's tendon model, an engine nobody here wrote.

- Moment arms: for random designs with stiff pulleys and random poses within the limits, MuJoCo's
  tendon Jacobian (dL/dq) equals minus tpsopt's moment arms to 1e-9 mm, and its tendon length
  equals tpsopt's path length to 1e-9 mm.
- Statics: a Newton solve on MuJoCo's own generalized forces (spring + tendon actuator at rest)
  finds tpsopt's joint angles to 1e-6 deg at the joints tpsopt leaves free, with tpsopt's locked
  joints held at their limits, where MuJoCo's net force pushes into the limit.
- Every shipped design file exports and loads.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.conftest import PROBLEMS
from tests.strategies import designs
from tests.test_cli import DESIGNS
from tpsopt import load_design, simulate
from tpsopt.design.schema import read_design
from tpsopt.model.geometry import finger_geometry
from tpsopt.model.tendon import moment_arm, path_length, tendon_path
from tpsopt.names import JOINTS
from tpsopt.output.mjcf import to_mjcf
from tpsopt.solvers.model_inputs import layout_of, parameters_of

mujoco = pytest.importorskip("mujoco")

ARM_TOL_MM = 1e-9
ANGLE_TOL_DEG = 1e-6


def _model(design):
    text, _ = to_mjcf(design)
    model = mujoco.MjModel.from_xml_string(text)
    return model, mujoco.MjData(model)


def tendon_jacobian(model, data) -> np.ndarray:
    """data.ten_J as a dense (ntendon x nv) array; MuJoCo 4 stores it sparse (rowadr/rownnz/colind)."""
    j = np.asarray(data.ten_J)
    if j.size == model.ntendon * model.nv and j.ndim == 2:
        return j
    dense = np.zeros((model.ntendon, model.nv))
    for t in range(model.ntendon):
        start, count = model.ten_J_rowadr[t], model.ten_J_rownnz[t]
        dense[t, model.ten_J_colind[start:start + count]] = j[start:start + count]
    return dense


@settings(max_examples=30, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(designs(kinds=("annular",)), st.lists(st.floats(0.0, 1.0), min_size=3, max_size=3))
def test_moment_arms_and_lengths_match_mujoco(data, fractions):
    design = read_design(data)
    layout = layout_of(design)
    theta = np.array([u * math.radians(lim) for u, lim in zip(fractions, design.finger.limits_deg, strict=True)])
    model, mj = _model(design)
    mj.qpos[:] = theta
    mujoco.mj_forward(model, mj)
    jac = tendon_jacobian(model, mj)
    geometry = finger_geometry(layout, parameters_of(design), theta)
    for k, t in enumerate(layout.tendons):
        path = tendon_path(t, geometry)
        assert mj.ten_length[k] * 1e3 == pytest.approx(path_length(path), abs=ARM_TOL_MM)
        for j in range(3):
            ours = moment_arm(path, geometry.joints[j], j) if layout.spans(t, j) else 0.0
            assert -jac[k, j] * 1e3 == pytest.approx(ours, abs=ARM_TOL_MM)


def _net_force(model, data, q):
    data.qpos[:] = q
    data.qvel[:] = 0
    mujoco.mj_forward(model, data)
    return np.asarray(data.qfrc_passive + data.qfrc_actuator, dtype=float).copy()


def mujoco_equilibrium(model, data, q0, free, tensions):
    """Damped Newton on MuJoCo's generalized forces at rest over the free joints (FD Jacobian, test-side)."""
    data.ctrl[:] = [-t for t in tensions]
    q = np.array(q0, dtype=float)
    for _ in range(50):
        f = _net_force(model, data, q)[free]
        if np.abs(f).max() < 1e-14:
            break
        jac = np.zeros((len(free), len(free)))
        for c, j in enumerate(free):
            dq = np.zeros(3)
            dq[j] = 1e-7
            jac[:, c] = (_net_force(model, data, q + dq)[free] - _net_force(model, data, q - dq)[free]) / 2e-7
        step, size = np.linalg.solve(jac, f), 1.0
        while size > 1e-4:  # backtracking on |f|: the full step can overshoot from the straight finger
            trial = q.copy()
            trial[free] -= size * step
            if np.linalg.norm(_net_force(model, data, trial)[free]) < np.linalg.norm(f):
                break
            size /= 2
        q = trial
    return q, _net_force(model, data, q)


@pytest.mark.parametrize("name", ["row10.yaml", "row19.yaml", "row26.yaml", "row17.yaml"])
@pytest.mark.parametrize("tension", [2.0, 3.5, 8.0])
def test_static_equilibrium_matches_mujoco(name, tension):
    design = load_design(PROBLEMS / "paper" / "table2" / name)
    summary = simulate(design, tension_N=tension).summary
    theta = np.radians([summary["theta_deg"][j] for j in JOINTS])
    locked = [j for j, joint in enumerate(JOINTS) if theta[j] >= math.radians(design.finger.limits_deg[j]) - 1e-9]
    free = [j for j in range(3) if j not in locked]
    model, mj = _model(design)
    tensions = [summary["tensions_N"][t.name] for t in layout_of(design).tendons]
    start = theta.copy()
    start[free] = 0.0
    start[locked] = np.radians([design.finger.limits_deg[j] for j in locked])
    q, force = mujoco_equilibrium(model, mj, start, free, tensions)
    np.testing.assert_allclose(np.degrees(q[free]), np.degrees(theta[free]), atol=ANGLE_TOL_DEG, rtol=0)
    for j in locked:
        assert force[j] > 0  # MuJoCo's springs and tendon push the locked joint into its limit


@pytest.mark.slow
def test_damped_settling_sits_at_the_same_limits():
    """MuJoCo's own dynamics, damped, settle where tpsopt's loading ends (C-C-C, 8 N: PIP and DIP locked).

    Its joint limits are soft; with the exported solref/solimp the locked joints sit within 1e-3 deg
    of their limits, and the free MCP settles within 1e-3 deg of tpsopt's angle after 10 s."""
    design = load_design(PROBLEMS / "paper" / "table2" / "row10.yaml")
    summary = simulate(design).summary
    model, mj = _model(design)
    ramp = int(5.0 / model.opt.timestep)
    for step in range(2 * ramp):
        mj.ctrl[:] = [-8.0 * min(1.0, step / ramp)]
        mujoco.mj_step(model, mj)
    settled = np.degrees(mj.qpos)
    for j, joint in enumerate(JOINTS):
        assert settled[j] == pytest.approx(summary["theta_deg"][joint], abs=1e-3)


@pytest.mark.parametrize("path", DESIGNS, ids=[str(p.relative_to(PROBLEMS)) for p in DESIGNS])
def test_every_shipped_design_exports_and_loads(path, tmp_path):
    from tpsopt.cli import main

    out = tmp_path / "finger.xml"
    assert main(["export", str(path), "--mjcf", str(out)]) == 0
    model = mujoco.MjModel.from_xml_path(str(out))
    design = load_design(path)
    assert model.nq == 3 and model.ntendon == len(design.tendons) and model.nu == len(design.tendons)
    assert model.nsite == 1 + 2 * len(design.pulleys) + len(design.tendons)


def _static_with_contacts(model, data, q0, tension, settle_s=4.0):
    """MuJoCo's static equilibrium with its soft contacts: its own damped dynamics from ``q0`` at
    constant tension for ``settle_s`` (which contacts close is MuJoCo's to find), then Newton
    (test-side central differences) on the actuator's generalized force less MuJoCo's inverse
    dynamics at rest (qacc = 0)."""
    data.qpos[:], data.qvel[:], data.ctrl[:] = q0, 0.0, [-tension]
    for _ in range(int(settle_s / model.opt.timestep)):
        mujoco.mj_step(model, data)

    def net(q):
        data.qpos[:], data.qvel[:], data.ctrl[:] = q, 0.0, [-tension]
        mujoco.mj_forward(model, data)
        actuator = data.qfrc_actuator.copy()
        data.qacc[:] = 0.0
        mujoco.mj_inverse(model, data)
        return actuator - data.qfrc_inverse

    q = data.qpos.copy()
    for _ in range(100):
        f = net(q)
        if np.abs(f).max() < 1e-12:
            break
        jac = np.column_stack([(net(q + dq) - net(q - dq)) / 2e-8 for dq in np.eye(model.nq) * 1e-8])
        step, size = np.linalg.solve(jac, f), 1.0
        while size > 1e-6 and not np.linalg.norm(net(q - size * step)) < np.linalg.norm(f):
            size /= 2
        q = q - size * step
    pushes = np.zeros(model.nbody - 1)  # per phalanx, in the order of the bodies (a hand's fingers in turn)
    for i in range(data.ncon):
        contact, frame = data.contact[i], np.zeros(6)
        mujoco.mj_contactForce(model, data, i, frame)
        body = model.geom_bodyid[contact.geom1 if model.geom_bodyid[contact.geom1] else contact.geom2]
        pushes[body - 1] += frame[0]
    return q, pushes, np.abs(net(q)).max()


@pytest.mark.parametrize(("tension", "pad_mm"), [(5.0, None), (8.0, None), (8.0, 5.0)])
def test_contact_forces_and_posture_match_mujoco(tension, pad_mm):
    """A 40 mm cylinder grasped by C-C (tests/test_contact.py; at 5 N middle and distal touch, at
    8 N all three): exported with the object as a geom and a frictionless contact pair per
    phalanx, MuJoCo's static equilibrium (its contacts soft, 3e5 N/m) sits within 0.5 deg of
    tpsopt's posture and its normal forces within 2% of tpsopt's for every phalanx that pushes
    more than 0.1 N (none where tpsopt has none). Measured: 0.004 deg and 0.2% at most; at 1e5
    N/m 0.02 deg and 8% (three contacts share the load by their stiffness); at 1e6 N/m the
    exported time step no longer settles."""
    from tests.test_contact import _design

    design = _design(**({"finger": {"pad_radius_mm": pad_mm}} if pad_mm else {}))  # a fuller fingertip pad too
    summary = simulate(design, tension_N=tension).summary
    theta = np.radians([summary["theta_deg"][j] for j in JOINTS])
    model, mj = _model(design)
    q, pushes, residual = _static_with_contacts(model, mj, theta, tension)
    assert residual < 1e-10
    np.testing.assert_allclose(np.degrees(q), np.degrees(theta), atol=0.5, rtol=0)
    assert_pushes_match([c["force_N"] for c in summary["contacts"].values()], pushes)


def assert_pushes_match(ours, theirs_all) -> None:
    """tpsopt's pushes per phalanx against MuJoCo's: at least two above 0.1 N, each of those within
    2% of MuJoCo's, and MuJoCo's below 0.02 N where tpsopt has none."""
    ours = np.asarray(ours)
    assert (ours > 0.1).sum() >= 2
    for mine, theirs in zip(ours, theirs_all, strict=True):
        if mine > 0.1:
            assert theirs == pytest.approx(mine, rel=0.02)
        else:
            assert theirs < 0.02


ACTUATED = {"actuator": {"tension_N_max": 10.0, "stroke_mm_max": 40.0, "stiffness_N_per_mm": 20.0}}


def _row10(extra=None):
    import yaml

    data = yaml.safe_load((Path(__file__).resolve().parents[1] / "problems" / "paper" / "table2" /
                           "row10.yaml").read_text())
    return read_design({**data, **(extra or {})})


def test_tendon_length_changes_match_mujoco():
    """MuJoCo's ten_length at the loading's recorded joint angles, less its length at the unloaded
    state, is tpsopt's excursion to 1e-9 mm (the changes an actuator sees, not only the lengths)."""
    from tpsopt import simulate

    design = _row10()
    result = simulate(design)
    model, mj = _model(design)
    lengths = []
    for k in range(result.states.shape[1]):
        mj.qpos[:] = result.states[:3, k]
        mujoco.mj_kinematics(model, mj)
        mujoco.mj_tendon(model, mj)
        lengths.append(mj.ten_length[0] * 1e3)
    excursion = lengths[0] - np.array(lengths)
    assert np.abs(excursion - result.column("excursion_FDP_mm")).max() < ARM_TOL_MM
    assert excursion.max() > 30.0


def test_the_actuators_cable_stiffness_and_limits_in_mujoco():
    """A compliant cable exports as a position actuator of its stiffness: at a loading state, with
    the control the unloaded length less tpsopt's stroke, MuJoCo's actuator force is the tension
    (1e-9 N); its force and stroke limits are the actuator's."""
    from tpsopt import simulate

    design = _row10(ACTUATED)
    result = simulate(design)
    model, mj = _model(design)
    k = result.index_at(8.0)
    mj.qpos[:] = result.states[:3, k]
    length0 = result.column("path_length_FDP_mm")[0]
    mj.ctrl[0] = (length0 - result.column("stroke_mm")[k]) * 1e-3
    mujoco.mj_forward(model, mj)
    assert -mj.actuator_force[0] == pytest.approx(8.0, abs=1e-9)
    assert model.actuator_forcerange[0].tolist() == [-10.0, 0.0]
    assert model.actuator_ctrlrange[0][0] * 1e3 == pytest.approx(length0 - 40.0, abs=1e-9)
    rigid = _row10({"actuator": {"tension_N_max": 10.0, "stroke_mm_max": 40.0}})
    model, _ = _model(rigid)
    assert model.actuator_ctrlrange[0].tolist() == [-10.0, 0.0]
    assert model.tendon_range[0][0] * 1e3 == pytest.approx(length0 - 40.0, abs=1e-9)  # the stroke: a least length
