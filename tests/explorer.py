"""Helpers of the explorer's tests: ``tpsopt explore`` as a real process, waited for by its URL line."""

from __future__ import annotations

import os
import queue
import re
import shutil
import subprocess
import sys
import threading
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
URL = re.compile(r"at (http://127\.0\.0\.1:\d+/)")
# The system's Chromium (Debian's package), never a downloaded browser; TPSOPT_CHROMIUM names another.
CHROMIUM = os.environ.get("TPSOPT_CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")
# The flags the machine's probe starts Chromium with: no connections of its own to the network.
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]


class ExplorerProcess:
    """``python -m tpsopt explore ARGS --no-browser``; ``url`` once its first line names it (a
    condition, not a fixed wait); ``lines`` of its standard output kept; ``stop(sig)`` its exit status."""

    def __init__(self, *args, cwd=ROOT, timeout: float = 180.0):
        self.proc = subprocess.Popen([sys.executable, "-m", "tpsopt", "explore", *map(str, args), "--no-browser"],
                                     cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.lines: queue.Queue = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()
        self.url = self._wait_for_url(timeout)

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.put(line)
        self.lines.put(None)

    def _wait_for_url(self, timeout: float) -> str:
        try:
            line = self.lines.get(timeout=timeout)
        except queue.Empty:
            self.proc.kill()
            raise AssertionError(f"no URL from tpsopt explore within {timeout:g} s") from None
        if line is None or not URL.search(line):
            self.proc.kill()
            raise AssertionError(f"tpsopt explore did not start: {line!r} {self.proc.stderr.read()!r}")
        return URL.search(line).group(1)

    @property
    def port(self) -> int:
        return int(self.url.rstrip("/").rsplit(":", 1)[1])

    def rss_kB(self) -> int:
        """The server's resident memory, kB (Linux)."""
        status = Path(f"/proc/{self.proc.pid}/status").read_text()
        return int(re.search(r"VmRSS:\s+(\d+) kB", status).group(1))

    def stop(self, sig) -> tuple[int, str]:
        self.proc.send_signal(sig)
        try:
            self.proc.wait(timeout=120)
        finally:
            if self.proc.poll() is None:
                self.proc.kill()
        return self.proc.returncode, self.proc.stderr.read()
