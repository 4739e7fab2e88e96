"""A single loading in one call (``Evaluators.run``: the unloaded state, the steps, the lock events,
the exact states and every state's outputs, ``tpsopt.solvers.loading._at_once``) against the
step-by-step path it stands in for (the path ``simulate`` still takes where the one call cannot
settle a design). Reference: the step-by-step path's own numbers; tolerance: none, the same
functions on the same doubles, so every tension, state, lock flag, event, output and summary
entry is equal bit for bit (in the virtual machine here; compiled, ``tests/test_compiled.py``)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from tests.conftest import DATA, PROBLEMS
from tests.random_designs import random_designs
from tpsopt import load_design, load_problem
from tpsopt.solvers import functions, loading
from tpsopt.solvers.model_inputs import layout_of

SHIPPED = ("friction-glove", "extensor-return", "spool-extensor", "cylinder-grasp", "thumb-pinch",
           "two-pulley-flexible", "patient-child-rof")


@pytest.fixture(autouse=True)
def at_once_from_the_first(monkeypatch):
    """The one call made at a process's first loading of a layout (not its ``RUN_FROM``-th)."""
    monkeypatch.setattr(functions, "RUN_FROM", 1)


def _step_by_step(design, at=None):
    plan, x0 = loading._started(design, None, at)
    return loading.finish_loading(plan, x0, loading.settle(plan.run, x0, plan.tensions))


def _assert_same(got, want):
    assert got.events == want.events and got.output_names == want.output_names
    for name in ("tensions_N", "states", "locked", "outputs"):
        assert np.array_equal(getattr(got, name), getattr(want, name), equal_nan=True), name
    assert json.dumps(got.summary, default=str) == json.dumps(want.summary, default=str)


def _designs():
    rows = [load_design(PROBLEMS / "paper" / "table2" / f"row{k:02d}.yaml") for k in (1, 3, 4, 10, 17)]
    return [*rows, *random_designs(6, seed=7), *(load_problem(PROBLEMS / f"{n}.yaml").design for n in SHIPPED)]


@pytest.mark.parametrize("design", _designs(), ids=lambda d: d.name)
def test_the_loading_in_one_call_is_the_step_by_step_one_bit_for_bit(design):
    assert loading._at_once(loading._planned(design, None, None)) is not None  # (the one call settled it)
    result = loading.simulate(design)
    assert result.converged
    _assert_same(result, _step_by_step(design))


def test_exact_states_at_zero_a_step_a_lock_and_past_the_target_are_the_step_by_step_ones():
    design = load_design(PROBLEMS / "paper" / "table2" / "row03.yaml")
    plain = loading.simulate(design)
    lock = next(t for t, e in zip(plain.tensions_N, plain.events, strict=True) if e.startswith("lock"))
    step = float(loading.plan_loading(design).tensions[10])
    at = [0.0, step, float(lock), 0.37 * plain.summary["tension_N"], 1.3 * plain.summary["tension_N"]]
    assert loading._at_once(loading._planned(design, None, at)) is not None
    result = loading.simulate(design, at=at)
    assert result.events.count("at") == len(at) + 1  # (and the target's)
    _assert_same(result, _step_by_step(design, at))


@pytest.mark.parametrize("case", ["snap-through", "pulleys that meet", "three steps"])
def test_a_design_the_one_call_cannot_settle_goes_step_by_step(case):
    """A step Newton leaves unconverged (the snap-through's fold, where a loading by tension stops:
    the design is loaded by stroke), pulleys that meet across a joint and steps so coarse that
    steps stay unconverged and two joints lock in one."""
    if case == "snap-through":
        design = load_design(PROBLEMS / "actuator" / "snap-through.yaml")
    elif case == "pulleys that meet":
        design = load_design(DATA / "pulleys-that-meet.yaml")
    else:
        row = load_design(PROBLEMS / "paper" / "table2" / "row03.yaml")
        design = dataclasses.replace(row, loading=dataclasses.replace(row.loading, steps=3))
    assert loading._at_once(loading._planned(design, None, None)) is None
    result = loading.simulate(design)
    assert result.converged == (case != "snap-through")
    _assert_same(result, _step_by_step(design))


def test_compiled_the_one_call_builds_nothing_new_and_is_the_step_by_step_loading(tmp_path, monkeypatch):
    """With the layout's functions compiled (``TPSOPT_JIT=1``), the one call is made of those very
    libraries: the cache holds no new file after it, and its numbers are the compiled step-by-step
    path's, bit for bit."""
    monkeypatch.setenv("TPSOPT_CACHE", str(tmp_path / "cache"))
    monkeypatch.setenv("TPSOPT_JIT", "1")
    design = load_design(PROBLEMS / "paper" / "table2" / "row10.yaml")
    want = _step_by_step(design)  # (compiles the layout's functions first)
    built = sorted(p.name for p in (tmp_path / "cache").rglob("*") if p.is_file())
    plan = loading._planned(design, None, None)
    assert plan.run.evaluators.compiled and loading._at_once(plan) is not None
    _assert_same(loading.simulate(design), want)
    assert sorted(p.name for p in (tmp_path / "cache").rglob("*") if p.is_file()) == built


def test_a_process_makes_the_one_call_at_its_run_from_th_loading_of_a_layout(monkeypatch):
    monkeypatch.setattr(functions, "RUN_FROM", 3)
    fns = functions.Evaluators(layout_of(load_design(PROBLEMS / "paper" / "table2" / "row10.yaml")), False)
    asked = [fns.run(200, 1, loading.RESIDUAL_TOLERANCE, loading.CONTACT_MM) for _ in range(4)]
    assert asked[0] is None and asked[1] is None and asked[2] is not None and asked[3] is asked[2]
    assert fns.run(200, 2, loading.RESIDUAL_TOLERANCE, loading.CONTACT_MM) is None  # (another count: its own)
