"""Every figure the commands write, read as an engineer reads it: no two pieces of text overlap,
every artist with a label appears in a legend, and every axis with numbers names its quantity
with a unit. Each command runs as a user runs it; the figures are checked as they are saved
(``tpsopt.output.plots.save``), with matplotlib's own text extents.
"""

from __future__ import annotations

import os
import re

import matplotlib
import pytest

from tests.conftest import PROBLEMS
from tpsopt.cli import main
from tpsopt.output import plots

matplotlib.use("Agg")
OVERLAP_PX2 = 4.0  # text boxes may touch; an overlap of more than 2 x 2 pixels is a collision
UNIT = re.compile(r"\((deg|mm|N|MPa|N mm|N mm/deg|-|%)\)")


def _texts(fig, renderer):
    """The texts a reader sees: every visible, non-empty text, tick labels only for ticks inside
    the axes' view (matplotlib keeps labels for ticks it does not draw)."""
    from matplotlib.text import Text

    ticks, drawn = set(), set()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            low, high = sorted(axis.get_view_interval())
            for tick in [*axis.get_major_ticks(), *axis.get_minor_ticks()]:
                labels = {id(tick.label1), id(tick.label2)}
                ticks |= labels
                if low - 1e-9 * abs(high - low) <= tick.get_loc() <= high + 1e-9 * abs(high - low):
                    drawn |= labels
    out = []
    for t in fig.findobj(Text):
        if id(t) in ticks and id(t) not in drawn:
            continue
        if not t.get_visible() or not t.get_text().strip() or (t.axes is not None and not t.axes.get_visible()):
            continue
        box = t.get_window_extent(renderer)
        if box.width > 0 and box.height > 0:
            out.append((t, box))
    return out


