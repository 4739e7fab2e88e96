"""``tpsopt explore`` in a real browser: headless Chromium from the system's packages (Debian's
``chromium``), driven by Playwright with that browser as its executable (no downloaded browser).
Skipped, with the reason, where either is missing; ``.ci/run`` installs the browser.

References: ``simulate`` of the same design (the ROF shown, to 1e-6 deg) and the shipped solve's
golden objective (``tests/data/golden/solve.json``, to 0.005 deg). Every wait is for a condition
on the page (a text, a value), never a fixed time.
"""

from __future__ import annotations

import json
import os
import re
import signal
from pathlib import Path

import pytest

from tests.conftest import PROBLEMS
from tests.explorer import CHROMIUM, FLAGS, ExplorerProcess
from tpsopt.design.problem import load_problem
from tpsopt.design.schema import load_design
from tpsopt.optimize.space import DesignSpace
from tpsopt.solvers.simulation import simulate

playwright = pytest.importorskip("playwright.sync_api", reason="Playwright for Python is not installed")
pytestmark = [pytest.mark.slow,
              pytest.mark.skipif(CHROMIUM is None, reason="no Chromium found (Debian: apt-get install chromium)")]

ORTHOSIS = PROBLEMS / "orthosis.yaml"
GOLDEN = Path(__file__).parent / "data" / "golden" / "solve.json"
WAIT_MS = 120_000
MODEL = "name => window.Bokeh && Bokeh.documents.length ? Bokeh.documents[0].get_model_by_name(name) : null"


@pytest.fixture(scope="module")
def explorer(tmp_path_factory):
    out = tmp_path_factory.mktemp("explore")
    proc = ExplorerProcess(ORTHOSIS, "--out", out)
    proc.out = out
    yield proc
    status, stderr = proc.stop(signal.SIGTERM)
    assert status == 143, stderr


@pytest.fixture(scope="module")
def browser():
    with playwright.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        yield b
        b.close()


class Page:
    """One browser tab on the explorer, with every request that is not to the server counted and blocked."""

    def __init__(self, browser, url: str):
        self.url = url.rstrip("/")
        self.foreign: list[str] = []
        self.page = browser.new_page(viewport={"width": 1500, "height": 1100})
        self.page.route("**/*", self._route)
        self.page.goto(url)
        self.wait_text("rof", "ROF ")

    def _route(self, route):
        if route.request.url.startswith(self.url + "/"):
            route.continue_()
        else:
            self.foreign.append(route.request.url)
            route.abort()

    def text(self, name: str) -> str:
        return self.page.evaluate(f"({MODEL})({name!r}).text")

    def value(self, name: str):
        return self.page.evaluate(f"({MODEL})({name!r}).value")

    def wait_text(self, name: str, part: str) -> str:
        self.page.wait_for_function(f"([n, p]) => {{ const m = ({MODEL})(n); return m && m.text.includes(p) }}",
                                    arg=[name, part], timeout=WAIT_MS)
        return self.text(name)

    def rof(self) -> float:
        return float(re.search(r"ROF (\S+) deg", self.text("rof")).group(1))

    def drawn_xs(self) -> list:
        return self.page.evaluate(f"({MODEL})('lines').data_source.data.xs.map(a => Array.from(a))")

    def type_into(self, key: str, text: str) -> None:
        box = self.page.locator(f".tpsopt-number-{_css(key)} input")
        box.fill(text)
        box.press("Enter")

    def close(self):
        self.page.close()


def _css(key: str) -> str:
    from tpsopt.explore.page import css_name

    return css_name(key)


def _rof_text(values: dict) -> str:
    """The headline's ROF for these free values, from ``simulate`` of the design they make."""
    design = DesignSpace(load_problem(ORTHOSIS)).design(values)
    return f"ROF {simulate(design).rof_at(8.0):.6f} deg"


@pytest.fixture
def page(browser, explorer):
    p = Page(browser, explorer.url)
    yield p
    p.close()


def test_the_page_loads_with_no_request_leaving_the_machine(page):
    assert page.foreign == []
    assert page.text("rof").startswith("ROF ")
    assert "bowstringing_mm_max" in page.text("rof")  # the start (C-C-C) bowstrings past 9 mm


def test_dragging_the_a2_slider_redraws_and_shows_simulates_rof(page):
    before_xs = page.drawn_xs()
    finger = page.page.locator(".tpsopt-finger")
    before_png = finger.screenshot()
    handle = page.page.locator(".tpsopt-slider-pulleys-0-at .noUi-handle")
    box = handle.bounding_box()
    page.page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    page.page.mouse.down()
    for dx in range(5, 61, 5):  # a real drag: many changes on the way
        page.page.mouse.move(box["x"] + box["width"] / 2 - dx, box["y"] + box["height"] / 2)
    page.page.mouse.up()
    at = page.value("slider:pulleys[0].at")
    assert at < 21.0 - 1.0  # moved proximally
    expected = _rof_text({"pulleys[0].at": at})
    page.wait_text("rof", expected)
    assert page.value("number:pulleys[0].at") == pytest.approx(at, abs=1e-12)
    assert page.drawn_xs() != before_xs
    assert finger.screenshot() != before_png
    reference = simulate(DesignSpace(load_problem(ORTHOSIS)).design({"pulleys[0].at": at})).rof_at(8.0)
    assert page.rof() == pytest.approx(reference, abs=1e-6)


