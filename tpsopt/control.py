"""Run control: an interrupt (Ctrl-C, SIGTERM) stops a run cleanly at the next safe point, and
solver logs stay off standard output.

IPOPT and CasADi swallow a Python exception raised inside them (the solve then reports
``NonIpopt_Exception_Thrown`` and the run would go on). So the command line installs handlers
that only record the signal; :func:`checkpoint`, called between solver calls, raises
:class:`Interrupted` there, and every result folder is written whole or not at all. A second
signal stops at once.
"""

from __future__ import annotations

import os
import signal
import sys
from contextlib import contextmanager

_pending: list[int] = []


class Interrupted(BaseException):
    """The run was interrupted by a signal; ``exit_status`` is 128 + the signal number."""

    def __init__(self, signum: int):
        self.signum = signum
        self.exit_status = 128 + signum
        super().__init__(signal.Signals(signum).name)


def _record(signum, frame):
    if _pending:  # the second signal: stop now
        raise Interrupted(signum)
    _pending.append(signum)


def record_signals() -> None:
    """Record SIGINT and SIGTERM from now on (the command line calls this before its heavy imports,
    so that a signal while modules load is acted on at the first checkpoint, not a traceback)."""
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, _record)


@contextmanager
def interruptible():
    """Within this block SIGINT and SIGTERM are recorded and raised at the next checkpoint (one
    recorded since :func:`record_signals`, before the block, is raised at once)."""
    previous = {s: signal.signal(s, _record) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        checkpoint()
        yield
        checkpoint()
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        _pending.clear()


def pending() -> int | None:
    """The signal recorded since the run started, if any (a server loop polls this)."""
    return _pending[0] if _pending else None


def checkpoint() -> None:
    """Raise :class:`Interrupted` if a signal arrived since the run started."""
    if _pending:
        raise Interrupted(_pending[0])


def worker_signals() -> None:
    """For worker processes: leave SIGINT to the parent, die on SIGTERM; then unblock both (a
    parent forks its workers with them blocked, :func:`signals_blocked`, so that none arrives
    while a worker still runs the parent's handlers)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})


def die_with_parent(parent: int) -> None:
    """For worker processes: end when the parent process ends, however it ends (SIGKILL too):
    Linux's PR_SET_PDEATHSIG; a parent already gone ends the worker at once."""
    import ctypes
    import ctypes.util

    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM, 0, 0, 0)  # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError):  # not Linux: the pool's own checks remain
        pass
    if os.getppid() != parent:
        os._exit(143)


@contextmanager
def signals_blocked():
    """Hold SIGINT and SIGTERM back while forking workers (they arrive when the block ends): a
    forked worker inherits the parent's Python handlers until :func:`worker_signals` runs, and a
    SIGTERM in between was caught by them (left alive, it hung ``Pool.terminate``)."""
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})


@contextmanager
def solver_output_to_stderr():
    """Send what compiled solvers print (IPOPT's log) to standard error, so that standard output
    holds only tpsopt's own output (``--json`` stays parseable)."""
    sys.stdout.flush()
    try:
        saved = os.dup(1)
    except OSError:  # no file descriptor 1 (an embedded interpreter): nothing to redirect
        yield
        return
    os.dup2(2, 1)
    try:
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)
