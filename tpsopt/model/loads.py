"""External loads and the extensor: joint moments from forces other than the flexor tendons.

A fixed external force F on a phalanx, at a point P on its axis, flexes each joint j proximal to
it by -(P - Z_j) x F (z component; flexion turns the finger clockwise), Z_j the joint's pivot
(its instantaneous centre with the ``arc`` model): the virtual work of F over the joint's
rotation. A dorsal extensor (a return tendon or elastic band) runs over the dorsum of every joint
up to its insertion at a constant moment arm r; its tension is preload + k e with e = r sum(theta_j)
its elongation from the straight finger, and it extends each joint it spans by T_e r.

Wound on the flexor's spool (``spool_ratio`` rho, the extensor's spool radius over the flexor's),
the motor pays the extensor out by rho times what it pulls the flexor in, from the straight finger:
e = r sum(theta_j) - rho (L_straight - L + c T), L the wound flexor's path length (L_straight on the
straight finger, its flexible loops slack), c T its cable's stretch. A cable cannot push: the
tension is max(0, preload + k e).
"""

from __future__ import annotations

from tpsopt.model import backend as bk
from tpsopt.model.geometry import finger_geometry
from tpsopt.model.tendon import path_length, tendon_path
from tpsopt.names import LOAD_PARAMETERS, SPOOL_PARAMETERS, load_parameter


def wound_flexor(layout):
    """The flexor an extensor shares its spool with: the FDP, or the FDS where it is alone."""
    return layout.tendons[0]


def straight_length_mm(layout, params):
    """The wound flexor's path length on the straight finger through its stiff corners, mm (its
    flexible loops slack there: the path passes as if they were not there)."""
    state = [0.0, 0.0, 0.0, *([0.5, 0.0] * len(layout.flexible)), *([0.0] * (3 if layout.contact else 0))]
    path = tendon_path(wound_flexor(layout), finger_geometry(layout, params, state))
    return path_length([p for p in path if p.pulley is None or p.pulley not in layout.flexible])


def extensor_elongation_mm(layout, params, state, geometry=None, flexor_tension_N=0.0):
    """The extensor's elongation from the straight finger, mm: r times the spanned joints' flexion,
    less what a shared spool paid out (``geometry``: the state's, for the wound flexor's path)."""
    flexion = 0.0
    for j in range(layout.extensor + 1):
        flexion = flexion + state[j]
    elongation = params["extensor.moment_arm_mm"] * flexion
    if layout.spool:
        ratio, compliance = (params[k] for k in SPOOL_PARAMETERS)
        pulled = straight_length_mm(layout, params) - path_length(tendon_path(wound_flexor(layout), geometry)) \
            + compliance * flexor_tension_N
        elongation = elongation - ratio * pulled
    return elongation


def extensor_tension_N(layout, params, state, geometry=None, flexor_tension_N=0.0):
    """The extensor's tension, N: preload plus stiffness times its elongation (at least 0 on a spool)."""
    e = extensor_elongation_mm(layout, params, state, geometry, flexor_tension_N)
    tension = params["extensor.preload_N"] + params["extensor.stiffness_N_per_mm"] * e
    return bk.fmax(tension, 0.0) if layout.spool else tension


def load_point(geometry, params, k: int, phalanx: int):
    """World position of external load k (on its phalanx's axis), mm."""
    return geometry.frames[phalanx + 1].to_world((params[load_parameter(k, LOAD_PARAMETERS[0])], 0.0))


def external_moments_Nmm(layout, params, state, geometry, contacts=(), extra_force=None, flexor_tension_N=0.0):
    """Flexion moment at each joint from the external loads, the object's pushes (``contacts``,
    from ``tpsopt.model.contact.contact_forces``), one ``extra_force`` (phalanx, point, force)
    and the extensor (``flexor_tension_N``: the wound flexor's, for a shared spool), N mm; None when
    the layout has none of them (the paper's model exactly)."""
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
        pull = extensor_tension_N(layout, params, state, geometry, flexor_tension_N) * params["extensor.moment_arm_mm"]
        for j in range(layout.extensor + 1):
            moments[j] = moments[j] - pull
    return moments
