"""The command line's manners (as git's and pytest's) and the Python API for building designs and
figures: the command table with no command, --version, swapped files, a closed pipe, progress only
on a terminal, nothing written that was not asked for, the final tension always reported, the
Pareto table's columns, and plotting functions that take an ax and return it."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import matplotlib
import pandas as pd
import pytest

import tpsopt
from tests.conftest import PROBLEMS, ROOT
from tpsopt.cli import main

matplotlib.use("Agg")
ROW4 = PROBLEMS / "paper" / "table2" / "row04.yaml"
SPEC = PROBLEMS / "specs" / "orthosis-grasp.yaml"


def _tpsopt(*args, cwd=None, **kw):
    return subprocess.run([sys.executable, "-m", "tpsopt", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd or ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)}, **kw)


def test_no_command_prints_the_command_table(capsys):
    assert main([]) == 2
    out = capsys.readouterr().out
    assert all(name in out for name in ("solve", "pareto", "check", "export", "fem", "simulate", "reproduce", "draw"))


def test_version(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0 and capsys.readouterr().out.strip() == f"tpsopt {tpsopt.__version__}"
    assert tpsopt.__version__[0].isdigit()


def test_swapped_files(capsys):
    assert main(["check", str(ROW4), str(SPEC)]) == 2
    assert "this is a design file, not a spec" in capsys.readouterr().err
    assert main(["check", str(SPEC), str(SPEC)]) == 2
    assert "this is a spec file" in capsys.readouterr().err


def test_a_closed_pipe_ends_quietly():
    """``--json | head -c 20``: the reader leaves early; no BrokenPipe traceback."""
    proc = subprocess.Popen([sys.executable, "-m", "tpsopt", "simulate", str(ROW4), "--json"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
    proc.stdout.close()  # nobody reads
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 0 and b"Traceback" not in err and b"BrokenPipe" not in err


@pytest.mark.slow
def test_progress_only_on_a_terminal(tmp_path):
    """stderr is a pipe here, not a terminal: no progress bar, no carriage returns."""
    done = _tpsopt("solve", PROBLEMS / "orthosis.yaml", "--out", tmp_path / "o")
    assert done.returncode == 0 and "\r" not in done.stderr and "starts" not in done.stderr


def test_draw_writes_where_asked_and_says_so(tmp_path):
    """Without --out, ``draw`` writes DESIGN-finger.png in the current folder, not beside the
    design file (which may be a shipped example); every path written is printed."""
    before = set(os.listdir(ROW4.parent))
    done = _tpsopt("draw", ROW4, "--tension", "8", cwd=tmp_path)
    assert done.returncode == 0 and (tmp_path / "row04-finger.png").is_file()
    assert "wrote row04-finger.png" in done.stdout
    assert set(os.listdir(ROW4.parent)) == before


@pytest.mark.slow
def test_solve_json_says_what_it_wrote_and_keeps_timings_out(tmp_path):
    done = _tpsopt("solve", PROBLEMS / "orthosis.yaml", "--json", "--out", tmp_path / "o")
    assert done.returncode == 0 and f"wrote {tmp_path / 'o'}/" in done.stderr
    assert "solve_seconds" in json.loads(done.stdout)
    assert "solve_seconds" not in json.loads((tmp_path / "o" / "summary.json").read_text())


def test_simulate_always_reports_the_final_tension(capsys):
    assert main(["simulate", str(ROW4), "--tension", "10", "--at", "2", "5", "8", "--json"]) == 0
    assert set(json.loads(capsys.readouterr().out)["rof_deg"]) == {"2.0", "5.0", "8.0", "10.0"}


@pytest.mark.slow
def test_pareto_table_names_status_and_units(tmp_path, capsys):
    assert main(["pareto", str(PROBLEMS / "orthosis.yaml"), "--vary", "bowstringing_mm_max=8.7:9.3:7",
                 "--out", str(tmp_path / "f")]) == 0
    text = capsys.readouterr().out
    table = pd.read_csv(tmp_path / "f" / "pareto.csv")
    assert {"status", "verified", "objective_rof_deg"} <= set(table)
    # the sweep's rounded bounds, and the knee where MCP bowstringing stops binding (6 digits)
    assert [f"{v:g}" for v in table["bound_bowstringing_mm_max"]] == ["8.7", "8.8", "8.9", "9", "9.01388", "9.1",
                                                                     "9.2", "9.3"]
    assert "objective_rof_deg" in text and "verified" in text


def test_plotting_functions_take_and_return_an_ax():
    import matplotlib.pyplot as plt

    result = tpsopt.simulate(tpsopt.load_design(ROW4), at=[2.0, 5.0])
    fig, (a, b) = plt.subplots(1, 2)
    assert tpsopt.plot_flexion(result, ax=a) is a and a.get_lines()
    assert tpsopt.draw_finger(result, [2.0, 8.0], ax=b) is b and b.get_legend() is not None
    plt.close(fig)


@pytest.mark.slow
def test_plot_front_takes_an_ax():
    import matplotlib.pyplot as plt

    problem = tpsopt.load_problem(PROBLEMS / "orthosis.yaml")
    result = tpsopt.pareto(problem, {"bowstringing_mm_max": (8.0, 10.0, 3)})
    fig, ax = plt.subplots()
    assert tpsopt.plot_front(result, ax=ax) is ax and ax.get_lines()
    plt.close(fig)
