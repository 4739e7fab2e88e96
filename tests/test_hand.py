"""A hand: several fingers on shared actuators (``tpsopt.design.hand``, ``tpsopt.solvers.hand``).

References: the single-finger loadings (tension- and stroke-controlled) for a hand of one finger
and for each finger of a hand at its own tension; the routings' definitions (series: one tension,
the strokes add; differential: the tensions in their ratios, the stroke the ratio-weighted sum);
the springs' closed-form energy for the actuator's work; each finger's own external joint
moments for the contact forces the hand reports; MuJoCo for the exported hand.
"""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest

from tests.conftest import PROBLEMS
from tests.test_cli import HANDS
from tpsopt.cli import main
from tpsopt.design.errors import ConfigError
from tpsopt.design.hand import hand_from_dict, load_hand
from tpsopt.design.schema import design_from_dict
from tpsopt.names import JOINTS, PHALANGES
from tpsopt.solvers.hand import simulate_hand
from tpsopt.solvers.loading import simulate
from tpsopt.solvers.stroke import simulate_stroke

TWO = PROBLEMS / "hands" / "two-finger-differential.yaml"
STIFF = [{"name": "A2", "phalanx": "proximal", "at": "C"}, {"name": "A4", "phalanx": "middle", "at": "C"}]
FDP = {"FDP": {"insertion": {"phalanx": "distal", "at": "C"}}}


def _finger(z, one_joint=False, **finger):
    if one_joint:  # PIP and DIP at their limits from the start: the MCP alone moves
        finger.update(limits_deg=[90, 0.001, 0.001], neutral_deg=[0, 0, 0], extension_limits_deg=[0, 0, 0])
    return {"base_mm": [0.0, 0.0, z], "finger": finger, "pulleys": copy.deepcopy(STIFF), "tendons": copy.deepcopy(FDP)}


def _hand(fingers, routing, loading, ratios=None, grasped=None, **actuator):
    branches = [{"finger": f, "tendon": "FDP"} for f in fingers]
    for branch, ratio in zip(branches, ratios or (), strict=False):
        branch["ratio"] = ratio
    return {"name": "test hand", "fingers": fingers, "actuators": {"m": {"routing": routing, "tendons": branches,
                                                                          **actuator}},
            **({"object": grasped} if grasped else {}), "loading": loading}


def test_a_hand_of_one_finger_is_the_single_finger_loading():
    """Tension control: the same states bit for bit; stroke control: the same as the single
    finger's stroke-controlled loading (``simulate_stroke``), to 1e-9."""
    data = _hand({"a": _finger(0.0)}, "independent", {"tension_N": {"m": 6.0}, "steps": 40})
    hand = hand_from_dict(data)
    result = simulate_hand(hand)
    single = simulate(design_from_dict({"pulleys": STIFF, "tendons": FDP, "loading": {"tension_N": 6.0,
                                                                                       "steps": 40}}))
    steps = [k for k, e in enumerate(single.events) if e in ("start", "step")]
    f = result.run.fingers[0]
    np.testing.assert_array_equal(result.states[f.start: f.stop, [k for k, e in enumerate(result.events)
                                                                  if e in ("start", "step")]], single.states[:, steps])
    assert result.summary["fingers"]["a"]["rof_deg"] == pytest.approx(single.summary["rof_deg"]["6.0"], abs=1e-12)
    assert result.summary["actuators"]["m"]["stroke_mm"] == pytest.approx(single.summary["stroke_mm"], abs=1e-12)
    assert result.summary["actuators"]["m"]["work_Nmm"] == pytest.approx(single.summary["work_Nmm"], rel=1e-9)
    by_stroke = simulate_hand(hand_from_dict({**data, "loading": {"control": "stroke", "stroke_mm": {"m": 9.0},
                                                                  "steps": 40}}))
    ref = simulate_stroke(design_from_dict({"pulleys": STIFF, "tendons": FDP, "loading": {
        "control": "stroke", "stroke_mm": 9.0, "steps": 40}}))
    assert by_stroke.converged and ref.converged
    k = [i for i, e in enumerate(ref.events) if e == "at"][-1]  # the exact state at 9 mm
    assert ref.column("stroke_mm")[k] == pytest.approx(9.0, abs=1e-9)
    np.testing.assert_allclose(by_stroke.states[:3, -1], ref.states[:3, k], atol=1e-9, rtol=0)
    assert by_stroke.summary["actuators"]["m"]["tension_N"] == pytest.approx(float(ref.tensions_N[k]), abs=1e-9)


