"""The command line on every shipped file, its outputs, and its exit statuses."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from tests.conftest import DATA, PROBLEMS
from tpsopt.cli import main
from tpsopt.design.schema import read_yaml

SHIPPED = sorted(PROBLEMS.rglob("*.yaml"))
DESIGNS = [p for p in SHIPPED if not {"objective", "requirements", "samples", "fingers"} & set(read_yaml(p))]
HANDS = [p for p in SHIPPED if "fingers" in read_yaml(p) and "objective" not in read_yaml(p)]
HAND_PROBLEMS = [p for p in SHIPPED if "fingers" in read_yaml(p) and "objective" in read_yaml(p)]
SPECS = [p for p in SHIPPED if "requirements" in read_yaml(p)]
ROW4 = PROBLEMS / "paper" / "table2" / "row04.yaml"


def test_a_sweep_file_given_as_a_design(capsys):
    assert main(["simulate", str(PROBLEMS / "sweeps" / "orthosis-positions.yaml")]) == 2
    assert "this is a sweep file, for `python -m tpsopt sweep SWEEP.yaml`" in capsys.readouterr().err


@pytest.mark.parametrize("path", DESIGNS, ids=[str(p.relative_to(PROBLEMS)) for p in DESIGNS])
def test_every_shipped_design_simulates(path, capsys):
    assert main(["simulate", str(path), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["converged"] and summary["max_residual_Nmm"] < 1e-9


def test_json_summary_has_the_documented_keys(capsys):
    assert main(["simulate", str(ROW4), "--at", "5", "8", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    for key in ("rof_deg", "theta_deg", "lock_tension_N", "bowstringing_mm", "bowstringing_joint",
                "bowstringing_by_joint_mm", "pulley_stress_MPa", "pulley_stress_at", "stress_by_pulley_MPa"):
        assert key in s
    assert set(s["rof_deg"]) == {"5.0", "8.0"}
    assert set(s["bowstringing_by_joint_mm"]) == {"MCP", "PIP", "DIP"}
    assert s["bowstringing_joint"] == "MCP" and s["pulley_stress_at"] == "C1"


def test_out_writes_curve_summary_and_plot(tmp_path, capsys):
    out = tmp_path / "row4"
    assert main(["simulate", str(ROW4), "--out", str(out)]) == 0
    assert "ROF at   8.0 N" in capsys.readouterr().out
    curve = pd.read_csv(out / "curve.csv")
    for column in ("tension_FDP_N", "theta_PIP_deg", "rof_deg", "bowstringing_PIP_mm", "stress_A4_MPa",
                   "moment_arm_FDP_MCP_mm", "taut_C1", "locked_DIP", "event"):
        assert column in curve
    assert json.loads((out / "summary.json").read_text())["converged"] is True
    assert (out / "flexion.png").stat().st_size > 1000
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_solver_failure_keeps_the_partial_curve_and_exits_1(tmp_path, capsys):
    """A design whose loading stops near 2.25 N (tests/data/folding-design.yaml): the curve up to
    there is written, marked, and the exit status is 1."""
    out = tmp_path / "out"
    assert main(["simulate", str(DATA / "folding-design.yaml"), "--out", str(out)]) == 1
    assert "no equilibrium found" in capsys.readouterr().err
    curve = pd.read_csv(out / "curve.csv")
    assert not curve["converged"].any()
    assert 2.0 < curve["tension_N"].max() < 2.3
    assert json.loads((out / "summary.json").read_text())["converged"] is False


def test_draw_overlays_tensions(tmp_path, capsys):
    out = tmp_path / "finger.png"
    assert main(["draw", str(ROW4), "--tension", "3", "8", "--out", str(out)]) == 0
    assert out.stat().st_size > 10_000
    assert main(["draw", str(ROW4), "--tension", "8", "--out", str(tmp_path / "finger.txt")]) == 2
    assert "--out: must end in .png, .svg or .pdf" in capsys.readouterr().err
    assert not (tmp_path / "finger.txt").exists()


def test_simulate_out_includes_a_drawing(tmp_path):
    assert main(["simulate", str(ROW4), "--out", str(tmp_path / "o")]) == 0
    assert (tmp_path / "o" / "finger.png").stat().st_size > 10_000


@pytest.mark.parametrize("path", SPECS, ids=[str(p.relative_to(PROBLEMS)) for p in SPECS])
def test_every_shipped_spec_checks(path, capsys):
    code = main(["check", str(path), str(ROW4), "--json"])
    out = json.loads(capsys.readouterr().out)
    assert code == (0 if out["passed"] else 1) and out["requirements"]


@pytest.mark.slow
def test_shipped_pareto_example_runs_with_its_own_sweep(tmp_path, capsys):
    assert main(["pareto", str(PROBLEMS / "pareto" / "orthosis-front.yaml"), "--out", str(tmp_path / "f")]) == 0
    table = pd.read_csv(tmp_path / "f" / "pareto.csv")
    assert len(table) == 19 and table["verified"].all()  # the file's 18 points and the knee


def test_solve_prints_its_report_before_it_draws_the_folder(tmp_path, capsys, monkeypatch, shipped_solve):
    """The report comes first, flushed, and the folder after it: importing matplotlib and drawing
    the figures take seconds more (the README's first command on a fresh machine)."""
    from tpsopt.optimize import multistart
    from tpsopt.output import folders

    result = shipped_solve("orthosis.yaml")[3]
    monkeypatch.setattr(multistart, "solve", lambda problem, progress=None: result)
    printed, write = [], folders.write_solve

    def writing(res, out):
        printed.append(capsys.readouterr().out)
        write(res, out)

    monkeypatch.setattr(folders, "write_solve", writing)
    out = tmp_path / "orthosis"
    assert main(["solve", str(PROBLEMS / "orthosis.yaml"), "--out", str(out)]) == 0
    assert printed[0].startswith("orthosis: maximize rof = 255.78") and "wrote" not in printed[0]
    assert capsys.readouterr().out == f"wrote {out}/\n" and (out / "finger.png").exists()


@pytest.mark.parametrize("given", [None, "4"])
def test_the_command_sets_one_blas_thread_unless_asked_and_exits_with_the_status(monkeypatch, given):
    """``entry`` (the ``tpsopt`` script, ``python -m tpsopt``): the BLAS's thread counts are 1 before
    the command's imports unless the user set them, and the process exits with the command's status."""
    import os

    import tpsopt.cli as cli
    from tpsopt.settings import THREAD_VARIABLES

    for variable in THREAD_VARIABLES:
        monkeypatch.delenv(variable, raising=False)
    if given:
        monkeypatch.setenv("OPENBLAS_NUM_THREADS", given)
    seen = {}
    monkeypatch.setattr(cli, "main", lambda: seen.update({v: os.environ.get(v) for v in THREAD_VARIABLES}) or 3)
    monkeypatch.setattr("gc.freeze", lambda: None)  # (the test process's objects stay collectable)
    with pytest.raises(SystemExit) as exit_:
        cli.entry()
    assert exit_.value.code == 3
    assert seen == {"OPENBLAS_NUM_THREADS": given or "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def test_a_commands_parser_alone_is_the_one_in_the_full_table():
    """A run builds its own command's parser only (``build_parser(only=...)``); reference: the full
    parser (``--help``, the docs): each command's options and help are the same text either way."""
    from tpsopt.cli import COMMANDS, build_parser

    def commands(parser):
        return parser._subparsers._group_actions[0].choices  # (argparse's table of subcommands)

    full = commands(build_parser())
    assert set(full) == set(COMMANDS)
    for name in COMMANDS:
        alone = commands(build_parser(only=name))
        assert list(alone) == [name] and alone[name].format_help() == full[name].format_help()
