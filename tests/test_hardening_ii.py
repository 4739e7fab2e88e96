"""Hardening II (issue 24): one test per class of fault found by hostile runs, each written from
its reproduction: the compile cache, sweep folders (a lock, chunks that carry their identity),
one validation for every path into a design, device files, bad input that was an internal error,
workers and signals, problem names, values accepted silently, the Python API, slow rejection.

Every wait is for a condition (a file, a line, a process gone), bounded, never a fixed delay.
"""

from __future__ import annotations

import contextlib
import dataclasses
import fcntl
import io
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.conftest import PROBLEMS, ROOT
from tpsopt.cli import main
from tpsopt.design.errors import ConfigError
from tpsopt.design.schema import load_design, read_design, read_yaml

ROW4 = PROBLEMS / "paper" / "table2" / "row04.yaml"
POSITIONS = PROBLEMS / "sweeps" / "orthosis-positions.yaml"


def cli(*args) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


def _wait(condition, what: str, seconds: float = 120.0) -> None:
    """Wait until ``condition()`` holds (polling), failing after ``seconds`` with ``what``."""
    deadline = time.monotonic() + seconds
    while not condition():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.02)


def _write(path: Path, data) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


# 1. the compile cache: a damaged library is never loaded, and is built again

CACHE_SCRIPT = """
import sys, casadi as ca
from tpsopt.solvers.functions import compiled_function
x = ca.SX.sym("x")
f = compiled_function(ca.Function("tpsopt_cache_probe", [x], [x * x + 1]))
print(float(f(3.0)))
"""


def _probe(cache: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", CACHE_SCRIPT], capture_output=True, text=True, cwd=ROOT,
                          env={**os.environ, "TPSOPT_CACHE": str(cache), "PYTHONPATH": str(ROOT)}, timeout=300)