def test_a_series_routing_carries_one_tension_and_adds_the_strokes():
    data = _hand({"a": _finger(0.0), "b": _finger(25.0, lengths_mm=[46, 29, 20])}, "series",
                 {"control": "stroke", "stroke_mm": {"m": 18.0}, "steps": 60})
    result = simulate_hand(hand_from_dict(data))
    assert result.converged
    ya, yb = result.outputs["a"], result.outputs["b"]
    tension = result.actuators["m"]["tension_N"]
    np.testing.assert_allclose(ya["tension_FDP_N"], tension, atol=1e-9, rtol=0)
    np.testing.assert_allclose(yb["tension_FDP_N"], tension, atol=1e-9, rtol=0)
    np.testing.assert_allclose(ya["excursion_FDP_mm"] + yb["excursion_FDP_mm"], result.actuators["m"]["stroke_mm"],
                               atol=1e-9, rtol=0)
    np.testing.assert_allclose(result.actuators["m"]["stroke_mm"][result.events.index("step"):][-1], 18.0, atol=1e-9)
    # the fingers differ, so they flex differently at the one tension
    assert abs(result.summary["fingers"]["a"]["rof_deg"] - result.summary["fingers"]["b"]["rof_deg"]) > 1.0
    # with friction at the transfer the second finger's tension is the capstan factor less
    friction = {"coefficient": 0.2, "wrap_deg": 90.0}
    data["actuators"]["m"]["friction"] = friction
    lossy = simulate_hand(hand_from_dict(data))
    factor = math.exp(-0.2 * math.pi / 2)
    np.testing.assert_allclose(lossy.outputs["b"]["tension_FDP_N"], factor * lossy.outputs["a"]["tension_FDP_N"],
                               atol=1e-9, rtol=0)


def _blocked_differential(steps=100):
    """Two one-joint fingers (MCP only) on a differential (0.3, 0.7); a 30 mm ball in the plane of
    finger a only (finger b, 40 mm across, misses it) blocks a part way."""
    return _hand({"a": _finger(0.0, True), "b": _finger(40.0, True)}, "differential",
                 {"control": "stroke", "stroke_mm": {"m": 8.0}, "steps": steps}, ratios=[0.3, 0.7],
                 grasped={"kind": "sphere", "diameter_mm": 30.0, "centre_mm": [30.0, -30.0, 0.0]})


def test_a_differential_keeps_its_ratios_and_a_blocked_finger_lets_the_other_close():
    """Closed forms on two one-joint fingers: the tensions stay 0.3 : 0.7; once the ball blocks
    finger a its joint angle stays where it touched while b closes on; b's state is the single
    finger's at its own tension (0.7 T); the stroke is 0.3 s_a + 0.7 s_b; the actuator's work
    (the integral of T dS) is the springs' energy, sum K theta^2 / 2."""
    hand = hand_from_dict(_blocked_differential())
    result = simulate_hand(hand)
    assert result.converged
    ya, yb = result.outputs["a"], result.outputs["b"]
    tension = result.actuators["m"]["tension_N"]
    np.testing.assert_allclose(ya["tension_FDP_N"], 0.3 * tension, atol=1e-12, rtol=0)
    np.testing.assert_allclose(yb["tension_FDP_N"], 0.7 * tension, atol=1e-12, rtol=0)
    np.testing.assert_allclose(0.3 * ya["excursion_FDP_mm"] + 0.7 * yb["excursion_FDP_mm"],
                               result.actuators["m"]["stroke_mm"], atol=1e-9, rtol=0)
    touch = result.summary["fingers"]["a"]["touch"]
    assert touch["phalanx"] == "proximal" and "touch" not in result.summary["fingers"]["b"]
    after = result.lam > touch["load_fraction"] + 1e-9
    theta_a, theta_b = ya["theta_MCP_deg"], yb["theta_MCP_deg"]
    assert after.sum() > 20
    np.testing.assert_allclose(theta_a[after], theta_a[after][0], atol=1e-9, rtol=0)  # held by the ball
    assert (np.diff(theta_b[after]) > 0.1).all()  # b closes on
    assert theta_b[-1] > theta_a[-1] + 30
    b = result.run.fingers[1]
    for k in np.flatnonzero(after)[::25]:  # b alone at its tension: the single-finger loading there
        x, r = b.run.solve(result.states[b.start: b.stop, k], 0.7 * tension[k], result.locked[3:6, k])
        assert r < 1e-11
        np.testing.assert_allclose(x, result.states[b.start: b.stop, k], atol=1e-9, rtol=0)
    stiffness = {f.name: np.radians(1) ** -1 * np.array(f.design.finger.stiffness_Nmm_per_deg) for f in
                 result.run.fingers}  # N mm/rad
    energy = sum(0.5 * stiffness[f][j] * np.radians(result.summary["fingers"][f]["theta_deg"][joint]) ** 2
                 for f in ("a", "b") for j, joint in enumerate(JOINTS))
    assert result.summary["actuators"]["m"]["work_Nmm"] == pytest.approx(energy, rel=1e-6)


