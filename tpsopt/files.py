"""Writing one file whole or not at all: to a temporary name beside it, then renamed onto it.

A regular file (or a new one) is replaced at once, so a failed or interrupted write leaves it as
it was; a device, FIFO or socket (``/dev/null``, ``/dev/stdout``, a named pipe) is written to
directly, never replaced by a regular file. A failed write is a :class:`WriteError`, one line.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from tpsopt.control import checkpoint


class WriteError(Exception):
    """A result could not be written (disk full, read-only file system, ...); nothing was written."""


def umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def safe_name(name: str) -> str:
    """A design's or problem's name as a file or folder name: letters, digits and ``-_.`` only,
    no leading dots (``..``, ``.x``), so that it stays inside the folder it is written to."""
    return "".join(c if c.isalnum() or c in "-_." else "-" for c in name).strip("-.") or "problem"


def is_special(path: Path) -> bool:
    """Whether ``path`` is an existing device, FIFO or socket (written to, not replaced)."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return stat.S_ISCHR(mode) or stat.S_ISBLK(mode) or stat.S_ISFIFO(mode) or stat.S_ISSOCK(mode)


def write_file_atomic(path, write) -> None:
    """Call ``write(tmp_path)`` and move the result onto ``path`` only if it succeeds; the file
    gets the usual permissions (those the umask gives a new file). A device or FIFO ``path`` is
    written to directly (``write(path)``)."""
    path = Path(path)
    if is_special(path):
        try:
            write(str(path))
        except OSError as exc:
            raise WriteError(f"cannot write {path}: {exc.strerror or exc}") from None
        return
    try:
        import tempfile  # (here: a run that writes nothing does not import it, 6 ms)

        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}-", suffix=path.suffix, dir=path.parent)
        os.close(fd)
    except OSError as exc:
        raise WriteError(f"cannot write {path}: {exc.strerror or exc}") from None
    try:
        write(tmp)
        checkpoint()
        os.chmod(tmp, 0o666 & ~umask())
        os.replace(tmp, path)
    except OSError as exc:
        raise WriteError(f"cannot write {path}: {exc.strerror or exc}; nothing was written") from None
    finally:
        Path(tmp).unlink(missing_ok=True)
