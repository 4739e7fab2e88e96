"""Hardening: each class of fault a user can meet, with its exit status, its one-line message, and
results/ left as it was (the README's "Exit status" and "Limits").

Classes: interrupts (real SIGINT/SIGTERM to a child process), non-finite and absurd values, a
start whose loading stops partway, YAML aliases, size limits, output paths (an existing file, a
read-only and a full file system, a failed write), IPOPT options, YAML 1.2 numbers, free bounds
and starts, specs that check nothing, odd files.
"""

from __future__ import annotations

import contextlib
import errno
import io
import json
import os
import signal
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import yaml

from tests.conftest import PROBLEMS, ROOT
from tpsopt.cli import main

ROW4 = PROBLEMS / "paper" / "table2" / "row04.yaml"
ORTHOSIS = PROBLEMS / "orthosis.yaml"
DESIGN = {"pulleys": [{"name": "A2", "phalanx": "proximal", "at": "C"}, {"name": "A4", "phalanx": "middle", "at": "C"}],
          "tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": "C"}}}}


def cli(*args) -> tuple[int, str, str]:
    """Run the command line in-process: (exit status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in args])
    return code, out.getvalue(), err.getvalue()


def one_line_error(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err
    return lines[0]


def write(tmp_path, name, data) -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return path


def snapshot(folder: Path) -> dict:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def no_hidden(folder: Path) -> bool:
    return not [p for p in folder.rglob(".*")]


# 1. interrupts: a real signal to a child process, at several moments


def _child(args, cwd):
    return subprocess.Popen([sys.executable, "-m", "tpsopt", *map(str, args)], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, start_new_session=True,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})


def _logging(problem: Path, folder: Path) -> Path:
    """A copy of a problem file whose IPOPT writes its iteration log (to standard error): the
    markers the interrupt tests wait for; every start runs (``starts.agree: 0``), so that a
    solve has late IPOPT solves to be interrupted in."""
    data = yaml.safe_load(problem.read_text())
    data["solver"] = {**(data.get("solver") or {}), "print_level": 5}
    data["starts"] = {**(data.get("starts") or {}), "agree": 0}
    copy = folder / problem.name
    copy.write_text(yaml.safe_dump(data, sort_keys=False))
    return copy


def _interrupt_at(proc, marker: str, count: int, sig, seconds: float = 300.0):
    """Signal the child's process group once ``marker`` has appeared ``count`` times on its standard
    error (however loaded the machine: no fixed delay); then its exit status and standard error."""
    lines, seen = [], threading.Event()

    def read():
        for raw in proc.stderr:
            lines.append(raw.decode(errors="replace"))
            if sum(marker in line for line in lines) >= count:
                seen.set()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    deadline = time.monotonic() + seconds
    while not seen.wait(0.05):
        assert proc.poll() is None, "the run ended before the marker: the test would check nothing"
        assert time.monotonic() < deadline, f"no {marker!r} x {count} on standard error"
    os.killpg(proc.pid, sig)
    proc.wait(timeout=120)
    reader.join(timeout=60)
    return proc.returncode, "".join(lines)


def _group_gone(pid: int, seconds: float = 60.0) -> bool:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        try:
            os.killpg(pid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.05)
    return False


ITERATION = "iter    objective"  # the head of each IPOPT solve's log


@pytest.mark.slow
@pytest.mark.parametrize(("sig", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
@pytest.mark.parametrize("solves", [1, 60, 150])  # in the first IPOPT solve, mid-way, late in the starts
def test_interrupted_solve_writes_nothing(tmp_path, sig, status, solves):
    out = tmp_path / "results" / "orthosis"
    out.mkdir(parents=True)
    (out / "summary.json").write_text('{"earlier": true}\n')
    before = snapshot(tmp_path / "results")
    problem = _logging(ORTHOSIS, tmp_path)
    code, err = _interrupt_at(_child(["solve", problem, "--out", out], tmp_path), ITERATION, solves, sig)
    assert code == status, err[-2000:]
    assert f"interrupted by {signal.Signals(sig).name}" in err and "Traceback" not in err
    assert snapshot(tmp_path / "results") == before and no_hidden(tmp_path)


def test_a_signal_while_modules_load_is_acted_on_cleanly(tmp_path):
    """The command line records signals before its heavy imports: one that arrives while they load
    (here sent by the child itself, at that moment) ends the run at the first checkpoint."""
    script = ("import os, signal, sys; sys.argv = ['-m']; import tpsopt; os.kill(os.getpid(), signal.SIGINT); "
              f"from tpsopt.cli import main; sys.exit(main(['simulate', {str(ROW4)!r}]))")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=tmp_path,
                          env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=300)
    assert done.returncode == 130, done.stderr
    assert done.stderr == "error: interrupted by SIGINT; nothing was written (earlier results are kept)\n"


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_interrupted_pareto_writes_nothing(tmp_path, sig):
    out = tmp_path / "front"
    problem = _logging(PROBLEMS / "pareto" / "orthosis-front.yaml", tmp_path)
    code, err = _interrupt_at(_child(["pareto", problem, "--out", out], tmp_path), ITERATION, 5, sig)
    assert code == 128 + sig and "Traceback" not in err
    assert not out.exists() and no_hidden(tmp_path)


@pytest.mark.slow
def test_sigterm_during_reproduce_ends_its_drawing_workers(tmp_path):
    """SIGTERM while ``reproduce`` draws its figures on both cores: exit 143, nothing written, and no
    process of the run's process group left behind."""
    out = tmp_path / "paper"
    proc = _child(["reproduce", "--problems", PROBLEMS / "paper", "--literature", PROBLEMS / "literature",
                   "--out", out], tmp_path)
    # signal once the figures are being drawn (the staging folder has its first file), however fast the machine
    deadline = time.monotonic() + 300
    while not [p for p in tmp_path.glob(".paper-*/*")] and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    assert proc.poll() is None, "the run ended before the signal: the test would check nothing"
    os.killpg(proc.pid, signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err.decode()
    assert _group_gone(proc.pid), "a process of the run's group is left"
    assert not out.exists() and no_hidden(tmp_path)


# 2. non-finite and physically impossible values


@pytest.mark.parametrize(("change", "where"), [
    ({"finger": {"lengths_mm": [1.0e300, 27, 19.5]}}, "finger.lengths_mm[0]: must be from 5 to 200 mm"),
    ({"tendons": {"FDP": {"insertion": {"phalanx": "distal", "at": "C", "height_mm": 1.0e300}}}},
     "tendons.FDP.insertion.height_mm: must be from 0.05 to 20 mm"),
    ({"pulleys": [{"name": "A2", "phalanx": "proximal", "at": "C", "width_mm": 1.0e300}]},
     "pulleys[0].width_mm: must be from 0.05 to 20 mm"),
    ({"finger": {"ground_pulley_mm": [-1.0e300, -5]}}, "finger.ground_pulley_mm[0]: must be from -100 to 100 mm"),
    ({"finger": {"neutral_deg": [-90, -90, -90]}}, "finger.neutral_deg[0]: must be from -30 to 180 deg"),
    ({"pulleys": [{"name": "A2", "phalanx": "proximal", "at": "C", "width_mm": 100}]}, "pulleys[0].width_mm"),
    ({"finger": {"bone_width_mm": 1.0e300}}, "finger.bone_width_mm: must be from 1 to 50 mm"),
    ({"finger": {"flexures": [{"length_mm": 5, "width_mm": 1e300, "thickness_mm": 2, "youngs_modulus_MPa": 9}]}},
     "finger.flexures[0].width_mm: must be from 0.1 to 100 mm"),
])
def test_absurd_values_are_rejected_with_their_range(tmp_path, change, where):
    results = tmp_path / "out"
    code, out, err = cli("simulate", write(tmp_path, "d.yaml", {**DESIGN, **change}), "--json", "--out", results)
    assert code == 2 and out == "" and where in one_line_error(err)
    assert not results.exists()


def test_json_output_is_strict_json(tmp_path):
    """--json never holds NaN or Infinity: a full flexion not reached is null, not Infinity."""
    spec = write(tmp_path, "s.yaml", {"tension_N": 5.0, "requirements": {"full_flexion_tension_N_max": 6.0}})
    code, out, _ = cli("check", spec, ROW4, "--json")
    assert code == 1
    data = json.loads(out, parse_constant=lambda c: pytest.fail(f"non-finite {c} in JSON"))
    assert data["requirements"][0]["value"] is None


@pytest.mark.parametrize("tension", ["inf", "1e400", "nan", "-1", "2000"])
def test_command_line_tensions_have_a_range(tension):
    code, _, err = cli("simulate", ROW4, "--tension", tension)
    assert code == 2 and "--tension: must be a tension from 0.001 to 1000 N" in one_line_error(err)


# 3. a start whose loading stops partway is one row, not a crash


@pytest.mark.slow
def test_solve_keeps_going_when_a_start_fails(tmp_path):
    """Four free pulleys, Bw <= 7.44 mm, 40 seeded starts, all run (``agree: 0``): some starts'
    loadings stop partway (the start design, or the optimum being verified); each is one row of
    starts.csv, the rest go on."""
    import csv

    problem = yaml.safe_load((PROBLEMS / "two-pulley-flexible.yaml").read_text())
    problem.update(name="four-free", constraints={"bowstringing_mm_max": 7.44},
                   starts={"count": 40, "seed": 3, "agree": 0})
    out = tmp_path / "out"
    code, stdout, err = cli("solve", write(tmp_path, "p.yaml", problem), "--json", "--out", out)
    assert code == 0 and "Traceback" not in err and "internal error" not in err
    summary = json.loads(stdout)
    with open(out / "starts.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == summary["starts"] >= 41  # the file's start, 40 random ones, the tie-break
    stopped = [r for r in rows if r["ipopt_status"] == "start not simulated" or "verification failed" in r["note"]]
    assert stopped and all("no equilibrium found" in r["note"] for r in stopped)
    assert summary["verified"]


# 4. YAML aliases


BOMB = "&a [x, x, x, x, x, x, x, x, x]"


@pytest.mark.parametrize(("command", "text"), [
    ("simulate", f"name: {BOMB}\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a]\n"),
    ("simulate", "pulleys:\n- {name: A2, phalanx: proximal, at: C, height_mm: &h [1, 1]}\n- {height_mm: *h}\n"),
    ("solve", "solver: &s {tol: 1.0e-9}\nstarts: *s\n"),
    ("simulate", "finger: &f {}\nloading: *f\n"),
])
def test_yaml_aliases_are_refused(tmp_path, command, text):
    code, _, err = cli(command, write(tmp_path, "bomb.yaml", text))
    assert code == 2 and "YAML aliases (*" in one_line_error(err)


def test_alias_bomb_in_a_spec_name(tmp_path):
    text = "name: [&a [1,1,1,1,1,1,1,1], &b [*a,*a,*a,*a,*a,*a,*a,*a], [*b,*b,*b,*b,*b,*b,*b,*b]]\n"
    code, _, err = cli("check", write(tmp_path, "s.yaml", text), ROW4)
    assert code == 2 and "YAML aliases" in one_line_error(err)


# 5. size limits


@pytest.mark.parametrize(("change", "where"), [
    ({"loading": {"steps": 1_000_000}}, "loading.steps: must be a whole number from 1 to 10000"),
    ({"loading": {"steps": 10_000_000}}, "loading.steps: must be a whole number from 1 to 10000"),
    ({"name": "x" * 1000}, "name: must be a non-empty string of at most 100 characters"),
])
def test_design_size_limits(tmp_path, change, where):
    code, _, err = cli("simulate", write(tmp_path, "d.yaml", {**DESIGN, **change}))
    assert code == 2 and where in one_line_error(err)


def test_start_and_sweep_limits(tmp_path):
    problem = yaml.safe_load(ORTHOSIS.read_text())
    code, _, err = cli("solve", write(tmp_path, "p.yaml", {**problem, "starts": {"count": 100_000_000}}))
    assert code == 2 and "starts.count: must be a whole number from 0 to 1000" in one_line_error(err)
    code, _, err = cli("pareto", ORTHOSIS, "--vary", "bowstringing_mm_max=7:14:100000", "--out", tmp_path / "f")
    assert code == 2 and "--vary.bowstringing_mm_max[2]: must be a whole number from 2 to 200" in one_line_error(err)


# 6. output paths


def test_output_path_that_is_a_file(tmp_path):
    existing = tmp_path / "existing.txt"
    existing.write_text("keep me")
    code, _, err = cli("simulate", ROW4, "--out", existing)
    assert code == 2 and "--out: " in one_line_error(err) and "is not a folder" in err
    assert existing.read_text() == "keep me" and no_hidden(tmp_path)
    code, _, err = cli("reproduce", "--out", existing)
    assert code == 2 and "is not a folder" in one_line_error(err)
    (tmp_path / "figure.png").mkdir()
    code, _, err = cli("draw", ROW4, "--tension", "8", "--out", tmp_path / "figure.png")
    assert code == 2 and "is a folder" in one_line_error(err)


@contextlib.contextmanager
def _small_file_system(tmp_path, options):
    mount = tmp_path / "fs"
    mount.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(mount)], capture_output=True).returncode:
        pytest.skip("cannot mount a small file system here (needs root); the mocked-write test covers the path")
    try:
        yield mount
    finally:
        subprocess.run(["umount", str(mount)], capture_output=True)


