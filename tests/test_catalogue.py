"""The requirement catalogue (``tpsopt.design.requirements``) is the one source of each requirement:
a requirement defined here, in the test only, as one catalogue entry is read, solved for, checked,
swept by ``pareto``, filtered by ``sweep`` and reported, with no other module touched. Also: the
catalogue's own rules, one exception type for a domain failure in ``solve`` and ``check``, the
named blocks of the program, the design space, and ``simulate --json`` equal to the API's summary.

References: the loading from zero (``tpsopt.solvers.loading.simulate``) for every value the
program or a report claims; tolerances are the catalogue's own (``LIMIT_TOLERANCE``).
"""

from __future__ import annotations

import json

import pytest

from tests.conftest import PROBLEMS, free_a2_problem
from tests.golden import run_cli
from tpsopt.design import requirements as catalogue
from tpsopt.design.errors import ConfigError
from tpsopt.design.problem import read_problem
from tpsopt.design.requirements import LIMIT_TOLERANCE, Requirement
from tpsopt.design.schema import load_design
from tpsopt.design.spec import read_spec
from tpsopt.solvers.loading import simulate

TOY = Requirement("theta_DIP_deg", True, (0.0, 180.0), "DIP angle at {t:g} N",
                  measure=lambda row, joints: row.get("theta_DIP_deg"), nlp=lambda c: [c.outputs["theta_DIP_deg"]],
                  sweep=True, doc="a toy: the DIP joint's flexion")
ORTHOSIS = {"pulleys": [{"name": "A2", "phalanx": "proximal", "at": {"free": [2.5, 39.5], "start": "C"}},
                        {"name": "A4", "phalanx": "middle", "at": {"free": [2.5, 24.5], "start": "C"}}],
            "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": "C"}}},
            "loading": {"tension_N": 8.0}, "objective": {"maximize": "rof"},
            "starts": {"count": 2, "screen": 128}}


@pytest.fixture
def toy(monkeypatch):
    """The toy requirement in the catalogue for one test (``theta_DIP_deg_max``)."""
    monkeypatch.setitem(catalogue.CATALOGUE, TOY.key, TOY)
    return TOY


def _dip_deg(design, tension_N=8.0) -> float:
    return float(simulate(design, tension_N=tension_N).outputs_at(tension_N)["theta_DIP_deg"])


def test_a_new_requirement_is_read_with_its_range_and_refused_where_it_does_not_exist(toy):
    assert toy.key == "theta_DIP_deg_max" and toy.key in catalogue.bound_keys() and toy.key in catalogue.spec_keys()
    problem = read_problem({**ORTHOSIS, "constraints": {toy.key: 40.0}})
    assert problem.constraints[toy.key] == 40.0
    with pytest.raises(ConfigError, match=r"^constraints.theta_DIP_deg_max: must be from 0 to 180 deg; got 200"):
        read_problem({**ORTHOSIS, "constraints": {toy.key: 200.0}})
    row = "| `theta_DIP_deg_max` | at most | 0 to 180 deg | solve, pareto, check, sweep |"
    assert row in catalogue.markdown_table()


def test_without_the_entry_the_key_is_unknown():
    with pytest.raises(ConfigError, match="^constraints.theta_DIP_deg_max: unknown key"):
        read_problem({**ORTHOSIS, "constraints": {TOY.key: 40.0}})


def test_solve_meets_a_new_requirement_and_reports_it(toy):
    """The program holds the toy's NLP expression below its bound; the verified design (loaded
    from zero) meets it, the summary's binding table has it, active, and the text shows it."""
    from tpsopt.optimize.multistart import solve
    from tpsopt.output.text import format_solve

    free = solve(read_problem(ORTHOSIS))
    unbounded = _dip_deg(free.design)
    limit = round(unbounded - 10.0, 1)
    result = solve(read_problem({**ORTHOSIS, "constraints": {toy.key: limit}}))
    assert result.succeeded
    dip = _dip_deg(result.design)
    assert dip <= limit * (1 + LIMIT_TOLERANCE)
    row = result.summary["binding"]["constraints"][toy.key]
    assert row["value"] == pytest.approx(dip, abs=1e-9) and row["unit"] == "deg" and row["active"]
    assert result.summary["rof_deg"] < free.summary["rof_deg"]  # the limit costs flexion
    assert toy.key in format_solve(result.summary)


def test_check_tests_a_new_requirement(toy):
    from tpsopt.output.text import format_check
    from tpsopt.specs.check import check

    design = load_design(PROBLEMS / "paper" / "table2" / "row04.yaml")
    dip = _dip_deg(design)
    passed = check(read_spec({"tension_N": 8.0, "requirements": {toy.key: dip + 1.0}}), design, suggest=False)
    failed = check(read_spec({"tension_N": 8.0, "requirements": {toy.key: dip - 1.0}}), design, suggest=False)
    assert passed.passed and not failed.passed
    (line,) = failed.requirements
    assert line.name == "DIP angle at 8 N" and line.value == pytest.approx(dip, abs=1e-12)
    assert line.margin == pytest.approx(-1.0, abs=1e-12)
    assert "DIP angle at 8 N (deg)" in format_check(failed)


