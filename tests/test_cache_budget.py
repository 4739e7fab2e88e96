"""The compiled functions' cache kept within its budget (``TPSOPT_CACHE_MB``): after each build the
libraries used longest ago go (``tpsopt.solvers.cache.prune``), each with its digest and what came
with it; a library being built, and the last one used, stay; a load marks a library used.

References: the files a synthetic cache folder holds before and after (sizes and times set by
the test); a real library's use time after a process loads it; the one-line error of a bad
budget, as every bad input's.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.conftest import ROOT
from tests.test_hardening import cli, one_line_error
from tpsopt.settings import CACHE_MB, SettingError, Settings, run_with
from tpsopt.solvers.cache import LEFTOVER_S, _compiler_identity, cache_bytes, prune, python_digest

NOW = 1.9e9  # the tests' clock (s): every file's time is set against it


def _library(folder: Path, name: str, age_s: float, size: int = 1000, building: bool = False) -> Path:
    """A library with its digest and its JSON, last used ``age_s`` before NOW."""
    library = folder / f"{name}-0123abcd.so"
    for suffix, data in ((".so", b"x" * size), (".sha256", b"d" * 65), (".json", b"null")):
        library.with_suffix(suffix).write_bytes(data)
    os.utime(library, (NOW - age_s, NOW - age_s))
    if building:
        library.with_suffix(".building").write_text("12345\n")
    return library


def _names(folder: Path) -> set[str]:
    return {p.name for p in folder.iterdir()}


def test_the_libraries_used_longest_ago_go_first_each_whole(tmp_path):
    old, older, oldest, new = (_library(tmp_path, n, age) for n, age in
                               (("old", 300), ("older", 400), ("oldest", 500), ("new", 10)))
    each = cache_bytes(tmp_path) // 4
    removed = prune(tmp_path, budget_bytes=2.5 * each, now=NOW)
    assert removed == [oldest, older]  # the least recently used, in that order, until within the budget
    assert cache_bytes(tmp_path) <= 2.5 * each
    for gone in (oldest, older):  # the library with its digest and what came with it
        assert not any(gone.with_suffix(s).exists() for s in (".so", ".sha256", ".json"))
    assert {old.name, new.name} <= _names(tmp_path)
    assert prune(tmp_path, budget_bytes=2.5 * each, now=NOW) == []  # within it: nothing more


def test_a_library_being_built_and_the_last_used_stay_whatever_the_budget(tmp_path):
    built = _library(tmp_path, "built", 900, building=True)
    last = _library(tmp_path, "last", 1, size=50_000)
    other = _library(tmp_path, "other", 100)
    assert prune(tmp_path, budget_bytes=1, now=NOW) == [other]
    assert {built.name, built.with_suffix(".building").name, last.name, last.with_suffix(".sha256").name} \
        <= _names(tmp_path)


def test_killed_builds_leftovers_go_and_fresh_ones_and_other_files_stay(tmp_path):
    _library(tmp_path, "kept", 10)
    for name, age in ((".job-stale.json", LEFTOVER_S + 60), (".job-fresh.json", 5.0)):
        (tmp_path / name).write_text("{}")
        os.utime(tmp_path / name, (NOW - age, NOW - age))
    for name, age in (("tmpstale", LEFTOVER_S + 60), ("tmpfresh", 5.0)):
        (tmp_path / name).mkdir()
        (tmp_path / name / "half.c").write_text("int x;")
        os.utime(tmp_path / name, (NOW - age, NOW - age))
    (tmp_path / "notes.txt").write_text("someone's file")
    prune(tmp_path, budget_bytes=1e9, now=NOW)
    assert _names(tmp_path) >= {".job-fresh.json", "tmpfresh", "notes.txt"}
    assert not {".job-stale.json", "tmpstale"} & _names(tmp_path)


LOAD = """
import casadi as ca
from tpsopt.solvers.functions import compiled_function
x = ca.SX.sym("x")
f = compiled_function(ca.Function("tpsopt_budget_probe_{k}", [x], [x * x + {k}]))
print(float(f(3.0)))
"""


def _compile(cache: Path, k: int, **env) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", LOAD.format(k=k)], capture_output=True, text=True, cwd=ROOT,
                          env={**os.environ, "TPSOPT_CACHE": str(cache), "PYTHONPATH": str(ROOT), **env},
                          timeout=300)


def test_a_load_marks_the_library_used_and_a_build_keeps_the_cache_within_its_budget(tmp_path):
    first = _compile(tmp_path, 1)
    assert first.returncode == 0 and first.stdout.strip() == "10.0", first.stderr
    (library,) = tmp_path.glob("tpsopt_budget_probe_1-*.so")
    os.utime(library, (time.time() - 86400, time.time() - 86400))  # last used a day ago
    again = _compile(tmp_path, 1)  # loaded from the cache: used now
    assert again.returncode == 0 and again.stderr == ""
    assert time.time() - library.stat().st_mtime < 3600
    os.utime(library, (time.time() - 86400, time.time() - 86400))
    second = _compile(tmp_path, 2, TPSOPT_CACHE_MB="0.000001")  # a budget below one library
    assert second.returncode == 0 and second.stdout.strip() == "11.0", second.stderr
    assert not library.exists() and not library.with_suffix(".sha256").exists()  # used longest ago: gone
    assert len(list(tmp_path.glob("tpsopt_budget_probe_2-*.so"))) == 1  # the one just built stays


@pytest.mark.parametrize("text", ["abc", "0", "-3", "inf", "nan", "1e400"])
def test_a_bad_budget_is_one_line_naming_the_variable(text, monkeypatch):
    with pytest.raises(SettingError, match="TPSOPT_CACHE_MB"):
        Settings.from_environment({"TPSOPT_CACHE_MB": text})
    monkeypatch.setenv("TPSOPT_CACHE_MB", text)
    code, out, err = cli("requirements")
    assert code == 2 and out == ""
    assert "TPSOPT_CACHE_MB" in one_line_error(err) and "megabytes" in err


def test_the_budget_is_megabytes_with_a_default():
    assert Settings.from_environment({}).cache_mb == CACHE_MB == Settings.from_environment(
        {"TPSOPT_CACHE_MB": ""}).cache_mb
    assert Settings.from_environment({"TPSOPT_CACHE_MB": "0.5"}).cache_mb == 0.5


def _content_digest(package: Path) -> str:
    """The reference: every ``.py`` file by its path and content, read now."""
    import hashlib

    h = hashlib.sha256()
    for path in sorted(package.rglob("*.py"), key=lambda p: p.relative_to(package).as_posix()):
        h.update(path.relative_to(package).as_posix().encode() + b"\0" + path.read_bytes())
    return h.hexdigest()


def test_the_source_digest_is_remembered_and_follows_every_write(tmp_path):
    """The source key is the files' content digest (the reference: read now), remembered beside
    their stamp (size, times, inode): read back while they stand, recomputed when one is written,
    even to the same size with its modification time set back; a damaged memo is recomputed."""
    package = tmp_path / "pkg"
    (package / "sub" / "__pycache__").mkdir(parents=True)
    (package / "a.py").write_text("x = 1\n")
    (package / "sub" / "b.py").write_text("y = 2\n")
    (package / "sub" / "__pycache__" / "b.cpython-311.pyc").write_bytes(b"not source")
    (package / "notes.txt").write_text("not source\n")
    with run_with(Settings(cache=tmp_path / "cache")):
        assert python_digest(package) == _content_digest(package)
        memo, = (tmp_path / "cache").glob("source-*.memo")
        stamp = memo.read_text().split("\n")[0]
        memo.write_text(f"{stamp}\nremembered")
        assert python_digest(package) == "remembered"  # read back, the files not read
        b = package / "sub" / "b.py"
        before = b.stat()
        b.write_text("y = 3\n")  # the same size...
        os.utime(b, ns=(before.st_atime_ns, before.st_mtime_ns))  # ... and modification time
        assert python_digest(package) == _content_digest(package) != "remembered"
        memo.write_text("garbage")
        assert python_digest(package) == _content_digest(package)


def test_the_compiler_is_asked_its_version_once_while_it_is_the_same_file(tmp_path):
    """The compiler's identity (part of every library's key) is remembered while its executable
    is the same file: a second process does not run it; a new compiler at that path does."""
    runs = tmp_path / "runs"
    compiler = tmp_path / "cc-fake"
    compiler.write_text(f'#!/bin/sh\necho run >> {runs}\necho "fake cc 1.0"\n')
    compiler.chmod(0o755)
    with run_with(Settings(cache=tmp_path / "cache")):
        first = _compiler_identity.__wrapped__(str(compiler))
        again = _compiler_identity.__wrapped__(str(compiler))
        compiler.write_text(f'#!/bin/sh\necho run >> {runs}\necho "fake cc 2.0"\n')
        changed = _compiler_identity.__wrapped__(str(compiler))
    assert (first, again, changed) == ("fake cc 1.0", "fake cc 1.0", "fake cc 2.0")
    assert runs.read_text().split() == ["run", "run"]
