"""Unit tests of the design space (``tpsopt.optimize.space``) and the program
(``tpsopt.optimize.program``): the free values' translation both ways, the program's named variable
blocks, and the program against the loading from zero at a loaded state.

References: the design file's own placement rules (``tpsopt.design.schema.placement_mm``) and the
loading from zero (``tpsopt.solvers.loading.simulate``), to 1e-9.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tpsopt.design import requirements as catalogue
from tpsopt.design.problem import read_problem
from tpsopt.optimize.program import Blocks, Program
from tpsopt.optimize.space import DesignSpace
from tpsopt.solvers.loading import simulate

PROBLEM = {"pulleys": [{"name": "A2", "phalanx": "proximal", "at": {"free": [2.5, 39.5], "start": "C"}},
                       {"name": "A4", "phalanx": "middle", "at": "D", "offset": {"free": [3.0, 10.0], "start": 4.0},
                        "height_mm": {"free": [0.5, 3.0]}}],
           "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": {"free": [2.5, 17.0], "start": "C"}}}},
           "loading": {"tension_N": {"free": [4.0, 10.0], "start": 8.0}},
           "objective": {"minimize": "tension"}, "constraints": {"rof_deg_min": 200.0, "bowstringing_mm_max": 9.0}}


@pytest.fixture(scope="module")
def problem():
    return read_problem(PROBLEM)


@pytest.fixture(scope="module")
def program(problem):
    return Program(problem)


def test_free_values_are_parsed_once_with_their_targets(problem):
    """Each free value knows the model value it sets: a D offset counts back from the phalanx's end."""
    by_path = {fv.path: fv for fv in problem.free}
    assert by_path["pulleys[0].at"].target == "A2.at_mm" and by_path["pulleys[0].at"].phalanx == 0
    d = by_path["pulleys[1].offset"]
    assert (d.target, d.base, d.gain) == ("A4.at_mm", problem.design.finger.lengths_mm[1], -1.0)
    assert by_path["pulleys[1].height_mm"].target == "A4.height_mm"
    assert by_path["loading.tension_N"].target == "tension_N"


def test_a_coded_start_is_placed_as_the_file_places_it(problem):
    space = DesignSpace(problem)
    targets = space.targets({})
    design = problem.design
    assert targets["A2.at_mm"] == pytest.approx(design.finger.lengths_mm[0] / 2, abs=1e-12)
    assert targets["A4.at_mm"] == pytest.approx(design.finger.lengths_mm[1] - 4.0, abs=1e-12)
    assert targets["tension_N"] == 8.0
    assert space.design({}).values()["A2.at_mm"] == pytest.approx(targets["A2.at_mm"], abs=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=5, max_size=5))
def test_scaled_values_go_there_and_back(u):
    space = DesignSpace(read_problem(PROBLEM))
    values = space.unscaled(np.array(u))
    assert np.allclose(space.scaled(values), u, atol=1e-12)
    for v in space.variables:
        assert v.low <= values[v.path] <= v.high
    # the model sees base + gain * value, numbers and symbols alike
    params, tension, _ = space.model_inputs(np.array(u), {}, 0.0, 0.0)
    targets = space.targets(values)
    assert tension == pytest.approx(targets["tension_N"], abs=1e-12)
    assert params["A4.at_mm"] == pytest.approx(targets["A4.at_mm"], abs=1e-12)


def test_values_of_a_design_are_its_free_values(problem):
    space = DesignSpace(problem)
    values = {"pulleys[0].at": 12.0, "pulleys[1].offset": 6.0, "pulleys[1].height_mm": 1.5,
              "tendons.FDP.insertion.at": 9.0, "loading.tension_N": 7.0}
    assert space.values_of(space.design(values)) == pytest.approx(values, abs=1e-9)


def test_blocks_pack_and_unpack_by_name():
    import casadi as ca

    blocks = Blocks()
    blocks.add("a", ca.SX.sym("a", 2), np.zeros(2), np.ones(2))
    blocks.add("empty", ca.SX.sym("e", 0), np.zeros(0), np.zeros(0))
    blocks.add("b", ca.SX.sym("b", 3), np.full(3, -1.0), np.full(3, 2.0))
    w = blocks.pack({"a": [1, 2], "empty": [], "b": [3, 4, 5]})
    assert list(w) == [1, 2, 3, 4, 5] and blocks.vector().shape[0] == 5
    parts = blocks.unpack(w)
    assert list(parts["a"]) == [1, 2] and list(parts["b"]) == [3, 4, 5] and parts["empty"].size == 0
    low, high = blocks.bounds({"b": (np.zeros(3), np.ones(3))})
    assert list(low) == [0, 0, 0, 0, 0] and list(high) == [1, 1, 1, 1, 1]
    with pytest.raises(ValueError, match="block a: 1 values for 2 variables"):
        blocks.pack({"a": [1], "empty": [], "b": [3, 4, 5]})


def test_the_program_has_one_block_per_kind_and_one_row_per_requirement_term(program, problem):
    assert list(program.blocks.symbols) == ["u", "x", "cases", "onsets", "epigraph", "pick", "pinch"]
    assert program.blocks.size("u") == len(problem.free) and program.blocks.size("x") == program.nx
    assert program.blocks.size("epigraph") == 0  # the least tension is one term: no epigraph
    assert program.active == [k for k in catalogue.bound_keys() if k in problem.constraints]
    assert program.w.shape[0] == sum(program.blocks.size(n) for n in program.blocks.symbols)


def test_the_program_agrees_with_the_loading_at_a_loaded_state(program, problem):
    """At the start design's loaded state, the program's metrics are the loading's (1e-9), the
    equilibrium rows hold and the split gives back the state."""
    space = program.space
    design = space.design({})
    loaded = simulate(design)
    x0 = loaded.state_at(design.loading.tension_N)
    joints = problem.constraints["bowstringing_joints"]
    metrics = catalogue.measure(loaded.state_row(design.loading.tension_N), joints)
    w0 = program.initial(space.scaled(space.values_of(design)), x0, metrics)
    u, xs = program.split(w0)
    assert np.allclose(xs[0], x0) and np.allclose(u, space.scaled(space.values_of(design)))
    (ours,) = program.program_metrics(w0)
    for q in ("rof_deg", "bowstringing_mm", "pulley_stress_MPa", "tension_N"):
        assert ours[q] == pytest.approx(metrics[q], abs=1e-9), q
    lbw, ubw = program._variable_bounds()
    assert (w0 >= lbw - 1e-12).all() and (w0 <= ubw + 1e-12).all()


def test_full_flexion_fixes_the_joint_angles(problem):
    full = read_problem({**PROBLEM, "constraints": {"rof_deg_min": 270.0}})
    program = Program(full)
    lbw, ubw = program._variable_bounds()
    x = program.blocks.unpack(lbw)["x"], program.blocks.unpack(ubw)["x"]
    limits = np.radians(full.design.finger.limits_deg)
    assert np.allclose(x[0][:3], limits) and np.allclose(x[1][:3], limits)
    # a lower bound keeps the angles free
    low, _ = Program(problem)._variable_bounds()
    assert (Program(problem).blocks.unpack(low)["x"][:3] < 0).all()