@pytest.mark.parametrize("damage", ["truncated", "overwritten", "empty", "text", "digest gone"])
def test_a_damaged_compiled_library_is_built_again(tmp_path, damage):
    first = _probe(tmp_path)
    assert first.returncode == 0 and first.stdout.strip() == "10.0", first.stderr
    (library,) = tmp_path.glob("tpsopt_cache_probe-*.so")
    data = library.read_bytes()
    if damage == "truncated":
        library.write_bytes(data[: len(data) // 2])
    elif damage == "overwritten":
        library.write_bytes(data[:4000] + os.urandom(4096) + data[8096:])
    elif damage == "empty":
        library.write_bytes(b"")
    elif damage == "text":
        library.write_text("not a library\n")
    else:
        library.with_suffix(".sha256").unlink()
    again = _probe(tmp_path)
    assert again.returncode == 0 and again.stdout.strip() == "10.0", again.stderr
    assert "building it again" in again.stderr and "Traceback" not in again.stderr
    assert library.read_bytes() != b"" and _probe(tmp_path).stderr == ""  # whole again: loaded quietly


def test_an_interrupt_while_the_compiler_runs_stops_it(tmp_path, monkeypatch):
    """The compiler is a child that is polled: a recorded interrupt ends it at the next poll."""
    from tpsopt import control
    from tpsopt.solvers import cache

    compiler = tmp_path / "cc"
    compiler.write_text("#!/bin/sh\nexec sleep 600\n")
    compiler.chmod(0o755)
    monkeypatch.setenv("CC", str(compiler))
    monkeypatch.setattr(control, "_pending", [signal.SIGINT])
    started = time.monotonic()
    with pytest.raises(control.Interrupted):
        cache.compile_all([(tmp_path / "a.c", tmp_path / "a.so")])
    assert time.monotonic() - started < 60  # not the compiler's 600 s: it was ended


# 2. sweep folders: a lock for the run; chunks checked on resume

SMALL = ["--samples", "600", "--chunk-size", "200", "--workers", "1"]


def _sweep_file(tmp_path: Path, seed: int = 0) -> Path:
    data = yaml.safe_load(POSITIONS.read_text())
    data["samples"]["seed"] = seed
    return _write(tmp_path / f"sweep-{seed}.yaml", data)


@pytest.fixture(scope="module")
def clean_sweep(tmp_path_factory):
    """A clean run of a small sweep: its results, the reference of the resume tests."""
    import pandas as pd

    folder = tmp_path_factory.mktemp("clean")
    out = folder / "out"
    code, _, err = cli("sweep", _sweep_file(folder), "--out", out, *SMALL)
    assert code == 0, err
    return pd.read_parquet(out / "results.parquet")


def test_a_second_sweep_into_a_locked_folder_is_refused(tmp_path):
    out = tmp_path / "out"
    (out / "chunks").mkdir(parents=True)
    with open(out / "chunks" / ".lock", "a+") as held:
        fcntl.flock(held, fcntl.LOCK_EX)
        code, _, err = cli("sweep", _sweep_file(tmp_path), "--out", out, *SMALL)
    assert code == 2 and "in use by another sweep" in err and err.count("\n") == 1
    assert not list((out / "chunks").glob("*.parquet"))


def test_two_sweeps_started_together_into_one_folder_never_mix(tmp_path, clean_sweep):
    """Both started at once, one with another seed: one runs (alone: the other waits for nothing
    and is refused, exit 2, by the lock or by the folder's marker), and what landed is that
    sweep's own results, exactly as a clean run of it."""
    import pandas as pd

    out = tmp_path / "out"
    runs = [subprocess.Popen([sys.executable, "-m", "tpsopt", "sweep", str(_sweep_file(tmp_path, seed)), "--out",
                              str(out), *SMALL], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             env={**os.environ, "PYTHONPATH": str(ROOT)}) for seed in (0, 7)]
    results = [r.communicate(timeout=600) + (r.returncode,) for r in runs]
    codes = [code for _, _, code in results]
    assert sorted(codes) == [0, 2], [err.decode() for _, err, _ in results]
    refused = results[codes.index(2)][1].decode()
    assert "in use by another sweep" in refused or "holds chunks of another sweep" in refused, refused
    landed = (0, 7)[codes.index(0)]
    if landed == 0:
        reference = clean_sweep
    else:
        assert cli("sweep", _sweep_file(tmp_path, 7), "--out", tmp_path / "clean-7", *SMALL)[0] == 0
        reference = pd.read_parquet(tmp_path / "clean-7" / "results.parquet")
    pd.testing.assert_frame_equal(pd.read_parquet(out / "results.parquet").reset_index(drop=True),
                                  reference.reset_index(drop=True))


@pytest.mark.parametrize("fault", ["truncated", "another sweep's", "digest gone"])
def test_a_chunk_that_is_not_this_sweeps_is_computed_again(tmp_path, clean_sweep, fault):
    import pandas as pd

    out, other = tmp_path / "out", tmp_path / "other"
    assert cli("sweep", _sweep_file(tmp_path), "--out", out, *SMALL)[0] == 0
    chunk = out / "chunks" / "chunk-000001.parquet"
    if fault == "truncated":
        chunk.write_bytes(chunk.read_bytes()[:500])
    elif fault == "digest gone":
        chunk.with_suffix(".sha256").unlink()
    else:  # a valid chunk of the same sweep with another seed, digest and all
        assert cli("sweep", _sweep_file(tmp_path, 7), "--out", other, *SMALL)[0] == 0
        for suffix in (".parquet", ".sha256"):
            (other / "chunks" / f"chunk-000001{suffix}").replace(chunk.with_suffix(suffix))
    code, _, err = cli("sweep", _sweep_file(tmp_path), "--out", out, *SMALL)
    assert code == 0 and "note: chunk 1 on disk is" in err and "computing it again" in err
    merged = pd.read_parquet(out / "results.parquet")
    pd.testing.assert_frame_equal(merged.reset_index(drop=True), clean_sweep.reset_index(drop=True))


# 3. one validation for every path into a design


def test_sweep_samples_get_the_range_checks_a_design_file_gets(tmp_path):
    from tpsopt.studies.sweep import designs, read_sweep, samples

    data = {**yaml.safe_load(ROW4.read_text()), "finger": {"neutral_deg": [{"uniform": [-60, 120]}, 0, 0]},
            "samples": {"count": 64, "method": "sobol", "seed": 0}}
    sweep = read_sweep(data)
    values = samples(sweep)
    built, reasons = designs(sweep, values)
    for v, d, why in zip(values, built, reasons, strict=True):
        neutral = v["finger.neutral_deg[0]"]
        if neutral < -30:
            assert d is None and why == "finger.neutral_deg[0]: must be from # to # deg", (neutral, why)
        if d is not None:
            assert d.finger.neutral_deg[0] == pytest.approx(neutral)
    assert any(r is not None for r in reasons) and any(d is not None for d in built)


@pytest.mark.parametrize(("change", "message"), [
    ({"stiffness_PIP_Nmm_per_deg": 200}, "finger.stiffness_Nmm_per_deg[1]: must be from 0.001 to 100 N mm/deg"),
    ({"A2.height_mm": 1e6}, "height_mm: must be from 0.05 to 20 mm"),
    ({"tension_N": 1e6}, "loading.tension_N: must be from 0.001 to 1000 N"),
    ({"neutral_MCP_deg": -49}, "finger.neutral_deg[0]: must be from -30 to 180 deg"),
])
def test_with_values_checks_what_a_file_checks(change, message):
    with pytest.raises(ConfigError, match=message.replace("[", r"\[").replace("]", r"\]")):
        load_design(ROW4).with_values(change)


@pytest.mark.parametrize(("change", "where"), [({"name": None}, "name"), ({"grasped": "abc"}, "object"),
                                               ({"finger": None}, "finger"), ({"loading": 3}, "loading"),
                                               ({"pulleys": ("A2",)}, "pulleys[0]")])
def test_replace_cannot_make_an_invalid_design(change, where):
    with pytest.raises(ConfigError) as info:
        dataclasses.replace(load_design(ROW4), **change)
    assert info.value.path == where and "\n" not in str(info.value)


def test_a_stiffness_from_flexures_is_range_checked(tmp_path):
    data = {**yaml.safe_load(ROW4.read_text()),
            "finger": {"flexures": [{"length_mm": 5.0, "width_mm": 8.0, "thickness_mm": 2.5,
                                     "youngs_modulus_MPa": 9000.0}] * 3}}
    data["finger"]["flexures"] = [dict(f) for f in data["finger"]["flexures"]]
    with pytest.raises(ConfigError, match=r"^finger.flexures\[0\]: gives the MCP joint a stiffness of .* N mm/deg"):
        read_design(data)


VALUES = st.dictionaries(st.sampled_from(["A2.at_mm", "C1.height_mm", "stiffness_PIP_Nmm_per_deg", "neutral_DIP_deg",
                                          "tension_N", "length_middle_mm", "FDP.insertion.width_mm"]),
                         st.floats(-1e4, 1e4, allow_nan=False), min_size=1, max_size=3)


@settings(max_examples=150, deadline=None)
@given(VALUES)
def test_every_value_the_api_accepts_a_design_file_accepts(values):
    """A change ``with_values`` accepts is one the file loader accepts: the changed design, written
    as a file's data, reads back equal."""
    design = load_design(ROW4)
    try:
        changed = design.with_values(values)
    except ConfigError:
        return
    data = changed.to_dict()
    assert read_design(data, name=changed.name) == changed


# 4. device files are written to, never replaced


def test_writing_a_design_to_a_device_does_not_replace_it():
    from tpsopt.files import WriteError

    with pytest.raises(WriteError, match="^cannot write /dev/full: No space left on device"):
        load_design(ROW4).to_yaml("/dev/full")
    assert Path("/dev/full").is_char_device()


def test_an_export_through_a_link_to_a_device_writes_the_device(tmp_path):
    link = tmp_path / "model.xml"
    link.symlink_to("/dev/null")
    code, out, err = cli("export", ROW4, "--mjcf", link)
    assert code == 0, err
    assert link.is_symlink() and Path("/dev/null").is_char_device()


def test_printing_to_a_full_disk_is_a_write_failure():
    with open("/dev/full", "w") as full:
        done = subprocess.run([sys.executable, "-m", "tpsopt", "simulate", str(ROW4), "--json"], stdout=full,
                              stderr=subprocess.PIPE, text=True, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)},
                              timeout=300)
    assert done.returncode == 1
    assert done.stderr == "error: cannot write the output: No space left on device\n"