def figure_problems(fig) -> list[str]:
    """What makes a figure hard to read: colliding text, labelled artists missing from every
    legend, axes whose numbers have no quantity and unit."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    problems = []
    texts = _texts(fig, renderer)
    for i, (a, box_a) in enumerate(texts):
        for b, box_b in texts[i + 1:]:
            x = min(box_a.x1, box_b.x1) - max(box_a.x0, box_b.x0)
            y = min(box_a.y1, box_b.y1) - max(box_a.y0, box_b.y0)
            if x > 0 and y > 0 and x * y > OVERLAP_PX2:
                problems.append(f"text {a.get_text()!r} overlaps {b.get_text()!r}")
    legends = [lg for lg in [*fig.legends, *(ax.get_legend() for ax in fig.axes)] if lg is not None]
    in_legend = {t.get_text() for lg in legends for t in lg.get_texts()}
    for ax in fig.axes:
        for label in ax.get_legend_handles_labels()[1]:
            if label not in in_legend:
                problems.append(f"{label!r} is in no legend")
    for ax in fig.axes:
        if not ax.get_visible() or not ax.axison:
            continue
        for axis, name in ((ax.xaxis, "x"), (ax.yaxis, "y")):
            shown = [t for t in axis.get_ticklabels() if t.get_visible() and t.get_text()]
            label = axis.get_label().get_text()
            partners = ax.get_shared_x_axes() if name == "x" else ax.get_shared_y_axes()
            named = [p for p in partners.get_siblings(ax)
                     if UNIT.search((p.xaxis if name == "x" else p.yaxis).get_label().get_text())]
            if shown and not UNIT.search(label) and not named:
                problems.append(f"{name} axis {label!r} of {ax.get_title()!r} has no unit")
    return problems


@pytest.fixture
def saved(monkeypatch):
    """The figures saved while a test runs: ``[(path, problems)]``, checked before saving."""
    found = []
    original = plots.save

    def checked(ax_or_fig, path, **kw):
        fig = ax_or_fig.figure if hasattr(ax_or_fig, "figure") and not hasattr(ax_or_fig, "savefig") else ax_or_fig
        found.append((str(path), figure_problems(fig)))
        original(ax_or_fig, path, **kw)

    monkeypatch.setattr(plots, "save", checked)
    monkeypatch.setattr(os, "cpu_count", lambda: 1)  # reproduce draws in this process, so it is checked too
    return found


def _assert_readable(saved, expected):
    assert len(saved) >= expected, [p for p, _ in saved]
    bad = {path: problems for path, problems in saved if problems}
    assert not bad, "\n".join(f"{p}: {q}" for p, q in bad.items())


ROW4 = PROBLEMS / "paper" / "table2" / "row04.yaml"


def test_simulate_and_draw_figures(tmp_path, saved):
    assert main(["simulate", str(ROW4), "--at", "2", "5", "--out", str(tmp_path / "s")]) == 0
    assert main(["simulate", str(PROBLEMS / "paper" / "combined" / "CD~=CD~=C-both.yaml"), "--out",
                 str(tmp_path / "b")]) == 0
    assert main(["draw", str(ROW4), "--tension", "2", "4", "8", "--out", str(tmp_path / "d.png")]) == 0
    _assert_readable(saved, 5)


@pytest.mark.slow
def test_solve_and_pareto_figures(tmp_path, saved):
    assert main(["solve", str(PROBLEMS / "orthosis.yaml"), "--out", str(tmp_path / "o")]) == 0
    assert main(["solve", str(PROBLEMS / "robust-orthosis.yaml"), "--out", str(tmp_path / "r")]) == 0
    assert main(["pareto", str(PROBLEMS / "pareto" / "orthosis-front.yaml"), "--out", str(tmp_path / "f")]) == 0
    _assert_readable(saved, 6)


@pytest.mark.slow
def test_paper_figures(tmp_path, saved):
    assert main(["reproduce", "--out", str(tmp_path / "paper")]) == 0
    _assert_readable(saved, 7)


@pytest.mark.slow
def test_fem_and_export_figures(tmp_path, saved):
    assert main(["fem", str(PROBLEMS / "validation" / "prototype-fdp.yaml"), "--elements", "6", "--steps", "20",
                 "--thickness-band", "2.0:2.2", "--out", str(tmp_path / "fem")]) == 0
    assert main(["export", str(ROW4), "--mjcf", str(tmp_path / "m.xml"), "--png", str(tmp_path / "m.png")]) == 0
    _assert_readable(saved, 2)


@pytest.mark.slow
def test_sweep_figures(tmp_path, saved):
    for name in ("orthosis-positions", "patient-population"):
        assert main(["sweep", str(PROBLEMS / "sweeps" / f"{name}.yaml"), "--samples", "64", "--workers", "1",
                     "--out", str(tmp_path / name)]) == 0
    _assert_readable(saved, 3)


def test_a_drawing_in_a_users_subplot_keeps_its_key_and_values_inside():
    """``draw_finger(ax=...)`` in a subplot: its legend and its values' text lie inside that axes."""
    import matplotlib.pyplot as plt

    import tpsopt

    result = tpsopt.simulate(tpsopt.load_design(PROBLEMS / "paper" / "table2" / "row04.yaml"), at=[5.0])
    fig, (ax, other) = plt.subplots(1, 2, figsize=(10, 4))
    tpsopt.draw_finger(result, [5.0, 8.0], ax=ax)
    fig.canvas.draw()
    renderer, box = fig.canvas.get_renderer(), ax.get_window_extent()
    pieces = [ax.get_legend(), *[t for t in ax.texts if t.get_text().startswith("joint angles")]]
    assert len(pieces) == 2
    for piece in pieces:
        extent = piece.get_window_extent(renderer)
        assert box.x0 - 1 <= extent.x0 and extent.x1 <= box.x1 + 1 and box.y0 - 1 <= extent.y0, piece
    plt.close(fig)


def test_an_unverified_pareto_point_is_drawn_at_its_loadings_values_never_the_programs():
    import pandas as pd

    table = pd.DataFrame({"bound_bowstringing_mm_max": [8.0, 9.0], "verified": [True, False],
                          "non_dominated": [True, False], "program_objective": [230.0, 203.0],
                          "verified_bowstringing_mm": [8.0, 9.4], "verified_rof_deg": [230.0, 161.2]})
    ax = plots.plot_front(table, "verified_bowstringing_mm", "verified_rof_deg")
    crosses = [line for line in ax.get_lines() if line.get_marker() == "x"]
    assert len(crosses) == 1 and list(crosses[0].get_ydata()) == [161.2] and list(crosses[0].get_xdata()) == [9.4]
    assert all(203.0 not in list(line.get_ydata()) for line in ax.get_lines())
