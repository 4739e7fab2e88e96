"""``check``: requirements that pass and fail on designs with known results (Table 2), exit codes,
suggestions that help when applied, stiffness bands, the literature designs."""

from __future__ import annotations

import json

import pytest
import yaml

from tests.conftest import PROBLEMS
from tpsopt import load_design, simulate
from tpsopt.cli import main
from tpsopt.design.errors import ConfigError
from tpsopt.design.spec import read_spec
from tpsopt.specs.check import check

ROW4 = PROBLEMS / "paper" / "table2" / "row04.yaml"    # CD~-CD~-C: ROF 176.9/255.7, Bw 9.01 MCP, PS 1.00 C1
ROW10 = PROBLEMS / "paper" / "table2" / "row10.yaml"   # C-C-C: Bw 13.59 PIP, PS 2.44 A4
ROW11 = PROBLEMS / "paper" / "table2" / "row11.yaml"   # C-C-C, w_a = 0.5 mm: PS 7.46 A4


def _spec(**requirements):
    return read_spec({"name": "test", "tension_N": 8.0, "requirements": requirements})


def _write(tmp_path, spec: dict):
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def test_passing_spec_exits_0(tmp_path, capsys):
    spec = {"tension_N": 8.0, "requirements": {"rof_deg_min": 250, "bowstringing_mm_max": 9.1,
                                                "pulley_stress_MPa_max": 2.5}}
    assert main(["check", str(_write(tmp_path, spec)), str(ROW4)]) == 0
    assert "PASS" in capsys.readouterr().out


def test_failing_requirements_are_the_right_ones_and_exit_1(tmp_path, capsys):
    spec = {"tension_N": 8.0, "requirements": {"rof_deg_min": 250, "bowstringing_mm_max": 9.0,
                                                "pulley_stress_MPa_max": 2.4}}
    assert main(["check", str(_write(tmp_path, spec)), str(ROW10), "--json"]) == 1
    out = json.loads(capsys.readouterr().out)
    passed = {r["requirement"].split(" at ")[0]: r["passed"] for r in out["requirements"]}
    assert passed == {"ROF": True, "bowstringing": False, "pulley stress": False}
    bw = next(r for r in out["requirements"] if r["requirement"].startswith("bowstringing"))
    assert bw["value"] == pytest.approx(13.59, abs=0.01) and bw["margin"] == pytest.approx(9.0 - bw["value"])
    for key in ("value", "limit", "margin", "passed", "suggestion"):
        assert key in bw


def test_posture_and_full_flexion(capsys):
    spec = _spec(full_flexion_tension_N_max=10.2, posture={"tension_N": 5.0, "theta_deg_min": {"PIP": 70.0}})
    result = check(spec, load_design(ROW4), suggest=False)
    full, pip = result.requirements
    assert full.passed and full.value == pytest.approx(10.13, abs=0.01)   # the paper's 10.1 N
    assert pip.passed and pip.value == pytest.approx(71.96, abs=0.01)
    spec = _spec(full_flexion_tension_N_max=10.0)
    assert not check(spec, load_design(ROW4), suggest=False).passed


def _apply(design, suggestion):
    return design.with_values({suggestion["parameter"]: suggestion["to"]})


@pytest.mark.parametrize(("path", "requirement", "column"), [
    (ROW10, {"bowstringing_mm_max": 9.0}, "bowstringing_PIP_mm"),
    (ROW11, {"pulley_stress_MPa_max": 2.5}, "stress_A4_MPa"),
    (ROW4, {"rof_deg_min": 200.0}, "rof_deg"),
])
def test_suggested_change_applied_improves_the_failing_quantity(path, requirement, column):
    spec = read_spec({"tension_N": 5.0 if "rof_deg_min" in requirement else 8.0, "requirements": requirement})
    design = load_design(path)
    (failing,) = check(spec, design).requirements
    assert not failing.passed and failing.suggestion["parameter"]
    changed = _apply(design, failing.suggestion)
    before = simulate(design, tension_N=spec.tension_N).summary
    after = simulate(changed, tension_N=spec.tension_N).curve.iloc[-1]
    # the failing quantity itself improves, and so does the requirement (the worst of its joints)
    value = float(after[column])
    old = before["rof_deg"][f"{spec.tension_N:.1f}"] if column == "rof_deg" else failing.value
    assert (value > old) if column == "rof_deg" else (value < old)
    requirement = failing.value_in(after)
    assert requirement == pytest.approx(failing.suggestion["simulated_value"], abs=1e-9)
    assert (requirement > failing.value) if failing.sense == "min" else (requirement < failing.value)


def test_stiffness_band_reports_the_worst_case():
    spec = _spec(rof_deg_min=240.0)
    nominal = check(spec, load_design(ROW4), suggest=False).requirements[0]
    band = check(spec, load_design(ROW4), stiffness_band=(0.85, 1.15), suggest=False).requirements[0]
    assert band.value < nominal.value - 1.0
    # independently: the least ROF over the nominal finger and the band's eight corners
    from tpsopt.design.domain import with_stiffness

    corners = [(a, b, c) for a in (0.85, 1.15) for b in (0.85, 1.15) for c in (0.85, 1.15)]
    rofs = {m: simulate(with_stiffness(load_design(ROW4), m)).summary["rof_deg"]["8.0"] for m in corners}
    assert band.value == pytest.approx(min(rofs.values()), abs=1e-9)
    assert rofs[band.worst_stiffness] == pytest.approx(band.value, abs=1e-9)
    assert band.worst_stiffness[:2] == (1.15, 1.15)   # stiffer MCP and PIP flex least


def test_spec_finger_overrides_the_design():
    spec = read_spec({"tension_N": 8.0, "requirements": {"rof_deg_min": 200.0},
                      "finger": {"stiffness_Nmm_per_deg": [1.9, 1.2, 1.2]}})
    stiff = check(spec, load_design(ROW4), suggest=False).requirements[0]
    assert stiff.value < 200.0 and not stiff.passed


LITERATURE = sorted((PROBLEMS / "literature").glob("[iv]*.yaml"))


@pytest.mark.parametrize("path", LITERATURE, ids=[p.stem for p in LITERATURE])
def test_literature_designs_against_the_9_mm_spec(path, capsys):
    code = main(["check", str(PROBLEMS / "literature" / "spec-9mm.yaml"), str(path), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == (0 if out["passed"] else 1)
    # Hume's two-pulleys-around-each-joint design is the one that meets the paper's limits
    assert out["passed"] == path.stem.startswith("iv-")


@pytest.mark.parametrize(("data", "message"), [
    ({"requirements": {"rof_deg_min": 200}}, "tension_N: is required"),
    ({"tension_N": 8, "requirements": {"rof_min": 200}}, "requirements.rof_min: unknown key"),
    ({"tension_N": 8, "requirements": {"rof_deg_min": 300}}, "requirements.rof_deg_min: must be from 0 to 270 deg"),
    ({"tension_N": 8, "requirements": {"posture": {"tension_N": 5, "theta_deg_min": {"knee": 3}}}},
     "requirements.posture.theta_deg_min.knee: unknown key"),
])
def test_bad_spec(data, message, tmp_path, capsys):
    with pytest.raises(ConfigError, match=message.replace("[", r"\[")):
        read_spec(data)
    assert main(["check", str(_write(tmp_path, data)), str(ROW4)]) == 2
    assert message in capsys.readouterr().err