# 5. bad input that was an internal error: exit 2, one line naming the key

SWEEP_BASE = {"pulleys": [{"name": "A2", "phalanx": "proximal", "at": "C"}, {"name": "A4", "phalanx": "middle",
                                                                            "at": "C"}],
              "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": "C"}}}, "loading": {"tension_N": 8.0},
              "samples": {"count": 20, "method": "sobol", "seed": 0}, "tensions_N": [8.0]}


@pytest.mark.parametrize(("at", "message"), [
    ({"choice": ["P", "C", "D"]}, "pulleys[0].at.choice: a pulley's kind is swept as {choice"),
    ({"choice": [5, "C", "bogus"]}, "pulleys[0].at.choice: a pulley's kind is swept as {choice"),
    ({"uniform": [2.5, 39.5], "normal": [20, 1]}, "pulleys[0].at: must be one range"),
])
def test_bad_sweep_ranges_name_their_key(tmp_path, at, message):
    data = yaml.safe_load(yaml.safe_dump(SWEEP_BASE))
    data["pulleys"][0]["at"] = at
    code, _, err = cli("sweep", _write(tmp_path / "s.yaml", data), "--out", tmp_path / "o", "--workers", "1")
    assert code == 2 and err.startswith(f"error: {message}") and err.count("\n") == 1, err
    assert not (tmp_path / "o").exists()


