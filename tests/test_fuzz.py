"""Fuzzing every file loader through the command line: random YAML trees, and random mutations of
the shipped design, problem and spec files. Whatever the input, the run ends with exit status
0, 1, 2 or 3, never a traceback or an internal error, and any JSON it prints is strict (no NaN
or Infinity). Derandomized (fixed examples) so that CI is reproducible.
"""

from __future__ import annotations

import contextlib
import copy
import io
import json

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.conftest import PROBLEMS
from tpsopt.cli import main

SETTINGS = settings(max_examples=40, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
ROW4 = PROBLEMS / "paper" / "table2" / "row04.yaml"
KEYS = ["name", "finger", "pulleys", "tendons", "loading", "objective", "constraints", "solver", "starts",
        "robust", "pareto", "requirements", "tension_N", "at", "phalanx", "kind", "height_mm", "width_mm",
        "free", "start", "FDP", "FDS", "insertion", "lengths_mm", "steps", "maximize", "minimize", "posture"]
SCALARS = st.one_of(st.none(), st.booleans(), st.integers(-10**12, 10**12),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
                    st.sampled_from(["P", "C", "D", "10%", "proximal", "middle", "distal", "flexible", "rof",
                                     "tension", "1e-9", "-0", "inf", ".nan"]))
TREES = st.recursive(SCALARS, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                      st.dictionaries(st.sampled_from(KEYS), inner, max_size=5)),
                     max_leaves=20)


def _run(args) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


def _assert_clean(code, out, err):
    assert code in (0, 1, 2, 3), (code, err)
    assert "Traceback" not in err and "internal error" not in err, err
    if out.strip().startswith("{"):
        json.loads(out, parse_constant=lambda c: (_ for _ in ()).throw(AssertionError(f"non-finite {c}")))


def _mutate(data, draw):
    """Replace, add or delete one node of parsed YAML data at a drawn place."""
    data = copy.deepcopy(data)
    node, path = data, []
    while isinstance(node, dict | list) and node and draw(st.booleans()):
        key = draw(st.sampled_from(sorted(node) if isinstance(node, dict) else list(range(len(node)))))
        path.append((node, key))
        node = node[key]
    if not path:
        data[draw(st.sampled_from(KEYS))] = draw(TREES)
        return data
    parent, key = path[-1]
    action = draw(st.sampled_from(["replace", "delete", "scale"]))
    if action == "delete":
        del parent[key]
    elif action == "scale" and isinstance(parent[key], int | float) and not isinstance(parent[key], bool):
        parent[key] = parent[key] * draw(st.sampled_from([-1, 0, 1e-9, 1e9, 1e300]))
    else:
        parent[key] = draw(TREES)
    return data


def _shipped(kind):
    files = {"design": sorted((PROBLEMS / "paper" / "table2").glob("*.yaml"))[:6] + [PROBLEMS / "literature" /
                                                                                     "iv-PD-PD-P-hume.yaml"],
             "problem": [PROBLEMS / "orthosis.yaml", PROBLEMS / "two-pulley-flexible.yaml",
                         PROBLEMS / "both-tendons.yaml"],
             "spec": [PROBLEMS / "specs" / "orthosis-grasp.yaml", PROBLEMS / "literature" / "spec-9mm.yaml"]}
    return [yaml.safe_load(p.read_text()) for p in files[kind]]


def _write(tmp_path, data, name="f.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, allow_unicode=True) if not isinstance(data, str) else data)
    return path


@SETTINGS
@given(st.data())
def test_random_trees_as_any_file(tmp_path, data):
    tree = data.draw(TREES)
    path = _write(tmp_path, tree)
    for args in (["simulate", path, "--json"], ["check", path, ROW4, "--json"], ["check", PROBLEMS / "specs" /
                 "orthosis-grasp.yaml", path, "--json"], ["solve", path, "--json", "--out", tmp_path / "o"]):
        _assert_clean(*_run(args))


@SETTINGS
@given(st.data())
def test_mutated_design_files(tmp_path, data):
    design = _mutate(data.draw(st.sampled_from(_shipped("design"))), data.draw)
    _assert_clean(*_run(["simulate", _write(tmp_path, design), "--json"]))


@SETTINGS
@given(st.data())
def test_mutated_spec_files(tmp_path, data):
    spec = _mutate(data.draw(st.sampled_from(_shipped("spec"))), data.draw)
    _assert_clean(*_run(["check", _write(tmp_path, spec), ROW4, "--json"]))


@settings(SETTINGS, max_examples=15)
@given(st.data())
def test_mutated_problem_files(tmp_path, data):
    """Problems are solved with a single start (no grid, no random starts) unless the mutation
    wrote the starts, to keep each example short."""
    problem = _mutate(data.draw(st.sampled_from(_shipped("problem"))), data.draw)
    if isinstance(problem, dict) and "starts" not in problem:
        problem["starts"] = {"count": 0, "grid": False}
    _assert_clean(*_run(["solve", _write(tmp_path, problem), "--json", "--out", tmp_path / "o"]))
