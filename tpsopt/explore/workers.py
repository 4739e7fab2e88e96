"""The explorer's background work: evaluations that keep only the newest request, and a problem's
solve in a process of its own that reports progress and can be cancelled. No web code here."""

from __future__ import annotations

import multiprocessing
import os
import threading
from dataclasses import replace


class Newest:
    """Run ``work(request)`` on one thread for the newest request only: :meth:`submit` replaces a
    request still waiting (a slider dragged fast sends many; the newest wins and nothing queues),
    and ``done(request, outcome)`` gets each run's return value or the exception it raised.
    ``submitted`` and ``evaluated`` count requests and runs."""

    def __init__(self, work, done):
        self._work, self._done = work, done
        self._pending = None
        self._wake = threading.Condition()
        self._stopped = False
        self.submitted = self.evaluated = 0
        self._thread = threading.Thread(target=self._run, name="tpsopt-explore-evaluate", daemon=True)
        self._thread.start()

    def submit(self, request) -> None:
        with self._wake:
            self._pending = request
            self.submitted += 1
            self._wake.notify()

    def stop(self) -> None:
        with self._wake:
            self._stopped = True
            self._wake.notify()

    @property
    def idle(self) -> bool:
        """Whether no request waits (one may still be running)."""
        with self._wake:
            return self._pending is None

    def _run(self) -> None:
        while True:
            with self._wake:
                while self._pending is None and not self._stopped:
                    self._wake.wait()
                if self._stopped:
                    return
                request, self._pending = self._pending, None
            try:
                outcome = self._work(request)
            except Exception as exc:  # the reason is shown beside the control; the views stay
                outcome = exc
            self.evaluated += 1
            self._done(request, outcome)


def with_given_start(problem, values: dict):
    """The problem with ``values`` (free values by key path) tried as its first start
    (``starts.values``), before its own starts."""
    given = (dict(values), *problem.starts.get("values", ()))
    return replace(problem, starts={**problem.starts, "values": given})


def _solve_in_child(data: dict, path: str, values: dict, queue, parent: int) -> None:
    """The child process: read the problem (the file's parsed ``data``), solve from ``values`` and
    the problem's own starts, and send ("progress", i, n, verified so far), then ("done", ...) or
    ("failed", why)."""
    from tpsopt.control import die_with_parent, worker_signals

    die_with_parent(parent)
    worker_signals()
    try:
        from pathlib import Path

        from tpsopt.design.problem import read_problem
        from tpsopt.optimize.multistart import solve

        verified = []

        def progress(i, n, start=None):
            verified.append(bool(start is not None and start.is_verified))
            queue.put(("progress", i, n, sum(verified)))

        problem = read_problem(data, name=Path(path).stem, source=path)
        result = solve(with_given_start(problem, values), progress=progress)
        if not result.succeeded:
            queue.put(("failed", "no verified optimum (solve exits 3 on this problem from here)"))
            return
        best = result.best
        queue.put(("done", {"values": dict(result.values), "objective": float(best.verified["objective"]),
                            "status": best.status, "iterations": int(best.iterations), "label": best.label,
                            "seconds": float(result.seconds)}))
    except Exception as exc:
        queue.put(("failed", f"{type(exc).__name__}: {exc}"))


class SolveJob:
    """A problem's solve from the explorer's values in a child process (IPOPT holds the GIL and
    cannot be interrupted from Python; a process can). ``source`` is the explorer's
    (:class:`~tpsopt.explore.evaluation.Source` of a problem); ``report(message)`` is called on a
    reader thread with each message of :func:`_solve_in_child`; :meth:`cancel` ends it."""

    def __init__(self, source, values: dict, report):
        ctx = multiprocessing.get_context("spawn")  # a fresh interpreter: no web server threads forked
        self._queue = ctx.Queue()
        self._report = report
        self.cancelled = False
        args = (source.data, source.path, dict(values), self._queue, os.getpid())
        self.process = ctx.Process(target=_solve_in_child, args=args, name="tpsopt-explore-solve", daemon=True)
        self.process.start()
        self._reader = threading.Thread(target=self._read, name="tpsopt-explore-solve-reader", daemon=True)
        self._reader.start()

    @property
    def running(self) -> bool:
        return self.process.is_alive()

    def cancel(self) -> None:
        self.cancelled = True
        self.process.terminate()
        self.process.join(timeout=10)
        if self.process.is_alive():
            self.process.kill()
        self._queue.put(("cancelled",))

    def _read(self) -> None:
        while True:
            try:
                message = self._queue.get(timeout=0.5)
            except Exception:  # nothing yet: stop once the child is gone and its queue drained
                if not self.process.is_alive() and self._queue.empty():
                    # (cancelled: said here too, since this look may come before cancel's message
                    # is queued; whichever comes first is the one report)
                    self._report(("cancelled",) if self.cancelled else
                                 ("failed", f"the solve's process ended (exit {self.process.exitcode})"))
                    return
                continue
            self._report(message)
            if message[0] in ("done", "failed", "cancelled"):
                return
