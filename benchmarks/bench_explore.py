"""The explorer's latency in a real browser: from a slider change to the redrawn views
(python benchmarks/bench_explore.py [CHANGES]).

``tpsopt explore`` of Table 2 row 3 (CD~-CD~-C, 200 steps) and of the orthosis problem, each in its
own server process, driven by headless Chromium (Debian's ``chromium``) through Playwright. Each
change sets the A2 slider's value in the page (as a drag does), and the time is taken in the page
(``performance.now``) from the change until the frame in which the headline shows the new
design's ROF has been painted (a ``requestAnimationFrame`` callback, then a task after its
paint): the server's evaluation (the loading, the margins, the drawing's coordinates), the round
trip over the WebSocket and BokehJS's redraw. The values alternate across the slider so that
every change makes a new design. The issue's aim: median under 100 ms, 95th percentile under
250 ms for CD~-CD~-C on this 2-core machine.
"""

from __future__ import annotations

import signal
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.explorer import CHROMIUM, FLAGS, ExplorerProcess  # noqa: E402

ONE_CHANGE = """async ([name, value]) => {
    const doc = Bokeh.documents[0];
    const slider = doc.get_model_by_name(name), headline = doc.get_model_by_name("rof");
    const before = headline.text, t0 = performance.now();
    slider.value = value;
    const shown = await new Promise(done => { const id = setInterval(() => {
        if (headline.text !== before) { clearInterval(id); done(true); }
        else if (performance.now() - t0 > 30000) { clearInterval(id); done(false); } }, 1); });
    if (!shown) throw new Error(`no new view within 30 s of ${name} = ${value}: ` +
                                doc.get_model_by_name("reason:" + name.slice(7)).text);
    await new Promise(done => requestAnimationFrame(() => setTimeout(done, 0)));  // after the next paint
    return performance.now() - t0;
}"""


def latencies(browser, file: Path, slider: str, low: float, high: float, changes: int) -> list[float]:
    with tempfile.TemporaryDirectory() as out:
        proc = ExplorerProcess(file, "--out", out)
        try:
            page = browser.new_page(viewport={"width": 1500, "height": 1100})
            page.goto(proc.url)
            page.wait_for_function("() => window.Bokeh && Bokeh.documents.length && "
                                   "Bokeh.documents[0].get_model_by_name('rof').text.includes('ROF')", timeout=120_000)
            times = []
            for k in range(changes + 5):  # the first five warm up
                value = low + (high - low) * ((k * 0.37) % 1.0)
                ms = page.evaluate(ONE_CHANGE, [slider, value])
                if k >= 5:
                    times.append(ms)
            page.close()
        finally:
            proc.stop(signal.SIGTERM)
    return times


def main() -> None:
    from playwright.sync_api import sync_playwright

    changes = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    if CHROMIUM is None:
        sys.exit("no Chromium found (Debian: apt-get install chromium)")
    cases = [("Table 2 row 3, CD~-CD~-C (design file)", ROOT / "problems/paper/table2/row03.yaml", "slider:A2.at_mm",
              5.0, 30.0),
             ("orthosis (problem file, with its margin)", ROOT / "problems/orthosis.yaml", "slider:pulleys[0].at",
              6.0, 36.0)]
    print(f"{changes} slider changes each, timed in the page from the change to the redrawn frame\n")
    print("| explorer on | median (ms) | 95th percentile (ms) | max (ms) |")
    print("|---|---|---|---|")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        for label, file, slider, low, high in cases:
            t = sorted(latencies(browser, file, slider, low, high, changes))
            p95 = t[min(len(t) - 1, int(0.95 * len(t)))]
            print(f"| {label} | {statistics.median(t):.1f} | {p95:.1f} | {t[-1]:.1f} |")
        browser.close()


if __name__ == "__main__":
    main()
