"""Bad design files: one line naming the key path and what is allowed, exit status 2, no traceback,
nothing written."""

from __future__ import annotations

import copy

import pytest
import yaml

import tpsopt
from tests.conftest import PROBLEMS
from tpsopt.cli import main
from tpsopt.design.errors import ConfigError
from tpsopt.design.schema import load_design, read_design

GOOD = yaml.safe_load((PROBLEMS / "paper" / "table2" / "row04.yaml").read_text())


def _with(path, value=None, delete=False):
    data = copy.deepcopy(GOOD)
    *parents, last = path
    node = data
    for key in parents:
        node = node[key]
    if delete:
        del node[last]
    else:
        node[last] = value
    return data


CASES = [
    ("missing tendons", _with(["tendons"], delete=True), "tendons: is required"),
    ("missing pulley position", _with(["pulleys", 0, "at"], delete=True), "pulleys[0].at: is required"),
    ("unknown top-level key", {**GOOD, "pulley": []}, "pulley: unknown key; allowed here"),
    ("unknown pulley key", _with(["pulleys", 1, "colour"], "red"), "pulleys[1].colour: unknown key"),
    ("wrong type", _with(["pulleys", 0, "width_mm"], "wide"), "pulleys[0].width_mm: must be a number"),
    ("boolean as number", _with(["loading", "tension_N"], True), "loading.tension_N: must be a number"),
    ("outside its phalanx", _with(["pulleys", 0, "at"], 50.0), "pulleys[0].at: puts it at 50 mm, off the bone"),
    ("inside a flexure", _with(["pulleys", 2, "at"], 1.0), "allowed 2.5 to 24.5 mm"),
    ("zero height", _with(["pulleys", 1, "height_mm"], 0.0), "pulleys[1].height_mm: must be from 0.05 to 20 mm; got 0"),
    ("negative width", _with(["pulleys", 0, "width_mm"], -1.0),
     "pulleys[0].width_mm: must be from 0.05 to 20 mm; got -1"),
    ("unknown phalanx", _with(["pulleys", 0, "phalanx"], "thumb"), "pulleys[0].phalanx: must be one of proximal"),
    ("unknown kind", _with(["pulleys", 0, "kind"], "stiff"), "pulleys[0].kind: must be one of annular, flexible"),
    ("bad placement", _with(["pulleys", 0, "at"], "X"), "pulleys[0].at: must be one of P, C, D"),
    ("bad offset", _with(["pulleys", 1, "offset"], "ten"), "pulleys[1].offset: must be a distance in mm"),
    ("FDS on the distal phalanx", _with(["tendons", "FDS"], {"insertion": {"phalanx": "distal", "at": "C"}}),
     "tendons.FDS.insertion.phalanx: the FDS inserts on the middle phalanx"),
    ("overlapping bars", _with(["pulleys", 1], {"name": "C1", "phalanx": "proximal", "at": 21.5}),
     "pulleys[1]: C1 overlaps A2 on the proximal phalanx"),
    ("duplicate names", _with(["pulleys", 3, "name"], "A4"), "pulleys[3].name: A4 names two pulleys"),
    ("zero tension", _with(["loading", "tension_N"], 0), "loading.tension_N: must be from 0.001 to 1000 N"),
    ("negative tension", _with(["loading", "tension_N"], -2.0), "loading.tension_N: must be from 0.001 to 1000 N"),
    ("no steps", _with(["loading", "steps"], 0), "loading.steps: must be a whole number from 1 to 10000"),
    ("fractional steps", _with(["loading", "steps"], 2.5), "loading.steps: must be a whole number"),
    ("share out of range", _with(["loading", "fds_share"], 0.4), "loading.fds_share: with the FDP alone"),
    ("no tendon", _with(["tendons"], {}), "tendons: needs at least one tendon"),
    ("stiffness list too short", _with(["finger"], {"stiffness_Nmm_per_deg": [1, 2]}),
     "finger.stiffness_Nmm_per_deg: must be a list of 3 numbers"),
    ("pulley beyond the insertion", _with(["pulleys", 3],
                                          {"name": "A5", "phalanx": "distal", "at": 15.0}),
     "pulleys[3].at: no tendon passes A5"),
]


