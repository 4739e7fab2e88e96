"""Tendon friction while the tendon is pulled (the capstan law at every path corner).

References: the capstan law T_out / T_in = exp(-mu phi), phi from the path's own segment vectors
(``arccos`` of their dot product, an independent formula from the model's); the total wrap of a
sheath-like routing (all turns one way) from the directions of the first and last segments; the
frictionless model (None: the same code as before friction existed; 0: equal to 1e-12).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import PROBLEMS
from tpsopt import load_design, simulate
from tpsopt.design.errors import ConfigError
from tpsopt.design.schema import read_design
from tpsopt.model.friction import ACTUATOR_DIRECTION
from tpsopt.model.geometry import finger_geometry
from tpsopt.model.statics import evaluate
from tpsopt.model.tendon import tendon_path
from tpsopt.solvers.model_inputs import layout_of, parameters_of

TABLE2 = sorted((PROBLEMS / "paper" / "table2").glob("row*.yaml"))
ROW10 = PROBLEMS / "paper" / "table2" / "row10.yaml"


def with_friction(design, mu, ground=None):
    values = {f"{p.name}.friction": (0.0 if p.flexible else mu) for p in design.pulleys}
    return design.with_values({**values, "ground_friction": mu if ground is None else ground})


@pytest.mark.parametrize("path", TABLE2, ids=[p.stem for p in TABLE2])
def test_zero_friction_is_the_frictionless_model(path):
    """Every Table 2 row: friction coefficients of 0 give the frictionless results bit for bit
    (every capstan factor is exp(-0) = 1.0 exactly, and the stress keeps Eq. 9's operations)."""
    design = load_design(path)
    a, b = simulate(design).summary, simulate(with_friction(design, 0.0)).summary
    assert not design.has_friction
    for key in ("rof_deg", "theta_deg", "lock_tension_N", "bowstringing_by_joint_mm", "stress_by_pulley_MPa"):
        assert a[key] == b[key], key


def _cross(a, b) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _segments(path):
    points = np.array([p.position for p in path], dtype=float)
    vectors = np.diff(points, axis=0)
    return vectors / np.linalg.norm(vectors, axis=1)[:, None]


def test_each_corner_follows_the_capstan_law():
    """Segment tensions drop by exp(-mu phi) at every corner, phi the angle between the segments
    (from arccos of their directions), the ground pulley's from the actuator's direction."""
    mu = 0.3
    design = with_friction(load_design(ROW10), mu)
    layout, params = layout_of(design), parameters_of(design)
    state = np.radians([40.0, 60.0, 30.0])
    statics = evaluate(layout, params, state, 8.0, 0.0)
    path = statics.paths["FDP"]
    directions = np.vstack([ACTUATOR_DIRECTION, _segments(path)])
    tension = [statics.segment_tension_N("FDP", k) for k in range(len(path) - 1)]
    before = 8.0
    for k, t in enumerate(tension):
        phi = math.acos(np.clip(directions[k] @ directions[k + 1], -1, 1))
        assert t == pytest.approx(before * math.exp(-mu * phi), rel=1e-12)
        before = t


def test_a_sheath_like_routing_follows_the_total_wrap_angle():
    """Many small wraps turning one way (six guides along a flexed finger, no ground friction):
    the tension at the insertion is T exp(-mu Theta), Theta the total turn of the tendon's
    direction from its first segment to its last."""
    mu = 0.25
    guides = [{"name": f"G{k}", "phalanx": ph, "at": at, "width_mm": 1.0, "friction": mu}
              for k, (ph, at) in enumerate([("proximal", 8.0), ("proximal", 22.0), ("proximal", 34.0),
                                            ("middle", 6.0), ("middle", 18.0), ("distal", 4.0)])]
    design = read_design({"name": "sheath", "finger": {"ground_friction": 0.0}, "pulleys": guides,
                          "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": 12.0}}}})
    layout, params = layout_of(design), parameters_of(design)
    state = np.radians([50.0, 60.0, 40.0])
    statics = evaluate(layout, params, state, 5.0, 0.0)
    path = statics.paths["FDP"]
    segments = _segments(path)
    turns = [math.atan2(_cross(a, b), a @ b) for a, b in zip(segments[:-1], segments[1:], strict=True)]
    assert all(t < 1e-12 for t in turns) or all(t > -1e-12 for t in turns)  # one way: a sheath
    total = abs(sum(turns))
    first, last = segments[0], segments[-1]
    assert total == pytest.approx(abs(math.atan2(_cross(first, last), first @ last)), abs=1e-9)
    left = statics.segment_tension_N("FDP", len(path) - 2)
    assert left == pytest.approx(5.0 * math.exp(-mu * total), rel=1e-12)


def test_a_joint_sees_the_tension_of_the_segment_that_spans_it():
    """The tendon moment at each joint is its spanning segment's tension times the moment arm."""
    from tpsopt.model.tendon import moment_arm, spanning_index

    design = with_friction(load_design(ROW10), 0.2)
    layout, params = layout_of(design), parameters_of(design)
    state = np.radians([30.0, 50.0, 20.0])
    statics = evaluate(layout, params, state, 6.0, 0.0)
    geometry = finger_geometry(layout, params, state)
    path = tendon_path(layout.tendons[0], geometry)
    for j in range(3):
        arm = moment_arm(path, geometry.pivots[j], j)
        assert statics.tendon_moment_Nmm[j] == pytest.approx(
            statics.segment_tension_N("FDP", spanning_index(path, j)) * arm, rel=1e-12)


