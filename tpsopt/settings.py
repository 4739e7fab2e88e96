"""Run settings that come from the environment, read in one place: where a run starts (the command
line reads them once and :func:`start` keeps them for the run), or, for a call of the Python API
outside such a run, when a solver asks (:func:`current`). Solvers never read ``os.environ``.

- ``TPSOPT_JIT=1``: compile the loading's functions to machine code (cached on disk);
- ``TPSOPT_CACHE``: the folder of that cache (default ``~/.cache/tpsopt``);
- ``CC``: the C compiler (default ``cc``);
- ``TPSOPT_DEBUG=1``: an internal error shows its traceback.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Settings:
    """How a run evaluates and reports (see the module's docstring for the variables)."""

    jit: bool = False
    cache: Path = Path.home() / ".cache" / "tpsopt"
    compiler: str = "cc"
    debug: bool = False

    @classmethod
    def from_environment(cls, environ=None) -> Settings:
        env = os.environ if environ is None else environ
        return cls(jit=env.get("TPSOPT_JIT") == "1",
                   cache=Path(env.get("TPSOPT_CACHE") or Path.home() / ".cache" / "tpsopt"),
                   compiler=env.get("CC") or "cc", debug=env.get("TPSOPT_DEBUG") == "1")


_RUN: list[Settings] = []


def start(settings: Settings) -> Settings:
    """Keep ``settings`` for the run that starts now (the command line calls this once)."""
    _RUN[:] = [settings]
    return settings


def current() -> Settings:
    """The settings of the run in progress, or, outside one, the environment's as it is now."""
    return _RUN[0] if _RUN else Settings.from_environment()
