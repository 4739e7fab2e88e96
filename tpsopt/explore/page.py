"""The explorer's page: Bokeh widgets and figures over an :class:`~tpsopt.explore.evaluation.Evaluation`.
The only module of tpsopt that knows Bokeh's models.

Every control change goes to a :class:`~tpsopt.explore.workers.Newest` (one evaluation at a time,
the newest request wins); its outcome comes back to the document on Bokeh's next tick (the only
thread-safe way to change a document). A failed evaluation shows its reason beside the control
and leaves the last valid views as they were.
"""

from __future__ import annotations

import html
import re
import threading
from functools import partial
from pathlib import Path

import numpy as np
from bokeh.layouts import column, row
from bokeh.models import (
    Button,
    ColumnDataSource,
    Div,
    FactorRange,
    LabelSet,
    NumericInput,
    PreText,
    Range1d,
    Select,
    Slider,
    TextAreaInput,
)
from bokeh.plotting import figure

from tpsopt.explore.controls import Choice, Control
from tpsopt.explore.evaluation import Evaluation, EvaluationError, Source, evaluate
from tpsopt.explore.workers import Newest, SolveJob
from tpsopt.names import JOINTS, theta_column

JOINT_COLORS = {"MCP": "#1f77b4", "PIP": "#ff7f0e", "DIP": "#2ca02c", "rof": "#444444"}
TENDON_COLORS = {"FDP": "#d62728", "FDS": "#9467bd"}
PASS_COLOR, FAIL_COLOR = "#2ca02c", "#d62728"


def css_name(key: str) -> str:
    """A control key as a CSS class fragment (``pulleys[0].at`` -> ``pulleys-0-at``)."""
    return re.sub(r"[^A-Za-z0-9_]+", "-", key).strip("-")


