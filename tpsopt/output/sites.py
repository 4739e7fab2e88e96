"""Where an exported model's sites sit: the tendon's path points in each body's frame, for the
MuJoCo and OpenSim exports. Flexible pulleys cannot be slack loops there: they are fixed where
they sit in tpsopt's equilibrium at the export tension."""

from __future__ import annotations

import math

import numpy as np

from tpsopt.design.domain import Design
from tpsopt.model.geometry import finger_geometry
from tpsopt.solvers.loading import simulate
from tpsopt.solvers.model_inputs import layout_of, parameters_of

MM = 1e-3


def stiffness_Nm_per_rad(k_Nmm_per_deg: float) -> float:
    """N mm/deg to N m/rad: x 180/pi x 1e-3."""
    return k_Nmm_per_deg * 180 / math.pi * 1e-3


def local_sites(design: Design, tension_N: float | None = None, target: str = "MJCF"):
    """Every site in its body's frame (m), with the flexible pulleys where they sit at equilibrium.

    Returns ``(sites, note)``: ``sites`` maps a site name to (body index 0-3, x, y) and ``note``
    says how the flexible pulleys were placed.
    """
    layout = layout_of(design)
    params = parameters_of(design)
    tension = design.loading.tension_N if tension_N is None else tension_N
    state, note = _placed_state(design, layout, tension, target)
    note = _left_out_note(layout, target, note)
    # local coordinates do not depend on the joint angles (for either joint model): the straight finger
    state[:3] = 0.0
    geometry = finger_geometry(layout, params, state)
    sites = {"ground": (0, geometry.ground[0] * MM, geometry.ground[1] * MM)}
    origin_x = [0.0, 0.0, params["length_proximal_mm"], params["length_proximal_mm"] + params["length_middle_mm"]]
    for i, p in enumerate(layout.pulleys):
        g = geometry.pulleys[i]
        for corner, point in (("Q", g.q), ("S", g.s)):
            sites[f"{p.name}_{corner}"] = (g.body, (point[0] - origin_x[g.body]) * MM, point[1] * MM)
    for t in layout.tendons:
        body = t.insertion_phalanx + 1
        point = geometry.insertions[t.name]
        sites[f"{t.name}_insertion"] = (body, (point[0] - origin_x[body]) * MM, point[1] * MM)
    return sites, note


def _placed_state(design: Design, layout, tension: float, target: str):
    """The model state that places the flexible pulleys (the loading's at ``tension``), and its note."""
    state = np.zeros(layout.state_size)
    if not layout.flexible:
        return state, ""
    result = simulate(design, tension_N=tension)
    if result.failure:
        raise RuntimeError(f"cannot place the flexible pulleys: {result.failure}")
    names = ", ".join(layout.pulleys[i].name for i in layout.flexible)
    return result.state_at(tension), (f"flexible pulleys ({names}) cannot be slack loops in {target}: they are "
                                      f"exported as fixed sites where they sit in tpsopt's equilibrium at "
                                      f"{tension:g} N")


def _left_out_note(layout, target: str, note: str) -> str:
    """The export's note, with what the engine's model leaves out (the arc joints' curvature, ...)."""
    if layout.joint_model == "arc":
        arc = (f"the arc joints (flexures bending at constant curvature) are exported as their pin equivalent, "
               f"hinges at the flexure centres: {target} joints rotate about a fixed axis")
        note = f"{note}; {arc}" if note else arc
    left_out = [what for what, present in (("the extensor", layout.extensor is not None),
                                          ("external loads", layout.loads),
                                          ("the object", layout.contact and target != "MJCF"),
                                          ("the hyperextension stops", layout.extension_stops and target != "MJCF"))
                if present]
    if left_out:
        extra = f"{' and '.join(left_out)} {'is' if len(left_out) == 1 else 'are'} not exported to {target}"
        note = f"{note}; {extra}" if note else extra
    return note


def tendon_site_names(layout, tendon) -> list[str]:
    """A tendon's sites in path order: the ground pulley, each pulley's Q and S, the insertion."""
    return ["ground"] + [f"{layout.pulleys[i].name}_{c}" for i in tendon.pulleys for c in ("Q", "S")] + \
        [f"{tendon.name}_insertion"]
