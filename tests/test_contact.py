"""Contact with an object (``tpsopt.model.contact``): a cylinder or a plane touched by the
phalanges (each a capsule: the palmar edge with rounded ends, the fingertip's pad), a
frictionless complementarity per phalanx.

References: this file's own kinematics and contact geometry (a pin chain, each phalanx a capsule
around its axis of the bone's half width, the nearest point to the cylinder), with which every
converged state must balance to 1e-9 N mm and meet the complementarity; the free-flexion
simulation, which the finger follows exactly until it touches; the program against its
verification; the stroke-controlled loading, which shows where a tension-controlled one stops at
a fold.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from tests.conftest import PROBLEMS, free_a2_problem
from tests.test_extensor import BALANCE_NMM, ROW10, _chain
from tests.test_folds import check_corner_fold, stated_tension, stroke_past
from tpsopt import load_design, simulate
from tpsopt.design.errors import ConfigError
from tpsopt.design.schema import read_design
from tpsopt.names import JOINTS, PHALANGES

CYLINDER = {"kind": "cylinder", "diameter_mm": 40.0, "centre_mm": [30.0, -26.0], "friction": 0.5}
GAP_TOL_MM = 1e-9
FORCE_TOL_N = 1e-9


def _design(grasped=CYLINDER, **extra):
    data = yaml.safe_load(ROW10.read_text())
    data["object"] = grasped
    data.update(extra)
    return read_design(data)


def _capsules(design, theta):
    """Each phalanx's contact capsule from this file's own pin chain: the joint centres, the ends
    of each axis segment (between the flexures) and the radius (the bone's half width)."""
    centres, angles = _chain(theta, design.finger.lengths_mm)
    flex = design.finger.flexure_length_mm / 2
    axes = []
    for i in range(3):
        axis = np.array([math.cos(angles[i]), math.sin(angles[i])])
        axes.append([centres[i] + xi * axis for xi in (flex, design.finger.lengths_mm[i] - flex)])
    return centres, axes, design.finger.bone_width_mm / 2


def _nearest(a, b, centre, radius):
    """A capsule's (axis a-b, radius) gap to a circle's centre (less its radius later), and its
    surface point nearest the centre."""
    on_axis = a + np.clip((centre - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0) * (b - a)
    toward = (centre - on_axis) / np.linalg.norm(centre - on_axis)
    return np.linalg.norm(centre - on_axis) - radius, on_axis + radius * toward


def test_every_contact_state_balances_and_meets_the_complementarity():
    """A 40 mm cylinder: the finger touches, wraps (proximal, middle, distal in turn) and squeezes.
    At every recorded state, from this file's geometry: each phalanx's gap to the cylinder >= 0,
    its push >= 0 and one of them zero; every free joint balances the tendon's moment, the
    pushes' moments (at the nearest points, along the normals) and its spring to 1e-9 N mm."""
    design = _design()
    run = simulate(design, tension_N=8.0)
    assert run.failure is None
    centre, radius = np.array(CYLINDER["centre_mm"]), CYLINDER["diameter_mm"] / 2
    k = np.array(design.finger.stiffness_Nmm_per_deg) * 180 / math.pi
    touched = set()
    for s in range(run.states.shape[1]):
        theta = run.states[:3, s]
        centres, axes, r_capsule = _capsules(design, theta)
        moments = np.array([run.tensions_N[s] * run.column(f"moment_arm_FDP_{j}_mm")[s] for j in JOINTS])
        moments -= k * (theta - np.radians(design.finger.neutral_deg))
        for i, (a, b) in enumerate(axes):
            distance, point = _nearest(a, b, centre, r_capsule)
            gap = distance - radius
            push = run.column(f"contact_force_{PHALANGES[i]}_N")[s]
            assert gap >= -GAP_TOL_MM and push >= -FORCE_TOL_N and min(gap, push) <= 1e-9
            force = push * (point - centre) / np.linalg.norm(point - centre)
            for j in range(i + 1):
                r = point - centres[j]
                moments[j] -= r[0] * force[1] - r[1] * force[0]
            if push > 1e-6:
                touched.add(PHALANGES[i])
        free = theta < np.radians(design.finger.limits_deg) - 1e-9
        assert np.abs(moments[free]).max(initial=0.0) <= BALANCE_NMM
    assert touched == set(PHALANGES)  # it wrapped
    assert run.summary["grasp_force_N"] == pytest.approx(sum(c["force_N"] for c in run.summary["contacts"].values()))


def test_until_it_touches_the_finger_flexes_as_without_the_object():
    """Contact onset: the states before the first push are the free finger's (1e-12 rad), and the
    first push comes in the step where the free finger's nearest palmar point reaches the surface."""
    free = simulate(load_design(ROW10), tension_N=8.0)
    run = simulate(_design(), tension_N=8.0)
    pushes = np.vstack([run.column(f"contact_force_{p}_N") for p in PHALANGES]).sum(axis=0)
    first = int(np.argmax(pushes > 1e-12))
    assert first > 0
    assert np.allclose(run.states[:3, :first], free.states[:3, :first], atol=1e-12, rtol=0)
    centre, radius = np.array(CYLINDER["centre_mm"]), CYLINDER["diameter_mm"] / 2

    def gap(theta):
        _, axes, r_capsule = _capsules(run.design, theta)
        return min(_nearest(a, b, centre, r_capsule)[0] - radius for a, b in axes)

    assert gap(free.states[:3, first - 1]) > 0 > gap(free.states[:3, first])


def test_a_plane_and_the_object_in_design_files(tmp_path):
    """Read, written back as given; an object that cuts into the finger at rest is refused with
    its key, and a malformed one with the key path."""
    plane = {"kind": "plane", "point_mm": [40.0, -45.0], "normal": [0.0, 2.0], "friction": 0.3}
    design = _design(plane)
    assert design.grasped.normal_deg == pytest.approx(90.0)
    run = simulate(design, tension_N=3.0)
    assert run.failure is None and run.summary["contacts"]["distal"]["force_N"] > 0  # the fingertip on a table
    for d in (design, _design()):
        d.to_yaml(tmp_path / "d.yaml")
        back = load_design(tmp_path / "d.yaml").grasped
        assert back.kind == d.grasped.kind
        assert np.allclose(list(vars(back).values())[1:], list(vars(d.grasped).values())[1:], atol=1e-9)
    with pytest.raises(ConfigError, match=r"^object: cuts .* into the proximal phalanx at rest"):
        simulate(_design({**plane, "point_mm": [40.0, 0.0]}))
    refused = {r"^object.kind: ": {"kind": "sphere"}, r"^object.normal: ": {**plane, "normal": [0, 0]},
               r"^object.diameter_mm: ": {**CYLINDER, "diameter_mm": -1.0},
               r"^object.normal: unknown key": {**CYLINDER, "normal": [0, 1]}}
    for where, grasped in refused.items():
        with pytest.raises(ConfigError, match=where):
            _design(grasped)


def test_solve_maximises_the_grasp_force():
    """problems/cylinder-grasp.yaml: the program's grasp force (the sum of its contact unknowns)
    agrees with the loading from zero, no screened sample does better, and the bound binds: the
    plain C-C placement grasps harder but bowstrings past 9 mm."""
    import dataclasses

    from tpsopt.design.problem import load_problem
    from tpsopt.optimize.multistart import solve

    problem = load_problem(PROBLEMS / "cylinder-grasp.yaml")
    problem = dataclasses.replace(problem, starts={**problem.starts, "count": 2, "grid": False, "screen": 128})
    result = solve(problem)
    assert result.succeeded and not result.warnings
    value = result.summary["objective"]["value"]
    assert result.best.program["grasp_force_N"] == pytest.approx(result.best.verified["grasp_force_N"], abs=1e-5)
    assert result.screen.best is None or result.screen.best.objective <= value + 1e-3
    plain = simulate(problem.design).summary
    assert plain["grasp_force_N"] > value and plain["bowstringing_mm"] > problem.constraints["bowstringing_mm_max"]
    assert result.summary["margins"]["bowstringing_mm"] == pytest.approx(0.0, abs=1e-4)


def test_a_grasp_bound_needs_an_object():
    from tpsopt.design.problem import read_problem

    data = free_a2_problem(constraints={"grasp_force_N_min": 1.0})
    with pytest.raises(ConfigError, match="^constraints.grasp_force_N_min: needs an object"):
        read_problem(data, name="p")
    data["objective"], data["constraints"] = {"maximize": "grasp_force"}, {}
    with pytest.raises(ConfigError, match="^objective.maximize: grasp_force needs an object"):
        read_problem(data, name="p")


def test_check_tests_grasp_fingertip_and_rest_requirements():
    """``check`` takes ``grasp_force_N_min``, ``fingertip_force_N_min`` and
    ``residual_flexion_deg_max`` from the loading's summary; a design without what they need is
    an error that says so."""
    from tpsopt.design.spec import read_spec
    from tpsopt.specs.check import check

    design = _design()
    summary = simulate(design).summary
    grasp, tip = summary["grasp_force_N"], summary["fingertip_force_N"]
    met = read_spec({"tension_N": 8.0, "requirements": {"grasp_force_N_min": grasp * 0.99,
                                                        "fingertip_force_N_min": tip * 0.99,
                                                        "residual_flexion_deg_max": 1.0}})
    assert check(met, design, suggest=False).passed
    unmet = read_spec({"tension_N": 8.0, "requirements": {"grasp_force_N_min": grasp * 1.01}})
    result = check(unmet, design, suggest=False)
    assert not result.passed and result.requirements[0].value == pytest.approx(grasp)
    with pytest.raises(ConfigError, match="^requirements.grasp_force_N_min: needs an object"):
        check(unmet, load_design(ROW10), suggest=False)


def _both_tendons_grasp(share):
    data = yaml.safe_load((PROBLEMS / "both-tendons.yaml").read_text())
    for p in data["pulleys"]:
        if isinstance(p["at"], dict):
            p["at"] = p["at"]["start"]
    for key in ("objective", "constraints", "starts"):
        data.pop(key)
    data["loading"] = {"tension_N": 8.0, "fds_share": share}
    data["object"] = CYLINDER
    return read_design(data)


def test_each_tendon_has_its_share_of_the_grasp():
    """Both tendons on a cylinder: ``grasp_share_N`` splits the grasp force by the moments that
    cause it (FDP, FDS, springs), the parts summing to it (1e-9 N); as the FDS takes more of the
    tension (``fds_share`` 0.2 to 0.8) the FDP's part falls, the FDS's rises past it, and the
    posture changes (the DIP, which only the FDP spans, opens)."""
    rows = []
    for share in (0.2, 0.4, 0.6, 0.8):
        summary = simulate(_both_tendons_grasp(share)).summary
        parts = summary["grasp_share_N"]
        assert set(parts) == {"FDP", "FDS", "springs and loads"}
        assert sum(parts.values()) == pytest.approx(summary["grasp_force_N"], abs=1e-9)
        rows.append((parts["FDP"], parts["FDS"], summary["theta_deg"]["DIP"]))
    fdp, fds, dip = (np.array(c) for c in zip(*rows, strict=True))
    assert (np.diff(fdp) < 0).all() and fds[0] < fdp[0] and fds[-1] > fdp[-1]
    assert (np.diff(dip) < 0).all()


def test_a_sweep_of_the_fds_share_with_an_object_has_the_grasp_columns(tmp_path):
    """``sweep`` over ``loading.fds_share`` with an object: the batch's grasp and fingertip forces
    and posture are simulate's."""
    import pandas as pd

    from tpsopt.output.sweep_folder import run_sweep
    from tpsopt.studies.sweep import load_sweep

    data = yaml.safe_load((PROBLEMS / "both-tendons.yaml").read_text())
    for p in data["pulleys"]:
        if isinstance(p["at"], dict):
            p["at"] = p["at"]["start"]
    sweep = {"name": "share-grasp", "pulleys": data["pulleys"], "tendons": data["tendons"], "object": CYLINDER,
             "loading": {"tension_N": 8.0, "fds_share": {"uniform": [0.2, 0.8]}},
             "samples": {"count": 8, "method": "sobol", "seed": 0}}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(sweep))
    summary = run_sweep(load_sweep(tmp_path / "s.yaml"), tmp_path / "out", workers=1)
    assert summary["evaluated"] == 8 and summary["failed"] == 0
    row = pd.read_parquet(tmp_path / "out" / "results.parquet").iloc[5]
    one = simulate(_both_tendons_grasp(float(row["value:loading.fds_share"]))).summary
    assert row["grasp_force_N"] == pytest.approx(one["grasp_force_N"], abs=1e-9)
    assert row["fingertip_force_N"] == pytest.approx(one["fingertip_force_N"], abs=1e-9)
    assert row["theta_DIP_deg"] == pytest.approx(one["theta_deg"]["DIP"], abs=1e-9)


THUMB = {"kind": "cylinder", "diameter_mm": 20.0, "centre_mm": [-3.28, -23.26], "friction": 0.8}


def test_a_held_fingertip_stays_put_and_balances_by_virtual_work():
    """``tpsopt.solvers.pinch``: a thumb pad (a 20 mm cylinder) in the fingertip's way. From the
    bisected onset, where the frictionless loading first pushes the distal phalanx, the held
    point stays where it touched (1e-9 mm), and at every held state the object's force F times
    the held point's Jacobian (central differences of the geometry) balances the tendon's and the
    springs' moments at the free joints (1e-7 N mm, the differences' round-off)."""
    from tpsopt.model.geometry import finger_geometry
    from tpsopt.model.statics import evaluate
    from tpsopt.solvers.model_inputs import layout_of, parameters_of
    from tpsopt.solvers.pinch import _contact_place, held_point, pinch

    design = _design(THUMB, loading={"tension_N": 12.0})
    loading = simulate(design)
    held = pinch(loading, steps=40)
    s = held.summary
    # 4.43 N: the fingertip's rounded pad meets the thumb (4.55 N when only the palmar edge could)
    assert s["holds"] and s["onset_N"] == pytest.approx(4.43, abs=0.01) and s["end_N"] == pytest.approx(12.0)
    layout, params = layout_of(design), parameters_of(design)
    before = np.nonzero(loading.column("contact_force_distal_N") > 1e-12)[0][0]
    assert loading.tensions_N[before - 1] <= s["onset_N"] <= loading.tensions_N[before]
    _, local, _ = _contact_place(layout, params, held.states[0])  # where it touched, on the rounded pad
    start = np.array(held_point(finger_geometry(layout, params, list(held.states[0])), local))
    k = np.array(design.finger.stiffness_Nmm_per_deg) * 180 / math.pi
    for t, x, force in zip(held.tensions_N, held.states, held.force_N, strict=True):
        here = np.array(held_point(finger_geometry(layout, params, list(x)), local))
        assert np.abs(here - start).max() <= 1e-9
        jac = np.zeros((2, 3))
        for j in range(3):
            dx = np.zeros_like(x)
            dx[j] = 1e-6
            plus = held_point(finger_geometry(layout, params, list(x + dx)), local)
            minus = held_point(finger_geometry(layout, params, list(x - dx)), local)
            jac[:, j] = (np.array(plus) - np.array(minus)) / 2e-6
        tendon = np.array(evaluate(layout, params, list(x), t, 0.0).tendon_moment_Nmm)
        balance = tendon + jac.T @ force - k * x[:3]
        free = x[:3] < np.radians(design.finger.limits_deg) - 1e-9
        assert np.abs(balance[free]).max(initial=0.0) <= 1e-7
    assert s["fingertip_normal_N"] > 3.0 and s["friction_needed"] < 0.8


def test_a_held_fingertip_slips_where_the_friction_cone_ends():
    """With less friction than the pinch needs at the end, it slips at the bisected tension where
    |F_t| / F_n reaches the coefficient (1e-6), and ``simulate`` says so."""
    from tpsopt.solvers.pinch import pinch

    needed = pinch(simulate(_design(THUMB, loading={"tension_N": 12.0})), steps=40).summary["friction_needed"]
    design = _design({**THUMB, "friction": needed / 2}, loading={"tension_N": 12.0})
    held = pinch(simulate(design), steps=40)
    s = held.summary
    assert not s["holds"] and s["slips_at_N"] is not None and s["onset_N"] < s["slips_at_N"] < 12.0
    assert held.friction_needed[-1] == pytest.approx(needed / 2, abs=1e-3)  # the last held step, just before
    assert held.friction_needed.max() <= needed / 2
    assert simulate(_design(THUMB)).column("contact_force_distal_N").max() > 0


def test_a_singular_newton_step_is_not_taken_for_convergence():
    """With PIP and DIP at their limits and the proximal and distal phalanges both on the thumb pad,
    the contact rows leave the Newton system singular: a step is NaN, whose max-norm CasADi's
    norm_inf reports as 0. The unrolled Newton counts such a step as not converged, so the loading
    falls back to its damped, step-halving Newton and goes on (it used to stop at 5.9 N with a
    'non-finite result')."""
    design = _design(THUMB).with_values({"A2.at_mm": 30.0, "A4.at_mm": 14.0})
    run = simulate(design, tension_N=14.5)
    assert run.failure is None and np.isfinite(run.outputs).all()
    assert run.summary["max_residual_Nmm"] <= BALANCE_NMM


def test_a_rof_bound_of_zero_is_refused_where_the_program_would_divide_by_it():
    from tpsopt.design.problem import read_problem

    data = free_a2_problem(object=THUMB, loading={"tension_N": {"free": [2.0, 30.0], "start": 10.0}},
                           objective={"minimize": "tension"},
                           constraints={"rof_deg_min": 0.0, "fingertip_force_N_min": 1.0})
    with pytest.raises(ConfigError, match="^constraints.rof_deg_min: must be greater than 0"):
        read_problem(data, name="p")
    data["constraints"] = {"fingertip_force_N_min": 1.0}  # the least tension for a fingertip force, no ROF
    assert read_problem(data, name="p").constraints["fingertip_force_N_min"] == 1.0
    data["pareto"] = {"vary": {"rof_deg_min": [0.0, 200.0, 3]}}
    with pytest.raises(ConfigError, match="^pareto.vary.rof_deg_min: must sweep ROFs greater than 0"):
        read_problem(data, name="p")


def test_solve_finds_the_least_tension_for_a_held_pinch():
    """problems/thumb-pinch.yaml: ``pinch_force_N_min`` in the program (the first touch at a free
    T_on, then the held state at T with the object's force F at the touched point, F_n >= bound,
    |F_t| <= mu F_n). The optimum's own pinch simulation holds and pushes the bound (1e-4 N); with
    A2 free it needs less tension than with A2 at C; a pinch bound needs an object with friction."""
    import dataclasses

    from tpsopt.design.problem import load_problem, read_problem
    from tpsopt.optimize.multistart import solve
    from tpsopt.solvers.pinch import pinch

    problem = load_problem(PROBLEMS / "thumb-pinch.yaml")
    problem = dataclasses.replace(problem, starts={**problem.starts, "count": 2, "grid": False, "screen": 64})
    result = solve(problem)
    assert result.succeeded and not result.warnings
    held = pinch(result.best.result).summary
    assert held["holds"] and held["fingertip_normal_N"] == pytest.approx(5.0, abs=1e-4)
    assert held["friction_needed"] <= problem.design.grasped.friction
    same_tension = {"A2.at_mm": 21.0, "tension_N": result.values["loading.tension_N"]}
    at_c = pinch(simulate(problem.design.with_values(same_tension)))
    assert at_c.summary["fingertip_normal_N"] < 5.0  # the same tension pinches less with A2 at C
    data = {"pulleys": [{"name": "A2", "phalanx": "proximal", "at": {"free": [15.0, 30.0], "start": "C"}}],
            "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": "C"}}}, "object": {**THUMB, "friction": 0.0},
            "loading": {"tension_N": {"free": [5.0, 40.0], "start": 12.0}},
            "objective": {"minimize": "tension"}, "constraints": {"pinch_force_N_min": 5.0}}
    with pytest.raises(ConfigError, match="^constraints.pinch_force_N_min: needs an object with friction"):
        read_problem(data, name="p")


