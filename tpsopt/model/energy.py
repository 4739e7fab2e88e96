"""Energy stored in the finger's springs, for the actuator's energy balance (issue: the actuator's side).

The loading is quasi-static, so the work the tendons do on the bones goes into the joints' springs,
the extensor and the potential of the fixed loads: the joint limits, hyperextension stops, the
inextensible flexible-pulley loops and a frictionless rigid object do no work (they do not move
where they push). Per state, from the straight finger:

    E = sum_j K_j (theta_j - theta_j0)^2 / 2 + (P e + k e^2 / 2) - sum_loads F . x_load,

with e = r sum(theta) the extensor's elongation (``tpsopt.model.loads``), P its preload and k its
stiffness. Differences of E between states are what a loading stores.
"""

from __future__ import annotations

from tpsopt.model import backend as bk
from tpsopt.model.loads import extensor_elongation_mm, load_point
from tpsopt.model.statics import RAD_PER_DEG, stiffness_Nmm_per_rad
from tpsopt.names import JOINTS, load_parameter


def spring_energy_Nmm(layout, params, state, geometry, flexor_tension_N=0.0):
    """Energy in the joints' springs, the extensor and the fixed loads' potential at ``state``, N mm."""
    energy = 0.0
    for j, joint in enumerate(JOINTS):
        bent = state[j] - params[f"neutral_{joint}_deg"] * RAD_PER_DEG
        energy = energy + 0.5 * stiffness_Nmm_per_rad(params, j) * bent * bent
    if layout.extensor is not None:
        preload, k = params["extensor.preload_N"], params["extensor.stiffness_N_per_mm"]
        stretch = extensor_elongation_mm(layout, params, state, geometry, flexor_tension_N)
        if layout.spool:  # slack below zero tension: no energy stored past there
            stretch = bk.where(k > 0, bk.fmax(stretch, -preload / bk.fmax(k, 1e-12)), stretch)
        energy = energy + preload * stretch + 0.5 * k * stretch * stretch
    for k, phalanx in enumerate(layout.loads):
        point = load_point(geometry, params, k, phalanx)
        force = (params[load_parameter(k, "force_x_N")], params[load_parameter(k, "force_y_N")])
        energy = energy - bk.dot(force, point)
    return energy
