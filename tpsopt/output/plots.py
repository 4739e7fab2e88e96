"""Plots of loading curves and finger drawings. matplotlib and pandas only.

Every function takes its data and an optional ``ax``, draws, and returns the Axes.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
matplotlib.rcParams["svg.hashsalt"] = "tpsopt"  # the same figure gives the same SVG file
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

LOCK_MARKERS = {"MCP": "p", "PIP": "*", "DIP": "D"}
JOINT_NAMES = tuple(LOCK_MARKERS)


def _axes(ax):
    if ax is None:
        _, ax = plt.subplots(figsize=(4.5, 3.4), layout="constrained")
    return ax


def plot_curve(curve: pd.DataFrame, y: str = "rof_deg", ax=None, label=None, mark_locks=True, **style):
    """A quantity against the more loaded tendon's tension, with joint-lock points marked.

    Parameters
    ----------
    curve : DataFrame
        A loading curve (``tpsopt.simulate(...).curve``): ``tension_N``, ``event`` and ``y``.
    y : str
        Column to plot, e.g. ``rof_deg``, ``bowstringing_PIP_mm``, ``stress_A4_MPa``.
    """
    ax = _axes(ax)
    rows = curve[curve["event"] != "at"]
    (line,) = ax.plot(rows["tension_N"], rows[y], label=label, **style)
    if mark_locks:
        for joint, marker in LOCK_MARKERS.items():
            locks = rows[rows["event"] == f"lock {joint}"]
            if len(locks):
                ax.plot(locks["tension_N"], locks[y], marker, color=line.get_color(), mfc="none", ms=7)
    ax.set_xlabel("tendon tension (N)")
    ax.set_ylabel(_label(y))
    ax.grid(True, alpha=0.3)
    return ax


def plot_band(curves: list, y: str = "rof_deg", ax=None, label=None, **style):
    """The range of a quantity over several loading curves (stiffness scenarios), shaded, on the
    first curve's tensions.

    Parameters
    ----------
    curves : list of DataFrame
        Loading curves as for :func:`plot_curve`.
    """
    ax = _axes(ax)
    rows = [c[c["event"] != "at"] for c in curves]
    tension = rows[0]["tension_N"].to_numpy()
    values = np.array([np.interp(tension, r["tension_N"].to_numpy(), r[y].to_numpy()) for r in rows])
    ax.fill_between(tension, values.min(axis=0), values.max(axis=0), label=label, **{"alpha": 0.25, **style})
    return ax


def lock_key(ax):
    """Legend entries for the lock markers that :func:`plot_curve` draws (open symbols)."""
    for joint, marker in LOCK_MARKERS.items():
        ax.plot([], [], marker, color="0.3", mfc="none", ms=7, ls="none", label=f"{joint} locks")
    return ax


# Events of the states that follow a loading (``tpsopt.solvers.release``): drawn dashed.
AFTER_LOADING = ("release", "reload")


def _loading_rows(curve: pd.DataFrame) -> pd.DataFrame:
    return curve[~curve["event"].isin(("at", *AFTER_LOADING))]


def plot_joint_angles(curve: pd.DataFrame, ax=None):
    """MCP, PIP and DIP angles and their sum (ROF) against tension; the states after the loading
    (a release), if any, dashed."""
    ax = _axes(ax)
    rows, after = _loading_rows(curve), curve[curve["event"].isin(AFTER_LOADING)]
    for joint in LOCK_MARKERS:
        line, = ax.plot(rows["tension_N"], rows[f"theta_{joint}_deg"], label=joint)
        if len(after):
            ax.plot(after["tension_N"], after[f"theta_{joint}_deg"], ls="--", lw=1, color=line.get_color())
    ax.plot(rows["tension_N"], rows["rof_deg"], "k", lw=2, label="ROF")
    if len(after):
        ax.plot(after["tension_N"], after["rof_deg"], "k--", lw=1.5, label="ROF after (release)")
    ax.set_xlabel("tendon tension (N)")
    ax.set_ylabel("angle (deg)")
    ax.legend(fontsize="small")
    ax.grid(True, alpha=0.3)
    return ax


def plot_loading(curve: pd.DataFrame, axes, at=(), bowstringing_limit_mm=None):
    """A loading in three panels: joint angles and ROF; bowstringing per joint (with a limit line
    if given); stress per pulley. Requested tensions ``at`` (N) are marked. Returns the axes."""
    rows = _loading_rows(curve)
    exact = curve[curve["event"] == "at"]
    plot_joint_angles(curve, ax=axes[0])
    panels = ((axes[1], [c for c in curve if c.startswith("bowstringing_") and c.count("_") == 2], "Bw {} (mm)"),
              (axes[2], [c for c in curve if c.startswith("stress_") and c.endswith("_MPa")], "{} (MPa)"))
    for ax, columns, _ in panels:
        for c in columns:
            ax.plot(rows["tension_N"], rows[c], label=c.split("_")[1])
        ax.set_xlabel("tendon tension (N)")
        ax.grid(True, alpha=0.3)
    axes[1].set_ylabel("bowstringing (mm)")
    axes[2].set_ylabel("pulley stress (MPa)")
    if bowstringing_limit_mm is not None:
        axes[1].axhline(bowstringing_limit_mm, color="tab:red", ls="--", lw=1,
                        label=f"{bowstringing_limit_mm:g} mm limit")
    for t in at:
        for ax in axes:
            ax.axvline(t, color="0.5", lw=0.8, ls=":")
    if len(at):
        axes[0].plot(exact["tension_N"], exact["rof_deg"], "kD", ms=4, label="requested tensions")
        axes[0].legend(fontsize="x-small")
    for ax, columns, _ in panels:
        if columns:
            ax.legend(fontsize="x-small")
    return axes


CONTACT_SHOWN_N = 1e-6  # a push below this is no contact (the relaxation leaves ~1e-8 N)


def plot_force_stroke(curve: pd.DataFrame, ax=None, tension_limit_N=None, stroke_limit_mm=None, folds=()):
    """The actuator's view of a loading: each tendon's tension against its stroke, joint locks
    marked (open symbols, pulley contacts among them: they lock their joint), where the object is
    touched by each phalanx (dots), and folds of the tension-controlled path (crosses, with
    the jump a tension-controlled loading would make, dotted), and the actuator's force and stroke
    limits as lines where given. Returns the axes.

    Parameters
    ----------
    curve : DataFrame
        A loading curve (``tpsopt.simulate(...).curve``) with ``stroke_{T}_mm`` and ``tension_{T}_N``.
    tension_limit_N, stroke_limit_mm : float, optional
        The actuator's limits (``actuator`` block), N and mm.
    folds : sequence of dict
        ``summary["folds"]`` of a stroke-controlled loading.
    """
    ax = _axes(ax)
    rows = _loading_rows(curve)
    tendons = [c[len("stroke_"):-len("_mm")] for c in curve if c.startswith("stroke_") and c.count("_") == 2]
    for t in tendons:
        (line,) = ax.plot(rows[f"stroke_{t}_mm"], rows[f"tension_{t}_N"], label=t)
        for joint, marker in LOCK_MARKERS.items():
            locks = rows[rows["event"] == f"lock {joint}"]
            if len(locks):
                ax.plot(locks[f"stroke_{t}_mm"], locks[f"tension_{t}_N"], marker, color=line.get_color(),
                        mfc="none", ms=7)
    _mark_folds(ax, folds)
    _mark_touches(ax, rows, tendons)
    if tension_limit_N is not None:
        ax.axhline(tension_limit_N, color="0.3", ls="--", lw=1, label=f"actuator {tension_limit_N:.3g} N")
    if stroke_limit_mm is not None:
        ax.axvline(stroke_limit_mm, color="0.3", ls="-.", lw=1, label=f"actuator {stroke_limit_mm:.3g} mm")
    lock_key(ax)
    ax.set_xlabel("stroke (mm)")
    ax.set_ylabel("tendon tension (N)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="x-small")
    return ax


def plot_population(scenarios: list, axes, limits: dict | None = None):
    """ROF, bowstringing and stroke of one layout on each hand of a population (nominal stiffness),
    against hand length (mm) where the finger is from a hand, else against size; ``limits`` (by
    quantity) drawn as dashed lines. ``axes``: three axes, returned."""
    rows = sorted((s for s in scenarios if s["stiffness_multipliers"] == [1.0, 1.0, 1.0]), key=lambda s: s["size"])
    x_key = "hand_length_mm" if rows and "hand_length_mm" in rows[0] else "size"
    x = [s[x_key] for s in rows]
    for ax, (q, label) in zip(axes, (("rof_deg", "ROF (deg)"), ("bowstringing_mm", "worst bowstringing (mm)"),
                                     ("stroke_mm", "stroke (mm)")), strict=True):
        ax.plot(x, [s.get(q, np.nan) for s in rows], "o-", color="tab:blue", ms=4)
        if limits and q in limits:
            ax.axhline(limits[q], color="tab:red", ls="--", lw=1, label="limit")
            ax.legend(fontsize="x-small")
        ax.set_xlabel("hand length (mm)" if x_key == "hand_length_mm" else "size (x the design's finger)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    return axes


def plot_fit(fitted: dict, ax=None):
    """Measured against fitted values of a ``tpsopt fit``, one marker per kind of data (angles deg,
    strokes mm, moments N mm), with the line where they are equal. Returns the axes.

    Parameters
    ----------
    fitted : dict
        ``FitResult.fitted``: per kind, (measured, fitted) arrays.
    """
    ax = _axes(ax)
    low, high = np.inf, -np.inf
    for kind, (measured, model) in fitted.items():
        ax.plot(measured, model, "o", ms=4, mfc="none", label=kind.replace("_", " "))
        low, high = min(low, measured.min(), model.min()), max(high, measured.max(), model.max())
    ax.plot([low, high], [low, high], "k-", lw=0.8, label="fitted = measured")
    ax.set_xlabel("measured")
    ax.set_ylabel("fitted")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="x-small")
    return ax


def _mark_folds(ax, folds) -> None:
    """Each fold of the tension-controlled path (a cross) and the jump tension control would make (dotted)."""
    for fold in folds:
        ax.plot([fold["stroke_mm"]], [fold["tension_N"]], "x", color="tab:red", ms=8)
        if fold["jumps_to_stroke_mm"] is not None:
            ax.plot([fold["stroke_mm"], fold["jumps_to_stroke_mm"]], [fold["tension_N"]] * 2, ":", color="tab:red",
                    lw=1.2)
    if folds:
        ax.plot([], [], "x:", color="tab:red", label="fold: tension control jumps")


def _mark_touches(ax, rows, tendons) -> None:
    """Where each phalanx first touches an object (a dot on every tendon's curve)."""
    touches = [c for c in rows if c.startswith("contact_force_") and (rows[c] > CONTACT_SHOWN_N).any()]
    for c in touches:
        first = rows[rows[c] > CONTACT_SHOWN_N].iloc[0]
        for t in tendons:
            ax.plot([first[f"stroke_{t}_mm"]], [first[f"tension_{t}_N"]], "o", color="k", ms=5)
    if touches:
        ax.plot([], [], "o", color="k", ms=5, label="a phalanx touches the object")


def _label(column: str) -> str:
    names = {"rof_deg": "range of flexion (deg)"}
    if column in names:
        return names[column]
    for unit, text in (("_deg", "deg"), ("_mm", "mm"), ("_MPa", "MPa"), ("_N", "N")):
        if column.endswith(unit):
            return f"{column[: -len(unit)].replace('_', ' ')} ({text})"
    return column


def save(ax_or_fig, path, **kw) -> None:
    fig = ax_or_fig.figure if hasattr(ax_or_fig, "figure") and not hasattr(ax_or_fig, "savefig") else ax_or_fig
    # "tight": the saved image takes in every legend and label placed beside the axes (nothing clips)
    fig.savefig(path, dpi=kw.pop("dpi", 120), bbox_inches=kw.pop("bbox_inches", "tight"), pad_inches=0.08, **kw)
    plt.close(fig)


PULLEY_COLORS = {False: "tab:brown", True: "tab:green"}
MIN_BAR_PT = 2.5  # a pulley bar is drawn at least this thick, whatever the scale


def draw_finger(shapes, ax=None, annotate=True, colors=None, key=True, limits=None, title=None):
    """Draw the finger at one or more states (``tpsopt.output.shapes.finger_shapes`` output, or a
    list, the last drawn solid).

    Bones grey; flexures black; each pulley as its post and bar, to scale (stiff brown, flexible
    green and dashed, faint when slack) and named; the FDP solid and the FDS dash-dotted, one
    colour per state; the ground pulley a circle. With ``annotate`` each state's joint angles
    and bowstringing are listed beside the drawing; with ``key`` a legend explains the symbols.
    ``limits`` ((xmin, xmax), (ymin, ymax)) in mm gives several drawings one scale (a gallery).
    On a figure of its own the key and the values stand beside the drawing; on a given ``ax`` (a
    user's subplot) they stay inside it. Returns the Axes (titled ``title``, with a note where
    the bones overlap).
    """
    beside = ax is None
    if ax is None:  # the drawing on the left, its key and values on the right
        ax = plt.figure(figsize=(7.6, 5.0)).add_axes((0.08, 0.1, 0.56, 0.8))
    states = shapes if isinstance(shapes, list) else [shapes]
    colors = colors or plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, sh in enumerate(states):
        final = k == len(states) - 1
        _draw_state(ax, sh, colors[k % len(colors)], 1.0 if final else 0.55, final)
    ax.set_aspect("equal", adjustable="box")
    (x0, x1), (y0, y1) = limits or _extent(states)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.grid(True, alpha=0.2)
    _name_pulleys(ax, states[-1])
    if annotate:
        text = "\n".join(["joint angles; Bw at MCP / PIP / DIP", *(_state_lines(sh) for sh in states)])
        where = {"x": 1.03, "y": 0.0, "ha": "left"} if beside else {
            "x": 0.99, "y": 0.01, "ha": "right", "bbox": {"fc": "white", "ec": "0.8", "alpha": 0.85}}
        ax.text(where.pop("x"), where.pop("y"), text, transform=ax.transAxes, fontsize=6.5, va="bottom",
                family="monospace", **where)
    note = "\n(bones overlap: no phalanx contact in the model)" if _bones_overlap(states[-1]) \
        else ""
    if title or note:
        ax.set_title(f"{title or ''}{note}", fontsize="x-small", loc="left")
    if key:
        _finger_key(ax, states, colors, beside)
    return ax


def _state_lines(sh) -> str:
    """A state's joint angles and bowstringing, two short lines (``shapes`` labels: joint, point, text)."""
    angles = "  ".join(text.split(",")[0] for _, _, text in sh["labels"])
    bw = " / ".join(text.split("Bw ")[1].replace(" mm", "") for _, _, text in sh["labels"] if "Bw " in text)
    return f"{sh['tension_N']:.3g} N: {angles}\n      Bw {bw} mm"


def finger_extent(shapes_list) -> tuple:
    """One set of limits ((xmin, xmax), (ymin, ymax)) in mm for several drawings (a gallery)."""
    return _extent([sh for shapes in shapes_list for sh in (shapes if isinstance(shapes, list) else [shapes])])


def _extent(states, margin=3.0):
    xy = np.vstack([np.vstack([*sh["bones"], *sh["tendons"].values(), sh["ground"][None, :], *_object_box(sh)])
                    for sh in states])
    return ((xy[:, 0].min() - margin, xy[:, 0].max() + margin), (xy[:, 1].min() - margin, xy[:, 1].max() + margin))


def _object_box(sh) -> list:
    """Corners a cylinder's section spans (the drawing shows it whole), as points."""
    grasped = sh.get("object")
    if grasped is None or grasped["kind"] != "cylinder":
        return []
    r = grasped["diameter_mm"] / 2
    return [grasped["at"][None, :] - r, grasped["at"][None, :] + r]


def _bones_overlap(sh) -> bool:
    from matplotlib.path import Path as Polygon

    bones = sh["bones"][1:]
    return any(Polygon(a).contains_points(b).any() for a, b in zip(bones[:-1], bones[1:], strict=True))


def _draw_state(ax, sh, color, alpha, final):
    """One state of :func:`draw_finger`: bones, flexures, joints, pulleys, insertions, tendons."""
    for bone in sh["bones"]:
        if final:
            ax.fill(bone[:, 0], bone[:, 1], color="0.88", ec="0.55", lw=0.8, zorder=1)
        else:
            ax.plot(bone[:, 0], bone[:, 1], color="0.6", lw=0.6, ls=":", zorder=1)
    for flexure in sh["flexures"]:
        ax.plot(flexure[:, 0], flexure[:, 1], color="k", lw=2.5, alpha=alpha, zorder=2)
    for z in sh["joints"]:
        ax.plot(*z, "o", color="k", ms=3, zorder=4)
    _draw_pulleys(ax, sh, alpha)
    for ins in sh["insertions"]:
        ax.plot(ins[:2, 0], ins[:2, 1], color="k", lw=MIN_BAR_PT, alpha=alpha, zorder=3)
    for name, path in sh["tendons"].items():
        ax.plot(path[:, 0], path[:, 1], color=color, lw=1.3, alpha=alpha, zorder=5, ls="-" if name == "FDP" else "-.")
    ax.plot(*sh["ground"], "o", ms=7, mfc="white", mec="k", zorder=6)
    if sh.get("extensor") is not None:
        ax.plot(sh["extensor"][:, 0], sh["extensor"][:, 1], color="tab:purple", lw=1.0, alpha=alpha, ls="--", zorder=5)
    for point, force in sh.get("loads", ()):
        if final:  # 10 mm per newton
            ax.annotate("", xy=point + 10 * force, xytext=point, zorder=7,
                        arrowprops={"arrowstyle": "-|>", "color": "tab:red", "lw": 1.2})
    if sh.get("object") is not None and final:
        _draw_object(ax, sh["object"])


def _draw_pulleys(ax, sh, alpha):
    """Each pulley's post and bar (flexible ones dashed, slack ones faint)."""
    for p in sh["pulleys"]:
        style = {"ls": "--" if p["flexible"] else "-", "alpha": alpha if p["taut"] else 0.35 * alpha}
        colour = PULLEY_COLORS[p["flexible"]]
        middle = (p["q"] + p["s"]) / 2
        ax.plot(*zip(p["base"], middle, strict=True), color=colour, lw=1.2, zorder=3, **style)
        ax.plot(*zip(p["q"], p["s"], strict=True), color=colour, lw=MIN_BAR_PT, solid_capstyle="butt", zorder=3,
                **style)


def _draw_object(ax, grasped):
    """The object (a cylinder's section, or a plane's trace with hatching on its side) and its
    pushes on the phalanges, 10 mm per newton."""
    from matplotlib.patches import Circle

    if grasped["kind"] == "cylinder":
        ax.add_patch(Circle(grasped["at"], grasped["diameter_mm"] / 2, fc="tab:cyan", ec="tab:blue", alpha=0.25,
                            zorder=0))
    else:
        angle = np.radians(grasped["normal_deg"])
        normal, along = np.array([np.cos(angle), np.sin(angle)]), np.array([-np.sin(angle), np.cos(angle)])
        ends = np.array([grasped["at"] - 60 * along, grasped["at"] + 60 * along])
        ax.plot(ends[:, 0], ends[:, 1], color="tab:blue", lw=1.5, zorder=0)
        ax.fill([*ends[:, 0], *(ends[::-1, 0] - 3 * normal[0])], [*ends[:, 1], *(ends[::-1, 1] - 3 * normal[1])],
                color="tab:cyan", alpha=0.25, zorder=0)
    for point, force in grasped["pushes"]:
        ax.annotate("", xy=point + 10 * force, xytext=point, zorder=7,
                    arrowprops={"arrowstyle": "-|>", "color": "tab:blue", "lw": 1.2})


def _name_pulleys(ax, sh):
    """Each pulley's name beside its bar, away from the bone, moved on until it collides with no
    other name (matplotlib's own text extents)."""
    renderer = ax.figure.canvas.get_renderer()
    placed = []
    for p in sh["pulleys"]:
        outward = p["s"] + p["q"] - 2 * p["base"]
        outward = outward / (np.linalg.norm(outward) or 1.0)
        for step in (1.6, 3.2, 4.8, 6.4, 8.0):
            text = ax.text(*((p["q"] + p["s"]) / 2 + outward * step), p["name"], fontsize=6, ha="center",
                           va="center", color=PULLEY_COLORS[p["flexible"]], zorder=7)
            box = text.get_window_extent(renderer)
            if not any(box.overlaps(other) for other in placed):
                placed.append(box)
                break
            text.remove()


def _finger_key(ax, states, colors, beside=True):
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles = [Patch(facecolor="0.88", edgecolor="0.55", label="bone"),
               Line2D([], [], color="k", lw=2.5, label="flexure (joint)"),
               Line2D([], [], color=PULLEY_COLORS[False], lw=MIN_BAR_PT, label="stiff pulley"),
               Line2D([], [], color=PULLEY_COLORS[True], lw=MIN_BAR_PT, ls="--",
                      label="flexible pulley (faint: slack)"),
               Line2D([], [], ls="none", marker="o", ms=7, mfc="white", mec="k", label="ground pulley")]
    if any("FDS" in sh["tendons"] for sh in states):
        handles += [Line2D([], [], color="0.3", ls="-", label="FDP"), Line2D([], [], color="0.3", ls="-.", label="FDS")]
    if any(sh.get("extensor") is not None for sh in states):
        handles.append(Line2D([], [], color="tab:purple", ls="--", lw=1.0, label="extensor"))
    if any(sh.get("object") is not None for sh in states):
        handles.append(Line2D([], [], color="tab:blue", marker=">", lw=1.2, label="object's push (10 mm/N)"))
    if any(sh.get("loads") for sh in states):
        handles.append(Line2D([], [], color="tab:red", marker=">", lw=1.2, label="external load (10 mm/N)"))
    handles += [Line2D([], [], color=colors[k % len(colors)], lw=1.3,
                       label=f"{sh['tension_N']:.3g} N: ROF {sh['rof_deg']:.0f}°") for k, sh in enumerate(states)]
    if beside:
        ax.legend(handles=handles, fontsize=6.5, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
    else:  # inside a given subplot
        ax.legend(handles=handles, fontsize=5.5, loc="upper left", framealpha=0.85)


def plot_front(table: pd.DataFrame, x: str, y: str, grid: pd.DataFrame | None = None, ax=None, limit=None,
               limit_label="limit"):
    """A one-bound trade-off front: non-dominated verified points joined, dominated ones open,
    unverified ones (not results) as crosses at their own loading's values where they have them
    (never the program's value, which the loading did not confirm); the P/C/D
    grid of the free positions, if given, as grey squares at their own values, its own front named.

    ``table`` has ``verified``, ``non_dominated``, ``program_objective``, a ``bound_*`` column and
    the columns ``x`` and ``y`` (verified values); ``grid`` has ``design`` and the two quantities
    without the ``verified_`` prefix. ``limit`` draws a vertical line (the problem's own bound).
    Returns the Axes.
    """
    if ax is None:
        ax = plt.figure(figsize=(8.6, 4.2)).add_axes((0.09, 0.12, 0.52, 0.8))
    front = table[table["non_dominated"]].sort_values(x)
    dominated = table[table["verified"] & ~table["non_dominated"]]
    failed = table[~table["verified"]]
    ax.plot(front[x], front[y], "o-", color="tab:blue", ms=5, label="front: verified, non-dominated")
    if len(dominated):
        ax.plot(dominated[x], dominated[y], "o", mfc="none", ms=5, color="tab:blue", label="verified, dominated")
    loaded = failed.dropna(subset=[x, y]) if x in failed and y in failed else failed.iloc[:0]
    if len(loaded):
        ax.plot(loaded[x], loaded[y], "x", color="tab:red",
                label=f"not a result ({len(loaded)}): its loading's values break a limit")
    gx, gy = x.replace("verified_", ""), y.replace("verified_", "")
    if grid is not None and len(grid):
        ax.plot(grid[gx], grid[gy], "s", color="0.6", ms=4, label="P/C/D grid of the free positions (named: its front)")
    if limit is not None:
        ax.axvline(limit, color="0.4", ls="--", lw=0.8, label=f"{limit_label} ({limit:g})")
    ax.set_xlabel(_label(gx))
    ax.set_ylabel(_label(gy))
    ax.legend(fontsize="x-small", loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
    ax.grid(True, alpha=0.3)
    if grid is not None and len(grid):
        ax.autoscale_view()  # the names are placed where the points will be drawn
        _name_grid_front(ax, grid, gx, gy, maximize=y.endswith("rof_deg"))
    return ax


def _name_grid_front(ax, grid, gx, gy, maximize):
    """Name the grid designs on the grid's own front (27 names would collide), skipping a name that
    would collide with one already placed."""
    best = -np.inf if maximize else np.inf
    renderer, placed = ax.figure.canvas.get_renderer(), []
    for _, row in grid.sort_values([gx, gy], ascending=[True, not maximize]).iterrows():
        if (row[gy] > best) if maximize else (row[gy] < best):
            best = row[gy]
            text = ax.annotate(row["design"], (row[gx], row[gy]), fontsize=6, color="0.35", xytext=(4, -10),
                               textcoords="offset points")
            box = text.get_window_extent(renderer)
            if any(box.overlaps(other) for other in placed):
                text.remove()
            else:
                placed.append(box)


def plot_front_2d(table: pd.DataFrame, x: str, y: str, color: str, ax=None):
    """A two-bound front: verified points at their two quantities, coloured by the objective."""
    ax = _axes(ax)
    ok = table[table["verified"]]
    sc = ax.scatter(ok[x], ok[y], c=ok[color], cmap="viridis", s=[40 if k else 12 for k in ok["non_dominated"]])
    ax.figure.colorbar(sc, ax=ax, label=_label(color.replace("verified_", "")))
    failed = table[~table["verified"]]
    if len(failed):
        ax.plot(failed.filter(like="bound_").iloc[:, 0], failed.filter(like="bound_").iloc[:, 1], "x",
                color="tab:red", label="no verified optimum (at its bounds)")
        ax.legend(fontsize="x-small")
    ax.set_xlabel(_label(x.replace("verified_", "")))
    ax.set_ylabel(_label(y.replace("verified_", "")))
    ax.grid(True, alpha=0.3)
    return ax


def draw_sites(sites: dict, paths: dict, ax, label="MuJoCo sites", engine="MuJoCo"):
    """Points (mm) by name, with polylines through named points (``paths``: name to site names)."""
    xy = list(sites.values())
    ax.plot([p[0] for p in xy], [p[1] for p in xy], "+", color="tab:red", ms=8, mew=1.2, zorder=8, label=label)
    for name, order in paths.items():
        ax.plot([sites[s][0] for s in order], [sites[s][1] for s in order], ":", color="tab:red", lw=1, zorder=8,
                label=f"{engine} {name} tendon")
    ax.legend(fontsize="x-small")
    return ax


# Runs of ``plot_fem_comparison`` that are the nominal strip with the other joint model.
JOINT_MODEL_RUNS = ("pin", "arc")


def plot_fem_comparison(tables: dict, axes, limits_deg=(90.0, 100.0, 80.0)):
    """PRBM against FEM in three panels: ROF against tension (each strip of a tolerance band as a
    thin line, the FEM's stop marked); the nominal joint angles; PRBM - FEM against the FEM's ROF,
    where every strip gives the same curve (both models scale with T / EI), with the tension at
    which a PRBM joint locks marked. ``tables`` maps a run's label (``nominal``, ``t2``, ...) to
    its ``fem_vs_prbm`` table; a run labelled ``arc`` (or ``pin``) is the nominal strip with the
    other joint model, drawn in green on the first and the difference panels. Returns the axes."""
    nominal = tables.get("nominal", next(iter(tables.values())))
    others = [m for m in JOINT_MODEL_RUNS if m in tables]
    own = next((m for m in JOINT_MODEL_RUNS if m not in others), "") if others else ""
    for model in others:  # the other joint model of the nominal strip: its own colour, on top
        _other_joint_model(tables[model], model, axes)
    strips = {k: t for k, t in tables.items() if k not in JOINT_MODEL_RUNS}
    for label, table in strips.items():
        _strip(table, label == "nominal", own, axes, limits_deg)
    for model in ("prbm", "fem"):
        for joint, ls in (("MCP", "-"), ("PIP", "--"), ("DIP", ":")):
            axes[1].plot(nominal["tension_N"], nominal[f"{model}_theta_{joint}_deg"], color=FEM_COLOURS[model],
                         ls=ls, label=f"{joint}, {model.upper()}")
    _fem_keys(axes, own, len(strips) > 1)
    axes[0].set_ylabel("range of flexion (deg)")
    axes[1].set_ylabel("joint angle (deg)")
    axes[2].set_ylabel("PRBM - FEM, ROF (deg)")
    axes[2].set_xlabel("FEM range of flexion (deg)")
    for ax in axes[:2]:
        ax.set_xlabel("tendon tension (N)")
    for ax, where in zip(axes, ("best", "best", "upper left"), strict=True):  # the difference rises to the right
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="x-small", loc=where)
    return axes


FEM_COLOURS = {"prbm": "tab:blue", "fem": "tab:orange"}


def _fem_keys(axes, own: str, several_strips: bool) -> None:
    """The legend entries of the comparison's panels that no line carries."""
    axes[0].plot([], [], color="0.4", lw=0.7, ls="--", label="other strips of the band")
    axes[0].plot([], [], "x", color="tab:orange", label="FEM stops (a joint at its limit)")
    axes[2].plot([], [], color="k", lw=1.6, label=f"{own + ' joints, ' if own else ''}nominal strip"
                 f"{' (others dashed)' if several_strips else ''}")
    for joint, marker in LOCK_MARKERS.items():
        axes[2].plot([], [], marker, mfc="none", color="k", ls="none", label=f"PRBM {joint} locks")


def _other_joint_model(table, model, axes):
    axes[0].plot(table["tension_N"], table["prbm_rof_deg"], color="tab:green", lw=1.3, ls="-.", zorder=5,
                 label=f"PRBM, {model} joints")
    axes[2].plot(table["fem_rof_deg"], table["difference_rof_deg"], color="tab:green", lw=1.6,
                 label=f"PRBM with {model} joints")


def _strip(table, main, own, axes, limits_deg):
    """One strip of the band: ROF of both models, the FEM's stop, the difference and the locks."""
    names = {"prbm": f"PRBM (tpsopt{', ' + own + ' joints' if own else ''})", "fem": "FEM (co-rotational beams)"}
    for model in ("prbm", "fem"):
        axes[0].plot(table["tension_N"], table[f"{model}_rof_deg"], color=FEM_COLOURS[model], lw=1.6 if main else 0.7,
                     ls="-" if main else "--", label=names[model] if main else None)
    axes[0].plot(table["tension_N"].iloc[-1], table["fem_rof_deg"].iloc[-1], "x", color="tab:orange", ms=6)
    axes[2].plot(table["fem_rof_deg"], table["difference_rof_deg"], color="k", lw=1.6 if main else 0.7,
                 ls="-" if main else "--")
    for j, joint in enumerate(JOINT_NAMES):
        locked = table[table[f"prbm_theta_{joint}_deg"] >= limits_deg[j] - 1e-6]
        if len(locked):
            axes[2].plot(locked["fem_rof_deg"].iloc[0], locked["difference_rof_deg"].iloc[0],
                         LOCK_MARKERS[joint], mfc="none", color="k", ms=7)