def test_simulate_writes_the_held_pinch_and_check_tests_it(tmp_path, capsys):
    """``simulate --out`` of a design whose object has friction writes ``pinch.csv`` (the held
    states, forces and friction needed) beside curve.csv; ``check`` tests ``pinch_force_N_min``."""
    import pandas as pd

    from tpsopt.cli import main
    from tpsopt.design.spec import read_spec
    from tpsopt.specs.check import check

    design = _design(THUMB, loading={"tension_N": 12.0})
    design.to_yaml(tmp_path / "d.yaml")
    assert main(["simulate", str(tmp_path / "d.yaml"), "--out", str(tmp_path / "out")]) == 0
    assert "fingertip held     from 4.428 N where it touched" in capsys.readouterr().out
    held = pd.read_csv(tmp_path / "out" / "pinch.csv")
    assert held["tension_N"].iloc[-1] == pytest.approx(12.0) and (held["friction_needed"] <= 0.8).all()
    force = held["normal_N"].iloc[-1]
    met = read_spec({"tension_N": 12.0, "requirements": {"pinch_force_N_min": force * 0.99}})
    unmet = read_spec({"tension_N": 12.0, "requirements": {"pinch_force_N_min": force * 1.01}})
    assert check(met, design, suggest=False).passed and not check(unmet, design, suggest=False).passed


