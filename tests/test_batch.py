"""Batch evaluation and sweeps: ``tpsopt.solvers.batch.evaluate`` gives the numbers a single
``simulate`` gives (ROF to 1e-9 deg, Bw to 1e-9 mm, PS to 1e-9 MPa: the same code runs, with the
steps computed by mapped, possibly compiled, functions), compiled and virtual-machine paths
agree, compiled functions are reused across processes, and ``sweep`` resumes, runs on a Dask
LocalCluster to the same table, and counts invalid samples by reason."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from tests.conftest import PROBLEMS, ROOT
from tests.random_designs import random_designs
from tpsopt import load_design, simulate
from tpsopt.cli import main
from tpsopt.solvers.batch import evaluate

SAME_DEG = SAME_MM = SAME_MPA = 1e-9


def _family(path, count, seed=0):
    """Designs of one layout: a Table 2 row with its A2 and A4 moved."""
    base = load_design(PROBLEMS / "paper" / "table2" / path)
    rng = np.random.default_rng(seed)
    a2, a4 = base.pulleys[0].name, next(p.name for p in base.pulleys if p.phalanx == "middle")
    return [base.with_values({f"{a2}.at_mm": rng.uniform(3.0, 18.0), f"{a4}.at_mm": rng.uniform(3.0, 12.0)})
            for _ in range(count)]


def _assert_same(table, designs, at=()):
    for i, design in enumerate(designs):
        s = simulate(design, at=at).summary
        row = table.iloc[i]
        assert bool(row["converged"]) == s["converged"]
        if not s["converged"]:
            continue
        for key, value in s["rof_deg"].items():
            assert row[f"rof_{key}_deg"] == pytest.approx(value, abs=SAME_DEG)
        for joint, value in s["bowstringing_by_joint_mm"].items():
            assert row[f"bowstringing_{joint}_mm"] == pytest.approx(value, abs=SAME_MM)
        for pulley, value in s["stress_by_pulley_MPa"].items():
            assert row[f"stress_{pulley}_MPa"] == pytest.approx(value, abs=SAME_MPA)
        for joint in ("MCP", "PIP", "DIP"):
            lock = s["lock_tension_N"].get(joint)
            assert (np.isnan(row[f"lock_{joint}_N"]) if lock is None else row[f"lock_{joint}_N"] == lock)


@pytest.mark.slow
def test_batch_equals_single_simulate_on_mixed_layouts():
    """Random designs (tests/random_designs.py: many layouts, flexible pulleys, both tendons) and
    two families of one layout each (C-C-C, CD~-CD~-C)."""
    designs = random_designs(20, seed=11) + _family("row10.yaml", 15) + _family("row03.yaml", 15)
    table = evaluate(designs, at=[5.0], compile_code=False)
    assert len(table) == len(designs)
    _assert_same(table, designs, at=[5.0])


def test_a_batch_in_the_virtual_machine_on_threads_is_the_serial_one(monkeypatch):
    """In the virtual machine a batch runs on every core (CasADi's thread map): the same table,
    number for number, as on one thread, on random designs of many layouts."""
    from tpsopt.solvers import batch

    designs = random_designs(12, seed=5) + _family("row03.yaml", 9, seed=2)
    monkeypatch.setattr(batch, "cores", lambda: 1)
    serial = evaluate(designs, at=[4.0], compile_code=False)
    monkeypatch.setattr(batch, "cores", lambda: 3)
    threaded = evaluate(designs, at=[4.0], compile_code=False)
    assert any(key[2] == 3 for key in batch._MAPS)  # the thread map ran
    pd.testing.assert_frame_equal(threaded, serial)


@pytest.mark.slow
def test_compiled_and_virtual_machine_agree(tmp_path, monkeypatch):
    monkeypatch.setenv("TPSOPT_CACHE", str(tmp_path / "cache"))
    designs = _family("row03.yaml", 12, seed=1)
    vm = evaluate(designs, compile_code=False)
    compiled = evaluate(designs, compile_code=True)
    assert list((tmp_path / "cache").glob("*.so"))
    numeric = [c for c in vm if vm[c].dtype.kind == "f"]
    np.testing.assert_allclose(compiled[numeric].to_numpy(), vm[numeric].to_numpy(), atol=1e-9, equal_nan=True)
    _assert_same(compiled, designs)


@pytest.mark.slow
def test_a_second_process_reuses_the_compiled_functions(tmp_path):
    code = ("from tests.test_batch import _family; from tpsopt.solvers.batch import evaluate; "
            "print(evaluate(_family('row10.yaml', 3), compile_code=True)['rof_8.0_deg'].sum())")
    env = {**os.environ, "TPSOPT_CACHE": str(tmp_path / "cache"), "PYTHONPATH": str(ROOT)}
    first = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, env=env, check=True)
    # the same files (a build renames a new one into place: another inode; a load only marks
    # its library used, its modification time)
    libraries = {p: (p.stat().st_ino, p.read_bytes()) for p in (tmp_path / "cache").glob("*.so")}
    second = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, env=env, check=True)
    assert libraries and first.stdout == second.stdout
    assert {p: (p.stat().st_ino, p.read_bytes()) for p in (tmp_path / "cache").glob("*.so")} == libraries
    assert "compiled" not in second.stderr


SWEEP = {"name": "small", "pulleys": [{"name": "A2", "phalanx": "proximal", "at": {"uniform": [2.5, 39.5]}},
                                      {"name": "A4", "phalanx": "middle", "at": {"grid": [2.5, 24.5, 3]}}],
         "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": {"uniform": [2.5, 17.0]}}}},
         "samples": {"count": 40, "method": "latin", "seed": 4}, "tensions_N": [5.0],
         "constraints": {"bowstringing_mm_max": 12.0}}


def _sweep(tmp_path, data, *args):
    """Run ``sweep`` on ``data``: the folder, the merged table, and the summary it printed."""
    import contextlib
    import io

    import yaml

    tmp_path.mkdir(parents=True, exist_ok=True)
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(data))
    out, printed = tmp_path / "out", io.StringIO()
    with contextlib.redirect_stdout(printed), contextlib.redirect_stderr(io.StringIO()):
        assert main(["sweep", str(path), "--out", str(out), "--chunk-size", "25", "--json", *map(str, args)]) == 0
    summary = json.loads(printed.getvalue())
    assert {k: v for k, v in summary.items() if k not in ("seconds", "resumed_chunks")} == \
        json.loads((out / "summary.json").read_text())
    return out, pd.read_parquet(out / "results.parquet"), summary


@pytest.mark.slow
def test_a_resumed_sweep_gives_the_table_of_one_run(tmp_path):
    """120 designs (3 grid points x 40 samples) in 5 chunks; two chunks deleted as if the run had
    been interrupted, then run again: only those two are computed, and the table is the same."""
    out, whole, summary = _sweep(tmp_path, SWEEP, "--workers", "2")
    assert summary["designs"] == len(whole) == 120 and summary["resumed_chunks"] == 0
    for chunk in (1, 3):
        (out / "chunks" / f"chunk-{chunk:06d}.parquet").unlink()
    _, again, summary = _sweep(tmp_path, SWEEP, "--workers", "1")
    assert summary["resumed_chunks"] == 3
    pd.testing.assert_frame_equal(whole, again)
    _assert_same(whole.iloc[:6].reset_index(drop=True), [_design_of(row) for _, row in whole.iloc[:6].iterrows()],
                 at=[5.0])


def _design_of(row):
    from tpsopt.design.schema import read_design

    return read_design({"pulleys": [{"name": "A2", "phalanx": "proximal", "at": row["value:pulleys[0].at"]},
                                    {"name": "A4", "phalanx": "middle", "at": row["value:pulleys[1].at"]}],
                        "tendons": {"FDP": {"insertion": {"phalanx": "distal",
                                                          "at": row["value:tendons.FDP.insertion.at"]}}}})


@pytest.mark.slow
def test_a_dask_local_cluster_gives_the_same_table(tmp_path):
    pytest.importorskip("distributed")
    _, local, _ = _sweep(tmp_path / "a", SWEEP, "--workers", "2")
    _, dask, _ = _sweep(tmp_path / "b", SWEEP, "--workers", "2", "--scheduler", "local")
    pd.testing.assert_frame_equal(local, dask)


def test_invalid_samples_are_counted_by_reason(tmp_path):
    data = {**SWEEP, "pulleys": [{"name": "A2", "phalanx": "proximal", "at": {"uniform": [-5.0, 45.0]}},
                                 {"name": "A4", "phalanx": "middle", "at": "C"}],
            "samples": {"count": 25, "method": "random", "seed": 1}}
    _, table, summary = _sweep(tmp_path, data, "--workers", "1")
    reasons = summary["invalid_by_reason"]
    assert summary["invalid"] == table["invalid"].notna().sum() > 0
    assert all("pulleys[0].at: puts it at # mm, off the bone of the proximal phalanx" in r for r in reasons)
    assert summary["evaluated"] + summary["invalid"] == 25


def test_a_sweep_of_another_definition_does_not_resume(tmp_path, capsys):
    _sweep(tmp_path, {**SWEEP, "samples": {"count": 5, "method": "random", "seed": 1}}, "--workers", "1")
    import yaml

    (tmp_path / "sweep.yaml").write_text(yaml.safe_dump({**SWEEP, "samples": {"count": 6, "method": "random"}}))
    assert main(["sweep", str(tmp_path / "sweep.yaml"), "--out", str(tmp_path / "out"), "--chunk-size", "25"]) == 2
    assert "holds chunks of another sweep" in capsys.readouterr().err


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(p.stem for p in (PROBLEMS / "sweeps").glob("*.yaml")))
def test_shipped_sweeps_run(tmp_path, name):
    assert main(["sweep", str(PROBLEMS / "sweeps" / f"{name}.yaml"), "--samples", "60", "--workers", "1",
                 "--out", str(tmp_path / name)]) == 0
    summary = json.loads((tmp_path / name / "summary.json").read_text())
    assert summary["designs"] == 60 and summary["evaluated"] + summary["invalid"] == 60
    assert (tmp_path / name / "rof_vs_bowstringing.png").is_file()