def test_the_forces_on_the_object_balance_and_agree_with_each_fingers_statics():
    """The pushes the hand reports, taken about each joint, are the finger's own external joint
    moments (the model's, 1e-9 N mm); the support's reaction balances them (1e-9 N); two mirror
    fingers about a ball's centre push it with no sideways force (1e-9 N)."""
    result = simulate_hand(load_hand(PROBLEMS / "hands" / "four-finger-series.yaml"))
    assert result.converged
    k = -1
    for f in result.run.fingers:
        contacts = result.object_forces["contacts"][f.name]
        y = result.outputs[f.name]
        for j, joint in enumerate(JOINTS):
            pivot = _pivots(result, f, k)[j] + np.array(f.base_mm[:2])
            moment = 0.0
            for i in range(j, 3):  # a joint carries the pushes on the phalanges distal to it
                arm, on_finger = contacts["at_mm"][i, :2, k] - pivot, -contacts["force_N"][i, :2, k]
                moment -= arm[0] * on_finger[1] - arm[1] * on_finger[0]
            assert moment == pytest.approx(float(y[f"external_moment_{joint}_Nmm"][k]), abs=1e-9)
        in_plane = np.linalg.norm(contacts["force_N"][:, :2, k], axis=1).sum()
        assert in_plane == pytest.approx(float(y["grasp_force_N"][k]), abs=1e-9)
    s = result.summary["object"]
    np.testing.assert_allclose(np.add(s["force_from_fingers_N"], s["support_reaction_N"]), 0.0, atol=1e-9)
    data = _hand({"a": _finger(-12.0), "b": _finger(12.0)}, "differential", {"tension_N": {"m": 12.0}, "steps": 40},
                 ratios=[0.5, 0.5], grasped={"kind": "sphere", "diameter_mm": 50.0, "centre_mm": [40.0, -35.0, 0.0]})
    mirror = simulate_hand(hand_from_dict(data))
    assert mirror.summary["object"]["grasp_force_N"] > 0.1
    assert abs(mirror.summary["object"]["force_from_fingers_N"][2]) < 1e-9
    moment = mirror.summary["object"]["moment_about_centre_Nmm"]
    assert np.abs(moment).max() < 1e-9  # a frictionless ball: every push through its centre


def _pivots(result, f, k):
    from tpsopt.model.geometry import finger_geometry
    from tpsopt.solvers.model_inputs import parameters_of

    geometry = finger_geometry(f.layout, parameters_of(f.design), result.states[f.start: f.stop, k])
    return [np.asarray(z, dtype=float) for z in geometry.pivots]


def test_tension_and_stroke_control_meet_at_the_same_states():
    """The two-finger glove loaded by its stroke to where tension control put it at 8 N: the same
    joint angles (1e-8 deg) and the same touches (1e-7 mm of stroke)."""
    hand = load_hand(TWO)
    data = hand_from_dict
    by_tension = simulate_hand(data({**_raw(TWO), "loading": {"tension_N": {"motor": 8.0}, "steps": 80}},
                                    folder=TWO.parent))
    stroke = by_tension.summary["actuators"]["motor"]["stroke_mm"]
    by_stroke = simulate_hand(data({**_raw(TWO), "loading": {"control": "stroke", "stroke_mm": {"motor": stroke},
                                                             "steps": 80}}, folder=TWO.parent))
    assert hand.actuators[0].routing == "differential" and by_stroke.converged
    assert by_stroke.summary["actuators"]["motor"]["tension_N"] == pytest.approx(8.0, abs=1e-7)
    for name in ("index", "middle"):
        for joint in JOINTS:
            assert by_stroke.summary["fingers"][name]["theta_deg"][joint] == pytest.approx(
                by_tension.summary["fingers"][name]["theta_deg"][joint], abs=1e-8)
        for key in ("touch", "fingertip_touch"):
            assert by_stroke.summary["fingers"][name][key]["stroke_mm"]["motor"] == pytest.approx(
                by_tension.summary["fingers"][name][key]["stroke_mm"]["motor"], abs=1e-7)


def _raw(path):
    from tpsopt.design.schema import read_yaml

    return read_yaml(path, "hand")


def test_a_stroke_past_every_finger_blocked_is_reported_not_invented():
    """The glove's stroke beyond where both fingers are blocked (their DIPs locked, MCPs on their
    stops, the tips on the cylinder): a failure that names the greatest stroke, and the states up
    to there."""
    data = {**_raw(TWO), "loading": {"control": "stroke", "stroke_mm": {"motor": 14.0}, "steps": 100}}
    result = simulate_hand(hand_from_dict(data, folder=TWO.parent))
    assert not result.converged and "every finger is blocked" in result.failure
    reached = float(result.actuators["motor"]["stroke_mm"].max())
    assert 12.0 < reached < 14.0 and f"{reached:.4g}"[:4] in result.failure