def test_a_kind_choice_must_name_kinds(tmp_path):
    data = yaml.safe_load(yaml.safe_dump(SWEEP_BASE))
    data["pulleys"][0]["kind"] = {"choice": ["annular", "bogus"]}
    code, _, err = cli("sweep", _write(tmp_path / "s.yaml", data), "--out", tmp_path / "o", "--workers", "1")
    assert code == 2 and "pulleys[0].kind.choice: must be a non-empty list of pulley kinds" in err


def test_a_swept_tension_reports_each_designs_own_rof(tmp_path):
    import json

    data = yaml.safe_load(yaml.safe_dump(SWEEP_BASE))
    data["loading"] = {"tension_N": {"uniform": [1, 20]}, "release": True}
    code, out, err = cli("sweep", _write(tmp_path / "s.yaml", data), "--out", tmp_path / "o", "--workers", "1",
                         "--json")
    assert code == 0, err
    summary = json.loads(out)
    assert summary["rof_column"] == "rof_deg" and summary["evaluated"] == 20
    best = summary["best"]["max_rof"]
    assert best["rof_deg"] == pytest.approx(simulate_rof(data, best["value:loading.tension_N"]), abs=1e-6)


def simulate_rof(data, tension):
    from tpsopt.solvers.loading import simulate

    design = read_design({**{k: v for k, v in data.items() if k not in ("samples", "tensions_N")},
                          "loading": {"tension_N": tension}})
    (rof,) = simulate(design).summary["rof_deg"].values()
    return rof


def test_pareto_over_a_bound_the_design_cannot_have_is_refused_at_once():
    code, _, err = cli("pareto", PROBLEMS / "orthosis.yaml", "--vary", "release_extends_N_min=6:10:3")
    assert code == 2 and err.startswith("error: --vary.release_extends_N_min: needs the friction model")


# 6. workers and signals


def _sweep_child(tmp_path: Path, out: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "tpsopt", "sweep", str(_sweep_file(tmp_path)), "--out", str(out),
                             "--samples", "8000", "--chunk-size", "200", "--workers", "2"], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})