def test_an_invalid_value_shows_its_reason_and_the_views_keep_the_last_valid_design(page):
    page.type_into("pulleys[0].at", "14.0")
    page.wait_text("rof", _rof_text({"pulleys[0].at": 14.0}))
    shown, xs = page.text("rof"), page.drawn_xs()
    page.type_into("pulleys[0].at", "45")
    reason = page.wait_text("reason:pulleys[0].at", "must be from")
    assert reason == "pulleys[0].at: must be from 2.5 to 39.5 mm; got 45"
    page.wait_text("status", "the last valid design stays")
    assert page.text("rof") == shown and page.drawn_xs() == xs


def test_save_writes_a_file_that_simulates_to_the_shown_numbers(page, explorer):
    page.type_into("pulleys[1].at", "9.5")
    page.wait_text("rof", _rof_text({"pulleys[1].at": 9.5}))
    page.page.locator(".tpsopt-save button").click()
    page.wait_text("action", "saved orthosis-explored.yaml, orthosis-starts.yaml")
    saved = simulate(load_design(explorer.out / "orthosis-explored.yaml"))
    assert saved.rof_at(8.0) == pytest.approx(page.rof(), abs=1e-6)
    numbers = dict(line.split("\t")[:2] for line in page.value("numbers").splitlines()[2:])
    assert float(numbers["bowstringing_PIP_mm"]) == pytest.approx(saved.summary["bowstringing_by_joint_mm"]["PIP"],
                                                                  abs=1e-9)
    assert load_problem(explorer.out / "orthosis-starts.yaml").starts["values"][0]["pulleys[1].at"] == 9.5


def test_500_fast_slider_changes_keep_memory_bounded_and_end_on_the_last(page, explorer):
    page.type_into("pulleys[0].at", "20.0")
    page.wait_text("rof", _rof_text({"pulleys[0].at": 20.0}))
    before = explorer.rss_kB()
    last = page.page.evaluate(f"""() => {{
        const s = ({MODEL})('slider:pulleys[0].at');
        let v = 0;
        for (let k = 0; k < 500; k++) {{ v = 3 + 0.07 * k; s.value = v; }}
        return v;
    }}""")
    page.wait_text("rof", _rof_text({"pulleys[0].at": last}))
    evaluated, changes = map(int, re.search(r"(\d+) evaluations of (\d+) changes", page.value("numbers")).groups())
    assert evaluated < changes  # coalesced: the newest wins
    assert page.value("number:pulleys[0].at") == pytest.approx(last, abs=1e-12)
    assert explorer.rss_kB() - before < 50_000  # kB: no queue of 500 evaluations or their views


def test_solve_from_here_reaches_the_objective_of_solve(page):
    golden = json.loads(GOLDEN.read_text())["orthosis.yaml"]["objective"]
    page.page.locator(".tpsopt-solve button").click()
    page.wait_text("action", "solve: st")
    status = page.wait_text("action", "solved: objective")
    objective = float(re.search(r"objective (\S+)", status).group(1))
    assert objective == pytest.approx(golden, abs=0.005)
    page.wait_text("rof", "meets every requirement")
    assert page.rof() == pytest.approx(objective, abs=1e-6)  # the objective is the ROF


def test_a_solve_can_be_cancelled(page):
    page.page.locator(".tpsopt-solve button").click()
    page.wait_text("action", "solve: st")
    page.page.locator(".tpsopt-cancel button").click()
    page.wait_text("action", "solve cancelled")
    assert not page.page.locator(".tpsopt-solve button").is_disabled()


def test_screenshot_of_the_explorer_on_the_orthosis_problem(page, tmp_path):
    """The README's screenshot, at the shipped solve's optimum (every requirement met):
    ``TPSOPT_SCREENSHOT_DIR=results/orthosis/explore`` keeps it there."""
    optimum = json.loads(GOLDEN.read_text())["orthosis.yaml"]["design"]
    keys = {"A2.at_mm": "pulleys[0].at", "A4.at_mm": "pulleys[1].at", "FDP.insertion.at_mm": "tendons.FDP.insertion.at"}
    values = {keys[k]: v for k, v in optimum.items()}
    for key, value in values.items():
        page.type_into(key, repr(value))
    page.wait_text("rof", _rof_text(values))
    assert "meets every requirement" in page.text("rof")
    shot = page.page.screenshot(path=tmp_path / "explorer.png", full_page=True)
    assert shot[:8] == b"\x89PNG\r\n\x1a\n" and len(shot) > 50_000
    if os.environ.get("TPSOPT_SCREENSHOT_DIR"):
        folder = Path(os.environ["TPSOPT_SCREENSHOT_DIR"])
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "explorer.png").write_bytes(shot)


def test_a_design_checked_against_a_spec_shows_checks_report(browser, tmp_path):
    """A design file with ``--spec``: the margins are the spec's, and "Check against" prints what
    ``check`` prints for that design (the reference), suggestions included."""
    from tpsopt.design.spec import load_spec
    from tpsopt.output.text import format_check
    from tpsopt.specs.check import check

    design, spec = PROBLEMS / "paper" / "table2" / "row04.yaml", PROBLEMS / "specs" / "orthosis-grasp.yaml"
    proc = ExplorerProcess(design, "--spec", spec, "--out", tmp_path / "out")
    try:
        page = Page(browser, proc.url)
        expected = format_check(check(load_spec(spec), load_design(design)))
        page.page.locator(".tpsopt-check button").click()
        assert page.wait_text("report", expected.splitlines()[0]) == expected
        assert page.foreign == []
        page.close()
    finally:
        assert proc.stop(signal.SIGINT)[0] == 130
