"""Fingers from hand measurements and hand-length populations (issue 26).

References: the phalanx shares of hand length of Buchholz, Armstrong and Goldstein (1992), copied
into ``tests/data/buchholz1992.csv`` (lengths to 1e-9 mm through ``simulate --json``); the normal
distribution's percentiles (z of 1.6449 at the 95th, to 1e-3 mm); the population solve checked by
simulating its layout on each hand of the population.
"""

from __future__ import annotations

import csv
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

import tpsopt
from tests.conftest import PROBLEMS
from tests.golden import run_cli
from tpsopt.design.domain import TABLE1, with_size
from tpsopt.design.errors import ConfigError
from tpsopt.design.problem import hand_groups, hand_sizes, load_problem, objective_of, read_problem
from tpsopt.design.schema import design_from_dict

TABLE = {row["digit"]: tuple(float(row[k]) for k in ("proximal", "middle", "distal"))
         for row in csv.DictReader(line for line in (Path(__file__).parent / "data" / "buchholz1992.csv").open()
                                   if not line.startswith("#"))}


def _design(finger: dict) -> dict:
    return {"finger": finger, "pulleys": [{"name": "A2", "phalanx": "proximal", "at_fraction": 0.4},
                                          {"name": "A4", "phalanx": "middle", "at_fraction": 0.4}],
            "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at_fraction": 0.35}}}}


@pytest.mark.parametrize("hand_mm", [160.0, 189.0, 205.0])
@pytest.mark.parametrize("digit", sorted(TABLE))
def test_simulate_json_shows_the_cited_tables_lengths(tmp_path, hand_mm, digit):
    path = tmp_path / "hand.yaml"
    path.write_text(yaml.safe_dump(_design({"hand": {"length_mm": hand_mm, "breadth_mm": 84.0}, "digit": digit})))
    code, summary = run_cli(["simulate", str(path), "--json"], None)
    assert code == 0
    finger = summary["finger"]
    want = [share * hand_mm for share in TABLE[digit]]
    assert list(finger["lengths_mm"].values()) == pytest.approx(want, abs=1e-9)
    assert (finger["hand_length_mm"], finger["digit"], finger["hand_breadth_mm"]) == (hand_mm, digit, 84.0)
    scale = sum(want) / sum(TABLE1["lengths_mm"])  # the rest by similarity with Table 1's finger
    assert finger["bone_width_mm"] == pytest.approx(TABLE1["bone_width_mm"] * scale, abs=1e-12)
    assert finger["flexure_length_mm"] == pytest.approx(TABLE1["flexure_length_mm"] * scale, abs=1e-12)


def test_explicit_values_override_the_hands():
    design = design_from_dict(_design({"hand": {"length_mm": 189.0}, "digit": "middle", "lengths_mm": [50, 30, 20],
                                       "bone_width_mm": 8.0}))
    assert design.finger.lengths_mm == (50.0, 30.0, 20.0) and design.finger.bone_width_mm == 8.0
    assert design.finger.flexure_length_mm == pytest.approx(5.0 * sum(TABLE["middle"]) * 189 / 88.5, abs=1e-12)
    again = design_from_dict(design.to_dict())  # a design file keeps where its finger came from
    assert again.finger == design.finger


def test_a_paper_finger_says_nothing_of_a_hand():
    finger = tpsopt.simulate(tpsopt.load_design(PROBLEMS / "paper" / "table2" / "row04.yaml")).summary["finger"]
    assert finger == {"lengths_mm": {"proximal": 42.0, "middle": 27.0, "distal": 19.5}, "flexure_length_mm": 5.0,
                      "bone_width_mm": 7.0}


@pytest.mark.parametrize(("finger", "words"), [
    ({"hand": {"length_mm": 50}}, r"finger\.hand\.length_mm: must be from 80 to 300"),
    ({"hand": {"length_mm": 180}, "digit": "thumb"}, r"finger\.digit: must be one of index, middle, ring, little"),
    ({"digit": "index"}, r"finger\.digit: needs finger\.hand"),
    ({"hand": {"breadth_mm": 80}}, r"finger\.hand\.length_mm: is required"),
    ({"hand": {"length_mm": 180, "width_mm": 80}}, r"finger\.hand\.width_mm: unknown key"),
])
def test_bad_hands_are_one_line(finger, words):
    with pytest.raises(ConfigError, match=words):
        design_from_dict(_design(finger))


# populations by hand length


def _hand_problem(population) -> dict:
    data = yaml.safe_load((PROBLEMS / "orthosis-hands.yaml").read_text())
    return {**data, "population": population}


def test_a_normal_populations_percentiles_are_its_quantiles():
    design = design_from_dict(_design({"hand": {"length_mm": 182.0}}))
    got = hand_sizes({"normal": {"mean": 182.0, "sd": 12.0}, "percentiles": [5, 50, 95]}, "p", design)
    assert got["hand_lengths_mm"] == pytest.approx((182 - 1.644854 * 12, 182.0, 182 + 1.644854 * 12), abs=1e-3)
    assert got["sizes"] == pytest.approx(tuple(h / 182.0 for h in got["hand_lengths_mm"]), abs=1e-12)
    drawn = hand_sizes({"uniform": {"low": 165.0, "high": 200.0}, "samples": 6, "seed": 3}, "p", design)
    assert drawn == hand_sizes({"uniform": {"low": 165.0, "high": 200.0}, "samples": 6, "seed": 3}, "p", design)
    assert len(drawn["hand_lengths_mm"]) == 6 and all(165 <= h <= 200 for h in drawn["hand_lengths_mm"])


