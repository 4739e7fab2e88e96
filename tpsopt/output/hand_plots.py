"""Figures of a hand's loading (``simulate HAND.yaml --out``): the hand from the side and from the
palm, and each finger's flexion and contact force against its actuator's stroke. Each function
takes an ``ax`` (or axes) and returns it; the coordinates come from the model
(``tpsopt.output.shapes.finger_shapes``), moved to each finger's base."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from tpsopt.names import JOINTS, theta_column
from tpsopt.output.shapes import finger_shapes


def hand_shapes(result, k: int = -1) -> list[dict]:
    """Each finger's drawing at the recorded state ``k`` (``finger_shapes``), in the hand's frame
    (x, y moved by its base), with its name, base and colour."""
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    out = []
    for i, f in enumerate(result.run.fingers):
        row = {name: float(v[k]) for name, v in result.outputs[f.name].items()}
        row["tension_N"] = max(row[f"tension_{t.name}_N"] for t in f.layout.tendons)
        sh = finger_shapes(f.design, result.states[f.start: f.stop, k], row)
        shift = np.array(f.base_mm[:2])
        out.append({"name": f.name, "base_mm": f.base_mm, "colour": colours[i % len(colours)], "row": row,
                    "bones": [b + shift for b in sh["bones"][1:]], "tendons": {t: p + shift for t, p in
                                                                               sh["tendons"].items()},
                    "joints": [np.asarray(z) + shift for z in sh["joints"]], "width_mm": f.design.finger.bone_width_mm,
                    "lengths_mm": f.design.finger.lengths_mm})
    return out


def shape_pairs(result, k: int = -1, shapes=None):
    """(at rest, at state k) per finger: ``shapes`` if given (computed once for several views)."""
    return shapes or list(zip(hand_shapes(result, 0), hand_shapes(result, k), strict=True))


def draw_hand_side(result, ax=None, k: int = -1, shapes=None):
    """The hand from the side (x distal, y dorsal): every finger's bones and tendons overlaid in
    its colour at rest (dotted) and at state ``k``, and the object's outline. ``shapes``: the
    fingers' drawings at rest and at k (``hand_shapes``), where already computed."""
    ax = ax or plt.figure(figsize=(6.5, 5.0)).add_subplot()
    for rest, now in shape_pairs(result, k, shapes):
        for bone in rest["bones"]:
            ax.plot(bone[:, 0], bone[:, 1], color=rest["colour"], lw=0.6, ls=":", alpha=0.7)
        for bone in now["bones"]:
            ax.fill(bone[:, 0], bone[:, 1], color=now["colour"], alpha=0.25, ec=now["colour"], lw=0.8)
        first = next(iter(now["tendons"]))
        for name, path in now["tendons"].items():
            ax.plot(path[:, 0], path[:, 1], color=now["colour"], lw=1.2, ls="-" if name == "FDP" else "-.",
                    label=f"{now['name']}: ROF {now['row']['rof_deg']:.0f}°" if name == first else None)
        ax.plot(*now["joints"][0], "o", color=now["colour"], ms=4)
    g = result.hand.grasped
    if g is not None:
        from matplotlib.patches import Circle

        ax.add_patch(Circle(g.centre_mm[:2], g.diameter_mm / 2, fc="tab:cyan", ec="tab:blue", alpha=0.25, zorder=0,
                            label=f"{g.kind} {g.diameter_mm:g} mm"))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (mm, distal)")
    ax.set_ylabel("y (mm, dorsal)")
    ax.grid(True, alpha=0.2)
    ax.legend(fontsize=7, loc="upper right")
    return ax


def draw_hand_palm(result, ax=None, k: int = -1, shapes=None):
    """The hand from the palm (x distal, z across): each finger's phalanges as bars of its bone's
    width, straight at rest (outlined) and as their projections at state ``k`` (filled), and the
    object's outline (``shapes`` as for :func:`draw_hand_side`)."""
    ax = ax or plt.figure(figsize=(6.0, 5.0)).add_subplot()
    for rest, now in shape_pairs(result, k, shapes):
        z, half = rest["base_mm"][2], rest["width_mm"] / 2
        for shapes, filled in ((rest, False), (now, True)):
            joints = [p[0] for p in shapes["joints"]]
            tip = shapes["bones"][-1][:, 0].max() if filled else rest["base_mm"][0] + sum(rest["lengths_mm"])
            ends = [*joints, tip]
            for a, b in zip(ends[:-1], ends[1:], strict=True):
                box = ([a, b, b, a, a], [z - half, z - half, z + half, z + half, z - half])
                if filled:
                    ax.fill(*box, color=now["colour"], alpha=0.5)
                else:
                    ax.plot(*box, color=rest["colour"], lw=0.7, ls=":")
        ax.text(rest["base_mm"][0] - 3, z, rest["name"], ha="right", va="center", fontsize=7, color=rest["colour"])
    g = result.hand.grasped
    if g is not None:
        from matplotlib.patches import Circle, Rectangle

        x, r = g.centre_mm[0], g.diameter_mm / 2
        if g.kind == "sphere":
            ax.add_patch(Circle((x, g.centre_mm[2]), r, fc="tab:cyan", ec="tab:blue", alpha=0.2, zorder=0))
        else:
            zs = [f.base_mm[2] for f in result.hand.fingers]
            low, high = min(zs) - 15, max(zs) + 15
            ax.add_patch(Rectangle((x - r, low), 2 * r, high - low, fc="tab:cyan", ec="tab:blue", alpha=0.2, zorder=0))
    ax.set_aspect("equal", adjustable="datalim")
    left = min(f.base_mm[0] for f in result.hand.fingers) - 18  # room for the fingers' names
    ax.set_xlim(left=min(ax.get_xlim()[0], left))
    ax.set_xlabel("x (mm, distal)")
    ax.set_ylabel("z (mm, across the hand)")
    ax.grid(True, alpha=0.2)
    return ax


def plot_hand_loading(result, axes):
    """Against each finger's actuator's stroke (mm): its ROF (deg), its push on the object (N) and
    the actuators' tensions (N); a finger's first touch marked. ``axes``: three Axes."""
    curve = result.curve
    for i, f in enumerate(result.run.fingers):
        colour = plt.rcParams["axes.prop_cycle"].by_key()["color"][i % 10]
        actuator = next(a for a, b in result.hand.branches_of(f.name)).name
        stroke = curve[f"{actuator}.stroke_mm"]
        axes[0].plot(stroke, curve[f"{f.name}.rof_deg"], color=colour, label=f"{f.name} ({actuator})")
        for joint, style in zip(JOINTS, (":", "--", "-."), strict=True):
            axes[0].plot(stroke, curve[f"{f.name}.{theta_column(joint)}"], color=colour, lw=0.7, ls=style)
        if f"{f.name}.grasp_force_N" in curve:
            axes[1].plot(stroke, curve[f"{f.name}.grasp_force_N"], color=colour, label=f.name)
        touch = result.summary["fingers"][f.name].get("touch")
        if touch:
            axes[0].axvline(touch["stroke_mm"][actuator], color=colour, lw=0.6, alpha=0.6)
    for a in result.hand.actuators:
        axes[2].plot(curve[f"{a.name}.stroke_mm"], curve[f"{a.name}.tension_N"], label=f"{a.name} ({a.routing})")
    labels = ("ROF; joints MCP : PIP -- DIP -. (deg)", "push on the object (N)", "actuator tension (N)")
    for ax, label in zip(axes, labels, strict=True):
        ax.set_xlabel("actuator stroke (mm)")
        ax.set_ylabel(label, fontsize="small")
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    return axes