@pytest.mark.parametrize(("label", "data", "message"), CASES, ids=[c[0] for c in CASES])
def test_bad_design_names_the_key(label, data, message):
    with pytest.raises(ConfigError) as info:
        read_design(data)
    assert message in str(info.value)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(("label", "data", "message"), CASES[:6], ids=[c[0] for c in CASES[:6]])
def test_cli_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, label, data, message):
    design = tmp_path / "bad.yaml"
    design.write_text(yaml.safe_dump(data))
    out = tmp_path / "out"
    assert main(["simulate", str(design), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and "Traceback" not in err
    assert not out.exists()
    assert [p.name for p in tmp_path.iterdir()] == ["bad.yaml"]


def test_missing_file(tmp_path, capsys):
    assert main(["simulate", str(tmp_path / "none.yaml")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_not_yaml(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("pulleys: [unclosed\n")
    assert main(["simulate", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "not valid YAML (line" in err and err.count("\n") == 1


def test_not_a_mapping(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("- just\n- a list\n")
    with pytest.raises(ConfigError, match="must hold a mapping"):
        load_design(bad)


def test_bad_command_line_tension(capsys):
    assert main(["simulate", str(PROBLEMS / "paper" / "table2" / "row04.yaml"), "--tension", "-1"]) == 2
    assert "--tension: must be a tension from 0.001 to 1000 N" in capsys.readouterr().err


def test_placements_and_offsets():
    """P, C, D with e = 4 mm or the paper's 10% offset, ^10 e_j = (l_j - l_f)/10 + l_f/2."""
    design = load_design(PROBLEMS / "paper" / "table2" / "row04.yaml")
    at = {p.name: p.at_mm for p in design.pulleys}
    assert at == {"A2": 21.0, "C1": pytest.approx(42 - 6.2), "A4": 13.5, "C3": pytest.approx(27 - 4.7)}
    assert design.insertions["FDP"].at_mm == 9.75
    assert read_design(_with(["pulleys", 1, "offset"], 4.0)).pulleys[1].at_mm == 38.0


def test_design_round_trips_through_to_dict():
    design = load_design(PROBLEMS / "paper" / "table2" / "row01.yaml")
    again = read_design(yaml.safe_load(yaml.safe_dump(design.to_dict())))
    assert again == design


def test_with_values_changes_flexure_thickness_and_the_stiffness_follows():
    """Thicker strips: K = E I / L with I = w t^3 / 12, so 2.2 mm gives (2.2/2.1)^3 times the
    stiffness of the prototype's 2.1 mm strip (problems/validation/prototype-fdp.yaml)."""
    design = load_design(PROBLEMS / "validation" / "prototype-fdp.yaml")
    thicker = design.with_values({"flexure_thickness_mm": 2.2})
    assert all(f.thickness_mm == 2.2 for f in thicker.finger.flexures)
    for k_new, k_old in zip(thicker.finger.stiffness_Nmm_per_deg, design.finger.stiffness_Nmm_per_deg, strict=True):
        assert k_new == pytest.approx(k_old * (2.2 / design.finger.flexures[0].thickness_mm) ** 3, rel=1e-12)


def test_designs_are_validated_when_built_in_python():
    """A Design built or changed in Python gets the file loader's checks and message."""
    import dataclasses

    design = load_design(PROBLEMS / "paper" / "table2" / "row10.yaml")
    moved = dataclasses.replace(design.pulleys[0], at_mm=60.0)
    with pytest.raises(ConfigError, match=r"pulleys\[0\]\.at: puts it at 60 mm, off the bone of the proximal"):
        dataclasses.replace(design, pulleys=(moved, *design.pulleys[1:]))
    with pytest.raises(ConfigError, match=r"A2\.at_mm: must be a number"):
        design.with_values({"A2.at_mm": float("nan")})
    with pytest.raises(ConfigError, match="is not a value of this design"):
        design.with_values({"A9.at_mm": 3.0})


def test_design_round_trip_through_yaml(tmp_path):
    design = load_design(PROBLEMS / "paper" / "table2" / "row04.yaml")
    design.to_yaml(tmp_path / "d.yaml")
    again = load_design(tmp_path / "d.yaml")
    assert again == design
    assert tpsopt.design_from_dict(design.to_dict(), name=design.name) == design