class Explorer:
    """One browser session's page. ``source`` is what the explorer was given; ``save(evaluation)``
    writes the shown design (and a problem's starts) and returns the files written."""

    def __init__(self, doc, source: Source, save):
        self.doc, self.source, self._save = doc, source, save
        self.controls = source.controls()
        self.values = {c.key: c.value for c in self.controls}
        self.last: Evaluation | None = None
        self._framed = False  # the finger's frame is fitted to the first design drawn, then kept
        self.job: SolveJob | None = None
        self._syncing = False
        self._build()
        self.newest = Newest(partial(evaluate, source), self._evaluated)
        doc.on_session_destroyed(self._closed)
        self.newest.submit(dict(self.values))

    # layout

    def _build(self) -> None:
        self.sliders, self.numbers, self.reasons = {}, {}, {}
        rows = [item for c in self.controls
                for item in (self._choice_row(c) if isinstance(c, Choice) else self._number_row(c))]
        self.general = Div(text="", name="reason:", styles={"color": FAIL_COLOR}, width=340, height=32,
                           css_classes=["tpsopt-reason-general"])
        self.status = Div(text="", name="status", width=340, height=20, css_classes=["tpsopt-status"])
        self.action = Div(text="", name="action", width=340, height=40, css_classes=["tpsopt-action"])  # save, solve
        buttons = [self._button("Save design", "save", self._save_clicked)]
        if self.source.problem is not None:
            buttons += [self._button("Solve from here", "solve", self._solve_clicked),
                        self._button("Cancel solve", "cancel", self._cancel_clicked, disabled=True)]
        if self.source.spec is not None:
            buttons.append(self._button(f"Check against {self.source.spec.name}", "check", self._check_clicked))
        self.report = PreText(text="", name="report", width=900, height=160, css_classes=["tpsopt-report"])
        title = Div(text=f"<h2>tpsopt explore: {html.escape(self.source.name)}</h2>"
                         f"<p>{html.escape(Path(self.source.path).name)}</p>", width=600)
        controls = column(*rows, width=360, height=820, styles={"overflow-y": "auto"})
        left = column(*buttons, self.action, self.status, self.general, controls, width=370)
        self._figures()
        right = column(row(self.finger, column(self.angles, self.margins)), row(self.force, self.numbers_box),
                       self.report)
        self.doc.add_root(column(title, row(left, right)))
        self.doc.title = f"tpsopt explore: {self.source.name}"

    def _number_row(self, c: Control):
        """A number's slider (over its span, titled with its key and unit), its box (to its whole
        range) and its reason."""
        slider = Slider(start=c.start, end=c.end, value=min(max(c.value, c.start), c.end), step=c.step,
                        title=f"{c.key} ({c.unit or '-'})", show_value=False, width=230, name=f"slider:{c.key}",
                        css_classes=[f"tpsopt-slider-{css_name(c.key)}"])
        number = NumericInput(value=c.value, mode="float", width=110, name=f"number:{c.key}",
                              css_classes=[f"tpsopt-number-{css_name(c.key)}"])
        slider.js_link("value", number, "value")
        slider.on_change("value", partial(self._slid, c.key))
        number.on_change("value", partial(self._typed, c.key))
        self.sliders[c.key], self.numbers[c.key] = slider, number
        return row(slider, number), self._reason(c.key)

    def _choice_row(self, c: Choice):
        select = Select(title=c.key, options=list(c.options), value=c.value, width=230, name=f"select:{c.key}",
                        css_classes=[f"tpsopt-select-{css_name(c.key)}"])
        select.on_change("value", partial(self._chosen, c.key))
        return select, self._reason(c.key)

    def _reason(self, key: str) -> Div:
        self.reasons[key] = Div(text="", width=340, height=16, name=f"reason:{key}", styles={"color": FAIL_COLOR},
                                css_classes=[f"tpsopt-reason-{css_name(key)}"])
        return self.reasons[key]

    def _button(self, label, name, handler, disabled=False) -> Button:
        b = Button(label=label, name=name, width=200, disabled=disabled, css_classes=[f"tpsopt-{name}"])
        b.on_click(handler)
        setattr(self, f"{name}_button", b)
        return b

    def _figures(self) -> None:
        # Few sources, fixed ranges: each source's change is one message to the browser, and a
        # range the browser fits itself is sent back to the server on every change.
        self.src = {"bones": ColumnDataSource({"xs": [], "ys": []}),
                    "lines": ColumnDataSource({"xs": [], "ys": [], "color": [], "width": [], "dash": []}),
                    "marks": ColumnDataSource({"x": [], "y": [], "text": [], "color": []}),
                    "object": ColumnDataSource({"x": [], "y": [], "radius": []})}
        f = figure(width=560, height=470, title="Finger at the loading tension", name="finger",
                   x_range=Range1d(-40, 60), y_range=Range1d(-70, 15),
                   tools="pan,wheel_zoom,reset,save", css_classes=["tpsopt-finger"], x_axis_label="x (mm)",
                   y_axis_label="y (mm)")
        f.circle("x", "y", radius="radius", source=self.src["object"], fill_color="#17becf", fill_alpha=0.25,
                 line_color="#1f77b4")
        f.patches("xs", "ys", source=self.src["bones"], fill_color="#e0e0e0", line_color="#8c8c8c")
        f.multi_line("xs", "ys", source=self.src["lines"], line_color="color", line_width="width",
                     line_dash="dash", name="lines")
        f.scatter("x", "y", source=self.src["marks"], size=5, color="color")
        f.add_layout(LabelSet(x="x", y="y", text="text", source=self.src["marks"], text_font_size="9pt",
                              text_color="color", x_offset=3, y_offset=3))
        self.finger = f
        self.src["curve"] = ColumnDataSource({"tension": [], "stroke": [], **{j: [] for j in JOINT_COLORS}})
        self.src["locks"] = ColumnDataSource({"tension": [], "theta": [], "text": []})
        tension = self.source.design.loading.tension_N
        a = figure(width=520, height=250, title="Joint angles against tension (locks marked)", name="angles",
                   x_range=Range1d(0, tension), y_range=Range1d(-10, sum(self.source.design.finger.limits_deg) + 10),
                   x_axis_label="tension (N)", y_axis_label="angle (deg)", tools="pan,wheel_zoom,reset,save")
        for j, color in JOINT_COLORS.items():
            a.line("tension", j, source=self.src["curve"], color=color, legend_label=j if j != "rof" else "ROF")
        a.scatter("tension", "theta", source=self.src["locks"], size=9, marker="x", color="black")
        a.add_layout(LabelSet(x="tension", y="theta", text="text", source=self.src["locks"], text_font_size="8pt",
                              x_offset=4, y_offset=4))
        a.legend.location = "top_left"
        a.legend.label_text_font_size = "8pt"
        self.angles = a
        self.src["margins"] = ColumnDataSource({"name": [], "share": [], "color": [], "text": []})
        judged = self.source.problem is not None or self.source.spec is not None
        m = figure(width=520, height=200, y_range=FactorRange(factors=[]), x_range=Range1d(-1, 1), name="margins",
                   title="Margins, as a share of each limit (green: met)" if judged else
                   "Margins: none (a design is judged against --spec SPEC.yaml)", tools="save")
        m.hbar(y="name", right="share", height=0.6, color="color", source=self.src["margins"])
        m.add_layout(LabelSet(x=0, y="name", text="text", source=self.src["margins"], text_font_size="8pt",
                              x_offset=4, y_offset=-6))
        self.margins = m
        s = figure(width=400, height=260, title="Force against stroke", name="force", x_axis_label="stroke (mm)",
                   x_range=Range1d(0, 1), y_range=Range1d(0, 1.05 * tension), y_axis_label="tension (N)",
                   tools="pan,wheel_zoom,reset,save")
        s.line("stroke", "tension", source=self.src["curve"], color="#d62728", line_width=2)
        self.force = s
        # The headline is the finger's title and the numbers (tab-separated, to copy) a text box: a
        # Div that changes costs the browser a layout pass of the whole page, these a redraw of their own.
        self.headline = f.title
        self.headline.update(text="evaluating...", name="rof", text_font_size="10pt")
        self.numbers_box = TextAreaInput(value="", name="numbers", width=620, height=300, title="Numbers (to copy)",
                                         css_classes=["tpsopt-numbers"], styles={"font-family": "monospace"})

    # control changes

    def _slid(self, key, attr, old, new) -> None:
        """A slider moved (its box follows in the browser, ``js_link``: no round trip)."""
        if self._syncing:
            return
        self._submit(key, float(new))

    def _typed(self, key, attr, old, new) -> None:
        """A value typed in a box (or the box following its slider: then nothing is new). The
        slider follows where the value lies in its span; a value past it stays in the box alone."""
        if self._syncing or new is None or new == self.values.get(key):
            return
        slider = self.sliders[key]
        if slider.start <= new <= slider.end:
            self._syncing = True
            try:
                slider.value = float(new)
            finally:
                self._syncing = False
        self._submit(key, float(new))

    def _chosen(self, key, attr, old, new) -> None:
        self._submit(key, new)

    def _submit(self, key, value) -> None:
        self.values[key] = value
        self.newest.submit(dict(self.values))

    def set_values(self, values: dict) -> None:
        """Move the controls to ``values`` (by key) and evaluate them once."""
        self._syncing = True
        try:
            for key, value in values.items():
                self.values[key] = float(value)
                self.numbers[key].value = float(value)
                s = self.sliders[key]
                s.value = min(max(float(value), s.start), s.end)
        finally:
            self._syncing = False
        self.newest.submit(dict(self.values))

    # outcomes (on the document's thread)

    def _evaluated(self, values, outcome) -> None:
        self.doc.add_next_tick_callback(partial(self._show, values, outcome))

    def _show(self, values, outcome) -> None:
        for reason in (*self.reasons.values(), self.general):
            reason.text = ""
        if isinstance(outcome, EvaluationError):
            where = self.reasons.get(outcome.key, self.general)
            where.text = html.escape(str(outcome))
            self.status.text = "not shown: the last valid design stays"
            return
        if isinstance(outcome, Exception):
            self.general.text = html.escape(f"evaluation failed: {type(outcome).__name__}: {outcome}")
            return
        self.last = outcome
        self.doc.hold("combine")  # every change of the views in one message to the browser
        try:
            self._draw(outcome)
        finally:
            self.doc.unhold()
        self.status.text = ""

    def _draw(self, e: Evaluation) -> None:
        """Every view of ``e``; the headline last, so that it shows once the rest has been sent."""
        sh = e.shapes
        if not self._framed:
            _frame(self.finger, np.vstack(sh["bones"]))
            self._framed = True
        self.src["bones"].data = _lines(sh["bones"])
        self.src["lines"].data = finger_lines(sh)
        self.src["marks"].data = finger_marks(sh)
        grasped = sh.get("object")
        self.src["object"].data = ({"x": [grasped["at"][0]], "y": [grasped["at"][1]],
                                    "radius": [grasped["diameter_mm"] / 2]}
                                   if grasped and grasped["kind"] == "cylinder" else {"x": [], "y": [], "radius": []})
        self._draw_curves(e)
        self._draw_margins(e)
        objective = (f"; {e.objective[0]} {e.objective[1]:.6f} {e.objective[2]}"  # the ROF is shown already
                     if e.objective and e.objective[0] != "rof" else "")
        failing = [m.name for m in e.margins if not m.passed]
        verdict = f"; violates {', '.join(failing)}" if failing else ("; meets every requirement" if e.margins else "")
        count = f"{self.newest.evaluated} evaluations of {self.newest.submitted} changes (newest wins)"
        self.numbers_box.value = "\n".join([count, "name\tvalue\tunit", *(f"{n}\t{v!r}\t{u}" for n, v, u in e.numbers)])
        self.headline.text = f"ROF {e.rof_deg:.6f} deg at {e.design.loading.tension_N:g} N{objective}{verdict}"

    def _draw_curves(self, e: Evaluation) -> None:
        r = e.result
        stroke = r.column("stroke_mm") if "stroke_mm" in r.output_names else np.full(len(r.tensions_N), np.nan)
        self.src["curve"].data = {"tension": r.tensions_N.tolist(), "stroke": stroke.tolist(),
                                  **{j: r.column(theta_column(j)).tolist() for j in JOINTS},
                                  "rof": r.column("rof_deg").tolist()}
        locks = r.summary.get("lock_tension_N", {})
        self.src["locks"].data = {"tension": list(locks.values()),
                                  "theta": [e.design.finger.limits_deg[JOINTS.index(j)] for j in locks],
                                  "text": [f"{j} locks {t:.2f} N" for j, t in locks.items()]}
        _widen(self.angles.x_range, e.design.loading.tension_N)
        if np.isfinite(stroke).any():
            _widen(self.force.x_range, 1.05 * np.nanmax(stroke))
            _widen(self.force.y_range, 1.05 * e.design.loading.tension_N)

    def _draw_margins(self, e: Evaluation) -> None:
        names = [m.name for m in e.margins]
        share = [max(-1.0, min(1.0, m.margin / max(abs(m.limit), 1e-9))) for m in e.margins]
        text = [f"{m.value:.4g} {m.unit} vs {'at most' if m.upper else 'at least'} {m.limit:g}" for m in e.margins]
        if list(self.margins.y_range.factors) != names:
            self.margins.y_range.factors = names
        self.src["margins"].data = {"name": names, "share": share, "text": text,
                                    "color": [PASS_COLOR if m.passed else FAIL_COLOR for m in e.margins]}

    # actions

    def _save_clicked(self) -> None:
        if self.last is None:
            self.action.text = "nothing to save yet: no valid design has been shown"
            return
        try:
            written = self._save(self.last)
        except OSError as exc:
            self.action.text = html.escape(f"save failed: {exc}")
            return
        self.action.text = "saved " + ", ".join(html.escape(Path(p).name) for p in written)

    def _solve_clicked(self) -> None:
        if self.job is not None and self.job.running:
            return
        self.solve_button.disabled, self.cancel_button.disabled = True, False
        self.action.text = "solve: starting (the problem's IPOPT multi-start, from here first)"
        self.job = SolveJob(self.source, dict(self.values), self._solve_message)

    def _cancel_clicked(self) -> None:
        if self.job is not None:
            self.job.cancel()

    def _solve_message(self, message) -> None:
        self.doc.add_next_tick_callback(partial(self._solve_shown, message))

    def _solve_shown(self, message) -> None:
        kind = message[0]
        if kind == "progress":
            _, i, n, verified = message
            self.action.text = f"solve: start {i} of {n} done, {verified} verified"
            return
        self.solve_button.disabled, self.cancel_button.disabled = False, True
        if kind == "done":
            r = message[1]
            self.action.text = (f"solved: objective {r['objective']:.6f} ({r['label']}, IPOPT {r['status']}, "
                                f"{r['iterations']} iterations, {r['seconds']:.1f} s); the controls moved there")
            self.set_values(r["values"])
        elif kind == "cancelled":
            self.action.text = "solve cancelled"
        else:
            self.action.text = html.escape(f"solve failed: {message[1]}")

    def _check_clicked(self) -> None:
        if self.last is None:
            return
        self.report.text = f"checking {self.last.design.name} against {self.source.spec.name}..."
        threading.Thread(target=self._check, args=(self.last.design,), daemon=True).start()

    def _check(self, design) -> None:
        """``check`` with its suggestions, off the document's thread (it loads the design again)."""
        from tpsopt.output.text import format_check
        from tpsopt.specs.check import check

        try:
            text = format_check(check(self.source.spec, design))
        except (RuntimeError, ValueError) as exc:
            text = f"check failed: {exc}"
        self.doc.add_next_tick_callback(partial(setattr, self.report, "text", text))

    def _closed(self, session_context) -> None:
        self.newest.stop()
        if self.job is not None and self.job.running:
            self.job.cancel()