def _random_grasps(count: int, seed: int):
    """``count`` cylinders of 10-60 mm placed at random in front of the palm (those that would
    cut into the straight finger are drawn again), each on the Table 2 row 4 layout with
    hyperextension stops at 0 deg (without them the MCP buckles backward as the fingertip pushes)."""
    base = yaml.safe_load((PROBLEMS / "paper" / "table2" / "row04.yaml").read_text())
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        grasped = {"kind": "cylinder", "diameter_mm": float(rng.uniform(10, 60)),
                   "centre_mm": [float(rng.uniform(-10, 90)), float(rng.uniform(-70, -5))]}
        design = read_design({**base, "finger": {"extension_limits_deg": [0, 0, 0]}, "object": grasped,
                              "loading": {"tension_N": 10.0}})
        try:
            out.append((design, simulate(design)))
        except ConfigError:  # it cuts into the finger at rest: not a grasp
            continue
    return out


@pytest.mark.slow
def test_random_grasps_converge_or_stop_at_a_fold_the_stroke_path_confirms():
    """50 random cylinders (a sphere centred in the finger's plane touches as the cylinder of its
    diameter: the model is sagittal). Each loading to 10 N converges, with every recorded state
    balanced (1e-9 N mm) and every push >= 0, or stops at a fold it states and confirms
    (``tpsopt.solvers.folds``), which an independent check confirms again:

    - a fold ("the path folds at T N"): the stroke-controlled loading of the same design, which
      follows the path through folds, has its first greatest tension past the stop within 2 % of
      T and then falls (a snap: the fingertip slides off the object round its pad);
    - a corner fold ("a corner fold at T N ... rounded fingertip pad"): as
      ``tests.test_folds.check_corner_fold`` checks (stroke control stops there too, at T; the
      contact carried on to T is at the end of the distal phalanx's flat face).

    Measured with seed 3: 36 converge, 12 stop at folds, 2 at corner folds."""
    grasps = _random_grasps(50, seed=3)
    touched = converged = folds = corners = 0
    for design, run in grasps:
        pushes = np.vstack([run.column(f"contact_force_{p}_N") for p in PHALANGES])
        assert pushes.min() >= -FORCE_TOL_N
        touched += pushes.max() > 0
        if run.failure is None:
            assert run.summary["max_residual_Nmm"] <= BALANCE_NMM
            converged += 1
            continue
        if "a corner fold at" in run.failure:
            check_corner_fold(design, run)
            corners += 1
            continue
        stroke, by_stroke = float(run.column("stroke_mm")[-1]), stroke_past(design, run)
        fold = stated_tension(run.failure, "the path folds at")
        tension, strokes = by_stroke.tensions_N, by_stroke.column("stroke_mm")
        after = np.flatnonzero((strokes >= stroke) & (np.r_[np.diff(tension), -np.inf] < 0))
        assert after.size, run.failure  # the tension turns down somewhere past the stop
        peak = int(after[0])
        assert tension[peak] == pytest.approx(fold, rel=0.02) and tension[peak + 1:].min() < tension[peak]
        folds += 1
    assert touched >= 40 and converged >= 30, (touched, converged)
    assert converged + folds + corners == len(grasps)
    assert corners >= 1  # the seed holds the case this test is for


