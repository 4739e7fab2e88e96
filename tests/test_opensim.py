"""OpenSim against tpsopt: the exported model (``export --osim``) opened by OpenSim's own Python
API, in a process of its own (``tpsopt/output/opensim_worker.py``: the opensim wheel bundles a
CasADi that clashes with tpsopt's in one process).

References and tolerances:
- OpenSim's ``GeometryPath.getLength`` equals tpsopt's path length to 1e-9 mm, and
  ``computeMomentArm`` tpsopt's moment arm to 1e-5 mm (the issue's floor for OpenSim's moment-arm
  solver; observed: 4e-13 mm, and lengths 3e-14 mm, since OpenSim 4 computes moment arms from
  generalized forces, not by finite differences), on random stiff-pulley designs and poses;
- at tpsopt's equilibrium for a tension, the generalized forces OpenSim computes (actuator with
  control = tension, flexure springs, limit forces) sum to zero within 1e-6 N mm at free joints,
  and the actuator's alone equal tension x tpsopt's moment arm within 1e-6 N mm;
- a damped forward simulation from the straight finger with the actuator held at the tension
  settles within 0.1 deg of tpsopt's equilibrium (the stiff limit forces let locked joints pass
  their limits by hundredths of a degree);
- the model loads without a warning in OpenSim's log.
"""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest

from tests.conftest import PROBLEMS
from tests.random_designs import random_designs
from tpsopt import load_design, simulate
from tpsopt.cli import main
from tpsopt.model.geometry import finger_geometry
from tpsopt.model.tendon import moment_arm, path_length, tendon_path
from tpsopt.names import JOINTS
from tpsopt.output.osim import run_opensim, to_osim
from tpsopt.solvers.model_inputs import layout_of, parameters_of

pytestmark = pytest.mark.skipif(importlib.util.find_spec("opensim") is None,
                                reason="the opensim package (test extra) is not installed")
LENGTH_TOL_MM = 1e-9
MOMENT_ARM_TOL_MM = 1e-5
BALANCE_TOL_NMM = 1e-6
SETTLE_TOL_DEG = 0.1
SETTLE_SECONDS = 1.0  # the exported flexures' damping (1e-3 N m s/rad) leaves the MCP underdamped
STIFF_DESIGNS = random_designs(6, seed=7, kinds=("annular",))


def _export(design, tmp_path, tension=None):
    path = tmp_path / "model.osim"
    text, note = to_osim(design, tension)
    path.write_text(text)
    return path, note


def _tpsopt_path(design, theta_deg):
    layout = layout_of(design)
    x = np.zeros(layout.state_size)
    x[:3] = np.radians(theta_deg)
    geometry = finger_geometry(layout, parameters_of(design), x)
    out = {}
    for t in layout.tendons:
        path = tendon_path(t, geometry)
        arms = [float(moment_arm(path, geometry.joints[j], j)) if layout.spans(t, j) else 0.0 for j in range(3)]
        out[t.name] = (float(path_length(path)), arms)
    return out


@pytest.mark.slow
@pytest.mark.parametrize("k", range(len(STIFF_DESIGNS)))
def test_lengths_and_moment_arms(tmp_path, k):
    design = STIFF_DESIGNS[k]
    rng = np.random.default_rng(k)
    poses = [[float(rng.uniform(-20, lim)) for lim in design.finger.limits_deg] for _ in range(8)]
    model, _ = _export(design, tmp_path)
    answer = run_opensim({"model": str(model), "poses_deg": poses})
    assert "[warning]" not in answer["log"] and "[error]" not in answer["log"]
    for p, pose in enumerate(poses):
        for name, (length, arms) in _tpsopt_path(design, pose).items():
            osim = answer["paths"][name]
            assert osim["length_m"][p] * 1e3 == pytest.approx(length, abs=LENGTH_TOL_MM)
            np.testing.assert_allclose(np.array(osim["moment_arm_m"][p]) * 1e3, arms, atol=MOMENT_ARM_TOL_MM)


def _equilibrium_request(design, model, tension):
    result = simulate(design, tension_N=tension)
    s = result.summary
    theta = [s["theta_deg"][j] for j in JOINTS]
    return result, {"model": str(model), "equilibrium": {"theta_deg": theta, "controls": s["tensions_N"]},
                    "settle": {"controls": s["tensions_N"], "seconds": SETTLE_SECONDS}}


@pytest.mark.slow
@pytest.mark.parametrize("path", [PROBLEMS / "paper" / "table2" / "row10.yaml",
                                  PROBLEMS / "paper" / "table2" / "row04.yaml", "random 0", "random 3"])
