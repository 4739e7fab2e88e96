"""The compiled path by default (issue 29, in part): a run of a new layout goes on at once in
CasADi's virtual machine while a detached process compiles its functions; the next run loads them.

References: the virtual machine's own loading (``TPSOPT_JIT=0``; the compiled one agrees to 1e-9
deg); the cache's files (a library loads only with its digest). Every wait is for a condition on
the cache folder (a file, a marker gone), polled, never a fixed sleep taken as enough.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.conftest import PROBLEMS, ROOT
from tpsopt.solvers.background import _alive

# C-C-C: a layout whose functions compile in a few seconds (a flexible pulley's, three times as long)
ROW10 = PROBLEMS / "paper" / "table2" / "row10.yaml"
WAIT_S = 900.0  # a generous bound on a loaded machine; the waits end as soon as the files are there

pytestmark = pytest.mark.slow

PROBE = """
import json, sys
from tpsopt.design.schema import load_design
from tpsopt.solvers.functions import evaluators
from tpsopt.solvers.loading import simulate
from tpsopt.solvers.model_inputs import layout_of
design = load_design(sys.argv[1])
print(json.dumps({"compiled": evaluators(layout_of(design)).compiled, "rof": simulate(design).rof_at(8.0)}))
"""


# The same, recording which of a loading's functions the run had to make (build in CasADi) itself.
MADE_PROBE = """
import json, sys
import tpsopt.solvers.functions as functions
made = []
for name in ("newton_function", "lock_function", "outputs_function", "gap_function", "design_loading_function"):
    def recording(*args, _original=getattr(functions, name), _name=name, **kwargs):
        made.append(_name)
        return _original(*args, **kwargs)
    setattr(functions, name, recording)
