"""The paper's figures, arranged as the paper arranges them, from loading curves (pandas only).

Each function takes ``{label: curve DataFrame}`` and returns the Figure.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import pandas as pd

from tpsopt.output.plots import plot_curve

PLACE_COLORS = {"P": "tab:red", "C": "tab:blue", "D": "tab:orange"}
PLACE_MARKERS = {"P": "^", "C": "s", "D": "o"}
QUANTITIES = {
    "rof_deg": "range of flexion (deg)",
    "bowstringing_max_mm": "critical bowstringing Bw (mm)",
    "stress_max_MPa": "critical pulley stress PS (MPa)",
}


def with_critical_columns(curve: pd.DataFrame) -> pd.DataFrame:
    """Add ``bowstringing_max_mm`` and ``stress_max_MPa``: the largest over joints and pulleys."""
    bw = [c for c in curve if c.startswith("bowstringing_") and c.count("_") == 2]
    ps = [c for c in curve if c.startswith("stress_") and c.endswith("_MPa")]
    out = curve.copy()
    out["bowstringing_max_mm"] = curve[bw].max(axis=1)
    out["stress_max_MPa"] = curve[ps].max(axis=1) if ps else 0.0
    return out


def fdp_grid(curves: dict, y: str = "rof_deg") -> plt.Figure:
    """The paper's Figs. 7-9: three panels by A2 location; colour = A4 location, marker = TAP location."""
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.6), sharey=True)
    fig.subplots_adjust(left=0.06, right=0.86, bottom=0.14, top=0.86, wspace=0.08)
    for ax, a2 in zip(axes, "PCD", strict=True):
        for a4 in "PCD":
            for tap in "PCD":
                curve = with_critical_columns(curves[f"{a2}-{a4}-{tap}"])
                plot_curve(curve, y, ax=ax, label=f"A4 {a4}, TAP {tap}", color=PLACE_COLORS[a4],
                           marker=PLACE_MARKERS[tap], markevery=25, ms=4, lw=1)
        ax.set_title(f"A2 at {a2}", fontsize="medium")
        ax.set_ylabel(QUANTITIES[y] if a2 == "P" else "")
    axes[-1].legend(fontsize="x-small", ncol=1, loc="center left", bbox_to_anchor=(1.0, 0.5))
    fig.suptitle("FDP, one pulley per phalanx, 27 designs (lock points: star PIP, diamond DIP)", fontsize="medium")
    return fig


def fds_grid(curves: dict) -> plt.Figure:
    """The paper's Fig. 10: the 9 FDS designs; colour = A2 location, marker = FDS-TAP location."""
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.4))
    fig.subplots_adjust(left=0.06, right=0.86, bottom=0.15, top=0.88, wspace=0.3)
    for ax, y in zip(axes, QUANTITIES, strict=True):
        for a2 in "PCD":
            for tap in "PCD":
                curve = with_critical_columns(curves[f"{a2}-{tap}-"])
                plot_curve(curve, y, ax=ax, label=f"A2 {a2}, TAP {tap}", color=PLACE_COLORS[a2],
                           marker=PLACE_MARKERS[tap], markevery=25, ms=4, lw=1)
        ax.set_ylabel(QUANTITIES[y])
    axes[-1].legend(fontsize="x-small", loc="center left", bbox_to_anchor=(1.0, 0.5))
    fig.suptitle("FDS, one pulley: 9 designs", fontsize="medium")
    return fig


def studies(panels: dict) -> plt.Figure:
    """Several studies side by side, each ``{title: {label: curve}}``, ROF/Bw/PS in rows."""
    fig, axes = plt.subplots(3, len(panels), figsize=(3.3 * len(panels), 8.4), sharex="col", squeeze=False)
    fig.subplots_adjust(left=0.22 / len(panels), right=0.98, bottom=0.06, top=0.96, wspace=0.3, hspace=0.08)
    for col, (title, curves) in enumerate(panels.items()):
        for row, y in enumerate(QUANTITIES):
            ax = axes[row, col]
            for label, curve in curves.items():
                plot_curve(with_critical_columns(curve), y, ax=ax, label=label, lw=1.2)
            if col == 0:
                ax.set_ylabel(QUANTITIES[y])
            else:
                ax.set_ylabel("")
            if row < 2:
                ax.set_xlabel("")
        axes[0, col].set_title(title, fontsize="small")
        axes[0, col].legend(fontsize="xx-small")
    return fig
