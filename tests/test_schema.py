"""The JSON Schemas of the file kinds and the key reference (issue 30).

References: the loader itself. Every shipped YAML file names its schema on its first line and
validates against it; the shipped schema files are ``python -m tpsopt schema KIND``'s output; the
schema never refuses what the loader accepts (random designs, random one-value changes of shipped
files) and refuses a set of bad files the loader refuses; the reference lists every key of the
loader's tables.
"""

from __future__ import annotations

import copy
import json
from pathlib import Path

import jsonschema
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.golden import run_cli
from tests.strategies import designs
from tpsopt.design import reference
from tpsopt.design import requirements as catalogue
from tpsopt.design.errors import ConfigError
from tpsopt.design.hand import read_hand, read_hand_problem
from tpsopt.design.problem import IPOPT_OPTIONS, PROBLEM_KEYS, read_problem
from tpsopt.design.schema import (
    ACTUATOR_KEYS,
    DESIGN_KEYS,
    EXTENSOR_KEYS,
    FINGER_KEYS,
    FLEXURE_KEYS,
    HAND_KEYS,
    INSERTION_KEYS,
    PULLEY_KEYS,
    design_from_dict,
    read_design,
    read_yaml,
)
from tpsopt.design.spec import read_spec, requirement_keys
from tpsopt.studies.sweep import SWEEP_KEYS, read_sweep

ROOT = Path(__file__).resolve().parents[1]
READERS = {"design": read_design, "problem": read_problem, "spec": read_spec, "sweep": read_sweep,
           "hand": lambda data, source: (read_hand_problem if "objective" in data else read_hand)(
               data, source=source, folder=Path(source).parent)}
VALIDATORS = {k: jsonschema.Draft202012Validator(reference.json_schema(k)) for k in reference.FILE_KINDS}


SHIPPED = sorted((ROOT / "problems").rglob("*.yaml")) + sorted((ROOT / "tests" / "data").glob("*.yaml"))


def test_the_shipped_schemas_are_the_commands_output(tmp_path):
    for kind in reference.FILE_KINDS:
        shipped = ROOT / reference.SCHEMA_FOLDER / f"{kind}.schema.json"
        assert json.loads(shipped.read_text()) == reference.json_schema(kind)
        code, printed = run_cli(["schema", kind], None)
        assert code == 0 and printed == reference.json_schema(kind)
        assert run_cli(["schema", kind, "--out", str(tmp_path / f"{kind}.json")], None)[0] == 0
        assert (tmp_path / f"{kind}.json").read_text() == shipped.read_text()
        jsonschema.Draft202012Validator.check_schema(reference.json_schema(kind))
    assert run_cli(["schema", "glove"], None)[0] == 2


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_shipped_file_names_its_schema_and_meets_it(path):
    data = read_yaml(path, "file")
    kind = reference.file_kind(data)
    up = "../" * (len(path.relative_to(ROOT).parts) - 1)
    first = path.read_text().split("\n", 1)[0]
    assert first == reference.editor_line(kind, up)
    assert (path.parent / first.split("$schema=")[1]).resolve().is_file()
    errors = [f"{list(e.absolute_path)}: {e.message}" for e in VALIDATORS[kind].iter_errors(data)]
    assert not errors
    READERS[kind](data, source=str(path))  # and the loader takes it


@given(designs())
@settings(max_examples=60, deadline=None)
def test_the_schema_accepts_every_design_the_loader_builds(data):
    """A random valid design, and the same design as tpsopt writes it back (``to_dict``)."""
    design = design_from_dict(data)
    assert VALIDATORS["design"].is_valid(data)
    assert VALIDATORS["design"].is_valid(design.to_dict())


def _leaves(node, path=()):
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _leaves(v, (*path, k))
    elif isinstance(node, list):
        for k, v in enumerate(node):
            yield from _leaves(v, (*path, k))
    else:
        yield path


JUNK = st.one_of(st.floats(allow_nan=False, allow_infinity=False, width=32), st.integers(-10**6, 10**6),
                 st.sampled_from(["C", "P", "D", "10%", "x", "", "annular", "flexible", "distal", "middle"]),
                 st.booleans(), st.just([1.0, 2.0]), st.just({"a": 1}))
SAMPLE = [p for p in SHIPPED if "table2" not in str(p) and "grid" not in str(p)] + \
    [ROOT / "problems/paper/table2/row03.yaml"]


@given(st.sampled_from(SAMPLE), st.data())
@settings(max_examples=300, deadline=None)
def test_what_the_schema_refuses_the_loader_refuses(path, draw):
    """One leaf of a shipped file set to a random value: if the schema refuses the file, so does the
    loader (the schema may accept what a rule between values refuses, never the other way)."""
    data = read_yaml(path, "file")
    kind = reference.file_kind(data)
    leaves = list(_leaves(data))
    where = draw.draw(st.sampled_from(leaves))
    changed = copy.deepcopy(data)
    node = changed
    for part in where[:-1]:
        node = node[part]
    node[where[-1]] = draw.draw(JUNK)
    if reference.file_kind(changed) != kind or VALIDATORS[kind].is_valid(changed):
        return
    with pytest.raises(ConfigError):
        READERS[kind](changed, source=str(path))