def _lines(items) -> dict:
    return {"xs": [p[:, 0].tolist() for p in items], "ys": [p[:, 1].tolist() for p in items]}


def finger_lines(sh: dict) -> dict:
    """Every line of the finger's drawing in one source: flexures, pulleys (post and bar),
    insertions, tendons and the bowstring segments (joint centre to the spanning chord)."""
    items = [(f, "black", 3, "solid") for f in sh["flexures"]]
    for p in sh["pulleys"]:
        middle = (p["q"] + p["s"]) / 2
        dash = "dashed" if p["flexible"] else "solid"
        items += [(np.array([p["base"], middle]), "#8c564b", 1.5, dash),
                  (np.array([p["q"], p["s"]]), "#8c564b", 4, dash)]
    items += [(ins[:2], "black", 4, "solid") for ins in sh["insertions"]]
    items += [(path, TENDON_COLORS.get(t, "black"), 2, "solid") for t, path in sh["tendons"].items()]
    items += [(np.array([z, foot]), "#9467bd", 1, "dashed") for _, _, z, foot, _ in sh["bowstrings"]]
    return {**_lines([i[0] for i in items]), "color": [i[1] for i in items], "width": [i[2] for i in items],
            "dash": [i[3] for i in items]}


def finger_marks(sh: dict) -> dict:
    """The drawing's points and names: joints, pulley names, and each joint's bowstringing (mm)."""
    marks = [(z, "", "black") for z in sh["joints"]]
    marks += [((p["q"] + p["s"]) / 2, p["name"], "#8c564b") for p in sh["pulleys"]]
    marks += [((z + foot) / 2, f"{joint} Bw {b:.2f} mm", "#9467bd") for joint, _, z, foot, b in sh["bowstrings"]]
    return {"x": [float(p[0]) for p, _, _ in marks], "y": [float(p[1]) for p, _, _ in marks],
            "text": [t for _, t, _ in marks], "color": [c for _, _, c in marks]}


def _frame(fig, points, margin_mm: float = 12.0, aspect: float = 500 / 420) -> None:
    """Fit the figure's fixed ranges around ``points`` (mm), with the same scale on both axes
    (the frame's width over height is about ``aspect``)."""
    (x0, y0), (x1, y1) = points.min(axis=0) - margin_mm, points.max(axis=0) + margin_mm
    width, height = max(x1 - x0, aspect * (y1 - y0)), max(y1 - y0, (x1 - x0) / aspect)
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    fig.x_range.start, fig.x_range.end = cx - width / 2, cx + width / 2
    fig.y_range.start, fig.y_range.end = cy - height / 2, cy + height / 2


def _widen(axis_range, end: float) -> None:
    """A fixed range from 0 that grows (never shrinks) to ``end``: changed only when it must."""
    if end > axis_range.end:
        axis_range.end = end
