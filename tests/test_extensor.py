"""External loads, the extensor and hyperextension stops (``tpsopt.model.loads``).

References: the equilibrium at 0 N in closed form (linear springs against a constant or elastic
extensor); the loads' joint moments from this file's own forward kinematics and from the virtual
work of the load over each joint's rotation (the Jacobian by central differences); the stops'
complementarity signs; a problem bounding the ROF left at 0 N.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from tests.conftest import PROBLEMS, free_a2_problem
from tpsopt import load_design, simulate
from tpsopt.design.errors import ConfigError
from tpsopt.design.schema import read_design
from tpsopt.model.geometry import finger_geometry
from tpsopt.model.loads import load_point
from tpsopt.model.statics import evaluate
from tpsopt.names import JOINTS
from tpsopt.solvers.model_inputs import layout_of, parameters_of

ROW10 = PROBLEMS / "paper" / "table2" / "row10.yaml"
BALANCE_NMM = 1e-9  # the loading's Newton tolerance is 1e-11 rad of K-scaled moment


def _design(**extra):
    data = yaml.safe_load(ROW10.read_text())
    data["tendons"] = {**data["tendons"], **extra.pop("tendons", {})}
    data.update(extra)
    return read_design(data)


LOADS = [{"phalanx": "middle", "at": "C", "force_N": [0.3, -0.4]},
         {"phalanx": "distal", "at": "D", "force_N": [-0.2, -0.5]}]


def _chain(theta, lengths):
    """Joint centres and axis angles of a pin-jointed chain: this file's own kinematics."""
    centres, angles, origin, angle = [], [], np.zeros(2), 0.0
    for j in range(3):
        angle -= theta[j]
        if j:
            origin = origin + lengths[j - 1] * np.array([math.cos(angles[-1]), math.sin(angles[-1])])
        centres.append(origin)
        angles.append(angle)
    return centres, angles


def test_the_loads_moments_and_the_balance_at_every_state_from_independent_kinematics():
    """At every recorded state of a loading with two external loads, the model's external joint
    moments equal -(P - Z_j) x F with P and Z_j from a pin chain written here, and every free
    joint balances tendon (tension x moment arm), load and spring moments to 1e-9 N mm."""
    design = _design(loads=LOADS)
    run = simulate(design, tension_N=8.0)
    assert run.failure is None
    k = np.array(design.finger.stiffness_Nmm_per_deg) * 180 / math.pi  # N mm / rad
    neutral = np.radians(design.finger.neutral_deg)
    for i in range(run.states.shape[1]):
        theta = run.states[:3, i]
        centres, angles = _chain(theta, design.finger.lengths_mm)
        expected = np.zeros(3)
        for load in design.loads:
            p = load.phalanx_index
            point = centres[p] + load.at_mm * np.array([math.cos(angles[p]), math.sin(angles[p])])
            for j in range(p + 1):
                r = point - centres[j]
                expected[j] -= r[0] * load.force_y_N - r[1] * load.force_x_N
        got = np.array([run.column(f"external_moment_{j}_Nmm")[i] for j in JOINTS])
        assert np.allclose(got, expected, atol=1e-12, rtol=1e-12)
        tendon = np.array([run.tensions_N[i] * run.column(f"moment_arm_FDP_{j}_mm")[i] for j in JOINTS])
        balance = tendon + expected - k * (theta - neutral)
        free = theta < np.radians(design.finger.limits_deg) - 1e-9
        assert np.abs(balance[free]).max(initial=0.0) <= BALANCE_NMM