BAD = [
    ("design", {"pulley": []}, "an unknown top-level key"),
    ("design", {"pulleys": [{"name": "A2", "phalanx": "proximal", "at": "C", "height_mm": -1}]}, "a negative height"),
    ("design", {"pulleys": [{"name": "A2", "phalanx": "proximal", "at": "Q"}]}, "an unknown placement code"),
    ("design", {"pulleys": [{"name": "A2", "phalanx": "proximal", "at": "C", "kind": "round"}]}, "an unknown kind"),
    ("design", {"finger": {"lengths_mm": [40, 20]}}, "two phalanx lengths"),
    ("design", {"finger": {"hand": {"length_mm": 180}, "digit": "thumb"}}, "an unknown digit"),
    ("design", {"loading": {"steps": "many"}}, "steps as text"),
    ("design", {"loading": {"tension_N": 1e6}}, "a tension out of range"),
    ("design", {"tendons": {"FDS": {"insertion": {"phalanx": "distal", "at": "C"}}}}, "an FDS on the distal phalanx"),
    ("design", {"object": {"kind": "cylinder", "diameter_mm": 40}}, "a cylinder without a centre"),
    ("problem", {"objective": {"maximize": "tension"}}, "an objective of the wrong sense"),
    ("problem", {"constraints": {"bowstringing_mm_max": 500}}, "a bound out of range"),
    ("problem", {"solver": {"linear_solver": "ma57"}}, "an IPOPT option tpsopt does not pass"),
    ("problem", {"starts": {"count": -1}}, "a negative start count"),
    ("problem", {"population": {"sizes": [0.1]}}, "a hand size out of range"),
    ("spec", {"requirements": {"rof_deg_max": 200}}, "a requirement that does not exist"),
    ("spec", {"tension_N": "eight"}, "a tension as text"),
    ("sweep", {"samples": {"method": "grid"}}, "an unknown sampler"),
]
BASES = {"design": "problems/paper/table2/row03.yaml", "problem": "problems/orthosis.yaml",
         "spec": "problems/specs/orthosis-grasp.yaml", "sweep": "problems/sweeps/orthosis-positions.yaml"}


@pytest.mark.parametrize(("kind", "change", "what"), BAD, ids=[b[2] for b in BAD])
def test_the_schema_and_the_loader_refuse_the_same_bad_files(kind, change, what):
    data = {**read_yaml(ROOT / BASES[kind], kind), **change}
    assert not VALIDATORS[kind].is_valid(data), what
    with pytest.raises(ConfigError):
        READERS[kind](data, source=str(ROOT / BASES[kind]))
    if kind != "design":  # a design's keys hold in every kind that has them
        return
    for other in ("problem", "sweep"):
        base = read_yaml(ROOT / BASES[other], other)
        assert not VALIDATORS[other].is_valid({**base, **change}), f"{other}: {what}"


def test_the_reference_lists_every_key_of_the_loaders_tables():
    """Walk the loader's key tuples: each key is a row of its file kind's reference (and so of the
    generated pages and the schema, which are made from the rows)."""
    paths = {kind: {r.path for r in reference.reference_rows(kind)} for kind in reference.FILE_KINDS}
    tables = {"": DESIGN_KEYS, "finger.": FINGER_KEYS, "finger.flexures[].": FLEXURE_KEYS, "finger.hand.": HAND_KEYS,
              "pulleys[].": PULLEY_KEYS, "tendons.FDP.insertion.": INSERTION_KEYS,
              "tendons.FDS.insertion.": INSERTION_KEYS, "tendons.extensor.": EXTENSOR_KEYS,
              "actuator.": ACTUATOR_KEYS}
    for kind in ("design", "problem", "sweep"):
        for prefix, keys in tables.items():
            assert {prefix + k for k in keys} <= paths[kind], (kind, prefix)
    assert {k for k in PROBLEM_KEYS} <= paths["problem"]
    assert {f"constraints.{k}" for k in (*catalogue.bound_keys(), *catalogue.case_keys())} <= paths["problem"]
    assert {f"solver.{k}" for k in IPOPT_OPTIONS} <= paths["problem"]
    assert {f"requirements.{k}" for k in requirement_keys()} <= paths["spec"]
    assert set(SWEEP_KEYS) <= paths["sweep"]
    assert {f"constraints.{k}" for k in catalogue.sweep_keys()} <= paths["sweep"]
    for kind, rows in paths.items():  # and nothing the loader does not know
        schema = json.dumps(reference.json_schema(kind))
        for path in rows:
            assert f'"{path.rsplit(".", 1)[-1].removesuffix("[]")}"' in schema


def test_a_reference_that_misses_a_loader_key_cannot_be_built():
    with pytest.raises(RuntimeError, match="the loader's are"):
        reference.mapping("loading", "", ("tension_N", "steps"), [reference.ranged("tension_N", "")])


def test_editors_find_the_schema_in_an_installed_package():
    """The schemas are package data (an installed tpsopt has them), one per file kind."""
    import tomllib

    import tpsopt

    folder = Path(tpsopt.__file__).parent / "schemas"
    assert sorted(p.name for p in folder.glob("*.json")) == sorted(f"{k}.schema.json" for k in reference.FILE_KINDS)
    setup = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert "schemas/*.json" in setup["package-data"]["tpsopt"]