def _children(pid: int) -> list[int]:
    found = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout.split()
    return [int(p) for p in found]


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    state = Path(f"/proc/{pid}/stat")
    return not state.exists() or state.read_text().split()[2] != "Z"


@pytest.mark.slow
def test_sigterm_to_a_sweep_with_two_workers_says_one_line(tmp_path):
    out = tmp_path / "out"
    proc = _sweep_child(tmp_path, out)
    _wait(lambda: list((out / "chunks").glob("chunk-*.sha256")) or proc.poll() is not None, "a first chunk")
    assert proc.poll() is None, "the sweep ended before the signal: the test would check nothing"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143
    assert "Traceback" not in err.decode() and "InvalidStateError" not in err.decode()
    assert "interrupted by SIGTERM" in err.decode()


@pytest.mark.slow
def test_workers_end_when_the_sweep_is_killed(tmp_path):
    out = tmp_path / "out"
    proc = _sweep_child(tmp_path, out)
    _wait(lambda: list((out / "chunks").glob("chunk-*.sha256")) or proc.poll() is not None, "a first chunk")
    children = _children(proc.pid)
    assert proc.poll() is None and children, "no worker to check"
    proc.kill()
    proc.wait(timeout=60)
    _wait(lambda: not any(_alive(c) for c in children), "the workers to end", seconds=60)


# 7. problem names cannot leave results/


def test_a_problem_named_dot_dot_writes_inside_results(tmp_path):
    problem = {**yaml.safe_load((PROBLEMS / "orthosis.yaml").read_text()), "name": "..",
               "starts": {"count": 0, "grid": False, "screen": 0}}
    path = _write(tmp_path / "p.yaml", problem)
    work = tmp_path / "work"
    work.mkdir()
    done = subprocess.run([sys.executable, "-m", "tpsopt", "solve", str(path)], cwd=work, capture_output=True,
                          text=True, env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=600)
    assert done.returncode in (0, 3), done.stderr
    assert sorted(p.name for p in work.iterdir()) == (["results"] if done.returncode == 0 else [])
    if done.returncode == 0:
        assert (work / "results" / "problem" / "summary.json").is_file()
    assert not (tmp_path / "summary.json").exists()


# 8. values accepted silently


def test_a_duplicate_key_is_refused_naming_both_lines(tmp_path):
    path = tmp_path / "d.yaml"
    path.write_text(ROW4.read_text() + "\nloading: {tension_N: 8}\nloading: {tension_N: 80}\n")
    with pytest.raises(ConfigError) as info:
        read_yaml(path)
    message = str(info.value)
    assert "the key 'loading' is given twice (lines" in message and "\n" not in message


@pytest.mark.parametrize(("text", "value"), [("010", 10), ("0o10", 8), ("0x1F", 31), ("1e-9", 1e-9), ("1.0e6", 1e6),
                                             ("-.5", -0.5), ("1:30", "1:30"), ("1_000", "1_000"), ("yes", "yes"),
                                             ("true", True), (".inf", math.inf)])
def test_numbers_are_yaml_1_2s(tmp_path, text, value):
    path = tmp_path / "v.yaml"
    path.write_text(f"a: {text}\n")
    assert read_yaml(path) == {"a": value}


def test_a_sexagesimal_tension_is_refused_not_read_as_90(tmp_path):
    data = ROW4.read_text().replace("tension_N: 8.0", "tension_N: 1:30")
    assert "1:30" in data
    path = tmp_path / "d.yaml"
    path.write_text(data)
    with pytest.raises(ConfigError, match="^loading.tension_N: must be a number; got '1:30'"):
        load_design(path)


# 9. the Python API checks what the file loader checks


@pytest.mark.parametrize(("kw", "message"), [({"tension_N": math.nan}, "tension_N: must be a number"),
                                             ({"tension_N": math.inf}, "tension_N: must be a number"),
                                             ({"tension_N": True}, "tension_N: must be a number"),
                                             ({"at": [1.0, -2.0]}, r"at\[1\]: must be at least 0")])
