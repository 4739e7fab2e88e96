"""Run settings that come from the environment, read in one place: where a run starts (the command
line reads them once and :func:`run_with` keeps them for the run), or, for a call of the Python API
outside such a run, when a solver asks (:func:`current`). Solvers never read ``os.environ``.

- ``TPSOPT_JIT``: unset, the loading's functions run compiled where the disk cache has them, and
  in CasADi's virtual machine at once (while a background process compiles them) where it does
  not; ``1`` compiles them before the run (waiting for the compiler); ``0`` never compiles;
- ``TPSOPT_CACHE``: the folder of that cache (default ``~/.cache/tpsopt``);
- ``CC``: the C compiler (default ``cc``);
- ``TPSOPT_DEBUG=1``: an internal error shows its traceback.
"""

from __future__ import annotations

import os
from contextlib import contextmanager
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

VARIABLES = ("TPSOPT_JIT", "TPSOPT_CACHE", "CC", "TPSOPT_DEBUG", "HOME")  # what the settings depend on


@dataclass(frozen=True)
class Settings:
    """How a run evaluates and reports (see the module's docstring for the variables)."""

    jit: bool | None = None  # None: compiled when cached, else built in the background (TPSOPT_JIT unset)
    cache: Path = Path.home() / ".cache" / "tpsopt"
    compiler: str = "cc"
    debug: bool = False

    @classmethod
    def from_environment(cls, environ=None) -> Settings:
        env = os.environ if environ is None else environ
        return cls(jit={"1": True, "0": False}.get(env.get("TPSOPT_JIT", "")),
                   cache=Path(env.get("TPSOPT_CACHE") or Path.home() / ".cache" / "tpsopt"),
                   compiler=env.get("CC") or "cc", debug=env.get("TPSOPT_DEBUG") == "1")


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