@pytest.mark.parametrize(("population", "words"), [
    ({"hand_length_mm": [150, 310]}, r"population\.hand_length_mm\[1\]: must be from 80 to 300 mm; got 310"),
    ({"hand_length_mm": [85, 180]}, r"population\.hand_length_mm\[0\]: must be 0\.5 to 2 times the design's hand"),
    ({"hand_length_mm": [170, 170]}, r"has a size twice"),
    ({"hand_length_mm": {"uniform": {"low": 160, "high": 200}, "percentiles": [5]}}, r"are of a normal"),
    ({"hand_length_mm": {"normal": {"mean": 182, "sd": 12}}}, r"give percentiles: \[5, 50, 95\] or samples"),
    ({"hand_length_mm": [170], "sizes": [1.0]}, r"give one of sizes"),
    ({"hand_length_mm": [170, 190], "objective_percentile": 101},
     r"population\.objective_percentile: must be at most 100; got 101"),
    ({"hand_length_mm": [170, 190], "objective_percentile": "low"},
     r"population\.objective_percentile: must be a number"),
    ({"objective_percentile": 10}, r"population: give one of sizes"),
])
def test_bad_hand_populations_are_one_line(tmp_path, population, words):
    problem = tmp_path / "bad.yaml"
    problem.write_text(yaml.safe_dump(_hand_problem(population)))
    with pytest.raises(ConfigError, match=words):
        load_problem(problem)
    code, _ = run_cli(["solve", str(problem)], tmp_path / "out")
    assert code == 2 and not (tmp_path / "out").exists()


def test_hand_lengths_need_a_finger_from_a_hand(tmp_path):
    data = yaml.safe_load((PROBLEMS / "orthosis.yaml").read_text())
    problem = tmp_path / "bad.yaml"
    problem.write_text(yaml.safe_dump({**data, "population": {"hand_length_mm": [170, 190]}}))
    with pytest.raises(ConfigError, match=r"population\.hand_length_mm: needs a finger from a hand"):
        load_problem(problem)


@pytest.mark.slow
def test_the_shipped_5th_to_95th_percentile_solve_meets_its_limits_on_every_hand(shipped_solve):
    """The layout of ``orthosis-hands.yaml`` simulated on each hand: Bw within 9 mm on each, the
    reported ROF the least, the report's hand lengths those of the stated percentiles."""
    code, summary, out, result = shipped_solve("orthosis-hands.yaml")
    assert code == 0 and (out / "population.png").is_file()
    robust = summary["robust"]
    assert robust["hand_lengths_mm"] == pytest.approx([162.26, 173.91, 182.0, 190.09, 201.74], abs=0.01)
    rofs = []
    for scenario in robust["scenarios"]:
        s = tpsopt.simulate(with_size(result.design, scenario["size"])).summary
        assert s["converged"] and s["bowstringing_mm"] <= 9.0 + 1e-6
        assert s["finger"]["hand_length_mm"] == pytest.approx(scenario["hand_length_mm"], abs=1e-9)
        assert s["rof_deg"]["8.0"] == pytest.approx(scenario["rof_deg"], abs=1e-6)
        rofs.append(s["rof_deg"]["8.0"])
    assert summary["objective"]["value"] == pytest.approx(min(rofs), abs=1e-6)
    assert robust["worst_size"]["rof_deg"] == min(robust["sizes"])  # the smallest hand flexes least


def test_check_over_hand_lengths_is_check_over_their_sizes(tmp_path, shipped_solve):
    _, _, out, _ = shipped_solve("orthosis-hands.yaml")
    spec = tmp_path / "spec.yaml"
    spec.write_text("name: nine\ntension_N: 8.0\nrequirements: {bowstringing_mm_max: 9.0, rof_deg_min: 230}\n")
    design = out / "design.yaml"
    code, by_length = run_cli(["check", str(spec), str(design), "--hand-lengths", "164,182,200", "--json"], None)
    sizes = ",".join(repr(h / 182.0) for h in (164, 182, 200))
    code2, by_size = run_cli(["check", str(spec), str(design), "--population", sizes, "--json"], None)
    assert code == code2 == 1  # the ROF falls below 230 deg on the 164 mm hand
    assert by_length["requirements"] == by_size["requirements"]
    code, _ = run_cli(["check", str(spec), str(PROBLEMS / "paper" / "table2" / "row04.yaml"), "--hand-lengths",
                       "170,190"], None)
    assert code == 2


