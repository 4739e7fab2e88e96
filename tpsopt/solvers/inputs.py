"""From a validated design to the model's inputs: its :class:`~tpsopt.model.layout.Layout` and parameters."""

from __future__ import annotations

import numpy as np

from tpsopt.design.schema import Design, passes
from tpsopt.model.layout import Layout, PulleyLayout, TendonLayout
from tpsopt.names import JOINTS


def layout_of(design: Design) -> Layout:
    """The static structure of a design: pulleys in path order, and which ones each tendon passes."""
    pulleys = tuple(PulleyLayout(p.name, p.phalanx_index, p.flexible) for p in design.pulleys)
    tendons = tuple(
        TendonLayout(
            name,
            ins.phalanx_index,
            tuple(i for i, p in enumerate(design.pulleys) if passes(p, ins)),
        )
        for name, ins in design.tendons
    )
    return Layout(pulleys, tendons)


def parameters_of(design: Design) -> dict[str, float]:
    """Parameter values by name, in the units of the names (see ``Layout.parameter_names``)."""
    f = design.finger
    params = {
        "length_proximal_mm": f.lengths_mm[0],
        "length_middle_mm": f.lengths_mm[1],
        "length_distal_mm": f.lengths_mm[2],
        "flexure_length_mm": f.flexure_length_mm,
        "bone_width_mm": f.bone_width_mm,
        "ground_x_mm": f.ground_pulley_mm[0],
        "ground_y_mm": f.ground_pulley_mm[1],
    }
    for j, joint in enumerate(JOINTS):
        params[f"stiffness_{joint}_Nmm_per_deg"] = f.stiffness_Nmm_per_deg[j]
        params[f"neutral_{joint}_deg"] = f.neutral_deg[j]
        params[f"limit_{joint}_deg"] = f.limits_deg[j]
    for p in design.pulleys:
        for key in ("at_mm", "height_mm", "width_mm", "depth_mm"):
            params[f"{p.name}.{key}"] = getattr(p, key)
    for name, ins in design.tendons:
        for key in ("at_mm", "height_mm", "width_mm"):
            params[f"{name}.insertion.{key}"] = getattr(ins, key)
    return params


def parameter_vector(design: Design, layout: Layout | None = None) -> np.ndarray:
    """The parameters as a vector in the order of ``layout.parameter_names()``."""
    layout = layout or layout_of(design)
    params = parameters_of(design)
    return np.array([params[n] for n in layout.parameter_names()], dtype=float)
