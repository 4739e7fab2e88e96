"""Writing results whole or not at all: every file goes to a temporary name, then is renamed
(one file: ``tpsopt.files.write_file_atomic``; a folder: :func:`output_folder`).

An interrupt (``tpsopt.control``) or a failed write leaves the destination as it was and no
staging files behind; a failed write is raised as :class:`WriteError` with a one-line message.
"""

from __future__ import annotations

import json
import math
import os
from contextlib import contextmanager
from pathlib import Path

from tpsopt.control import checkpoint
from tpsopt.files import WriteError, write_file_atomic

__all__ = ["WriteError", "json_text", "output_folder", "write_file_atomic", "write_json"]


@contextmanager
def output_folder(path):
    """Yield a fresh staging folder; on success its files replace those of ``path`` at once.

    On any exception the staging folder is removed and ``path`` is left as it was.
    """
    import shutil
    import tempfile  # (here: a run that writes nothing does not import them, 6 ms)

    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=f".{path.name}-", dir=path.parent))
    except OSError as exc:
        raise WriteError(f"cannot write {path}: {exc.strerror or exc}") from None
    try:
        try:
            yield staging
        except OSError as exc:
            raise WriteError(f"cannot write {path}: {exc.strerror or exc}; nothing was written") from None
        checkpoint()
        _commit(staging, path)
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _commit(staging: Path, path: Path) -> None:
    try:
        path.mkdir(parents=True, exist_ok=True)
        for item in sorted(staging.rglob("*")):
            if item.is_file():
                target = path / item.relative_to(staging)
                target.parent.mkdir(parents=True, exist_ok=True)
                os.replace(item, target)
    except OSError as exc:
        raise WriteError(f"cannot write {path}: {exc.strerror or exc}") from None


def _finite(value):
    """JSON has no NaN or infinity: a value that is not a finite number is written as null
    (numpy scalars first become Python numbers)."""
    if hasattr(value, "item") and not hasattr(value, "__len__"):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


def json_text(data, **kw) -> str:
    """Strict JSON of ``data`` (numpy scalars as numbers, NaN and infinity as null)."""
    return json.dumps(_finite(data), allow_nan=False, default=_plain, **kw)


def write_json(path, data) -> None:
    Path(path).write_text(json_text(data, indent=2) + "\n")


def _plain(value):
    if hasattr(value, "item"):
        return value.item()
    if isinstance(value, set | tuple):
        return list(value)
    raise TypeError(f"cannot write {type(value).__name__} as JSON")