@pytest.mark.parametrize("joint_model", ["pin", "arc"])
def test_a_load_does_the_virtual_work_of_its_joint_moments(joint_model):
    """The loads' joint moments are J^T F, J = dP/dtheta of each load point (central differences
    of the model's geometry, 1e-6 rad): with the arc joints too, whose pivots move."""
    finger = {"joint_model": joint_model}
    design = _design(loads=LOADS, finger=finger)
    layout, params = layout_of(design), parameters_of(design)
    theta = np.radians([35.0, 60.0, 40.0])
    moments = evaluate(layout, params, list(theta), 0.0, 0.0).external_moment_Nmm
    virtual = np.zeros(3)
    h = 1e-6
    for j in range(3):
        for sign in (1, -1):
            shifted = theta.copy()
            shifted[j] += sign * h
            geometry = finger_geometry(layout, params, list(shifted))
            for k, load in enumerate(design.loads):
                point = np.array(load_point(geometry, params, k, load.phalanx_index))
                virtual[j] += sign * point @ np.array([load.force_x_N, load.force_y_N]) / (2 * h)
    assert np.allclose(moments, virtual, atol=1e-6)


def test_an_extensor_at_rest_in_closed_form():
    """No pull: K_j (theta_j - theta0_j) = -(p + k r sum(theta)) r at every joint, a linear
    system solved here; the loading's first state matches it to 1e-12 rad. A constant-tension
    extensor (k = 0) opens each joint by p r / K_j."""
    for stiffness in (0.0, 0.2):
        extensor = {"insertion": {"phalanx": "distal"}, "preload_N": 0.8, "stiffness_N_per_mm": stiffness,
                    "moment_arm_mm": 3.5}
        design = _design(tendons={"extensor": extensor}, finger={"neutral_deg": [10.0, 20.0, 10.0]})
        k = np.array(design.finger.stiffness_Nmm_per_deg) * 180 / math.pi
        r, p = 3.5, 0.8
        a = np.diag(k) + stiffness * r * r * np.ones((3, 3))
        b = k * np.radians(design.finger.neutral_deg) - p * r
        rest = np.linalg.solve(a, b)
        run = simulate(design, tension_N=2.0)
        assert run.failure is None
        assert np.allclose(run.states[:3, 0], rest, atol=1e-12)
        assert run.summary["residual_flexion_deg"] == pytest.approx(np.degrees(rest.sum()), abs=1e-9)
        if stiffness == 0.0:
            assert np.allclose(rest, np.radians(design.finger.neutral_deg) - p * r / k, atol=1e-15)


def test_hyperextension_stops_hold_the_finger_with_the_right_sign():
    """A strong extensor on a finger with stops at 0 deg: at 0 N every joint rests on its stop,
    pushed against it (the stop's moment, -contact moment, >= 0); pulled, the joints leave the
    stops and the loading balances everywhere off them."""
    extensor = {"insertion": {"phalanx": "distal"}, "preload_N": 3.0, "moment_arm_mm": 3.0}
    design = _design(tendons={"extensor": extensor}, finger={"extension_limits_deg": [0.0, 0.0, 0.0]})
    run = simulate(design, tension_N=8.0)
    assert run.failure is None
    assert np.allclose(run.states[:3, 0], 0.0, atol=1e-12)
    assert all(run.column(f"contact_moment_{j}_Nmm")[0] < 0 for j in JOINTS)
    assert run.summary["residual_flexion_deg"] == pytest.approx(0.0, abs=1e-9)
    assert run.summary["rof_deg"]["8.0"] > 100.0 and run.summary["max_residual_Nmm"] <= BALANCE_NMM
    free = _design(tendons={"extensor": extensor})  # no stops: the finger hyperextends
    assert simulate(free, tension_N=8.0).summary["residual_flexion_deg"] < -10.0


def test_without_extras_the_model_has_no_extra_terms():
    """A design without an extensor, loads or stops has the paper's parameters and outputs only."""
    plain = layout_of(load_design(ROW10))
    assert plain.extensor is None and not plain.loads and not plain.extension_stops
    assert not any(n.startswith(("extensor", "loads", "extension_limit")) for n in plain.parameter_names())
    assert "residual_flexion_deg" not in simulate(load_design(ROW10)).summary


