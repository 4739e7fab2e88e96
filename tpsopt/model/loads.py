"""External loads and the extensor: joint moments from forces other than the flexor tendons.

A fixed external force F on a phalanx, at a point P on its axis, flexes each joint j proximal to
it by -(P - Z_j) x F (z component; flexion turns the finger clockwise), Z_j the joint's pivot
(its instantaneous centre with the ``arc`` model): the virtual work of F over the joint's
rotation. A dorsal extensor (a return tendon or elastic band) runs over the dorsum of every joint
up to its insertion at a constant moment arm r; its tension is preload + k r sum(theta_j) (its
elongation from the straight finger), and it extends each joint it spans by T_e r.
"""

from __future__ import annotations

from tpsopt.model import backend as bk
from tpsopt.names import LOAD_PARAMETERS, load_parameter


def extensor_tension_N(layout, params, state):
    """The extensor's tension, N: preload plus stiffness times r times the spanned joints' flexion."""
    r = params["extensor.moment_arm_mm"]
    flexion = 0.0
    for j in range(layout.extensor + 1):
        flexion = flexion + state[j]
    return params["extensor.preload_N"] + params["extensor.stiffness_N_per_mm"] * r * flexion


def load_point(geometry, params, k: int, phalanx: int):
    """World position of external load k (on its phalanx's axis), mm."""
    return geometry.frames[phalanx + 1].to_world((params[load_parameter(k, LOAD_PARAMETERS[0])], 0.0))


def external_moments_Nmm(layout, params, state, geometry, contacts=(), extra_force=None):
    """Flexion moment at each joint from the external loads, the object's pushes (``contacts``,
    from ``tpsopt.model.contact.contact_forces``), one ``extra_force`` (phalanx, point, force)
    and the extensor, N mm; None when the layout has none of them (the paper's model exactly)."""
    if layout.extensor is None and not layout.loads and not contacts and extra_force is None:
        return None
    moments = [0.0, 0.0, 0.0]
    forces = [(load_point(geometry, params, k, phalanx), phalanx,
               (params[load_parameter(k, "force_x_N")], params[load_parameter(k, "force_y_N")]))
              for k, phalanx in enumerate(layout.loads)]
    forces += [(point, phalanx, force) for phalanx, (_, point, force, _) in enumerate(contacts)]
    if extra_force is not None:
        phalanx, point, force = extra_force
        forces.append((point, phalanx, force))
    for point, phalanx, force in forces:
        for j in range(phalanx + 1):
            moments[j] = moments[j] - bk.cross(bk.sub(point, geometry.pivots[j]), force)
    if layout.extensor is not None:
        pull = extensor_tension_N(layout, params, state) * params["extensor.moment_arm_mm"]
        for j in range(layout.extensor + 1):
            moments[j] = moments[j] - pull
    return moments
