"""Layouts that scale with the hand (issue 26, in part): positions as fractions of their phalanx.

Reference: a position given as ``at_fraction`` f is f times its phalanx's length from the proximal
joint, exactly (a layout given in fractions equals the same layout in mm on every finger size), and
a free fraction solves to the optimum the same problem reaches with free mm.
"""

from __future__ import annotations

import pytest
import yaml

import tpsopt
from tests.conftest import PROBLEMS
from tests.golden import run_cli
from tpsopt.design.errors import ConfigError

LENGTHS = [(36.0, 23.0, 17.0), (42.0, 27.0, 19.5), (48.0, 31.0, 22.0)]  # a small, the paper's and a large finger


def _layout(lengths, fractions: bool):
    def at(phalanx, share):
        return {"at_fraction": share} if fractions else {"at": share * lengths[phalanx]}

    return {"finger": {"lengths_mm": list(lengths)},
            "pulleys": [{"name": "A2", "phalanx": "proximal", **at(0, 0.35)},
                        {"name": "A4", "phalanx": "middle", **at(1, 0.4)}],
            "tendons": {"FDP": {"insertion": {"phalanx": "distal", **at(2, 0.3)}}}}


@pytest.mark.parametrize("lengths", LENGTHS)
def test_a_layout_in_fractions_equals_it_in_mm_on_every_size(lengths):
    by_fraction = tpsopt.design_from_dict(_layout(lengths, True))
    by_mm = tpsopt.design_from_dict(_layout(lengths, False))
    assert by_fraction == by_mm
    assert by_fraction.pulleys[0].at_mm == pytest.approx(0.35 * lengths[0], abs=1e-12)
    assert tpsopt.simulate(by_fraction).summary["rof_deg"] == tpsopt.simulate(by_mm).summary["rof_deg"]


def test_a_free_fraction_solves_to_the_free_mm_optimum(tmp_path, shipped_solve):
    data = yaml.safe_load((PROBLEMS / "orthosis.yaml").read_text())
    lengths = (42.0, 27.0, 19.5)
    for node, phalanx in ((data["pulleys"][0], 0), (data["pulleys"][1], 1), (data["tendons"]["FDP"]["insertion"], 2)):
        low, high = node["at"]["free"]
        node["at_fraction"] = {"free": [low / lengths[phalanx], high / lengths[phalanx]], "start": 0.5}
        del node["at"]
    problem = tmp_path / "fractions.yaml"
    problem.write_text(yaml.safe_dump(data))
    code, summary = run_cli(["solve", str(problem), "--json"], tmp_path / "out")
    _, reference, _, _ = shipped_solve("orthosis.yaml")
    assert code == 0 and summary["objective"]["value"] == pytest.approx(reference["objective"]["value"], abs=0.01)
    for key, value in reference["design"].items():  # the positions it reports are the model's, in mm
        assert summary["design"][key] == pytest.approx(value, abs=0.05)


@pytest.mark.parametrize("node, path, words", [
    ({"name": "A2", "phalanx": "proximal", "at_fraction": 1.5}, "pulleys[0].at_fraction", "must be from 0 to 1"),
    ({"name": "A2", "phalanx": "proximal", "at_fraction": 0.5, "at": "C"}, "pulleys[0].at", "not both"),
    ({"name": "A2", "phalanx": "proximal"}, "pulleys[0].at", "is required"),
    ({"name": "A2", "phalanx": "proximal", "at_fraction": 0.0}, "pulleys[0].at_fraction", "bone"),
])
def test_bad_fractions_are_one_line(node, path, words):
    data = {"pulleys": [node], "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": "C"}}}}
    with pytest.raises(ConfigError) as raised:
        tpsopt.design_from_dict(data)
    assert str(raised.value).startswith(f"{path}:") and words in str(raised.value)