def test_design_files_give_an_extensor_loads_and_stops(tmp_path):
    """Read, written back by ``Design.to_yaml`` as given, refused with the key path otherwise."""
    extensor = {"insertion": {"phalanx": "middle"}, "preload_N": 1.0, "stiffness_N_per_mm": 0.1}
    design = _design(tendons={"extensor": extensor}, loads=LOADS, finger={"extension_limits_deg": [-10, 0, 0]})
    assert design.extensor.moment_arm_mm == design.finger.bone_width_mm / 2  # the dorsal surface
    assert design.loads[1].at_mm == pytest.approx(design.finger.lengths_mm[2] - 4.0)  # D, 4 mm offset
    design.to_yaml(tmp_path / "d.yaml")
    back = load_design(tmp_path / "d.yaml")
    assert (back.extensor, back.loads, back.finger.extension_limits_deg) == \
        (design.extensor, design.loads, design.finger.extension_limits_deg)
    refused = {
        r"^tendons.extensor.preload_N: ": {"tendons": {"extensor": {**extensor, "preload_N": -1}}},
        r"^tendons.extensor.insertion.phalanx: ": {"tendons": {"extensor": {"insertion": {"phalanx": "thumb"}}}},
        r"^tendons.extensor.insertion: is required": {"tendons": {"extensor": {"preload_N": 1}}},
        r"^loads\[0\].force_N: ": {"loads": [{"phalanx": "distal", "at": "C", "force_N": [1]}]},
        r"^loads\[0\].phalanx: ": {"loads": [{"phalanx": "palm", "at": "C", "force_N": [0, 1]}]},
        r"^loads: ": {"loads": {"phalanx": "distal"}},
        r"^finger.extension_limits_deg\[1\]: ": {"finger": {"extension_limits_deg": [0, 120, 0]}},
        r"^tendons: needs at least one tendon": {"tendons": {"extensor": extensor}, "replace": True},
    }
    base = yaml.safe_load(ROW10.read_text())
    for where, change in refused.items():
        data = dict(base)
        if change.pop("replace", False):
            data["tendons"] = change["tendons"]
        else:
            data.update({k: ({**base[k], **v} if k == "tendons" else v) for k, v in change.items()})
        with pytest.raises(ConfigError, match=where):
            read_design(data)


def test_a_problem_bounds_the_flexion_left_at_rest():
    """problems/extensor-return.yaml: the band's preload is free, the ROF at 0 N at most 10 deg
    (one more equilibrium of the program, at 0 N, with the stops' two-sided complementarity). The
    bound binds, the loading from zero verifies it, and the solved design released to 0 N opens
    to it; a problem bounding it without an extensor or loads is refused."""
    import dataclasses

    from tpsopt.design.problem import load_problem, read_problem
    from tpsopt.optimize.multistart import solve
    from tpsopt.solvers.release import release

    problem = load_problem(PROBLEMS / "extensor-return.yaml")
    problem = dataclasses.replace(problem, starts={**problem.starts, "count": 2, "grid": False, "screen": 128})
    result = solve(problem)
    assert result.succeeded and not result.warnings
    assert result.best.verified["residual_flexion_deg"] == pytest.approx(10.0, abs=1e-4)
    assert result.best.program["residual_flexion_deg"] == pytest.approx(10.0, abs=1e-4)
    back = release(result.best.result)
    assert back.failure is None and back.summary["residual_flexion_deg"] == pytest.approx(10.0, abs=1e-4)
    weaker = result.design.with_values({"extensor.preload_N": result.values["tendons.extensor.preload_N"] * 0.9})
    assert simulate(weaker).summary["residual_flexion_deg"] > 10.0  # the band is just strong enough
    data = free_a2_problem(constraints={"residual_flexion_deg_max": 5.0})
    with pytest.raises(ConfigError, match="^constraints.residual_flexion_deg_max: needs an extensor"):
        read_problem(data, name="p")


def test_the_export_says_what_it_leaves_out(tmp_path):
    from tpsopt.output.mjcf import to_mjcf

    extensor = {"insertion": {"phalanx": "distal"}, "preload_N": 1.0}
    _, note = to_mjcf(_design(tendons={"extensor": extensor}, loads=LOADS), 8.0)
    assert "the extensor and external loads are not exported to MJCF" in note
