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


def plot_joint_angles(curve: pd.DataFrame, ax=None):
    """MCP, PIP and DIP angles and their sum (ROF) against tension."""
    ax = _axes(ax)
    rows = curve[curve["event"] != "at"]
    for joint in LOCK_MARKERS:
        ax.plot(rows["tension_N"], rows[f"theta_{joint}_deg"], label=joint)
    ax.plot(rows["tension_N"], rows["rof_deg"], "k", lw=2, label="ROF")
    ax.set_xlabel("tendon tension (N)")
    ax.set_ylabel("angle (deg)")
    ax.legend(fontsize="small")
    ax.grid(True, alpha=0.3)
    return ax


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
    fig.savefig(path, dpi=kw.pop("dpi", 120), **kw)
    plt.close(fig)


def draw_finger(shapes, ax=None, annotate=True, colors=None):
    """Draw the finger at one or more states (``tpsopt.output.shapes.finger_shapes`` output, or a list).

    Bones grey, flexures black, stiff pulleys solid, flexible ones dashed (faint when slack),
    tendons coloured per state, ground pulley a circle; each state's joint angles and bowstringing
    annotated at the joints when ``annotate``.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(5.5, 5.5), layout="constrained")
    states = shapes if isinstance(shapes, list) else [shapes]
    colors = colors or plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, sh in enumerate(states):
        final = k == len(states) - 1
        _draw_state(ax, sh, colors[k % len(colors)], 1.0 if final else 0.6, final, annotate, k)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.legend(fontsize="small", loc="best")
    ax.grid(True, alpha=0.2)
    return ax


def _draw_state(ax, sh, color, alpha, final, annotate, k):
    """One state of :func:`draw_finger`: bones, flexures, joints, pulleys, insertions, tendons."""
    for bone in sh["bones"]:
        if final:
            ax.fill(bone[:, 0], bone[:, 1], color="0.85", ec="0.5", lw=0.8, zorder=1)
        else:
            ax.plot(bone[:, 0], bone[:, 1], color="0.6", lw=0.6, ls=":", zorder=1)
    for flexure in sh["flexures"]:
        ax.plot(flexure[:, 0], flexure[:, 1], color="k", lw=2.5, alpha=alpha, zorder=2)
    for z in sh["joints"]:
        ax.plot(*z, "o", color="k", ms=3, zorder=4)
    for p in sh["pulleys"]:
        style = {"ls": "--" if p["flexible"] else "-", "alpha": alpha if p["taut"] else 0.35 * alpha}
        pulley_color = "tab:green" if p["flexible"] else "tab:brown"
        for corner in ("q", "s"):
            ax.plot(*zip(p["base"], p[corner], strict=True), color=pulley_color, lw=1, zorder=3, **style)
        ax.plot(*zip(p["q"], p["s"], strict=True), color=pulley_color, lw=2, zorder=3, **style)
    for ins in sh["insertions"]:
        ax.plot(ins[:2, 0], ins[:2, 1], color="k", lw=2, alpha=alpha, zorder=3)
    first = next(iter(sh["tendons"]))
    for name, path in sh["tendons"].items():
        ax.plot(path[:, 0], path[:, 1], color=color, lw=1.4, alpha=alpha, zorder=5, ls="-" if name == "FDP" else "-.",
                label=f"{sh['tension_N']:g} N: ROF {sh['rof_deg']:.0f}°" if name == first else None)
    ax.plot(*sh["ground"], "o", ms=7, mfc="white", mec="k", zorder=6)
    if annotate:
        for _, z, text in sh["labels"]:
            ax.annotate(text, z, xytext=(6, 4 + 9 * k), textcoords="offset points", fontsize=7, color=color)


def plot_front(table: pd.DataFrame, x: str, y: str, grid: pd.DataFrame | None = None, ax=None):
    """A one-bound trade-off front: non-dominated verified points joined, dominated and failed apart.

    ``table`` has ``verified``, ``non_dominated`` and the columns ``x`` and ``y`` (verified values);
    ``grid`` optional reference designs (columns ``design``, and the same two quantities without the
    ``verified_`` prefix) are drawn as labelled grey points.
    """
    ax = _axes(ax)
    front = table[table["non_dominated"]].sort_values(x)
    dominated = table[table["verified"] & ~table["non_dominated"]]
    failed = table[~table["verified"]]
    ax.plot(front[x], front[y], "o-", color="tab:blue", label="front (verified, non-dominated)")
    if len(dominated):
        ax.plot(dominated[x], dominated[y], "o", mfc="none", color="tab:blue", label="dominated")
    if len(failed):
        xs = [bx for bx in failed.filter(like="bound_").iloc[:, 0]]
        ax.plot(xs, [ax.get_ylim()[0]] * len(xs), "x", color="tab:red", label="no verified optimum (at its bound)")
    if grid is not None and len(grid):
        gx, gy = x.replace("verified_", ""), y.replace("verified_", "")
        ax.plot(grid[gx], grid[gy], "s", color="0.6", ms=4, label="paper's P/C/D grid")
        for _, row in grid.iterrows():
            ax.annotate(row["design"], (row[gx], row[gy]), fontsize=5, color="0.4", xytext=(2, 2),
                        textcoords="offset points")
    ax.set_xlabel(_label(x.replace("verified_", "")))
    ax.set_ylabel(_label(y.replace("verified_", "")))
    ax.legend(fontsize="x-small")
    ax.grid(True, alpha=0.3)
    return ax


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


def plot_fem_comparison(tables: dict, axes):
    """ROF (left) and joint angles (right) against tension for PRBM and FEM; with several tables
    (a tolerance band) the band between the extremes is shaded and the ``nominal`` one drawn."""
    nominal = tables.get("nominal", next(iter(tables.values())))
    for model, color in (("prbm", "tab:blue"), ("fem", "tab:orange")):
        label = {"prbm": "PRBM (tpsopt)", "fem": "FEM (co-rotational beams)"}[model]
        if len(tables) > 1:
            t = nominal["tension_N"].to_numpy()
            stack = []
            for tb in tables.values():
                values = np.interp(t, tb["tension_N"], tb[f"{model}_rof_deg"], right=np.nan)
                stack.append(values)
            axes[0].fill_between(t, np.nanmin(stack, axis=0), np.nanmax(stack, axis=0), color=color, alpha=0.25,
                                 lw=0, label=f"{label}, tolerance band")
        axes[0].plot(nominal["tension_N"], nominal[f"{model}_rof_deg"], color=color, label=label)
        for joint, ls in (("MCP", "-"), ("PIP", "--"), ("DIP", ":")):
            axes[1].plot(nominal["tension_N"], nominal[f"{model}_theta_{joint}_deg"], color=color, ls=ls,
                         label=f"{joint}, {model.upper()}")
    axes[0].set_xlabel("tendon tension (N)")
    axes[0].set_ylabel("range of flexion (deg)")
    axes[1].set_xlabel("tendon tension (N)")
    axes[1].set_ylabel("joint angle (deg)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="x-small")
    return axes