""" + PROBE.replace('"rof": simulate(design).rof_at(8.0)', '"rof": simulate(design).rof_at(8.0), "made": made')


def _env(cache: Path, jit: str | None = None, **extra) -> dict:
    env = {k: v for k, v in os.environ.items() if k != "TPSOPT_JIT"}
    env.update(TPSOPT_CACHE=str(cache), **extra)
    if jit is not None:
        env["TPSOPT_JIT"] = jit
    return env


def _probe(cache: Path, jit: str | None = None, code: str = PROBE, **extra) -> tuple[dict, str]:
    out = subprocess.run([sys.executable, "-c", code, str(ROW10)], env=_env(cache, jit, **extra), cwd=ROOT,
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout), out.stderr


def _wait_until(condition, what: str) -> None:
    deadline = time.monotonic() + WAIT_S
    while not condition():
        if time.monotonic() > deadline:
            pytest.fail(f"{what} did not happen within {WAIT_S:g} s")
        time.sleep(0.2)  # polling for the condition: each look is cheap


def _built(cache: Path) -> bool:
    """Every library in the cache whole (its digest beside it) and no build running."""
    libraries = list(cache.glob("*.so"))
    return (bool(libraries) and not list(cache.glob("*.building")) and not list(cache.glob(".job-*"))
            and all(p.with_suffix(".sha256").is_file() for p in libraries))


@pytest.fixture(scope="module")
def vm_rof(tmp_path_factory):
    return _probe(tmp_path_factory.mktemp("vm"), "0")[0]["rof"]


@pytest.fixture(scope="module")
def compiled_first(tmp_path_factory):
    """A run with ``TPSOPT_JIT=1`` on an empty cache (compiled before the run, waiting for the
    compiler), once for the module: its output and its cache, whole (the damage tests damage copies)."""
    cache = tmp_path_factory.mktemp("whole") / "cache"
    return _probe(cache, "1")[0], cache


def test_a_new_layout_runs_at_once_and_is_compiled_for_the_next_run(tmp_path, vm_rof):
    """A new layout runs at once in the virtual machine, its functions compiled in the background;
    the next run loads them without making (building) them first: their libraries are found by how
    they are made (``tpsopt.solvers.functions.made``), their output names beside them."""
    cache = tmp_path / "cache"
    first, _ = _probe(cache, code=MADE_PROBE)
    assert not first["compiled"] and first["rof"] == pytest.approx(vm_rof, abs=1e-12)  # the VM, at once
    assert {"newton_function", "lock_function", "outputs_function", "design_loading_function"} <= set(first["made"])
    _wait_until(lambda: _built(cache), "the background build")
    names = {p.name.split("-")[0] for p in cache.glob("*.so")}
    assert {"newton", "lock", "outputs", "design_loading"} <= names
    second, stderr = _probe(cache, code=MADE_PROBE)
    assert second["compiled"] and second["rof"] == pytest.approx(vm_rof, abs=1e-9)
    assert second["made"] == []  # nothing built: every function from the cache
    assert "note:" not in stderr  # nothing to say: the cache was whole
    for sidecar in cache.glob("*.json"):  # what came with each, whole; a damaged one is made again
        sidecar.write_text("{not json")
    third, _ = _probe(cache, code=MADE_PROBE)
    assert third["compiled"] and third["rof"] == pytest.approx(vm_rof, abs=1e-9) and third["made"]


def test_a_cache_that_cannot_be_written_leaves_the_run_in_the_virtual_machine(tmp_path, vm_rof):
    """``TPSOPT_CACHE`` under a file (no folder can be made there): the run goes on, uncompiled."""
    (tmp_path / "file").write_text("not a folder")
    out, _ = _probe(tmp_path / "file" / "cache", code=MADE_PROBE)
    assert not out["compiled"] and out["rof"] == pytest.approx(vm_rof, abs=1e-12)


def test_tpsopt_jit_forces_one_path(tmp_path, vm_rof, compiled_first):
    never, _ = _probe(tmp_path / "never", "0")
    assert not never["compiled"] and not (tmp_path / "never").exists()
    now, cache = compiled_first  # compiled before the run, waiting for the compiler
    assert now["compiled"] and now["rof"] == pytest.approx(vm_rof, abs=1e-9)
    assert _built(cache)


def test_a_killed_build_leaves_no_library_a_run_would_load(tmp_path, vm_rof):
    """The builder killed while its compiler runs (a compiler that says so, then waits): no library
    at its place; the next run takes the stale build over (removing any job a builder was killed
    before reading: ``_built`` allows none) and the library comes whole."""
    cache, started = tmp_path / "cache", tmp_path / "compiler-started"
    slow = tmp_path / "slow-cc"
    slow.write_text(f'#!/bin/sh\nif [ "$1" = "--version" ]; then exec cc --version; fi\ntouch {started}\n'
                    'exec sleep 3600\n')  # killed long before it would end
    slow.chmod(0o755)
    first, _ = _probe(cache, CC=str(slow))
    assert not first["compiled"]
    _wait_until(started.exists, "the compiler's start")
    builders = {int(m.read_text().split()[0]) for m in cache.glob("*.building")}  # the layout's and its loading's
    for builder in builders:
        os.killpg(builder, signal.SIGKILL)
    _wait_until(lambda: not any(_alive(b) for b in builders), "the builders' end")
    assert not list(cache.glob("*.so"))  # nothing half-written where a run would load it
    assert list(cache.glob("*.building"))  # the dead build's markers are left behind...
    again, _ = _probe(cache)  # ... and the next run takes them over with the real compiler
    assert not again["compiled"] and again["rof"] == pytest.approx(vm_rof, abs=1e-12)
    _wait_until(lambda: _built(cache), "the rebuilt background build")
    assert _probe(cache)[0]["compiled"]


@pytest.mark.parametrize("damage", ["truncated", "garbage", "another architecture"])
def test_a_damaged_cache_file_is_rebuilt_with_a_one_line_notice(tmp_path, vm_rof, compiled_first, damage):
    cache = tmp_path / "cache"
    shutil.copytree(compiled_first[1], cache)  # a whole cache
    newton = next(cache.glob("newton-*.so"))
    if damage == "truncated":
        newton.write_bytes(newton.read_bytes()[:1000])
    elif damage == "garbage":
        newton.write_bytes(os.urandom(20_000))
    else:  # bytes no loader takes, with a digest that matches them: it must not load
        import hashlib

        newton.write_bytes(b"\x7fELF" + os.urandom(20_000))
        newton.with_suffix(".sha256").write_text(hashlib.sha256(newton.read_bytes()).hexdigest() + "\n")
    damaged, stderr = _probe(cache)
    notes = [line for line in stderr.splitlines() if line.startswith("note:")]
    assert len(notes) == 1 and newton.name in notes[0] and notes[0].endswith("compiling it again in the background")
    assert not damaged["compiled"] and damaged["rof"] == pytest.approx(vm_rof, abs=1e-12)
    _wait_until(lambda: _built(cache) and not _damaged(newton), "the rebuild")
    whole, stderr = _probe(cache)
    assert whole["compiled"] and "note:" not in stderr


def _damaged(library: Path) -> str:
    from tpsopt.solvers.cache import damaged

    return damaged(library)


BATCH_PROBE = """
import json, sys
import numpy as np
from tpsopt.design.schema import load_design
from tpsopt.solvers import functions
from tpsopt.solvers.batch import evaluate_rows
design = load_design(sys.argv[1])
designs = [design.with_values({"stiffness_MCP_Nmm_per_deg": k}) for k in np.linspace(0.5, 1.5, 40)]
rows = evaluate_rows(designs, compile_code=None if sys.argv[2] == "default" else False)
names = [p.name.split("-")[0] for p in functions.cache_folder().glob("*.so")]
print(json.dumps({"angles": [r["theta_MCP_deg"] + r["theta_PIP_deg"] for r in rows], "libraries": names}))
"""


def _batch(cache: Path, how: str) -> dict:
    out = subprocess.run([sys.executable, "-c", BATCH_PROBE, str(ROW10), how], env=_env(cache), cwd=ROOT,
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def test_a_batch_of_a_new_layout_runs_at_once_and_is_compiled_for_the_next():
    """A batch of 40 designs (a solve's screen, a sweep's chunk, a generation of a search) on an empty
    cache: the virtual machine's numbers at once, no library yet; the summary function compiled in
    the background; the next batch from the cache, with the same numbers (1e-9 deg)."""
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        cache = Path(folder) / "cache"
        vm = _batch(Path(folder) / "vm", "vm")
        first = _batch(cache, "default")
        assert first["angles"] == pytest.approx(vm["angles"], abs=1e-12) and "summary" not in first["libraries"]
        _wait_until(lambda: _built(cache) and any(p.name.startswith("summary-") for p in cache.glob("*.so")),
                    "the background build of the batch's summary")
        second = _batch(cache, "default")
        assert "summary" in second["libraries"]
        assert second["angles"] == pytest.approx(vm["angles"], abs=1e-9)