def test_simulate_checks_its_arguments(kw, message):
    import tpsopt

    with pytest.raises(ConfigError, match=f"^{message}"):
        tpsopt.simulate(load_design(ROW4), **kw)


def test_simulate_and_check_of_something_that_is_not_a_design():
    import tpsopt

    with pytest.raises(ConfigError, match="^design: must be a Design"):
        tpsopt.simulate(None)
    spec = tpsopt.load_spec(PROBLEMS / "specs" / "orthosis-grasp.yaml")
    with pytest.raises(ConfigError, match="^design: must be a Design"):
        tpsopt.check(spec, "row04.yaml")
    with pytest.raises(ConfigError, match=r"^stiffness_band: must bracket 1 with low < high"):
        tpsopt.check(spec, load_design(ROW4), stiffness_band=(1.2, 0.8))


@pytest.mark.parametrize(("vary", "message"), [({"bowstringing_mm_max": [math.nan, 2, 3]},
                                                 r"vary.bowstringing_mm_max\[0\]: must be a number"),
                                                ({"height_mm": [1, 2, 3]}, "vary.height_mm: must be ")])
def test_pareto_checks_its_sweep(vary, message):
    import tpsopt

    with pytest.raises(ConfigError, match=f"^{message}"):
        tpsopt.pareto(tpsopt.load_problem(PROBLEMS / "orthosis.yaml"), vary)


# 10. slow rejection, odd bytes


def test_a_file_of_hundreds_of_thousands_of_values_is_refused_before_parsing(tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text("finger: {lengths_mm: [" + ",".join("1" for _ in range(400_000)) + "]}\n")
    assert path.stat().st_size < 1_000_000
    with pytest.raises(ConfigError, match="holds about 400,000 values; a design file holds at most 20,000"):
        read_yaml(path)


def test_a_nul_byte_is_one_line(tmp_path):
    path = tmp_path / "nul.yaml"
    path.write_bytes(b"name: a\x00b\n")
    code, _, err = cli("simulate", path)
    assert code == 2 and err.count("\n") == 1 and "NUL byte" in err


# 11. random valid designs: the failures that remain are a stated limitation, said as such

BENT_BACK = {"pulleys": [{"name": "P0", "phalanx": "proximal", "at": 6.673, "kind": "flexible", "height_mm": 0.45,
                          "width_mm": 0.867},
                         {"name": "M0", "phalanx": "middle", "at": 10.498, "kind": "flexible", "height_mm": 1.81,
                          "width_mm": 1.53}],
             "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": 7.745}},
                         "extensor": {"insertion": {"phalanx": "distal"}, "preload_N": 0.72,
                                      "stiffness_N_per_mm": 0.066}}}


def test_an_extensor_that_bends_a_flexible_pulley_finger_back_says_why_it_cannot_load():
    """With no stops the extensor bends the finger back at 0 N and the slack loop's bar would sit
    below its base (the tendon would rest on the bone: not modelled); with stops it loads."""
    from tpsopt.solvers.loading import simulate

    failed = simulate(read_design(BENT_BACK))
    assert failed.failure.startswith("no unloaded equilibrium found (residual inf): at 0 N the finger bends back")
    assert "M0 would sit below its base" in failed.failure and "finger.extension_limits_deg" in failed.failure
    stopped = simulate(read_design({**BENT_BACK, "finger": {"extension_limits_deg": [0, 0, 0]}}))
    assert stopped.failure is None and stopped.summary["rof_deg"]["8.0"] > 200


def test_the_command_lines_settings_end_with_its_run(monkeypatch, capsys):
    """``main`` reads the environment once for its run; after it, the API reads it again (no stale
    settings in a process that runs the command line and then the API)."""
    from tpsopt import settings

    monkeypatch.delenv("TPSOPT_JIT", raising=False)
    assert main(["requirements"]) == 0
    monkeypatch.setenv("TPSOPT_JIT", "1")
    assert settings.current().jit
