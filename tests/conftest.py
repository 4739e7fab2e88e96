"""Shared helpers for the tests. Reference numbers live in tests/data/ (copied from the paper)."""

from __future__ import annotations

import csv
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"
PROBLEMS = ROOT / "problems"


def table2_rows() -> list[dict]:
    """The paper's Table 2, one dict per row (tests/data/table2.csv, copied from the paper)."""
    with open(DATA / "table2.csv") as f:
        return list(csv.DictReader(f))


def free_a2_problem(**keys) -> dict:
    """A problem file's data: A2 free on the proximal phalanx, the FDP inserted at C, the most ROF;
    ``keys`` add to or replace its top-level keys."""
    return {"pulleys": [{"name": "A2", "phalanx": "proximal", "at": {"free": [2.5, 39.5], "start": "C"}}],
            "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": "C"}}}, "objective": {"maximize": "rof"},
            **keys}


def fdp_design(a2="C", a4="C", tap="C", width_mm=1.0, extra=(), name=None) -> dict:
    """A one-pulley-per-phalanx FDP design as YAML-like data (e = 4 mm unless ``extra`` says)."""
    pulleys = [
        {"name": "A2", "phalanx": "proximal", "at": a2, "width_mm": width_mm},
        {"name": "A4", "phalanx": "middle", "at": a4, "width_mm": width_mm},
        *extra,
    ]
    return {
        "name": name or f"{a2}-{a4}-{tap}",
        "pulleys": pulleys,
        "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": tap}}},
    }


@pytest.fixture(scope="session", autouse=True)
def compile_cache(tmp_path_factory):
    """Every test that compiles (``TPSOPT_JIT=1``, batches, sweeps) uses the test session's own
    cache folder, never the user's ``~/.cache/tpsopt``; subprocesses inherit it."""
    folder = tmp_path_factory.mktemp("compile-cache")
    # and no test starts a background compile unless it asks (TPSOPT_JIT unset is the users'
    # default: compile new layouts in the background; the tests of that set it themselves)
    before = {k: os.environ.get(k) for k in ("TPSOPT_CACHE", "TPSOPT_JIT")}
    os.environ["TPSOPT_CACHE"] = str(folder)
    os.environ.setdefault("TPSOPT_JIT", "0")
    yield folder
    for key, value in before.items():
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value


@pytest.fixture(scope="session")
def shipped_solve(tmp_path_factory):
    """``solve NAME --json --out DIR`` of a shipped problem (``problems/NAME``), run once per test
    session and shared by every test that needs it: (exit status, the printed summary, DIR, the
    ``SolveResult`` the command computed)."""
    from tests import golden
    from tpsopt.optimize import multistart

    runs = {}

    def run(name: str):
        if name not in runs:
            out = tmp_path_factory.mktemp("shipped") / Path(name).stem
            kept, solve = [], multistart.solve

            def keeping(*args, **kw):
                kept.append(solve(*args, **kw))
                return kept[-1]

            multistart.solve = keeping  # the command's own solve, kept for the tests of its result
            try:
                runs[name] = (*golden.run_cli(["solve", str(PROBLEMS / name), "--json"], out), out, kept[0])
            finally:
                multistart.solve = solve
        return runs[name]

    return run


@pytest.fixture(scope="session")
def table2():
    return table2_rows()
