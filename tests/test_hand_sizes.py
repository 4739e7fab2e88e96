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


def test_a_population_of_one_size_is_the_plain_solve(tmp_path, shipped_solve):
    data = yaml.safe_load((PROBLEMS / "orthosis.yaml").read_text())
    data["population"] = {"sizes": [1.0]}
    problem = tmp_path / "one-size.yaml"
    problem.write_text(yaml.safe_dump(data))
    code, summary = run_cli(["solve", str(problem), "--json"], tmp_path / "out")
    _, plain, _, _ = shipped_solve("orthosis.yaml")
    assert code == 0 and summary["objective"]["value"] == pytest.approx(plain["objective"]["value"], abs=1e-6)
    assert summary["design"] == pytest.approx(plain["design"], abs=1e-6)


def test_every_hand_size_of_the_population_solve_meets_its_limits(shipped_solve):
    """Each size's design simulated on its own: Bw within 9 mm on each, the reported ROF the least."""
    from tpsopt.design.domain import with_size

    code, summary, _, result = shipped_solve("orthosis-sizes.yaml")
    assert code == 0
    rofs = []
    for size in (0.85, 1.0, 1.15):
        s = tpsopt.simulate(with_size(result.design, size)).summary
        assert s["converged"] and s["bowstringing_mm"] <= 9.0 + 1e-6
        rofs.append(s["rof_deg"]["8.0"])
    assert summary["objective"]["value"] == pytest.approx(min(rofs), abs=1e-6)
    assert [s["size"] for s in summary["robust"]["scenarios"]] == [1.0, 0.85, 1.15]
    assert summary["robust"]["worst_size"]["rof_deg"] == 0.85


def test_with_size_scales_every_length_and_keeps_the_bars():
    from tpsopt.design.domain import with_size

    design = tpsopt.load_design(PROBLEMS / "paper" / "table2" / "row04.yaml")
    big = with_size(design, 1.2)
    assert big.finger.lengths_mm == pytest.approx(tuple(1.2 * v for v in design.finger.lengths_mm), abs=1e-12)
    assert big.finger.bone_width_mm == pytest.approx(1.2 * design.finger.bone_width_mm, abs=1e-12)
    for p, q in zip(design.pulleys, big.pulleys, strict=True):
        assert q.at_mm == pytest.approx(1.2 * p.at_mm, abs=1e-12)
        assert (q.height_mm, q.width_mm) == (p.height_mm, p.width_mm)
    assert big.finger.stiffness_Nmm_per_deg == design.finger.stiffness_Nmm_per_deg


def test_check_over_a_population(tmp_path, shipped_solve):
    """The orthosis optimum (Bw 9.00 mm on the paper's finger) fails a 9 mm spec on a larger hand."""
    _, _, _, result = shipped_solve("orthosis.yaml")
    design = tmp_path / "optimum.yaml"
    result.design.to_yaml(design)
    spec = tmp_path / "spec.yaml"
    spec.write_text("name: nine\ntension_N: 8.0\nrequirements: {bowstringing_mm_max: 9.0}\n")
    code, alone = run_cli(["check", str(spec), str(design), "--json"], None)
    assert code == 0 and alone["passed"]
    code, over = run_cli(["check", str(spec), str(design), "--population", "0.9,1,1.1", "--json"], None)
    assert code == 1 and not over["passed"] and over["population_sizes"] == [0.9, 1.0, 1.1]
    assert over["requirements"][0]["value"] > 9.0


@pytest.mark.parametrize("sizes, words", [([0.2, 1.0], "must be from 0.5 to 2"), ([], "a list of 1 to 20"),
                                          ([1.0, 1.0], "has a size twice")])
def test_bad_populations_are_one_line(tmp_path, sizes, words):
    data = yaml.safe_load((PROBLEMS / "orthosis.yaml").read_text())
    data["population"] = {"sizes": sizes}
    problem = tmp_path / "bad.yaml"
    problem.write_text(yaml.safe_dump(data))
    code, _ = run_cli(["solve", str(problem)], tmp_path / "out")
    assert code == 2 and not (tmp_path / "out").exists()
    from tpsopt.design.problem import load_problem

    with pytest.raises(ConfigError, match=words):
        load_problem(problem)
