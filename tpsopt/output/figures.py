"""The paper's figures, arranged as the paper arranges them, from loading curves (pandas only).

Each function takes ``{label: curve DataFrame}`` and returns the Figure.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import pandas as pd

from tpsopt.output.plots import lock_key, plot_curve

PLACE_COLORS = {"P": "tab:red", "C": "tab:blue", "D": "tab:orange"}
PLACE_MARKERS = {"P": "^", "C": "s", "D": "o"}
PLACE_STYLES = {"P": "-", "C": "--", "D": ":"}  # curves that coincide still show each other's dashes
BW_LIMIT_MM = 9.0  # the limit the paper's claims and its orthosis example are about


def _bowstringing_limit(ax, y):
    if y == "bowstringing_max_mm":
        ax.axhline(BW_LIMIT_MM, color="tab:red", lw=0.8, ls="--", label=f"{BW_LIMIT_MM:g} mm (the paper's limit)")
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


def _shared_key(axes):
    """One key, beside the last panel, for panels that show the same designs: their curves, the
    lock markers and the 9 mm line (from whichever panel has it)."""
    lock_key(axes[-1])
    handles, labels = axes[-1].get_legend_handles_labels()
    for ax in axes[:-1]:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            if "limit" in label and label not in labels:
                handles, labels = [*handles, handle], [*labels, label]
        for line in ax.get_lines():
            line.set_label("_" + line.get_label())
    axes[-1].legend(handles, labels, fontsize="x-small", loc="center left", bbox_to_anchor=(1.0, 0.5))


def fdp_grid(curves: dict, y: str = "rof_deg") -> plt.Figure:
    """The paper's Figs. 7-9: three panels by A2 location; colour = A4 location, marker = TAP location."""
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.6), sharey=True)
    fig.subplots_adjust(left=0.06, right=0.86, bottom=0.14, top=0.86, wspace=0.08)
    for ax, a2 in zip(axes, "PCD", strict=True):
        for a4 in "PCD":
            for tap in "PCD":
                curve = with_critical_columns(curves[f"{a2}-{a4}-{tap}"])
                plot_curve(curve, y, ax=ax, label=f"A4 {a4}, TAP {tap}", color=PLACE_COLORS[a4],
                           marker=PLACE_MARKERS[tap], markevery=25, ms=4, lw=1, ls=PLACE_STYLES[tap])
        _bowstringing_limit(ax, y)
        ax.set_title(f"A2 at {a2}", fontsize="medium")
        ax.set_ylabel(QUANTITIES[y] if a2 == "P" else "")
    _shared_key(axes)
    fig.suptitle("FDP, one pulley per phalanx, 27 designs", fontsize="medium")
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
                           marker=PLACE_MARKERS[tap], markevery=25, ms=4, lw=1, ls=PLACE_STYLES[tap])
        _bowstringing_limit(ax, y)
        ax.set_ylabel(QUANTITIES[y])
    _shared_key(axes)
    fig.suptitle("FDS, one pulley: 9 designs", fontsize="medium")
    return fig


def studies(panels: dict) -> plt.Figure:
    """Several studies side by side, each ``{title: {label: curve}}``, ROF/Bw/PS in rows."""
    fig, axes = plt.subplots(3, len(panels), figsize=(3.6 * len(panels), 10.0), sharex="col", sharey="row",
                             squeeze=False)
    fig.subplots_adjust(left=0.25 / len(panels), right=0.98, bottom=0.22, top=0.96, wspace=0.12, hspace=0.12)
    for col, (title, curves) in enumerate(panels.items()):
        for row, y in enumerate(QUANTITIES):
            ax = axes[row, col]
            for k, (label, curve) in enumerate(curves.items()):
                plot_curve(with_critical_columns(curve), y, ax=ax, label=label if row == 0 else f"_{label}", lw=1.2,
                           ls=list(PLACE_STYLES.values())[k % 3])
            ax.set_ylabel(QUANTITIES[y] if col == 0 else "")
            if y == "bowstringing_max_mm":
                ax.axhline(BW_LIMIT_MM, color="tab:red", lw=0.8, ls="--",
                           label=f"{BW_LIMIT_MM:g} mm (the paper's limit)" if col == 0 else None)
            if row < 2:
                ax.set_xlabel("")
        axes[0, col].set_title(title, fontsize="small")
        handles, labels = axes[0, col].get_legend_handles_labels()
        if col == 0:
            lock_key(axes[0, 0])
            handles, labels = axes[0, col].get_legend_handles_labels()
            bw = axes[1, 0].get_legend_handles_labels()
            handles, labels = handles + bw[0], labels + bw[1]
        # the column's key below its plots, so that it covers no curve
        axes[2, col].legend(handles, labels, fontsize="x-small", loc="upper left", frameon=False,
                            bbox_to_anchor=(0.0, -0.22), borderaxespad=0)
    return fig
