"""Compiling in the background: a run that finds a function missing from the disk cache evaluates
it in CasADi's virtual machine at once and hands its build to a detached, low-priority process
(``python -m tpsopt.solvers.background JOB``), so that the next run finds it compiled.

The job file (the functions' own serialization and where each library goes) is written whole,
under a temporary name then renamed; a marker beside each library (``.building``, holding the
builder's process id and its job) keeps two runs from building it at once, and a marker whose
process is gone (killed, crashed) is taken over, the job removed with it (a builder killed before it
read its job leaves it behind). Libraries are renamed into place whole with their digest after
(``tpsopt.solvers.cache.build_all``), so a build killed at any point leaves no half-written
library where a run would load it.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

MARKER = ".building"
STALE_S = 1800.0  # a marker older than this is taken over whatever its process (a build never takes it)
_SCHEDULED: set[str] = set()  # libraries this process handed over already


def _marker(library: Path) -> Path:
    return library.with_suffix(MARKER)


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (a zombie, killed and not yet reaped, does not)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:  # Linux: the state after the command's name
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except (OSError, IndexError):
        return True


def _claim(library: Path) -> bool:
    """Take the library's marker for a new build: False where a live build holds it."""
    marker = _marker(library)
    for _ in range(2):
        try:
            fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                held = marker.read_text().split()
                pid = int(held[0])
                stale = time.time() - marker.stat().st_mtime > STALE_S or not _alive(pid)
            except (OSError, ValueError, IndexError):
                held, stale = [], True
            if not stale:
                return False
            if len(held) > 1:  # a builder killed before it read its job leaves the job: remove it
                Path(held[1]).unlink(missing_ok=True)
            marker.unlink(missing_ok=True)  # its builder is gone: take it over
            continue
        with os.fdopen(fd, "w") as f:
            f.write(f"{os.getpid()}\n")
        return True
    return False


_PENDING: list = []  # (fn, library) handed over by this run and not yet started


def schedule(fn, library: Path) -> None:
    """Hand ``fn``'s build to the background (once per library and process); :func:`start` then
    starts one builder for all handed over since. Where another build of it runs already, or the
    cache cannot be written, nothing (the run goes on in the virtual machine either way)."""
    if str(library) in _SCHEDULED:
        return
    _SCHEDULED.add(str(library))
    try:
        library.parent.mkdir(parents=True, exist_ok=True)
        if _claim(library):
            _PENDING.append((fn, library))
    except OSError:
        return


def start() -> None:
    """One detached builder for every function :func:`schedule` was given since the last start."""
    pending = list(_PENDING)
    _PENDING.clear()
    if not pending:
        return
    folder = pending[0][1].parent
    job = {"functions": [{"name": fn.name(), "serialized": fn.serialize(), "library": str(library)}
                         for fn, library in pending]}
    try:
        with tempfile.NamedTemporaryFile("w", dir=folder, prefix=".job-", suffix=".tmp", delete=False) as f:
            json.dump(job, f)
        path = Path(f.name).with_suffix(".json")
        os.replace(f.name, path)
        _start(path, [library for _, library in pending])
    except OSError:
        for _, library in pending:
            _marker(library).unlink(missing_ok=True)


def _start(job: Path, libraries: list[Path]) -> None:
    """The detached builder: its own session (a Ctrl-C of this run does not reach it), low priority,
    no terminal output; its process id in the markers."""
    process = subprocess.Popen([sys.executable, "-m", "tpsopt.solvers.background", str(job)],
                               stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                               start_new_session=True, preexec_fn=lambda: os.nice(10))
    for library in libraries:
        _marker(library).write_text(f"{process.pid} {job}\n")


def build_job(job: Path) -> None:
    """The builder's work: each function of the job built into the cache unless already whole
    there; the job file removed once read, the markers after, whatever happened."""
    import casadi as ca

    from tpsopt.solvers.cache import build_all, damaged

    entries = json.loads(job.read_text())["functions"]
    job.unlink(missing_ok=True)  # read: a build killed from here on leaves no job behind
    try:
        jobs = [(ca.Function.deserialize(entry["serialized"]), Path(entry["library"])) for entry in entries
                if damaged(Path(entry["library"]))]
        if jobs:
            with open(os.devnull, "w") as quiet:
                build_all(jobs, jobs[0][1].parent, quiet)  # a compiler per core, at this process's low priority
    finally:
        for entry in entries:
            _marker(Path(entry["library"])).unlink(missing_ok=True)


if __name__ == "__main__":
    build_job(Path(sys.argv[1]))
