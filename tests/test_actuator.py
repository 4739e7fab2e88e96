"""The actuator's side (excursion, stroke, work; stroke-controlled loading; actuator limits).

References and tolerances: the excursion is the path-length difference (to 1e-9 mm) and, by
Brand's relation (Brand & Hollister, *Clinical Mechanics of the Hand*: dL = -sum_j d_j dtheta_j,
the moment arm the derivative of the tendon's length), the integral of the moment arms over the
joint angles, to the quadrature's error, which falls at its order (4) as the steps halve; the
work equals the energy stored plus what friction dissipated to 1e-6 (an energy balance the
statics must satisfy, not an identity); the stroke-controlled loading gives the tension-controlled
states (1e-9) where that path is monotone, and equilibria (residual below 1e-9 N mm) through a fold.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

import tpsopt
from tests.golden import run_cli
from tpsopt.design.errors import ConfigError
from tpsopt.design.problem import load_problem
from tpsopt.solvers.actuation import path_integral
from tpsopt.solvers.loading import simulate as load
from tpsopt.solvers.stroke import simulate_stroke

ROOT = Path(__file__).resolve().parents[1]
PROBLEMS = ROOT / "problems"
ROW10 = PROBLEMS / "paper" / "table2" / "row10.yaml"
SNAP = PROBLEMS / "actuator" / "snap-through.yaml"


def _with_steps(design, steps):
    return dataclasses.replace(design, loading=dataclasses.replace(design.loading, steps=steps))


@pytest.mark.parametrize("path", [ROW10, PROBLEMS / "paper" / "table2" / "row03.yaml",
                                  PROBLEMS / "both-tendons.yaml"])
def test_excursion_is_the_path_length_difference(path):
    design = load_problem(path).design if "objective" in path.read_text() else tpsopt.load_design(path)
    curve = load(design).curve
    for t in [c[len("excursion_"):-3] for c in curve if c.startswith("excursion_")]:
        expected = curve[f"path_length_{t}_mm"].iloc[0] - curve[f"path_length_{t}_mm"]
        assert np.abs(curve[f"excursion_{t}_mm"] - expected).max() <= 1e-9
        assert np.abs(curve[f"stroke_{t}_mm"] - expected).max() <= 1e-9  # a rigid cable: stroke = excursion


def test_brands_relation_at_the_quadratures_order():
    """Excursion against the integral of the moment arms over the joint angles: the error falls
    about 16-fold per halving of the step (fourth order) and is below 1e-7 mm at 200 steps."""
    design = tpsopt.load_design(ROW10)
    errors = []
    for steps in (25, 50, 100, 200):
        result = load(_with_steps(design, steps))
        c = result.curve
        brand = sum(path_integral(result.tensions_N, c[f"moment_arm_FDP_{j}_mm"].to_numpy(),
                                  np.radians(c[f"theta_{j}_deg"].to_numpy()), result.events)
                    for j in ("MCP", "PIP", "DIP"))
        errors.append(float(np.abs(brand - c["excursion_FDP_mm"].to_numpy()).max()))
    orders = [math.log2(a / b) for a, b in zip(errors[:-1], errors[1:], strict=True)]
    assert min(orders) > 3.5, (errors, orders)
    assert errors[-1] < 1e-7


@pytest.mark.parametrize("path", [ROW10, PROBLEMS / "friction-glove.yaml", PROBLEMS / "extensor-return.yaml", SNAP,
                                  PROBLEMS / "paper" / "table2" / "row07.yaml"])
def test_work_is_stored_plus_dissipated(path):
    design = load_problem(path).design if "objective" in path.read_text() else tpsopt.load_design(path)
    result = tpsopt.simulate(design)
    s = result.summary
    assert not result.failure
    lost = s.get("dissipated_Nmm", 0.0)
    assert abs(s["work_Nmm"] - s["stored_energy_Nmm"] - lost) <= 1e-6 * s["work_Nmm"]
    assert (lost > 1.0) == design.has_friction  # friction dissipates; without it nothing is lost


def test_a_cable_stiffness_adds_its_stretch_and_its_energy():
    design = tpsopt.design_from_dict({**_row10_data(), "actuator": {"stiffness_N_per_mm": 4.0,
                                                                    "sheath_mm_per_N": 0.05}})
    rigid = load(tpsopt.load_design(ROW10)).summary
    s = load(design).summary
    c = 1 / 4.0 + 0.05
    assert s["excursion_mm"]["FDP"] == pytest.approx(rigid["excursion_mm"]["FDP"], abs=1e-12)
    assert s["stroke_mm"] == pytest.approx(rigid["stroke_mm"] + c * 8.0, abs=1e-12)
    assert s["stored_energy_Nmm"] == pytest.approx(rigid["stored_energy_Nmm"] + 0.5 * c * 64.0, abs=1e-9)
    assert abs(s["energy_balance_Nmm"]) <= 1e-6 * s["work_Nmm"]


def test_stroke_control_gives_the_tension_controlled_states_where_that_path_is_monotone():
    design = tpsopt.load_design(ROW10)
    by_tension = load(design, at=[3.0])
    strokes = [by_tension.column("stroke_mm")[by_tension.index_at(t)] for t in (3.0, 8.0)]
    by_stroke = simulate_stroke(design, strokes)
    assert by_stroke.converged
    for t, s in zip((3.0, 8.0), strokes, strict=True):
        k = [i for i, e in enumerate(by_stroke.events)
             if e == "at" and abs(by_stroke.column("stroke_mm")[i] - s) < 1e-12]
        assert by_stroke.tensions_N[k[0]] == pytest.approx(t, abs=1e-9)
        assert np.abs(by_stroke.states[:, k[0]] - by_tension.state_at(t)).max() <= 1e-9
    assert by_stroke.summary["lock_tension_N"] == pytest.approx(by_tension.summary["lock_tension_N"], abs=1e-9)
    assert by_stroke.summary["folds"] == []


def test_stroke_control_passes_a_fold_that_tension_control_cannot():
    design = tpsopt.load_design(SNAP)
    pulled = load(dataclasses.replace(design, loading=dataclasses.replace(design.loading, control="tension",
                                                                          stroke_mm=(), tension_N=5.0)))
    assert pulled.failure and "fold" in pulled.failure
    result = simulate_stroke(design)
    s = result.summary
    assert result.converged and s["max_residual_Nmm"] < 1e-9
    fold = s["folds"][0]
    assert fold["tension_N"] == pytest.approx(float(pulled.tensions_N.max()), abs=0.05)  # where tension control stopped
    assert fold["jumps_to_stroke_mm"] > fold["stroke_mm"] + 10  # the jump tension control would make
    def steps_of(r):
        k = [i for i, e in enumerate(r.events) if e in ("start", "step")]
        return r.tensions_N[k], r.column("stroke_mm")[k]

    tension, stroke = steps_of(result)
    assert (np.diff(stroke) > 0).all()
    assert (np.diff(tension) < 0).any()  # the tension falls past the fold while the stroke grows
    # continuous: with steps half as long the largest change of tension between steps halves (a jump would not)
    finer, _ = steps_of(simulate_stroke(_with_steps(design, 2 * design.loading.steps)))
    assert np.abs(np.diff(finer)).max() < 0.6 * np.abs(np.diff(tension)).max()
    assert np.abs(result.column("stroke_mm")[[k for k, e in enumerate(result.events) if e == "at"]]
                  - np.array(design.loading.stroke_mm)).max() < 1e-9


def test_simulate_stroke_on_the_command_line_writes_the_force_stroke_figure(tmp_path):
    code, summary = run_cli(["simulate", str(SNAP), "--json"], tmp_path / "out")
    assert code == 0 and summary["control"] == "stroke" and summary["folds"]
    assert (tmp_path / "out" / "force-stroke.png").stat().st_size > 10_000
    assert summary["actuator"]["meets"] and summary["actuator"]["delivers_mm"] == 40.0


def _row10_data():
    import yaml

    return yaml.safe_load(ROW10.read_text())


@pytest.mark.parametrize("change, path, words", [
    ({"loading": {"control": "stroke", "stroke_mm": -3}}, "loading.stroke_mm", "from 0.001 to 1000 mm"),
    ({"loading": {"control": "stroke", "stroke_mm": [10, 0]}}, "loading.stroke_mm[1]", "from 0.001 to 1000 mm"),
    ({"loading": {"control": "stroke"}}, "loading.stroke_mm", "required"),
    ({"loading": {"control": "stroke", "stroke_mm": 10, "tension_N": 8}}, "loading.tension_N", "follows"),
    ({"loading": {"control": "position"}}, "loading.control", "tension, stroke"),
    ({"loading": {"tension_N": 8, "stroke_mm": 10}}, "loading.stroke_mm", "control: stroke"),
    ({"actuator": {"spool": {"radius_mm": 5, "turns": 2}}}, "actuator.spool.torque_Nmm", "required"),
    ({"actuator": {"stiffness_N_per_mm": 0}}, "actuator.stiffness_N_per_mm", "from 0.001"),
    ({"actuator": {"stiffness_N_per_mm": -2}}, "actuator.stiffness_N_per_mm", "from 0.001"),
    ({"actuator": {"spool": {"radius_mm": 5, "torque_Nmm": 100, "turns": 2}, "tension_N_max": 10}},
     "actuator.spool", "not both"),
    ({"actuator": {"sheath": 1}}, "actuator.sheath", "unknown key"),
])
def test_bad_actuator_input_is_one_line_naming_the_key(tmp_path, change, path, words):
    import yaml

    data = {**_row10_data(), **change}
    with pytest.raises(ConfigError) as raised:
        tpsopt.design_from_dict(data)
    assert str(raised.value).startswith(f"{path}:") and words in str(raised.value)
    file = tmp_path / "bad.yaml"
    file.write_text(yaml.safe_dump(data))
    code, out = run_cli(["simulate", str(file)], tmp_path / "out")
    assert code == 2 and not (tmp_path / "out").exists()


def test_a_stroke_beyond_full_flexion_is_refused_with_the_greatest_reachable(tmp_path):
    with pytest.raises(ConfigError, match=r"--stroke: 60 mm is beyond .* at most 39.29 mm"):
        tpsopt.simulate(tpsopt.load_design(ROW10), stroke_mm=60, stroke_path="--stroke")
    code, _ = run_cli(["simulate", str(ROW10), "--stroke", "60"], tmp_path / "out")
    assert code == 2 and not (tmp_path / "out").exists()


def test_a_spool_sets_the_actuators_limits_and_check_reports_stroke_and_work(tmp_path):
    design = tpsopt.design_from_dict({**_row10_data(), "actuator": {"spool": {"radius_mm": 5.0, "torque_Nmm": 30.0,
                                                                              "turns": 1.0}}})
    s = tpsopt.simulate(design).summary
    assert s["actuator"]["delivers_N"] == pytest.approx(6.0) and s["actuator"]["delivers_mm"] == pytest.approx(
        2 * math.pi * 5.0)
    assert not s["actuator"]["meets"] and len(s["actuator"]["short_of"]) == 2  # 8 N and 37 mm asked of it
    assert tpsopt.design_from_dict(design.to_dict()) == design  # written and read back
    spec = tmp_path / "spec.yaml"
    spec.write_text("name: stroke spec\ntension_N: 8.0\nrequirements: {stroke_mm_max: 35.0, work_Nmm_max: 140.0}\n")
    code, r = run_cli(["check", str(spec), str(ROW10), "--json"], None)
    rows = {q["requirement"]: q for q in r["requirements"]}
    assert code == 1
    assert rows["actuator stroke at 8 N"]["value"] == pytest.approx(s["stroke_mm"], abs=1e-9)
    assert not rows["actuator stroke at 8 N"]["passed"] and rows["actuator work at 8 N"]["passed"]


def test_the_least_stroke_optimum_is_the_loadings_stroke(shipped_solve):
    code, summary, _, result = shipped_solve("min-stroke-full-flexion.yaml")
    assert code == 0 and summary["objective"]["quantity"] == "stroke"
    loaded = tpsopt.simulate(result.design)
    assert loaded.summary["stroke_mm"] == pytest.approx(summary["objective"]["value"], abs=1e-6)
    assert loaded.rof_at(result.design.loading.tension_N) >= 270 - 1e-5
    # shorter than the orthosis layout's own start (C positions, 0.5 mm pulleys) at its full flexion
    start = load_problem(PROBLEMS / "min-stroke-full-flexion.yaml").design
    full = tpsopt.simulate(start, tension_N=15.0).summary
    assert summary["objective"]["value"] < full["stroke_for_rof_mm"]["270"]


def test_work_needs_no_friction_in_solve(tmp_path):
    text = (PROBLEMS / "friction-glove.yaml").read_text()
    problem = tmp_path / "p.yaml"
    problem.write_text(text.replace("constraints: {", "constraints: {work_Nmm_max: 500, ", 1))
    code, out = run_cli(["solve", str(problem)], tmp_path / "out")
    assert code == 2 and not (tmp_path / "out").exists()


def test_sweep_rows_carry_stroke_and_work():
    from tpsopt.solvers.batch import evaluate

    designs = [tpsopt.load_design(ROW10), tpsopt.load_design(PROBLEMS / "paper" / "table2" / "row03.yaml")]
    table = evaluate(designs)
    for design, row in zip(designs, table.to_dict("records"), strict=True):
        s = load(design).summary
        assert row["stroke_mm"] == pytest.approx(s["stroke_mm"], abs=1e-9)
        assert row["work_Nmm"] == pytest.approx(s["work_Nmm"], rel=1e-6)  # stored energy = the integrated work


def test_summary_json_keys_are_plain(tmp_path):
    code, summary = run_cli(["simulate", str(ROW10), "--json"], None)
    assert code == 0
    json.dumps(summary)
    assert set(summary["stroke_for_rof_mm"]) == set(summary["tension_for_rof_N"])


def test_a_pareto_front_of_rof_against_stroke(tmp_path):
    code, r = run_cli(["pareto", str(PROBLEMS / "orthosis.yaml"), "--vary", "stroke_mm_max=30:33:2"], tmp_path / "out")
    assert code == 0, r
    table = __import__("pandas").read_csv(tmp_path / "out" / "pareto.csv")
    verified = table[table["verified"]].sort_values("bound_stroke_mm_max")
    assert len(verified) >= 2  # the two bounds asked for (and where the front turns, if found)
    for _, point in verified.iterrows():  # each verified point's own loading meets its stroke bound
        assert point["verified_stroke_mm"] <= point["bound_stroke_mm_max"] + 1e-6
    assert verified["objective_rof_deg"].is_monotonic_increasing  # a longer stroke allowed: no less ROF


SPOOL = PROBLEMS / "actuator" / "spool-flexor-extensor.yaml"


def test_the_spools_extensor_tension_against_a_closed_form_on_one_joint():
    """One joint: the PIP and DIP lock straight (limits 0 deg, neutral -0.5 deg: they lock within
    the first newtons) and the extensor spans the MCP only. Then the FDP's path G - Q - S - insertion
    changes only in |G - Q(theta)|, Q turning about the MCP pivot with the proximal phalanx, so the
    extensor's tension is in closed form,
    max(0, P + k (r theta - rho (|G - Q0| - |G - Q(theta)| + c T)))."""
    from tpsopt.model.geometry import finger_geometry
    from tpsopt.solvers.model_inputs import layout_of, parameters_of

    data = {"finger": {"neutral_deg": [0.0, -0.5, -0.5], "limits_deg": [90.0, 0.0, 0.0]},
            "pulleys": [{"name": "A2", "phalanx": "proximal", "at": "C"}],
            "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": "C"}},
                        "extensor": {"insertion": {"phalanx": "proximal"}, "preload_N": 1.0,
                                     "stiffness_N_per_mm": 0.8, "moment_arm_mm": 3.0, "spool_ratio": 0.5}},
            "loading": {"tension_N": 6.0}, "actuator": {"stiffness_N_per_mm": 20.0}}
    design = tpsopt.design_from_dict(data)
    result = load(design)
    assert result.converged
    layout = layout_of(design)
    at_rest = finger_geometry(layout, parameters_of(design), [0.0, 0.0, 0.0])
    pivot, q0 = np.array(at_rest.pivots[0], dtype=float), np.array(at_rest.pulleys[0].q, dtype=float)
    ground = np.array(design.finger.ground_pulley_mm)
    straight = (result.locked[1] & result.locked[2])  # the states with PIP and DIP locked straight
    assert straight.sum() > 150
    theta = np.radians(result.column("theta_MCP_deg"))[straight]
    assert np.abs(result.column("theta_PIP_deg")[straight]).max() < 1e-12 and theta.max() > 0.5
    c, s_ = np.cos(-theta), np.sin(-theta)
    q = pivot[:, None] + np.vstack([c * (q0[0] - pivot[0]) - s_ * (q0[1] - pivot[1]),
                                    s_ * (q0[0] - pivot[0]) + c * (q0[1] - pivot[1])])
    pulled = np.linalg.norm(ground - q0) - np.linalg.norm(ground[:, None] - q, axis=0) \
        + result.tensions_N[straight] / 20.0
    expected = np.maximum(0.0, 1.0 + 0.8 * (3.0 * theta - 0.5 * pulled))
    assert np.abs(result.column("extensor_tension_N")[straight] - expected).max() < 1e-9
    s = result.summary
    assert abs(s["energy_balance_Nmm"]) < 1e-6 * s["work_Nmm"]  # the motor's work: the flexor's less the extensor's


def test_the_spool_design_stays_taut_and_balances_its_energy():
    result = tpsopt.simulate(tpsopt.load_design(SPOOL))
    s = result.summary
    least, most = s["extensor_tension_range_N"]
    assert result.converged and least > 0.5 and most < 4.0
    assert abs(s["energy_balance_Nmm"]) < 1e-6 * s["work_Nmm"]
    # with the ratio, the extensor fights less than the same cable anchored (ratio 0 would be the band model)
    anchored = tpsopt.simulate(dataclasses.replace(result.design, extensor=dataclasses.replace(
        result.design.extensor, spool_ratio=None))).summary
    assert s["rof_deg"]["12.0"] > anchored["rof_deg"]["12.0"] + 5


def test_a_zero_radius_ratio_is_refused(tmp_path):
    import yaml

    data = yaml.safe_load(SPOOL.read_text())
    data["tendons"]["extensor"]["spool_ratio"] = 0
    with pytest.raises(ConfigError, match=r"^tendons.extensor.spool_ratio: must be greater than 0"):
        tpsopt.design_from_dict(data)
    file = tmp_path / "bad.yaml"
    file.write_text(yaml.safe_dump(data))
    code, _ = run_cli(["simulate", str(file)], tmp_path / "out")
    assert code == 2 and not (tmp_path / "out").exists()


def test_solve_chooses_the_spools_ratio(shipped_solve):
    code, summary, _, result = shipped_solve("spool-extensor.yaml")
    assert code == 0
    ratio = result.design.extensor.spool_ratio
    least, most = tpsopt.simulate(result.design).summary["extensor_tension_range_N"]
    assert least >= 1.5 - 1e-6 and most <= 4.0 + 1e-6
    # a slightly larger ratio (more ROF) would let the extensor fall below its least tension
    looser = dataclasses.replace(result.design, extensor=dataclasses.replace(result.design.extensor,
                                                                             spool_ratio=ratio * 1.01))
    s = tpsopt.simulate(looser).summary
    assert s["extensor_tension_range_N"][0] < 1.5 and s["rof_deg"]["12.0"] > summary["rof_deg"]


def test_plot_force_stroke_draws_into_the_given_axes():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tpsopt.output.plots import plot_force_stroke

    result = tpsopt.simulate(load_problem(PROBLEMS / "both-tendons.yaml").design)
    fig, (left, right) = plt.subplots(1, 2)
    ax = plot_force_stroke(result.curve, right, tension_limit_N=9.0, stroke_limit_mm=30.0)
    assert ax is right and not left.lines
    labels = [line.get_label() for line in ax.lines]
    assert {"FDP", "FDS", "actuator 9 N", "actuator 30 mm"} <= set(labels)
    fdp = next(line for line in ax.lines if line.get_label() == "FDP")
    steps = result.curve[~result.curve["event"].isin(("at",))]
    assert np.allclose(fdp.get_xdata(), steps["stroke_FDP_mm"]) and np.allclose(fdp.get_ydata(), steps["tension_FDP_N"])
    plt.close(fig)