def test_statics_and_settling_match_tpsopt(tmp_path, path):
    """Row 10 (C-C-C, stiff pulleys), row 4 (flexible pulleys, exported where they sit at the
    tension) and random stiff designs (some with both tendons), each at a tension below full
    flexion so that at least one joint is free."""
    design = STIFF_DESIGNS[int(path.split()[1])] if isinstance(path, str) else load_design(path)
    tension = 0.5 * min([v for v in simulate(design).summary["lock_tension_N"].values()] or [design.loading.tension_N])
    model, _ = _export(design, tmp_path, tension)
    result, request = _equilibrium_request(design, model, tension)
    answer = run_opensim(request)
    s = result.summary
    free = [j for j, joint in enumerate(JOINTS) if s["theta_deg"][joint] < design.finger.limits_deg[j] - 1e-6]
    assert free
    total = np.array(answer["generalized_force_Nm"]) * 1e3
    assert np.abs(total[free]).max() < BALANCE_TOL_NMM
    row = result.outputs_at(tension)  # moment arms at the equilibrium, flexible pulleys where they sit
    actuator = sum(np.array([row.get(f"moment_arm_{name}_{j}_mm", 0.0) for j in JOINTS]) * t
                   for name, t in s["tensions_N"].items())
    np.testing.assert_allclose(np.array(answer["actuator_generalized_force_Nm"]) * 1e3, actuator,
                               atol=BALANCE_TOL_NMM)
    np.testing.assert_allclose(answer["settled_deg"], [s["theta_deg"][j] for j in JOINTS], atol=SETTLE_TOL_DEG)
    assert max(abs(v) for v in answer["settled_speed_deg_s"]) < 1.0


@pytest.mark.slow
def test_settling_with_locked_joints(tmp_path):
    """At 8 N row 10 has PIP and DIP locked: OpenSim's stiff limit forces hold them within
    SETTLE_TOL_DEG of their limits and the free MCP settles where tpsopt's equilibrium is."""
    design = load_design(PROBLEMS / "paper" / "table2" / "row10.yaml")
    model, _ = _export(design, tmp_path)
    result, request = _equilibrium_request(design, model, 8.0)
    answer = run_opensim(request)
    theta = [result.summary["theta_deg"][j] for j in JOINTS]
    assert theta[1:] == [100.0, 80.0]
    np.testing.assert_allclose(answer["settled_deg"], theta, atol=SETTLE_TOL_DEG)


def test_file_contents(tmp_path):
    """SI units, pin joints with -z axes (frames turned by pi about x), springs in N m/rad with the
    neutral angles as rest lengths, and the flexible pulleys' note in the file."""
    design = load_design(PROBLEMS / "paper" / "table2" / "row04.yaml")
    text, note = to_osim(design)
    assert "cannot be slack loops in OpenSim" in note and "cannot be slack loops in OpenSim" in text
    k = design.finger.stiffness_Nmm_per_deg[1] * 180 / math.pi * 1e-3
    assert f"<stiffness>{k:.17g}</stiffness>" in text
    assert text.count("<PinJoint") == 3 and text.count("<PathActuator") == 1
    assert text.count("<orientation>3.1415926535897931 0 0</orientation>") == 6


def test_command_line(tmp_path, capsys):
    out = tmp_path / "row10.osim"
    assert main(["export", str(PROBLEMS / "paper" / "table2" / "row10.yaml"), "--osim", str(out)]) == 0
    assert out.read_text().startswith('<?xml version="1.0"') and f"wrote {out}" in capsys.readouterr().out
    assert main(["export", str(PROBLEMS / "paper" / "table2" / "row10.yaml")]) == 2
    assert "give --mjcf FILE.xml (MuJoCo) or --osim FILE.osim" in capsys.readouterr().err
    assert main(["export", str(PROBLEMS / "paper" / "table2" / "row10.yaml"), "--osim", str(tmp_path / "m.xml")]) == 2
    assert "--osim: must end in .osim" in capsys.readouterr().err


@pytest.mark.slow
def test_tendon_length_changes_match_opensim(tmp_path):
    """OpenSim's path length at the loading's recorded joint angles, less its length at the
    unloaded state, is tpsopt's excursion to 1e-9 mm; the actuator's force is the PathActuator's
    control range."""
    import yaml

    data = yaml.safe_load((PROBLEMS / "paper" / "table2" / "row10.yaml").read_text())
    design = load_design(PROBLEMS / "paper" / "table2" / "row10.yaml")
    result = simulate(design)
    picked = list(range(0, result.states.shape[1], 20)) + [result.states.shape[1] - 1]
    poses = [[float(v) for v in np.degrees(result.states[:3, k])] for k in picked]
    model, _ = _export(design, tmp_path)
    answer = run_opensim({"model": str(model), "poses_deg": poses})
    lengths = np.array(answer["paths"]["FDP"]["length_m"]) * 1e3
    excursion = lengths[0] - lengths
    assert np.abs(excursion - result.column("excursion_FDP_mm")[picked]).max() < LENGTH_TOL_MM
    from tpsopt import design_from_dict

    text, _ = to_osim(design_from_dict({**data, "actuator": {"tension_N_max": 12.5}}))
    assert "<min_control>0</min_control>" in text and "<max_control>12.5</max_control>" in text