@pytest.mark.parametrize("path", HANDS, ids=lambda p: p.name)
def test_every_shipped_hand_simulates_and_exports(path, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "touch order" in text
    summary = json.loads((out / "summary.json").read_text())
    assert summary["converged"] and summary["first_touch"] in summary["fingers"]
    for name in ("curve.csv", "hand-side.png", "hand-palm.png", "hand-loading.png"):
        assert (out / name).stat().st_size > 1000
    assert main(["export", str(path), "--mjcf", str(tmp_path / "hand.xml")]) == 0
    assert "<spatial" in (tmp_path / "hand.xml").read_text()


BAD = [
    (("actuators", "motor", "tendons", 0, "finger"), "thumb", "actuators.motor.tendons[0].finger: must be one of"),
    (("actuators", "motor", "tendons", 1, "tendon"), "FDS", "actuators.motor.tendons[1].tendon: must be one of FDP"),
    (("actuators", "motor", "tendons", 0, "ratio"), -0.5, "actuators.motor.tendons[0].ratio: must be greater than 0"),
    (("actuators", "motor", "tendons", 0, "ratio"), 0.7, "actuators.motor.tendons: a differential's ratios"),
    (("fingers", "middle", "base_mm"), [2.0, 0.0, 5.0], "fingers.middle.base_mm: overlaps index"),
    (("object", "centre_mm"), [40.0, -20.0], "object: cuts"),
    (("actuators", "motor", "routing"), "belt", "actuators.motor.routing: must be one of"),
    (("fingers", "index", "finger", "lengths_mm"), [40, 20], "fingers.index.finger.lengths_mm: must be a list of 3"),
    (("loading", "tension_N"), {"servo": 5.0}, "loading.tension_N.servo: unknown key"),
    (("actuators", "motor", "tension_N_max"), -3.0, "actuators.motor.tension_N_max: must be from 0.001 to 1000 N"),
]


@pytest.mark.parametrize(("where", "value", "message"), BAD, ids=[b[2].split(":")[0] + " " + str(b[1]) for b in BAD])
def test_bad_hands_are_refused_in_one_line_and_write_nothing(where, value, message, tmp_path, capsys):
    data = _raw(TWO)
    node = data
    for part in where[:-1]:
        node = node[part]
    node[where[-1]] = value
    path = tmp_path / "hand.yaml"
    import yaml

    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    assert main(["simulate", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {message}") and err.count("\n") == 1, err
    assert not out.exists()
    with pytest.raises(ConfigError, match=message.split(":")[0].replace("[", r"\[").replace("]", r"\]")):
        simulate_hand(hand_from_dict(data, folder=TWO.parent))


def test_the_exported_hand_matches_mujoco():
    """MuJoCo on the exported two-finger glove (a spatial tendon with a pulley branch per finger):
    its tendon length is the routing's 0.5 L_index + 0.5 L_middle and its Jacobian -0.5 times each
    finger's moment arms (1e-9 mm); at tpsopt's state at 8 N its own static equilibrium with soft
    contacts sits within 0.5 deg and its pushes within 2% (as for one finger, tests/test_mujoco.py)."""
    mujoco = pytest.importorskip("mujoco")
    from tests.test_mujoco import tendon_jacobian
    from tpsopt.output.mjcf import hand_to_mjcf

    data = {**_raw(TWO), "loading": {"tension_N": {"motor": 8.0}, "steps": 80}}
    hand = hand_from_dict(data, folder=TWO.parent)
    result = simulate_hand(hand)
    model = mujoco.MjModel.from_xml_string(hand_to_mjcf(hand)[0])
    mj = mujoco.MjData(model)
    q = np.concatenate([result.states[f.start: f.start + 3, -1] for f in result.run.fingers])
    for k in (len(result.lam) // 3, -1):
        mj.qpos[:] = np.concatenate([result.states[f.start: f.start + 3, k] for f in result.run.fingers])
        mujoco.mj_forward(model, mj)
        length = sum(0.5 * result.outputs[f]["path_length_FDP_mm"][k] for f in ("index", "middle"))
        assert mj.ten_length[0] * 1e3 == pytest.approx(length, abs=1e-9)
        jac = tendon_jacobian(model, mj)[0]
        for i, f in enumerate(("index", "middle")):
            for j, joint in enumerate(JOINTS):
                arm = float(result.outputs[f][f"moment_arm_FDP_{joint}_mm"][k])
                assert -jac[3 * i + j] * 1e3 == pytest.approx(0.5 * arm, abs=1e-9)
    from tests.test_mujoco import _static_with_contacts, assert_pushes_match

    posture, pushes = _static_with_contacts(model, mj, q, 8.0)[:2]
    np.testing.assert_allclose(np.degrees(posture), np.degrees(q), atol=0.5, rtol=0)
    assert_pushes_match(np.concatenate([[result.summary["fingers"][f]["contacts_N"][p] for p in PHALANGES]
                                        for f in ("index", "middle")]), pushes)


TOUCH = PROBLEMS / "hands" / "touch-together.yaml"


def _signed_spread(problem, ratio):
    """The index's fingertip touch stroke less the middle's, by the hand's loading at ``ratio``."""
    from tpsopt.design.hand import with_ratio

    s = simulate_hand(with_ratio(problem.hand, problem.free, ratio)).summary["fingers"]
    return s["index"]["fingertip_touch"]["stroke_mm"]["motor"] - s["middle"]["fingertip_touch"]["stroke_mm"]["motor"]


def test_the_differential_ratio_is_solved_so_that_the_fingertips_touch_together(tmp_path, capsys):
    """touch-together.yaml (a spastic middle finger): an even whiffletree leaves its fingertip 4.6
    mm of stroke behind the index's; solve's ratio brings them within 1e-3 mm, verified by the
    loading, and the loading alone (not the program) shows the touches cross there: the index
    touches first just below the ratio and last just above it. The written hand file loads back to
    the same ratio and spread."""
    from tpsopt.design.hand import load_hand_problem

    out = tmp_path / "solved"
    assert main(["solve", str(TOUCH), "--out", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["verified"] and summary["solver"]["converged"] and not summary["violations"]
    ratio = summary["ratios"]["values"][0]
    assert sum(summary["ratios"]["values"]) == pytest.approx(1.0, abs=1e-12)
    assert 0.2 < ratio < 0.5 and summary["verified_value"] < 1e-3
    problem = load_hand_problem(TOUCH)
    assert abs(_signed_spread(problem, 0.5)) > 3.0
    below, above = _signed_spread(problem, ratio - 0.005), _signed_spread(problem, ratio + 0.005)
    assert below * above < 0 and min(abs(below), abs(above)) > 10 * summary["verified_value"]
    again = simulate_hand(load_hand(out / "hand.yaml"))
    assert again.summary["fingertip_touch_spread_mm"]["motor"] == pytest.approx(summary["verified_value"], abs=1e-9)
    for name in ("curve.csv", "hand-side.png", "hand-loading.png"):
        assert (out / name).is_file()


def test_a_hand_problem_it_cannot_meet_writes_nothing_and_exits_3(tmp_path, capsys):
    """The ratio kept to [0.45, 0.55]: the touches stay more than 1 mm apart (no verified optimum)."""
    import yaml

    data = _raw(TOUCH)
    data["actuators"]["motor"]["tendons"][0]["ratio"] = {"free": [0.45, 0.55], "start": 0.5}
    path = tmp_path / "narrow.yaml"
    path.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    assert main(["solve", str(path), "--out", str(out)]) == 3
    captured = capsys.readouterr()
    assert "fingertip touch spread" in captured.out and "no verified optimum" in captured.err
    assert not out.exists()


BAD_PROBLEMS = [
    ({"objective": {"maximize": "rof"}}, "objective.maximize: a hand problem can maximize grasp_force"),
    ({"objective": {"minimize": "rof"}}, "objective.minimize: a hand problem can minimize fingertip_touch_spread, "
                                         "tension, stroke"),
    ({"objective": {"minimize": "stroke"}}, "constraints.grasp_force_N_min: is required with minimize: stroke"),
    ({"objective": {"minimize": "tension"}}, "constraints.grasp_force_N_min: is required with minimize: tension"),
    ({"constraints": {"rof_deg_min": 200}}, "constraints.rof_deg_min: unknown key"),
    ({"constraints": {"fingertip_touch_spread_mm_max": -1}}, "constraints.fingertip_touch_spread_mm_max: must be"),
]


@pytest.mark.parametrize(("change", "message"), BAD_PROBLEMS, ids=[m.split(":")[0] for _, m in BAD_PROBLEMS])
def test_bad_hand_problems_are_refused_in_one_line(change, message, tmp_path, capsys):
    import yaml

    path = tmp_path / "problem.yaml"
    path.write_text(yaml.safe_dump({**_raw(TOUCH), **change}))
    assert main(["solve", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {message}") and err.count("\n") == 1, err
    assert not (tmp_path / "out").exists()


def test_a_free_ratio_needs_a_differential(tmp_path, capsys):
    import yaml

    data = _raw(TOUCH)
    data["actuators"]["motor"]["routing"] = "series"
    path = tmp_path / "problem.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main(["solve", str(path)]) == 2
    assert "free ratios are a differential's (routing: differential)" in capsys.readouterr().err
    assert main(["simulate", str(TOUCH)]) == 2
    assert "this is a hand problem, for `python -m tpsopt solve" in capsys.readouterr().err


def _problem(objective, constraints):
    from pathlib import Path

    from tpsopt.design.hand import read_hand_problem

    return read_hand_problem({**_raw(TOUCH), "objective": objective, "constraints": constraints},
                             folder=Path(TOUCH).parent)


def _pushes(problem, ratio, tension):
    from dataclasses import replace

    from tpsopt.design.hand import with_ratio

    hand = replace(with_ratio(problem.hand, problem.free, ratio), targets={"motor": tension})
    s = simulate_hand(hand).summary["fingers"]
    return [s[f]["grasp_force_N"] for f in ("index", "middle")]


def test_the_least_tension_for_a_grasp_is_solved_and_both_fingers_bind():
    """minimize: tension with each finger pushing at least 1 N: verified by the loading at the
    solved ratio and tension; the loading alone shows neither can be cut: 1% less tension, or the
    ratio moved 0.02 either way at that tension, leaves a finger below 1 N."""
    from tpsopt.optimize.hand_program import solve_hand_problem

    problem = _problem({"minimize": "tension"}, {"grasp_force_N_min": 1.0})
    solution = solve_hand_problem(problem)
    assert solution.summary["verified"], solution.violations
    r, t = solution.ratio, solution.tension_N
    assert min(_pushes(problem, r, t)) >= 1.0 * (1 - 1e-7)
    assert min(_pushes(problem, r, 0.99 * t)) < 1.0
    assert min(_pushes(problem, r - 0.02, t)) < 1.0 and min(_pushes(problem, r + 0.02, t)) < 1.0
    # the least stroke for the same grasp: verified, and no longer than the least tension's stroke
    shortest = solve_hand_problem(_problem({"minimize": "stroke"}, {"grasp_force_N_min": 1.0}))
    assert shortest.summary["verified"], shortest.violations
    assert shortest.value <= solution.verified.summary["actuators"]["motor"]["stroke_mm"] + 1e-6


def test_the_most_grasp_force_at_the_actuators_tension_is_solved():
    """maximize: grasp_force at the actuator's limit (the motor's tension_N_max, 40 N): the
    verified total push is at least the loading's at the even split and at the ratio moved 0.01
    either way within its bounds."""
    from tpsopt.optimize.hand_program import solve_hand_problem

    problem = _problem({"maximize": "grasp_force"}, {"bowstringing_mm_max": 11.0})
    solution = solve_hand_problem(problem)
    assert solution.summary["verified"], solution.violations
    best = solution.value
    assert solution.tension_N == 40.0
    assert best == pytest.approx(sum(_pushes(problem, solution.ratio, 40.0)), abs=1e-9)
    for ratio in (0.5, solution.ratio - 0.01, solution.ratio + 0.01):  # within the free bounds
        if problem.free.low[0] <= ratio <= problem.free.high[0]:
            assert sum(_pushes(problem, ratio, 40.0)) <= best + 1e-6


def test_a_finger_on_two_actuators_by_tension_and_by_stroke():
    """FDP and FDS of one finger, each on its own actuator: by tension (2 N and 1 N, before any
    joint locks: past a lock the strokes no longer fix the tensions) the states are the
    single-finger loading's at 2 N with an FDS share of 1/3, bit for bit; by stroke, to the strokes
    that loading reached, the coupled equations (the share now a ratio of unknowns) give back 2 N
    and 1 N (1e-7 N) and the same joint angles (1e-7 deg)."""
    tendons = {"FDP": {"insertion": {"phalanx": "distal", "at": "C"}},
               "FDS": {"insertion": {"phalanx": "middle", "at": "C"}}}
    finger = {"base_mm": [0.0, 0.0, 0.0], "pulleys": copy.deepcopy(STIFF), "tendons": tendons}
    actuators = {"deep": {"routing": "independent", "tendons": [{"finger": "a", "tendon": "FDP"}]},
                 "superficial": {"routing": "independent", "tendons": [{"finger": "a", "tendon": "FDS"}]}}
    data = {"fingers": {"a": finger}, "actuators": actuators,
            "loading": {"tension_N": {"deep": 2.0, "superficial": 1.0}, "steps": 60}}
    by_tension = simulate_hand(hand_from_dict(data))
    single = simulate(design_from_dict({"pulleys": STIFF, "tendons": tendons,
                                        "loading": {"tension_N": 2.0, "fds_share": 1 / 3, "steps": 60}}))
    steps = [k for k, e in enumerate(single.events) if e in ("start", "step")]
    mine = [k for k, e in enumerate(by_tension.events) if e in ("start", "step")]
    f = by_tension.run.fingers[0]
    np.testing.assert_array_equal(by_tension.states[f.start: f.stop, mine], single.states[:, steps])
    assert not any(e.startswith("lock") for e in by_tension.events)
    strokes = {a: by_tension.summary["actuators"][a]["stroke_mm"] for a in actuators}
    by_stroke = simulate_hand(hand_from_dict({**data, "loading": {"control": "stroke", "stroke_mm": strokes,
                                                                  "steps": 60}}))
    assert by_stroke.converged
    for a, t in (("deep", 2.0), ("superficial", 1.0)):
        assert by_stroke.summary["actuators"][a]["tension_N"] == pytest.approx(t, abs=1e-7)
    for joint in JOINTS:
        assert by_stroke.summary["fingers"]["a"]["theta_deg"][joint] == pytest.approx(
            by_tension.summary["fingers"]["a"]["theta_deg"][joint], abs=1e-7)


def test_an_optimum_past_the_actuators_limits_is_not_verified():
    """The least tension for a 1 N grasp is about 15 N; a motor that delivers 12 N cannot: the
    violation names it, and no optimum is verified."""
    from pathlib import Path

    from tpsopt.design.hand import read_hand_problem
    from tpsopt.optimize.hand_program import solve_hand_problem

    data = {**_raw(TOUCH), "objective": {"minimize": "tension"}, "constraints": {"grasp_force_N_min": 1.0}}
    data["actuators"]["motor"]["tension_N_max"] = 12.0
    solution = solve_hand_problem(read_hand_problem(data, folder=Path(TOUCH).parent))
    assert not solution.summary["verified"]
    assert any(v.startswith("the actuator motor: tension") and "> 12 N" in v for v in solution.violations)


def _free_a2(data, shared=False):
    for f in data["fingers"].values():
        f["pulleys"][0] = {"name": "A2", "phalanx": "proximal", "at_fraction": {"free": [0.1, 0.9], "start": 0.5}}
    return {**data, **({"shared_layout": True} if shared else {})}


@pytest.mark.parametrize("shared", [False, True], ids=["each finger's A2", "one A2 for both"])
def test_free_layouts_across_fingers_lower_the_least_tension_for_a_grasp(shared, tmp_path, capsys):
    """The least tension for a 1 N grasp with each finger's A2 free (as a fraction of its
    proximal phalanx), or one A2 fraction shared by both: verified, no more than the fixed layout's
    (A2 at C), the shared one the same fraction in both; the loading at 1% less tension leaves a
    finger short; the written hand file loads back to the verified pushes."""
    from pathlib import Path

    from tpsopt.design.hand import read_hand_problem
    from tpsopt.optimize.hand_program import solve_hand_problem

    fixed = solve_hand_problem(_problem({"minimize": "tension"}, {"grasp_force_N_min": 1.0}))
    data = _free_a2({**_raw(TOUCH), "objective": {"minimize": "tension"}, "constraints": {"grasp_force_N_min": 1.0}},
                    shared)
    solution = solve_hand_problem(read_hand_problem(data, folder=Path(TOUCH).parent))
    assert solution.summary["verified"], solution.violations
    assert solution.tension_N <= fixed.tension_N + 1e-6
    fractions = [solution.layout[(f, "pulleys[0].at_fraction")] for f in ("index", "middle")]
    assert all(0.1 - 1e-7 <= v <= 0.9 + 1e-7 for v in fractions)  # IPOPT relaxes bounds by 1e-8
    if shared:
        assert fractions[0] == fractions[1]
    import yaml

    problem_file = tmp_path / "problem.yaml"
    problem_file.write_text(yaml.safe_dump(data))
    # the file's design of A2 is relative to the problem's folder: the fingers are inline, so it loads anywhere
    assert main(["solve", str(problem_file), "--out", str(tmp_path / "out")]) == 0
    capsys.readouterr()
    again = simulate_hand(load_hand(tmp_path / "out" / "hand.yaml"))
    pushes = [again.summary["fingers"][f]["grasp_force_N"] for f in ("index", "middle")]
    assert min(pushes) >= 1.0 * (1 - 1e-7)
    from dataclasses import replace

    shorter = replace(again.hand, targets={"motor": 0.99 * again.hand.targets["motor"]})
    assert min(simulate_hand(shorter).summary["fingers"][f]["grasp_force_N"] for f in ("index", "middle")) < 1.0


BAD_LAYOUTS = [
    (lambda d: d["fingers"]["index"]["pulleys"][0].update(height_mm={"free": [0.5, 3.0]}) or d, None),
    (lambda d: d["fingers"]["index"]["finger"].update(bone_width_mm={"free": [8, 12]}) or d,
     "fingers.index.finger.bone_width_mm: cannot be free"),
    (lambda d: {**_free_a2(d), "shared_layout": True, "fingers": {**_free_a2(d)["fingers"], "middle": {
        **_free_a2(d)["fingers"]["middle"], "pulleys": [{"name": "A2", "phalanx": "proximal", "at_fraction": {
            "free": [0.2, 0.8]}}, _raw(TOUCH)["fingers"]["middle"]["pulleys"][1]]}}},
     "fingers.index.pulleys[0].at_fraction.free: with shared_layout each free value is in every finger"),
]


@pytest.mark.parametrize(("change", "message"), BAD_LAYOUTS, ids=["a free height is fine", "the bone", "unequal"])
def test_free_layout_values_are_checked(change, message):
    from pathlib import Path

    from tpsopt.design.hand import read_hand_problem

    data = change({**_raw(TOUCH), "objective": {"minimize": "tension"}, "constraints": {"grasp_force_N_min": 1.0}})
    if message is None:
        assert read_hand_problem(data, folder=Path(TOUCH).parent).layout
        return
    with pytest.raises(ConfigError, match=message.replace("[", r"\[").replace("]", r"\]")):
        read_hand_problem(data, folder=Path(TOUCH).parent)


def test_a_free_spool_trades_the_actuators_force_against_its_travel():
    """The most grasp force from a motor of 100 N mm turning half a turn, its spool's radius free
    (2 to 12 mm): a small spool pulls harder but winds less cable. The solved radius puts the
    stroke the grasp needs at the spool's travel (2 pi r turns) within 1e-6 mm, verified by the
    loading; a 2% larger spool (less force) grasps less, a 2% smaller one cannot wind the stroke
    (the loading at its force needs more than it travels)."""
    import math
    from dataclasses import replace
    from pathlib import Path

    from tpsopt.design.hand import read_hand_problem, with_layout, with_ratio, with_spool
    from tpsopt.optimize.hand_program import solve_hand_problem

    data = {**_raw(TOUCH), "objective": {"maximize": "grasp_force"}, "constraints": {"bowstringing_mm_max": 11.0}}
    motor = data["actuators"]["motor"]
    del motor["tension_N_max"], motor["stroke_mm_max"]
    motor["spool"] = {"radius_mm": {"free": [2.0, 12.0], "start": 5.0}, "torque_Nmm": 100.0, "turns": 0.5}
    problem = read_hand_problem(data, folder=Path(TOUCH).parent)
    solution = solve_hand_problem(problem)
    assert solution.summary["verified"], solution.violations
    radius = solution.layout["spool_radius_mm"]
    assert solution.tension_N == pytest.approx(100.0 / radius, rel=1e-12)
    stroke = solution.verified.summary["actuators"]["motor"]["stroke_mm"]
    assert stroke == pytest.approx(2 * math.pi * radius * 0.5, abs=1e-6)

    def grasp(r_spool):
        hand = with_spool(with_layout(with_ratio(problem.hand, problem.free, solution.ratio), {}), "motor", r_spool)
        s = simulate_hand(replace(hand, targets={"motor": 100.0 / r_spool})).summary
        return sum(s["fingers"][f]["grasp_force_N"] for f in ("index", "middle")), s["actuators"]["motor"]

    assert grasp(1.02 * radius)[0] < solution.value
    assert not grasp(0.98 * radius)[1]["limits"]["meets"]


def test_with_friction_each_fingertip_is_held_as_the_single_fingers_pinch():
    """An object with friction: each finger's held pinch (by tension, fingers apart) is the single
    finger's (``tpsopt.solvers.simulation.simulate``) at its own tension, and the report says it."""
    from tpsopt.solvers.simulation import simulate as simulate_design

    data = {**_raw(TWO), "object": {**_raw(TWO)["object"], "friction": 0.5},
            "loading": {"tension_N": {"motor": 12.0}, "steps": 80}}
    hand = hand_from_dict(data, folder=TWO.parent)
    result = simulate_hand(hand)
    for f in hand.fingers:
        single = simulate_design(hand.finger_design(f)).summary["pinch"]
        assert result.summary["fingers"][f.name]["pinch"] == single
    from tpsopt.output.text import format_hand_summary

    assert "fingertip held by friction 0.5" in format_hand_summary(result.summary)


def test_three_fingers_on_one_whiffletree_touch_together():
    """Index, middle (spastic) and ring on one differential, its three ratios free (summing to 1):
    solved so that the three fingertips touch the cylinder at one stroke of the motor; the loading
    at the solved ratios has the three touches within 1e-3 mm of stroke, where even ratios leave
    them more than 1 mm apart."""
    from pathlib import Path

    from tpsopt.design.hand import read_hand_problem, with_ratio
    from tpsopt.optimize.hand_program import solve_hand_problem

    data = _raw(TOUCH)
    data["fingers"]["ring"] = {**copy.deepcopy(data["fingers"]["index"]), "base_mm": [0.0, 0.0, 42.0]}
    data["fingers"]["ring"]["finger"] = {"hand": {"length_mm": 182.0}, "digit": "ring",
                                         "extension_limits_deg": [0, 0, 0]}
    free = {"free": [0.15, 0.6], "start": 1 / 3}
    data["actuators"]["motor"]["tendons"] = [{"finger": f, "tendon": "FDP", "ratio": dict(free)}
                                             for f in ("index", "middle", "ring")]
    problem = read_hand_problem(data, folder=Path(TOUCH).parent)
    solution = solve_hand_problem(problem)
    assert solution.summary["verified"], solution.violations
    assert sum(solution.ratios) == pytest.approx(1.0, abs=1e-9) and solution.value < 1e-3

    def touches(ratios):
        s = simulate_hand(with_ratio(problem.hand, problem.free, ratios)).summary["fingers"]
        return [s[f]["fingertip_touch"]["stroke_mm"]["motor"] for f in ("index", "middle", "ring")]

    at_optimum = touches(solution.ratios)
    assert max(at_optimum) - min(at_optimum) < 1e-3
    even = touches((1 / 3, 1 / 3, 1 / 3))
    assert max(even) - min(even) > 1.0


def test_the_actuators_catalogued_bounds_hold_in_a_hand_problem():
    """stroke_mm_max on the differential's actuator: the most grasp force at its 40 N with the
    stroke at most 12.5 mm binds there (verified within 1e-7 of it) at another ratio than without
    the bound; tension_N_max below the least tension a 1 N grasp needs leaves no verified optimum
    (IPOPT finds the program infeasible, or the loading shows the actuator's bound violated)."""
    from tpsopt.optimize.hand_program import solve_hand_problem

    free = solve_hand_problem(_problem({"maximize": "grasp_force"}, {}))
    bound = solve_hand_problem(_problem({"maximize": "grasp_force"}, {"stroke_mm_max": 12.5}))
    assert bound.summary["verified"], bound.violations
    stroke = bound.verified.summary["actuators"]["motor"]["stroke_mm"]
    assert 12.5 * (1 - 1e-3) < stroke <= 12.5 * (1 + 1e-7)
    assert abs(bound.ratio - free.ratio) > 0.05 and bound.value < free.value
    short = solve_hand_problem(_problem({"minimize": "tension"}, {"grasp_force_N_min": 1.0, "tension_N_max": 14.0}))
    assert not short.summary["verified"]
    assert any(v.startswith("the actuator motor: tension") for v in short.violations) or not short.converged


def test_a_finger_from_a_design_file(tmp_path):
    """A finger given as a design file (the paper's Table 2 row 10; its loading is the hand's) is
    that design's finger: a one-finger hand of it loads as the design does at the hand's tension;
    a design file with an object is refused, naming the key."""
    import yaml

    row10 = PROBLEMS / "paper" / "table2" / "row10.yaml"
    alone = {"m": {"routing": "independent", "tendons": [{"finger": "a", "tendon": "FDP"}]}}
    hand = hand_from_dict({"fingers": {"a": {"base_mm": [0, 0, 0], "design": str(row10)}}, "actuators": alone,
                           "loading": {"tension_N": {"m": 5.0}, "steps": 50}})
    result = simulate_hand(hand)
    from tpsopt.design.schema import load_design

    single = simulate(dataclasses_replace_loading(load_design(row10), 5.0, 50))
    assert result.summary["fingers"]["a"]["rof_deg"] == pytest.approx(single.summary["rof_deg"]["5.0"], abs=1e-9)
    grasping = tmp_path / "grasp.yaml"
    grasping.write_text(yaml.safe_dump({**_raw(row10), "object": {"kind": "cylinder", "diameter_mm": 40,
                                                                  "centre_mm": [30, -30]}}))
    with pytest.raises(ConfigError, match=r"fingers\.a\.design: .*has an object key"):
        hand_from_dict({"fingers": {"a": {"base_mm": [0, 0, 0], "design": str(grasping)}}, "actuators": alone,
                        "loading": {"tension_N": {"m": 5.0}}})


def dataclasses_replace_loading(design, tension_N, steps):
    from dataclasses import replace

    return replace(design, loading=replace(design.loading, tension_N=tension_N, steps=steps))
