"""``tpsopt fit``: a finger's parameters estimated from measurements (issue 26, the fit).

References and tolerances: noise-free data made by ``simulate`` from a known design are recovered
to 1e-6 relative; over 200 seeded noisy data sets (Gaussian, stated deviation) the 95 % intervals
(Gauss-Newton covariance, Student's t) cover the truth 90-99 % of the time (a binomial band around
95 % for 1,200 intervals is 93.8-96.2 %; the issue's wider band allows for the linearisation); a
parameter the data cannot move is refused; one the data barely separate from another is warned of.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import tpsopt
from tests.conftest import PROBLEMS
from tests.golden import run_cli
from tpsopt.design.errors import ConfigError
from tpsopt.design.measurements import Measurements, read_measurements
from tpsopt.optimize.fit import Fitter, fit

ROW10 = PROBLEMS / "paper" / "table2" / "row10.yaml"
TRUTH = {"stiffness_MCP_Nmm_per_deg": 1.3, "stiffness_PIP_Nmm_per_deg": 0.5, "stiffness_DIP_Nmm_per_deg": 0.7,
         "neutral_MCP_deg": 5.0, "neutral_PIP_deg": 10.0, "neutral_DIP_deg": 3.0}
TENSIONS = [0.5 * k for k in range(1, 9)]


def _synthetic(tmp_path, columns=("tension_N", "theta_MCP_deg", "theta_PIP_deg", "theta_DIP_deg", "stroke_mm")):
    design = tpsopt.load_design(ROW10).with_values(TRUTH)
    result = tpsopt.simulate(design, tension_N=max(TENSIONS), at=TENSIONS)
    curve = result.curve[result.curve["event"] == "at"]
    path = tmp_path / "data.csv"
    curve[list(columns)].to_csv(path, index=False)
    return path, curve


def test_noise_free_data_are_recovered(tmp_path):
    path, _ = _synthetic(tmp_path)
    start = tpsopt.load_design(ROW10)
    result = fit(start, read_measurements(path, start.finger))
    assert result.converged and not result.warnings
    for key, value in TRUTH.items():
        assert result.estimate[key] == pytest.approx(value, rel=1e-6, abs=1e-6 if value == 0 else 0)
    assert max(result.loaded_rms.values()) < 1e-5  # the fitted design, loaded from zero, meets the data


def test_simulates_curve_csv_is_fit_data_as_it_is(tmp_path):
    design = tpsopt.load_design(ROW10).with_values(TRUTH)
    data_dir = tmp_path / "run"
    truth_file = tmp_path / "truth.yaml"
    design.to_yaml(truth_file)
    code, _ = run_cli(["simulate", str(truth_file), "--tension", "3", "--json"], data_dir)
    assert code == 0
    out = tmp_path / "fitted.yaml"
    code, summary = run_cli(["fit", str(data_dir / "curve.csv"), str(ROW10), "--out", str(out), "--json"], None)
    assert code == 0, summary
    for key, value in TRUTH.items():
        assert summary["estimate"][key] == pytest.approx(value, rel=1e-6)
    fitted = tpsopt.load_design(out)  # the written design: simulate and solve take it as it is
    assert fitted.finger.stiffness_Nmm_per_deg == pytest.approx((1.3, 0.5, 0.7), rel=1e-6)
    assert out.with_suffix(".png").stat().st_size > 10_000


def test_passive_moment_angle_data(tmp_path):
    angles = np.linspace(10, 80, 8)
    path = tmp_path / "passive.csv"
    rows = ["theta_PIP_deg,moment_PIP_Nmm"] + [f"{a},{0.8 * (a - 12.0)}" for a in angles]
    path.write_text("\n".join(rows) + "\n")
    start = tpsopt.load_design(ROW10)
    result = fit(start, read_measurements(path, start.finger), ["stiffness_PIP_Nmm_per_deg", "neutral_PIP_deg"])
    assert result.estimate["stiffness_PIP_Nmm_per_deg"] == pytest.approx(0.8, rel=1e-6)
    assert result.estimate["neutral_PIP_deg"] == pytest.approx(12.0, rel=1e-6)


@pytest.mark.slow
def test_the_95_percent_intervals_cover_the_truth(tmp_path):
    """200 seeded data sets with 0.5 deg of goniometer noise: the share of intervals that hold
    the truth is within 90-99 %."""
    path, curve = _synthetic(tmp_path, ("tension_N", "theta_MCP_deg", "theta_PIP_deg", "theta_DIP_deg"))
    start = tpsopt.load_design(ROW10)
    clean = read_measurements(path, start.finger)
    fitter = Fitter(start, clean)
    rng = np.random.default_rng(26)
    hits, total = 0, 0
    for _ in range(200):
        noisy = {j: a + rng.normal(0.0, 0.5, len(a)) for j, a in clean.angles_deg.items()}
        result = fitter.solve(dataclasses.replace(clean, angles_deg=noisy))
        assert result.converged
        for key, value in TRUTH.items():
            low, high = result.interval[key]
            hits += low <= value <= high
            total += 1
    assert 0.90 <= hits / total <= 0.99, hits / total


def test_a_parameter_the_data_cannot_move_is_refused(tmp_path):
    path, _ = _synthetic(tmp_path, ("tension_N", "theta_MCP_deg"))
    start = tpsopt.load_design(ROW10)
    passive = tmp_path / "passive.csv"
    passive.write_text("theta_PIP_deg,moment_PIP_Nmm\n10,1\n20,9\n30,17\n")
    with pytest.raises(ConfigError, match=r"^--fit stiffness_MCP_Nmm_per_deg: the data cannot identify it"):
        fit(start, read_measurements(passive, start.finger), ["stiffness_MCP_Nmm_per_deg"])
    code, _ = run_cli(["fit", str(passive), str(ROW10), "--fit", "stiffness_MCP_Nmm_per_deg", "--out",
                       str(tmp_path / "f.yaml")], None)
    assert code == 2 and not (tmp_path / "f.yaml").exists()


def test_a_pair_the_data_barely_separate_is_warned_of(tmp_path):
    """Angles at one tension only: a joint's stiffness and neutral angle trade off against each
    other (theta = theta_0 + M / K), so the fit names the pair."""
    data = Measurements(np.array([2.0, 2.0, 2.0, 2.1]), {"PIP": np.array([40.0, 40.2, 39.9, 41.0])}, None, {},
                        "one-tension.csv")
    start = tpsopt.load_design(ROW10)
    result = fit(start, data, ["stiffness_PIP_Nmm_per_deg", "neutral_PIP_deg"])
    assert any("stiffness_PIP_Nmm_per_deg and neutral_PIP_deg are hard to tell apart" in w for w in result.warnings)


@pytest.mark.parametrize("text, words", [
    ("tension_N,theta_PIP_deg\n1,10\n2,\n3,30\n4,40\n", "row 3, column theta_PIP_deg: must be a finite number; got an"),
    ("tension_N,theta_PIP_deg\n1,10\n2,x\n3,30\n4,40\n", "row 3, column theta_PIP_deg: must be a finite number; "
                                                      "got 'x'"),
    ("tension_N,theta_PIP_deg\n1,10\n2,inf\n3,30\n4,40\n", "row 3, column theta_PIP_deg: must be a finite number"),
    ("tension,theta_PIP_deg\n1,10\n2,20\n", "column 'tension': has no unit; name it tension_N"),
    ("tension_N,theta_PIP_deg\n1,10\n2,120\n3,30\n", "row 3, column theta_PIP_deg: must be from -90 to 100 deg"),
    ("tension_N,theta_PIP_deg\n1,10\n2,20\n", "has 2 measured numbers for 6 parameters"),
    ("a,b\n1,2\n", "has no data tpsopt can fit"),
])
def test_bad_data_is_one_line_and_nothing_is_written(tmp_path, text, words):
    data = tmp_path / "bad.csv"
    data.write_text(text)
    out = tmp_path / "f.yaml"
    code, _ = run_cli(["fit", str(data), str(ROW10), "--out", str(out)], None)
    assert code == 2 and not out.exists() and not out.with_suffix(".png").exists()
    start = tpsopt.load_design(ROW10)
    with pytest.raises(ConfigError) as raised:
        fit(start, read_measurements(data, start.finger))
    assert words in str(raised.value) and "\n" not in str(raised.value)


def test_a_fit_that_does_not_converge_exits_1_and_writes_nothing(tmp_path, monkeypatch):
    from tpsopt.optimize import fit as fitting

    path, _ = _synthetic(tmp_path)
    monkeypatch.setitem(fitting.DEFAULT_IPOPT, "max_iter", 1)
    out = tmp_path / "f.yaml"
    code, _ = run_cli(["fit", str(path), str(ROW10), "--out", str(out)], None)
    assert code == 1 and not out.exists() and not out.with_suffix(".png").exists()


def test_the_shipped_measurements_give_back_the_patient():
    """problems/fit/: measurements made from patient-truth.yaml with 0.5 deg and 0.05 mm of noise;
    the fit from the average finger holds every true value within its 95 % interval."""
    start = tpsopt.load_design(PROBLEMS / "fit" / "patient-start.yaml")
    truth = tpsopt.load_design(PROBLEMS / "fit" / "patient-truth.yaml").values()
    result = fit(start, read_measurements(PROBLEMS / "fit" / "patient-measurements.csv", start.finger))
    assert result.converged and not result.warnings
    for key, (low, high) in result.interval.items():
        assert low <= truth[key] <= high, key


def test_the_worked_examples_orthosis_is_for_the_fitted_finger(tmp_path):
    """problems/fit/orthosis-for-patient.yaml takes the fit's estimates (rounded): each inside its
    95 % interval, and its solve verifies."""
    from tpsopt.design.problem import load_problem

    start = tpsopt.load_design(PROBLEMS / "fit" / "patient-start.yaml")
    result = fit(start, read_measurements(PROBLEMS / "fit" / "patient-measurements.csv", start.finger))
    problem = load_problem(PROBLEMS / "fit" / "orthosis-for-patient.yaml")
    values = problem.design.values()
    for key, (low, high) in result.interval.items():
        assert low <= values[key] <= high, key
    code, summary = run_cli(["solve", str(PROBLEMS / "fit" / "orthosis-for-patient.yaml"), "--json"],
                            tmp_path / "out")
    assert code == 0 and summary["verified"]