@pytest.mark.slow
def test_pareto_sweeps_a_new_requirement(toy, tmp_path):
    """``pareto --vary theta_DIP_deg_max=60:80:2``: each verified point meets its own bound of the
    toy, the front trades ROF for it, and the table and its text name the bound."""
    import pandas as pd
    import yaml

    problem = tmp_path / "orthosis.yaml"
    problem.write_text(yaml.safe_dump(ORTHOSIS))
    code, printed = run_cli(["pareto", str(problem), "--vary", f"{toy.key}=60:80:2"], tmp_path / "front")
    assert code == 0 and toy.key in printed["text"]
    table = pd.read_csv(tmp_path / "front" / "pareto.csv")
    assert list(table[f"bound_{toy.key}"]) == [60.0, 80.0]
    verified = table[table["verified"]]
    assert len(verified) == 2
    assert (verified["verified_theta_DIP_deg"] <= verified[f"bound_{toy.key}"] * (1 + LIMIT_TOLERANCE)).all()
    assert verified["objective_rof_deg"].iloc[1] >= verified["objective_rof_deg"].iloc[0] - 0.01


def test_sweep_filters_by_a_new_requirement(toy):
    from tpsopt.output.sweep_folder import feasible, summarize
    from tpsopt.studies.sweep import evaluate_chunk, read_sweep

    data = {"pulleys": [{"name": "A2", "phalanx": "proximal", "at": {"uniform": [2.5, 39.5]}},
                        {"name": "A4", "phalanx": "middle", "at": {"uniform": [2.5, 24.5]}}],
            "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": "C"}}}, "loading": {"tension_N": 8.0},
            "samples": {"count": 64, "method": "sobol", "seed": 0}, "tensions_N": [8.0]}
    table = evaluate_chunk(read_sweep(data), 0, chunk_size=64)
    limit = 79.0  # most of these designs lock the DIP at its 80 deg limit at 8 N; some do not
    sweep = read_sweep({**data, "constraints": {toy.key: limit}})
    ok = feasible(sweep, table)
    converged = table[table["converged"].fillna(False).astype(bool)]
    assert 0 < len(ok) < len(converged)
    assert (ok["theta_DIP_deg"] <= limit + 1e-9).all()
    assert set(converged[converged["theta_DIP_deg"] <= limit]["sample"]) == set(ok["sample"])
    assert summarize(sweep, table)["feasible"] == len(ok)


def test_a_domain_failure_is_one_exception_with_one_message_in_solve_and_check():
    """A grasp force asked of a design with no object: ConfigError, the same words after the key path."""
    from tpsopt.specs.check import check

    with pytest.raises(ConfigError) as solved:
        read_problem(free_a2_problem(constraints={"grasp_force_N_min": 1.0}))
    with pytest.raises(ConfigError) as checked:
        check(read_spec({"tension_N": 8.0, "requirements": {"grasp_force_N_min": 1.0}}),
              load_design(PROBLEMS / "paper" / "table2" / "row04.yaml"), suggest=False)
    assert solved.value.path == "constraints.grasp_force_N_min"
    assert checked.value.path == "requirements.grasp_force_N_min"
    assert str(solved.value).split(": ", 1)[1] == str(checked.value).split(": ", 1)[1]


def test_every_quantity_is_measured_the_same_on_the_loading_and_the_batch():
    """One measure for each quantity: on the loading's state and on the compiled batch's row."""
    from tpsopt.optimize.screen import metrics_of
    from tpsopt.solvers.batch import evaluate_rows

    design = load_design(PROBLEMS / "paper" / "table2" / "row04.yaml")
    joints = ("MCP", "PIP", "DIP")
    loaded = catalogue.measure(simulate(design).state_row(8.0), joints)
    (row,) = evaluate_rows([design])
    batch = metrics_of(row, joints, 8.0)
    assert set(loaded) == set(batch) >= {"rof_deg", "bowstringing_mm", "pulley_stress_MPa", "tension_N"}
    for q, value in loaded.items():
        # the loading integrates the work (fourth order in the step); the batch has the energy stored,
        # which is the work without friction (tests/test_actuator.py): they agree to the quadrature's error
        assert batch[q] == pytest.approx(value, abs=1e-6, rel=1e-6 if q == "work_Nmm" else 0), q


def test_worst_of_takes_each_quantity_by_its_sense():
    worst = catalogue.worst_of([{"rof_deg": 200.0, "bowstringing_mm": 8.0, "tension_N": 8.0},
                                {"rof_deg": 190.0, "bowstringing_mm": 9.0, "tension_N": 8.0}])
    assert worst == {"rof_deg": 190.0, "bowstringing_mm": 9.0, "tension_N": 8.0}


def _designs():
    """Every shipped file that is a design (not a problem, spec or sweep)."""
    out = []
    for path in sorted(PROBLEMS.rglob("*.yaml")):
        try:
            load_design(path)
        except ConfigError:
            continue
        out.append(path)
    return out


@pytest.mark.parametrize("path", _designs(), ids=lambda p: str(p.relative_to(PROBLEMS)))
def test_simulate_json_is_the_api_summary(path):
    """Whatever ``simulate --json`` prints, ``tpsopt.simulate(...).summary`` holds, key by key."""
    import tpsopt
    from tpsopt.output.atomic import json_text

    code, printed = run_cli(["simulate", str(path), "--json"], None)
    api = json.loads(json_text(tpsopt.simulate(tpsopt.load_design(path)).to_json()))
    assert code in (0, 1)
    assert set(printed) == set(api)
    for key in api:
        assert printed[key] == api[key], key


def test_the_reference_page_is_the_catalogue(capsys):
    """The documentation's requirements page holds ``python -m tpsopt requirements``'s output, unchanged."""
    from tpsopt.cli import main
    from tpsopt.output.reference_pages import requirements_page

    assert main(["requirements"]) == 0
    printed = capsys.readouterr().out.strip()
    assert printed == catalogue.markdown_table() and f"\n{printed}\n" in requirements_page()
    assert main(["requirements", "--json"]) == 0
    listed = json.loads(capsys.readouterr().out)
    assert [r["key"] for r in listed["requirements"]] == list(catalogue.CATALOGUE)