@settings(max_examples=8, deadline=None)
@given(st.floats(0.0, 0.4), st.floats(0.01, 0.2))
def test_more_friction_flexes_the_finger_less(mu, more):
    """At the same actuator tension, a larger coefficient never gives more flexion."""
    design = load_design(ROW10)
    low = simulate(with_friction(design, mu), tension_N=6.0).rof_at(6.0)
    high = simulate(with_friction(design, mu + more), tension_N=6.0).rof_at(6.0)
    assert high <= low + 1e-9


def test_friction_is_validated_and_written_back():
    design = with_friction(load_design(ROW10), 0.2)
    data = design.to_dict()
    assert data["pulleys"][0]["friction"] == 0.2 and data["finger"]["ground_friction"] == 0.2
    assert read_design(data).values() == design.values()
    bad = {**data, "pulleys": [{**data["pulleys"][0], "friction": 5.0}, *data["pulleys"][1:]]}
    with pytest.raises(ConfigError, match=r"pulleys\[0\].friction: must be from 0 to 2"):
        read_design(bad)
    flexible = load_design(PROBLEMS / "paper" / "table2" / "row03.yaml")
    i = next(k for k, p in enumerate(flexible.pulleys) if p.flexible)
    with pytest.raises(ConfigError, match="flexible"):
        flexible.with_values({f"{flexible.pulleys[i].name}.friction": 0.2})


def test_the_shipped_friction_problem_needs_more_tension_than_without_friction():
    """problems/friction-glove.yaml: least actuator tension for full flexion with mu = 0.2 at
    every guide; verified, and higher than the same problem without friction."""
    import dataclasses

    from tpsopt.design.problem import load_problem
    from tpsopt.optimize.multistart import solve

    problem = load_problem(PROBLEMS / "friction-glove.yaml")
    quick = {**problem.starts, "count": 2, "grid": False, "screen": 128}
    with_mu = solve(dataclasses.replace(problem, starts=quick))
    assert with_mu.succeeded and with_mu.summary["rof_deg"] == pytest.approx(270.0, abs=1e-4)
    frictionless = with_friction(problem.design, 0.0)
    without = solve(dataclasses.replace(problem, design=frictionless, starts=quick))
    assert without.succeeded
    assert with_mu.summary["tension_N"] > without.summary["tension_N"] + 1.0
    left = with_mu.best_result.summary["tension_at_insertion_N"]["FDP"]
    assert 0 < left < with_mu.summary["tension_N"]


def test_friction_coefficients_can_be_swept(tmp_path):
    """A sweep over the guides' coefficients: the batch evaluator gives what simulate gives."""
    from tpsopt.output.sweep_folder import run_sweep
    from tpsopt.studies.sweep import load_sweep

    (tmp_path / "s.yaml").write_text(
        "name: friction-sweep\n"
        "finger: {ground_friction: {uniform: [0.0, 0.3]}}\n"
        "pulleys:\n"
        "  - {name: A2, phalanx: proximal, at: C, friction: {uniform: [0.0, 0.4]}}\n"
        "  - {name: A4, phalanx: middle, at: C, friction: 0.1}\n"
        "tendons: {FDP: {insertion: {phalanx: distal, at: C}}}\n"
        "samples: {count: 16, method: sobol, seed: 0}\n")
    sweep = load_sweep(tmp_path / "s.yaml")
    summary = run_sweep(sweep, tmp_path / "out", workers=1)
    assert summary["evaluated"] == 16 and summary["failed"] == 0
    import pandas as pd

    table = pd.read_parquet(tmp_path / "out" / "results.parquet")
    row = table.iloc[3]
    design = read_design({
        "name": "one", "finger": {"ground_friction": float(row["value:finger.ground_friction"])},
        "pulleys": [{"name": "A2", "phalanx": "proximal", "at": "C",
                     "friction": float(row["value:pulleys[0].friction"])},
                    {"name": "A4", "phalanx": "middle", "at": "C", "friction": 0.1}],
        "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": "C"}}}})
    assert row["rof_8.0_deg"] == pytest.approx(simulate(design).rof_at(8.0), abs=1e-9)
    assert row["release_extends_N"] == pytest.approx(simulate(design).summary["release_extends_N"], abs=1e-9)


def test_a_friction_coefficient_can_be_a_free_value():
    """``friction: {free: [...]}``: the program has it as a variable (exact derivatives through the
    capstan factors) and the verified optimum keeps it within its bounds."""
    from tpsopt.design.problem import read_problem
    from tpsopt.optimize.multistart import solve

    problem = read_problem({
        "name": "free-friction",
        "pulleys": [{"name": "A2", "phalanx": "proximal", "at": "C", "friction": {"free": [0.0, 0.3]}},
                    {"name": "A4", "phalanx": "middle", "at": {"free": [2.5, 24.5], "start": "C"},
                     "friction": 0.2}],
        "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": "C"}}},
        "objective": {"maximize": "rof"}, "constraints": {"bowstringing_mm_max": 14.0},
        "starts": {"count": 2, "screen": 64}}, name="free-friction")
    result = solve(problem)
    assert result.succeeded
    assert 0.0 <= result.values["pulleys[0].friction"] <= 0.3
    assert result.design.pulleys[0].friction == pytest.approx(result.values["pulleys[0].friction"])
