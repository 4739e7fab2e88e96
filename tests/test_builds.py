"""Builds of compiled functions (issue 29, in part): a compiler per core, the largest source first,
each library renamed into the cache as soon as it is built, a failure kept to its own function;
a layout's loading functions built in one such build.

Fake compilers (shell scripts given as ``CC``) stand for ``cc`` where what is tested is the
scheduling; each waits for a condition (a file), bounded, never for a fixed time.
"""

from __future__ import annotations

import subprocess
from pathlib import Path

import casadi as ca
import pytest

from tpsopt import load_design, simulate
from tpsopt.solvers import cache, functions
from tpsopt.solvers.loading import finish_loading, plan_loading, settle, unloaded_state
from tpsopt.solvers.model_inputs import layout_of

ROW10 = Path(__file__).resolve().parents[1] / "problems" / "paper" / "table2" / "row10.yaml"

# (``$4`` is the source and ``$6`` the library: ``CC -O2 -fPIC -shared SOURCE -o LIBRARY``)
LOGGING = """#!/bin/sh
basename "$4" >> "{log}"
case "$4" in *bad.c) exit 1 ;; esac
echo built > "$6"
"""
# builds only once two compilers have started (at most a minute): two at once, or exit 3
TOGETHER = """#!/bin/sh
touch "$4.started"
i=0
while [ "$(ls {folder}/*.started | wc -l)" -lt 2 ]; do
    i=$((i + 1)); [ $i -gt 6000 ] && exit 3; sleep 0.01
done
echo built > "$6"
"""
# the function called "slow" builds once the library of "fast" is in the cache (at most a minute)
AFTER_FAST = """#!/bin/sh
case "$4" in *slow.c)
    i=0
    while [ ! -e "{fast}" ]; do i=$((i + 1)); [ $i -gt 6000 ] && exit 3; sleep 0.01; done ;;
esac
echo built > "$6"
"""


def _compiler(tmp_path: Path, text: str, monkeypatch) -> None:
    script = tmp_path / "fake-cc"
    script.write_text(text)
    script.chmod(0o755)
    monkeypatch.setenv("CC", str(script))


def _sources(folder: Path, sizes: dict) -> list:
    folder.mkdir(exist_ok=True)
    pairs = []
    for name, size in sizes.items():
        (folder / f"{name}.c").write_text("x" * size)
        pairs.append((folder / f"{name}.c", folder / f"{name}.so"))
    return pairs


def test_the_largest_source_is_compiled_first_and_a_failure_is_its_own(tmp_path, monkeypatch):
    log = tmp_path / "log"
    _compiler(tmp_path, LOGGING.format(log=log), monkeypatch)
    pairs = _sources(tmp_path / "src", {"small": 10, "large": 30, "bad": 20})
    built = []
    errors = cache.compile_all(pairs, workers=1, done=built.append)
    assert log.read_text().split() == ["large.c", "bad.c", "small.c"]
    assert errors[0] is None and errors[1] is None and isinstance(errors[2], subprocess.CalledProcessError)
    assert built == [1, 0]  # (the pairs' indices, as each was built)
    assert pairs[0][1].read_text() == "built\n" and not pairs[2][1].exists()


def test_compilers_run_at_once_one_per_worker(tmp_path, monkeypatch):
    folder = tmp_path / "src"
    _compiler(tmp_path, TOGETHER.format(folder=folder), monkeypatch)
    pairs = _sources(folder, {"a": 10, "b": 10})
    assert cache.compile_all(pairs, workers=2) == [None, None]  # each saw the other start
    assert all(built.read_text() == "built\n" for _, built in pairs)


def test_a_missing_compiler_is_an_error_per_source(tmp_path, monkeypatch):
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    errors = cache.compile_all(_sources(tmp_path / "src", {"a": 1, "b": 2}), workers=2)
    assert all(isinstance(e, OSError) for e in errors)


def _function(name: str) -> ca.Function:
    x = ca.SX.sym("x")
    return ca.Function(name, [x], [2 * x])


def test_each_library_is_in_the_cache_as_soon_as_it_is_built(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    fast, slow = folder / "fast.so", folder / "slow.so"
    _compiler(tmp_path, AFTER_FAST.format(fast=fast), monkeypatch)
    monkeypatch.setattr(cache, "cores", lambda: 2)
    failed = cache.build_all([(_function("slow"), slow), (_function("fast"), fast)], folder, log=None)
    assert failed == {}  # slow's compiler saw fast's library renamed into place while it ran
    assert not cache.damaged(fast) and not cache.damaged(slow)
    assert sorted(p.name for p in folder.iterdir()) == ["fast.sha256", "fast.so", "slow.sha256", "slow.so"]


def test_a_layouts_loading_functions_are_one_build(tmp_path, monkeypatch, capfd):
    """``TPSOPT_JIT=1`` (``compiled=True``): the loading's functions a layout lacks go to one
    build (a compiler per core); where the compiler fails, each runs in the virtual machine with a
    one-line notice, and the loading gives the virtual machine's numbers."""
    monkeypatch.setenv("TPSOPT_CACHE", str(tmp_path / "cache"))
    # (nothing made or loaded earlier in this process: an earlier test may have compiled this layout)
    monkeypatch.setattr(functions, "_MADE", {})
    monkeypatch.setattr(functions, "_COMPILED", {})
    calls = []

    def failing(jobs, folder, log):
        calls.append([fn.name() for fn, _ in jobs])
        return {library: subprocess.CalledProcessError(1, ["cc"]) for _, library in jobs}

    monkeypatch.setattr(functions, "build_all", failing)
    design = load_design(ROW10)
    made = functions.Evaluators(layout_of(design), True)
    assert len(calls) == 1 and {"newton", "lock", "level", "outputs", "guess"} <= set(calls[0])
    notes = capfd.readouterr().err.splitlines()
    assert notes == [f"note: cannot compile {name} (CalledProcessError); evaluating it in CasADi's virtual machine"
                     for name in calls[0]]
    assert not made.compiled
    monkeypatch.setenv("TPSOPT_JIT", "0")
    reference = simulate(design)
    plan = plan_loading(design)
    plan.run.evaluators = made
    x0, _ = unloaded_state(plan.run, design)
    again = finish_loading(plan, x0, settle(plan.run, x0, plan.tensions))
    assert again.summary["rof_deg"] == pytest.approx(reference.summary["rof_deg"], abs=1e-9)