@pytest.mark.slow
def test_random_spheres_in_a_one_finger_hand_converge_or_stop_at_a_stated_fold():
    """20 random balls (10-60 mm, centred up to 0.8 of their radius off the finger's plane) held
    in front of a one-finger hand of the Table 2 row 4 layout, loaded to 10 N: the finger meets
    each as the circle the ball cuts from its plane (diameter 2 sqrt(R^2 - dz^2), to 1e-12 mm),
    and each loading converges or stops at a fold it states and confirms (``the path folds at``,
    ``a corner fold at``), like the cylinders above. Measured with seed 5: all 20 touch, 16
    converge, 4 stop at folds."""
    from tpsopt.design.hand import hand_from_dict
    from tpsopt.solvers.hand import simulate_hand

    base = yaml.safe_load((PROBLEMS / "paper" / "table2" / "row04.yaml").read_text())
    finger = {"base_mm": [0.0, 0.0, 0.0], "finger": {"extension_limits_deg": [0, 0, 0]},
              "pulleys": base["pulleys"], "tendons": base["tendons"]}
    rng = np.random.default_rng(5)
    outcomes = []
    while len(outcomes) < 20:
        radius = float(rng.uniform(5, 30))
        centre = [float(rng.uniform(-10, 90)), float(rng.uniform(-70, -5)), float(rng.uniform(-0.8, 0.8) * radius)]
        data = {"name": "one finger", "fingers": {"a": finger},
                "actuators": {"m": {"routing": "independent", "tendons": [{"finger": "a", "tendon": "FDP"}]}},
                "object": {"kind": "sphere", "diameter_mm": 2 * radius, "centre_mm": centre},
                "loading": {"tension_N": {"m": 10.0}}}
        try:
            result = simulate_hand(hand_from_dict(data))
        except ConfigError:  # it cuts into the finger at rest, or misses its plane: not a grasp
            continue
        section = result.run.fingers[0].design.grasped
        assert section.diameter_mm == pytest.approx(2 * math.sqrt(radius**2 - centre[2] ** 2), abs=1e-12)
        stated = result.failure and ("the path folds at" in result.failure or "a corner fold at" in result.failure)
        assert result.converged or stated, result.failure
        pushes = [result.outputs["a"][f"contact_force_{p}_N"] for p in PHALANGES]
        outcomes.append((result.converged, max(float(np.max(f)) for f in pushes) > 0))
    assert sum(c for c, _ in outcomes) >= 10 and all(t for _, t in outcomes)


def test_the_fingertip_pad_radius_is_a_design_value(tmp_path):
    """``finger.pad_radius_mm``: the distal phalanx's capsule. Equal to half the bone width it is
    the default, bit for bit; a fuller pad (5 mm) meets the thumb earlier; it round-trips through a
    design file; a value out of range is one line naming the key."""
    from tpsopt.solvers.pinch import pinch

    def onset(**finger):
        design = _design(THUMB, loading={"tension_N": 12.0}, **({"finger": finger} if finger else {}))
        return design, pinch(simulate(design)).summary["onset_N"]

    plain, at_default = onset()
    same, at_half = onset(pad_radius_mm=plain.finger.bone_width_mm / 2)
    assert at_half == at_default
    assert np.array_equal(simulate(plain).states, simulate(same).states)
    fuller, at_fuller = onset(pad_radius_mm=5.0)
    assert at_fuller < at_default - 0.05
    fuller.to_yaml(tmp_path / "pad.yaml")
    assert load_design(tmp_path / "pad.yaml").finger.pad_radius_mm == 5.0
    with pytest.raises(ConfigError, match=r"^finger\.pad_radius_mm: must be from 0\.5 to 25 mm; got 30"):
        _design(THUMB, finger={"pad_radius_mm": 30.0})