def test_a_sweep_over_hand_lengths_is_the_finger_from_each_hand(tmp_path):
    """``finger.hand.length_mm: {normal: [182, 12]}`` in a sweep: each sample's ROF (the compiled
    batch) equals ``simulate`` of the design whose finger is built from that hand (1e-6 deg)."""
    from tpsopt.studies.sweep import evaluate_chunk, load_sweep

    data = _design({"hand": {"length_mm": {"normal": [182.0, 12.0]}}, "digit": "index"})
    path = tmp_path / "hands.yaml"
    path.write_text(yaml.safe_dump({**data, "samples": {"count": 12, "method": "sobol", "seed": 1},
                                    "tensions_N": [8.0]}))
    table = evaluate_chunk(load_sweep(path), 0, 12)
    hands = table["value:finger.hand.length_mm"]
    assert hands.std() > 5  # a spread of hands
    for hand, rof in zip(hands, table["rof_8.0_deg"], strict=True):
        direct = design_from_dict(_design({"hand": {"length_mm": float(hand)}, "digit": "index"}))
        assert rof == pytest.approx(tpsopt.simulate(direct).rof_at(8.0), abs=1e-6)


PERCENTILE_POPULATION = {"hand_length_mm": {"normal": {"mean": 182.0, "sd": 12.0}, "percentiles": [5, 25, 50, 75, 95]}}


@given(values=st.lists(st.floats(100, 300), min_size=5, max_size=5),
       percentile=st.floats(0, 100), sense=st.sampled_from(["maximize", "minimize"]))
@settings(max_examples=200, deadline=None)
def test_a_percentile_objective_is_numpys_inverted_cdf_over_the_hands(values, percentile, sense):
    """objective_of over five hands (one scenario each) against ``numpy.percentile(method=
    "inverted_cdf")`` (exact: both pick one hand's value); at 0 (maximize) or 100 (minimize) the worst."""
    problem = read_problem({**_hand_problem({**PERCENTILE_POPULATION, "objective_percentile": percentile}),
                                 "objective": {sense: "stroke" if sense == "minimize" else "rof"}})
    quantity = problem.objective.quantity
    per_scenario = [{quantity: v} for v in values]  # the nominal 182 mm hand is the population's median
    by_hand = [per_scenario[group[0]][quantity] for group in hand_groups(problem)]
    assert objective_of(problem, per_scenario) == np.percentile(by_hand, percentile, method="inverted_cdf")
    worst = objective_of(replace(problem, robust={**problem.robust, "objective_percentile": 0 if sense == "maximize"
                                                  else 100}), per_scenario)
    assert worst == (min(values) if sense == "maximize" else max(values))


def test_a_percentile_objective_needs_a_value_on_each_hand():
    data = {**_hand_problem({**PERCENTILE_POPULATION, "objective_percentile": 90}),
            "objective": {"minimize": "tension"}, "loading": {"tension_N": {"free": [1.0, 20.0]}},
            "constraints": {"rof_deg_min": 200, "bowstringing_mm_max": 9.0}}
    with pytest.raises(ConfigError, match=r"population\.objective_percentile: applies to an objective with a value "
                                          r"on each hand \(rof, stroke, work\); tension is held on every hand"):
        read_problem(data)


@pytest.mark.slow
def test_a_percentile_solve_reaches_its_percentile_on_the_hands_and_meets_every_limit(tmp_path, shipped_solve):
    """``population.objective_percentile: 25`` on the shipped 5-hand problem: the layout simulated on
    each hand meets Bw 9 mm on every hand, the reported ROF is the second-least of those simulated
    (the 25th percentile of five), and it is no worse than the same percentile of the worst-case
    optimum (the greedy search starts from it); at percentile 0 the solve is the worst-case one."""
    _, worst_summary, _, worst_result = shipped_solve("orthosis-hands.yaml")
    problem = tmp_path / "p25.yaml"
    problem.write_text(yaml.safe_dump(_hand_problem({**PERCENTILE_POPULATION, "objective_percentile": 25})))
    code, summary = run_cli(["solve", str(problem), "--json"], tmp_path / "out")
    assert code == 0 and summary["objective"]["percentile"] == 25
    design = tpsopt.load_design(tmp_path / "out" / "design.yaml")
    rofs, worst_rofs = [], []
    for size in summary["robust"]["sizes"]:
        s = tpsopt.simulate(with_size(design, size)).summary
        assert s["converged"] and s["bowstringing_mm"] <= 9.0 + 1e-6
        rofs.append(s["rof_deg"]["8.0"])
        worst_rofs.append(tpsopt.simulate(with_size(worst_result.design, size)).rof_at(8.0))
    assert summary["objective"]["value"] == pytest.approx(sorted(rofs)[1], abs=1e-6)
    assert summary["objective"]["value"] >= sorted(worst_rofs)[1] - 0.01
    assert "percentile: 1 worst hand left out" in (tmp_path / "out" / "starts.csv").read_text()
    problem.write_text(yaml.safe_dump(_hand_problem({**PERCENTILE_POPULATION, "objective_percentile": 0})))
    code, at_zero = run_cli(["solve", str(problem), "--json"], tmp_path / "zero")
    assert code == 0 and at_zero["objective"]["value"] == pytest.approx(worst_summary["objective"]["value"], abs=0.01)
