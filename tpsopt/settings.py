"""Run settings that come from the environment, read in one place: where a run starts (the command
line reads them once and :func:`run_with` keeps them for the run), or, for a call of the Python API
outside such a run, when a solver asks (:func:`current`). Solvers never read ``os.environ``.

- ``TPSOPT_JIT``: unset, the loading's functions run compiled where the disk cache has them, and
  in CasADi's virtual machine at once (while a background process compiles them) where it does
  not; ``1`` compiles them before the run (waiting for the compiler); ``0`` never compiles;
- ``TPSOPT_CACHE``: the folder of that cache (default ``~/.cache/tpsopt``);
- ``TPSOPT_CACHE_MB``: the most it keeps, in megabytes (default 512): after a build the libraries
  used longest ago are removed (``tpsopt.solvers.cache.prune``);
- ``CC``: the C compiler (default ``cc``);
- ``TPSOPT_DEBUG=1``: an internal error shows its traceback.
"""

from __future__ import annotations

import math
import os
from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

VARIABLES = ("TPSOPT_JIT", "TPSOPT_CACHE", "TPSOPT_CACHE_MB", "CC", "TPSOPT_DEBUG", "HOME")  # what they depend on
# the BLAS's thread counts: a command and a sweep's workers set them to 1 (unless the user has)
THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
CACHE_MB = 512.0  # the cache's default budget: about 300 layouts' loading functions (1.7 MB each)


@dataclass(frozen=True)
class Settings:
    """How a run evaluates and reports (see the module's docstring for the variables)."""

    jit: bool | None = None  # None: compiled when cached, else built in the background (TPSOPT_JIT unset)
    cache: Path = Path.home() / ".cache" / "tpsopt"
    cache_mb: float = CACHE_MB
    compiler: str = "cc"
    debug: bool = False

    @classmethod
    def from_environment(cls, environ=None) -> Settings:
        env = os.environ if environ is None else environ
        return cls(jit={"1": True, "0": False}.get(env.get("TPSOPT_JIT", "")),
                   cache=Path(env.get("TPSOPT_CACHE") or Path.home() / ".cache" / "tpsopt"),
                   cache_mb=_megabytes(env.get("TPSOPT_CACHE_MB")),
                   compiler=env.get("CC") or "cc", debug=env.get("TPSOPT_DEBUG") == "1")


def cores() -> int:
    """The cores this process may run on (its affinity where the system has one)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def _megabytes(text: str | None) -> float:
    """``TPSOPT_CACHE_MB`` as a number: unset or empty, the default; else a positive number."""
    if not text:
        return CACHE_MB
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not 0 < value < math.inf:
        raise SettingError("TPSOPT_CACHE_MB", f"must be a positive number of megabytes (the compiled functions' "
                           f"cache keeps at most this much; default {CACHE_MB:g}); got {text!r}")
    return value


class SettingError(ValueError):
    """An environment variable tpsopt cannot use: the message names it and what is allowed (the
    command line's one line, exit 2, as a file's ``ConfigError``)."""

    def __init__(self, variable: str, message: str):
        self.path, self.detail = variable, message
        super().__init__(f"{variable}: {message}")


_RUN: list[Settings] = []


@contextmanager
def run_with(settings: Settings):
    """Keep ``settings`` for the run inside this block (the command line's, read once at its start);
    after it, :func:`current` reads the environment again."""
    _RUN.append(settings)
    try:
        yield settings
    finally:
        _RUN.pop()


def current() -> Settings:
    """The settings of the run in progress, or, outside one, the environment's as it is now (read
    again whenever one of its variables changes: a solver asks for them per design)."""
    return _RUN[-1] if _RUN else _of(tuple(os.environ.get(k) for k in VARIABLES))


@lru_cache(maxsize=8)
def _of(values: tuple) -> Settings:
    return Settings.from_environment({k: v for k, v in zip(VARIABLES, values, strict=True) if v is not None})
