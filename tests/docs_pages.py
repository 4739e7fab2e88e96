"""Running a documentation page: its code blocks, in order, in a scratch folder.

- ```` ```yaml ```` blocks whose first line is ``# file: NAME`` are written to NAME (later blocks use them);
- ```` ```console ```` blocks: each ``$ COMMAND`` line is run (``python`` is this interpreter) and
  the lines after it are its shown output: each shown line must be found, in order, among the
  output's lines, words equal and numbers within ``REL_TOL`` relative (or ``ABS_TOL``); a line
  ``...`` stands for any lines. ``# exits N`` at the end of a command gives its exit status (default 0);
- ```` ```python ```` blocks are executed (each in a fresh namespace);
- a block preceded by ``<!-- not run: REASON -->`` is skipped (the reason says what tests it instead).
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

REL_TOL = 5e-3
ABS_TOL = 0.015
BLOCK = re.compile(r"(?P<skip><!-- not run: [^>]*-->\s*)?```(?P<lang>[\w-]*)[^\n]*\n(?P<body>.*?)```", re.S)
NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:e[-+]?\d+)?")


@dataclass
class Block:
    lang: str
    body: str
    skipped: bool


def blocks(text: str) -> list[Block]:
    return [Block(m["lang"], textwrap.dedent(m["body"]), bool(m["skip"])) for m in BLOCK.finditer(text)]


def commands(body: str) -> list[tuple[str, int, list[str]]]:
    """(command, exit status, shown output lines) of a console block."""
    out = []
    for line in body.rstrip("\n").split("\n"):
        if line.startswith("$ "):
            command, _, status = line[2:].partition("# exits ")
            out.append((command.strip(), int(status) if status else 0, []))
        elif out:
            out[-1][2].append(line)
    return out


def _close(shown: str, got: str) -> bool:
    a, b = NUMBER.split(shown), NUMBER.split(got)
    if [w.split() for w in a] != [w.split() for w in b]:
        return False
    for x, y in zip(NUMBER.findall(shown), NUMBER.findall(got), strict=True):
        x, y = float(x), float(y)
        if abs(x - y) > max(ABS_TOL, REL_TOL * abs(x)):
            return False
    return True


def matches(shown: list[str], output: str) -> str | None:
    """None if every shown line is found in order in the output (``...`` skips any lines), else
    the first shown line that is not."""
    lines = output.rstrip("\n").split("\n")
    at = 0
    for want in (w for w in shown if w.strip()):
        if want.strip() == "...":
            continue
        while at < len(lines) and not _close(want.strip(), lines[at].strip()):
            at += 1
        if at == len(lines):
            return want
        at += 1
    return None


def run_page(page: Path, folder: Path, env: dict) -> list[str]:
    """Run every block of a page in ``folder``; the problems found (empty: the page is true)."""
    problems = []
    for block in blocks(page.read_text()):
        if block.skipped:
            continue
        if block.lang == "yaml" and block.body.startswith("# file: "):
            name = block.body.split("\n", 1)[0].removeprefix("# file: ").strip()
            (folder / name).write_text(block.body)
        elif block.lang == "console":
            for command, status, shown in commands(block.body):
                argv = shlex.split(command)
                argv[0] = sys.executable if argv[0] == "python" else argv[0]
                done = subprocess.run(argv, cwd=folder, env=env, capture_output=True, text=True, timeout=900)
                if done.returncode != status:
                    problems.append(f"{page.name}: `{command}` exited {done.returncode}, not {status}: "
                                    f"{done.stderr.strip()[-300:]}")
                    continue
                missing = matches(shown, done.stdout + done.stderr)
                if missing is not None:
                    problems.append(f"{page.name}: `{command}` did not print {missing!r}; it printed:\n{done.stdout}")
        elif block.lang == "python":
            done = subprocess.run([sys.executable, "-c", block.body], cwd=folder, env=env, capture_output=True,
                                  text=True, timeout=900)
            if done.returncode != 0:
                problems.append(f"{page.name}: a python block failed: {done.stderr.strip()[-300:]}")
    return problems


def scratch(folder: Path, root: Path) -> dict:
    """A folder where a page's commands run as in the project: problems/ and a copy of results/
    (pages read shipped results and write their own); returns the environment to run in."""
    import shutil

    (folder / "problems").symlink_to(root / "problems")
    (folder / "tpsopt").symlink_to(root / "tpsopt")  # the schemas' paths, as in the project
    shutil.copytree(root / "results", folder / "results")
    return {**os.environ, "PYTHONPATH": str(root), "MPLBACKEND": "Agg"}
