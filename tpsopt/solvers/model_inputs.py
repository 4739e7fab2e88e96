"""From a validated design to the model's inputs: its :class:`~tpsopt.model.layout.Layout` and parameters."""

from __future__ import annotations

import numpy as np

from tpsopt.design.domain import Design, passes
from tpsopt.model.layout import Layout, PulleyLayout, TendonLayout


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
    extensor = design.extensor.phalanx_index if design.extensor is not None else None
    return Layout(pulleys, tendons, design.finger.joint_model, design.has_friction, extensor,
                  tuple(load.phalanx_index for load in design.loads), design.finger.extension_limits_deg is not None,
                  design.grasped.kind if design.grasped is not None else None,
                  design.extensor is not None and design.extensor.spool_ratio is not None)


def parameters_of(design: Design) -> dict[str, float]:
    """Parameter values by name, in the units of the names (see ``Layout.parameter_names``)."""
    return design.values()


def parameter_vector(design: Design, layout: Layout | None = None) -> np.ndarray:
    """The parameters as a vector in the order of ``layout.parameter_names()``."""
    layout = layout or layout_of(design)
    params = parameters_of(design)
    return np.array([params[n] for n in layout.parameter_names()], dtype=float)