def test_read_only_file_system(tmp_path):
    with _small_file_system(tmp_path, "size=1m") as fs:
        (fs / "results").mkdir()
        subprocess.run(["mount", "-o", "remount,ro", str(fs)], check=True)
        code, _, err = cli("simulate", ROW4, "--out", fs / "results" / "row4")
        assert code == 2 and "cannot write in" in one_line_error(err)


def test_full_disk(tmp_path):
    """A 16 kB file system fills up while the results are written: exit 1, one line, nothing left."""
    with _small_file_system(tmp_path, "size=16k") as fs:
        code, _, err = cli("simulate", ROW4, "--out", fs / "row4")
        assert code == 1 and "No space left on device" in one_line_error(err)
        assert not [p for p in fs.iterdir()]


def test_failed_write_leaves_earlier_results(tmp_path, monkeypatch):
    out = tmp_path / "row4"
    assert cli("simulate", ROW4, "--out", out)[0] == 0
    before = snapshot(out)

    def full(self, *args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(Path, "write_text", full)
    code, _, err = cli("simulate", ROW4, "--out", out)
    assert code == 1 and "cannot write" in one_line_error(err)
    assert snapshot(out) == before and no_hidden(tmp_path)


def test_files_get_the_usual_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        assert cli("draw", ROW4, "--tension", "8", "--out", tmp_path / "f.png")[0] == 0
        assert cli("export", ROW4, "--mjcf", tmp_path / "f.xml")[0] == 0
    finally:
        os.umask(old)
    for name in ("f.png", "f.xml"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o644


# 7. IPOPT options


@pytest.mark.parametrize(("options", "where"), [
    ({"no_such_option": 3}, "solver.no_such_option: is not an IPOPT option"),
    ({"tol": -1}, "solver.tol: must be at least 1e-14"),
    ({"max_iter": -5}, "solver.max_iter: must be a whole number from 0 to 100000"),
    ({"mu_strategy": "fast"}, "solver.mu_strategy: must be one of monotone, adaptive"),
    ({"print_level": 99}, "solver.print_level: must be a whole number from 0 to 12"),
    ({"max_iter": "lots"}, "solver.max_iter: must be a whole number"),
])
def test_bad_solver_options(tmp_path, options, where):
    problem = yaml.safe_load(ORTHOSIS.read_text())
    code, _, err = cli("solve", write(tmp_path, "p.yaml", {**problem, "solver": options}), "--out", tmp_path / "o")
    assert code == 2 and where in one_line_error(err) and not (tmp_path / "o").exists()


@pytest.mark.slow
def test_solver_log_stays_out_of_json(tmp_path):
    problem = yaml.safe_load(ORTHOSIS.read_text())
    problem.update(solver={"print_level": 5}, starts={"count": 0, "grid": False})
    proc = subprocess.run([sys.executable, "-m", "tpsopt", "solve", str(write(tmp_path, "p.yaml", problem)), "--json",
                           "--out", str(tmp_path / "o")], capture_output=True, text=True, cwd=tmp_path,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode in (0, 3)
    json.loads(proc.stdout)  # the whole of stdout is the summary
    assert "Ipopt" in proc.stderr or "iter" in proc.stderr


# 8. YAML 1.2 numbers


def test_numbers_as_users_write_them(tmp_path):
    design = {**DESIGN, "loading": {"tension_N": "1.0e1"}}
    text = yaml.safe_dump(design).replace("'1.0e1'", "1.0e1")
    code, out, _ = cli("simulate", write(tmp_path, "d.yaml", text), "--json")
    assert code == 0 and json.loads(out)["tension_N"] == 10.0
    problem = ORTHOSIS.read_text() + "solver: {tol: 1e-9, acceptable_tol: 1E-6}\n"
    from tpsopt import load_problem

    assert load_problem(write(tmp_path, "p.yaml", problem)).solver == {"tol": 1e-9, "acceptable_tol": 1e-6}


# 9. free bounds and starts


@pytest.mark.parametrize(("line", "where"), [
    ("pulleys[0].height_mm", "pulleys[0].height_mm.free[0]: must be from 0.05 to 20 mm"),
    ("pulleys[0].at low", "pulleys[0].at.free[0]: must be from 0 to 200 mm; got -10"),
    ("pulleys[0].at high", "pulleys[0].at.free: puts it at 60 mm, off the bone of the proximal phalanx"),
    ("pulleys[0].at start", "pulleys[0].at.start: C puts it at 21 mm, outside the free bounds [25, 39.5]"),
    ("loading.tension_N", "loading.tension_N.free[0]: must be from 0.001 to 1000 N"),
])
def test_free_bounds_are_checked_like_values(tmp_path, line, where):
    problem = yaml.safe_load(ORTHOSIS.read_text())
    if line == "pulleys[0].height_mm":
        problem["pulleys"][0]["height_mm"] = {"free": [-1, 2]}
    elif line == "pulleys[0].at low":
        problem["pulleys"][0]["at"] = {"free": [-10, 30]}
    elif line == "pulleys[0].at high":
        problem["pulleys"][0]["at"] = {"free": [10, 60]}
    elif line == "pulleys[0].at start":
        problem["pulleys"][0]["at"] = {"free": [25, 39.5], "start": "C"}
    else:
        problem["loading"] = {"tension_N": {"free": [-5, 10]}}
    code, _, err = cli("solve", write(tmp_path, "p.yaml", problem), "--out", tmp_path / "o")
    assert code == 2 and where in one_line_error(err)


def test_swept_bounds_are_checked_like_values(tmp_path):
    code, _, err = cli("pareto", ORTHOSIS, "--vary", "bowstringing_mm_max=-5:-1:2", "--out", tmp_path / "f")
    assert code == 2 and "--vary.bowstringing_mm_max[0]: must be from 0.1 to 100 mm" in one_line_error(err)


# 10. specs that check nothing


@pytest.mark.parametrize(("spec", "where"), [
    ({"tension_N": 8, "requirements": {"bowstringing_joints": ["PIP"]}},
     "requirements.bowstringing_joints: limits nothing without bowstringing_mm_max"),
    ({"tension_N": 8, "requirements": {"posture": {"tension_N": 5, "theta_deg_min": {}}}},
     "requirements.posture.theta_deg_min: needs at least one of MCP, PIP, DIP"),
    ({"name": "", "tension_N": 8, "requirements": {"rof_deg_min": 100}}, "name: must be a non-empty string"),
    ({"tension_N": 8, "requirements": {}}, "requirements: needs at least one of"),
    ("", "is empty; a spec file holds a mapping of keys"),
])
def test_vacuous_specs_are_bad_input(tmp_path, spec, where):
    code, _, err = cli("check", write(tmp_path, "s.yaml", spec), ROW4)
    assert code == 2 and where in one_line_error(err)


def test_stiffness_bands_have_sane_limits():
    spec = PROBLEMS / "specs" / "orthosis-grasp.yaml"
    code, _, err = cli("check", spec, ROW4, "--stiffness-band", "1.0e-9:1.0e9")
    assert code == 2 and "--stiffness-band" in one_line_error(err)


def test_design_given_as_the_spec(tmp_path):
    code, _, err = cli("check", ROW4, PROBLEMS / "specs" / "orthosis-grasp.yaml")
    assert code == 2 and "this is a design file, not a spec" in one_line_error(err)


# 11. odd files


@pytest.mark.parametrize(("name", "content", "message"), [
    ("binary.yaml", bytes(range(256)) * 4, "not UTF-8 text"),
    ("utf16.yaml", "tendons: {}\n".encode("utf-16"), "not UTF-8 text"),
    ("deep.yaml", b"[" * 5000 + b"]" * 5000, "nested too deeply"),
    ("list.yaml", b"[1, 2]", "must hold a mapping of design keys"),
])
def test_odd_files(tmp_path, name, content, message):
    path = tmp_path / name
    path.write_bytes(content)
    commands = (["simulate", path], ["draw", path, "--tension", "8"], ["export", path, "--mjcf", tmp_path / "m.xml"])
    for command in commands:
        code, _, err = cli(*command)
        assert code == 2 and message in one_line_error(err)


def test_a_folder_given_as_the_file(tmp_path):
    code, _, err = cli("simulate", tmp_path)
    assert code == 2 and "is a folder, not a design file" in one_line_error(err)
    code, _, err = cli("solve", tmp_path)
    assert code == 2 and "is a folder, not a problem file" in one_line_error(err)


# 12. valid designs load


@pytest.mark.slow
def test_random_valid_designs_load_to_their_final_tension():
    """300 designs from the seeded generator of tests/random_designs.py (one or two annular or
    flexible pulleys on each of the proximal and middle phalanges, the FDP alone or both
    tendons): at least 299 load to their final tension."""
    from tests.random_designs import random_designs
    from tpsopt import simulate

    failed = [d for d in random_designs(300, seed=0) if simulate(d).failure]
    assert len(failed) <= 1


def test_command_line_size_limits(tmp_path):
    code, _, err = cli("simulate", ROW4, "--at", *["1"] * 101)
    assert code == 2 and "--at: at most 100 tensions; got 101" in one_line_error(err)
    code, _, err = cli("fem", PROBLEMS / "validation" / "prototype-fdp.yaml", "--elements", "100000")
    assert code == 2 and "--elements and --steps: must be from 1 to 200" in one_line_error(err)
