"""The documentation site (issue 30): it builds from the sources with warnings as errors, every
internal link and anchor of the built pages resolves, the generated reference lists every key the
loader accepts and every command, and the tutorial's and how-to pages' code runs and prints what
the pages show (``tests/docs_pages.py``: numbers within 0.5 %)."""

from __future__ import annotations

import re
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

from tests.docs_pages import matches, run_page, scratch
from tpsopt.design import reference

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = [DOCS / "tutorial.md", *sorted((DOCS / "howto").glob("*.md"))]


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    pytest.importorskip("sphinx")
    out = tmp_path_factory.mktemp("site")
    done = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-n", "-q", "-b", "html",
                           "-d", str(out / "doctrees"), str(DOCS), str(out / "html")],
                          capture_output=True, text=True, timeout=1200)
    assert done.returncode == 0, done.stderr[-3000:]
    return out / "html"


class _Links(HTMLParser):
    def __init__(self):
        super().__init__()
        self.links, self.ids = [], set()

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if "id" in attrs:
            self.ids.add(attrs["id"])
        for key in ("href", "src"):
            if attrs.get(key):
                self.links.append(attrs[key])


@pytest.mark.slow
def test_the_site_builds_with_no_warning_and_every_internal_link_resolves(site):
    pages = {p: _Links() for p in site.rglob("*.html") if "_static" not in p.relative_to(site).parts}
    for path, parser in pages.items():
        parser.feed(path.read_text())
    broken = []
    for path, parser in pages.items():
        for link in parser.links:
            url = urlparse(link)
            if url.scheme or link.startswith("//") or link.startswith("mailto:"):
                continue
            target = (path.parent / unquote(url.path)).resolve() if url.path else path
            if not target.exists():
                broken.append(f"{path.relative_to(site)}: {link}")
            elif url.fragment and target.suffix == ".html" and target in pages and \
                    url.fragment not in pages[target].ids:
                broken.append(f"{path.relative_to(site)}: {link} (no such anchor)")
    assert not broken, broken[:20]
    assert (site / "tutorial.html").is_file() and (site / "reference" / "api.html").is_file()


@pytest.mark.slow
def test_the_generated_reference_lists_every_key_and_command(site):
    from tpsopt.cli import COMMANDS

    for kind in reference.FILE_KINDS:
        text = (site / "reference" / "generated" / f"{kind}-keys.html").read_text()
        for row in reference.reference_rows(kind):
            assert f">{row.path}<" in text, (kind, row.path)
    commands = (site / "reference" / "generated" / "commands.html").read_text()
    for name in COMMANDS:
        assert re.search(rf">{name}<", commands), name
    api = (site / "reference" / "api.html").read_text()
    for name in ("load_design", "simulate", "solve", "check", "pareto"):
        assert f'id="tpsopt.{name}"' in api


@pytest.mark.slow
@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.relative_to(DOCS).as_posix())
def test_each_pages_code_runs_and_prints_what_the_page_shows(tmp_path, page):
    problems = run_page(page, tmp_path, scratch(tmp_path, ROOT))
    assert not problems, "\n".join(problems)


def test_the_runner_compares_numbers_within_tolerance_and_keeps_order():
    output = "ROF 255.8 deg at 8 N\n  starts: 15 of 37\n  3.15 s\n"
    assert matches(["ROF 255.9 deg at 8 N", "...", "starts: 15 of 37"], output) is None  # 0.04 %
    assert matches(["ROF 250 deg at 8 N"], output) == "ROF 250 deg at 8 N"  # 2 % off
    assert matches(["starts: 15 of 37", "ROF 255.8 deg at 8 N"], output) is not None  # out of order
    assert matches(["ROF 255.8 rad at 8 N"], output) is not None  # words differ


def test_every_key_of_the_reference_has_a_type_an_allowed_range_and_an_example():
    """The generated key pages: a row per key of the loader's tables (``reference_rows``), each
    with what is allowed and an example (a shipped file's value where one has the key)."""
    from tpsopt.output.reference_pages import key_page, shipped_examples

    examples = shipped_examples(ROOT)
    for kind in reference.FILE_KINDS:
        rows = [line for line in key_page(kind, examples[kind]).split("\n") if line.startswith("| `")]
        assert len(rows) == len(reference.reference_rows(kind))
        for line in rows:
            cells = [c.strip() for c in line.strip("|").split(" | ")]
            assert cells[4] and cells[5], line  # allowed, example
    assert "`[0.85, 1.0, 1.15]`" in key_page("problem", examples["problem"])  # orthosis-sizes.yaml's sizes
