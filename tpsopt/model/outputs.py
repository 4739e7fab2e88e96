"""Bowstringing and pulley stress (Section 2.2 of the paper), and every named output of a state.

Bowstringing B_jt: distance from joint centre Z_j to the tendon chord that spans the joint,
clamped to the chord's ends (the paper's Eq. for B_21). The chord runs between the nearest
corners that hold the tendon: stiff pulleys, insertions, the ground pulley and taut flexible
pulleys; slack flexible ones are skipped.

Pulley stress, Eq. (9) of the paper, summed over the tendons that pass a pulley:
sigma_axial = sum_t T_t (cos phi1 + cos phi2) / (w D),
sigma_bending = sum_t h T_t (sin phi1 - sin phi2) (w/2) / I with I = D w^3 / 12,
sigma_net = |sigma_axial| + |sigma_bending|; phi1, phi2 measured from the pulley's direction.
"""

from __future__ import annotations

from tpsopt.model import backend as bk
from tpsopt.model.contact import along_phalanx
from tpsopt.model.energy import spring_energy_Nmm
from tpsopt.model.loads import extensor_tension_N
from tpsopt.model.pulley import is_taut, passing_tendons
from tpsopt.model.statics import RAD_PER_DEG, evaluate, release_onset_N
from tpsopt.model.tendon import path_length, pulley_segments, q_index, spanning_index
from tpsopt.names import JOINTS, PHALANGES, bowstringing_column, stress_column, theta_column


def chord_foot(point, start, end):
    """The point of the segment [start, end] nearest ``point`` (mm)."""
    along = bk.sub(end, start)
    t = bk.clip(bk.dot(bk.sub(point, start), along) / bk.dot(along, along), 0.0, 1.0)
    return bk.add(start, bk.scale(along, t))


def clamped_distance(point, start, end):
    """Distance from ``point`` to the segment [start, end], mm."""
    return bk.norm(bk.sub(point, chord_foot(point, start, end)))


def _select(condition, point, other):
    return (bk.where(condition, point[0], other[0]), bk.where(condition, point[1], other[1]))


def spanning_chord(path, joint, taut):
    """Ends of the tendon chord spanning ``joint``, skipping corners of slack flexible pulleys.

    ``taut`` maps each flexible pulley's index to its taut flag (a boolean or a symbolic one).
    """
    k = spanning_index(path, joint)
    start = path[0].position
    for point in path[1 : k + 1]:
        start = _select(taut[point.pulley], point.position, start) if point.pulley in taut else point.position
    end = path[-1].position
    for point in reversed(path[k + 1 : -1]):
        end = _select(taut[point.pulley], point.position, end) if point.pulley in taut else point.position
    return start, end


def pulley_angles(path, pulley, direction):
    """The paper's phi1 and phi2 of a tendon at a pulley, rad (Eq. 3 of the paper)."""
    u1, u2 = pulley_segments(path, pulley)
    phi1 = bk.atan2(bk.cross(u1, direction), bk.dot(u1, direction))
    phi2 = bk.atan2(bk.cross(direction, u2), bk.dot(direction, u2))
    return phi1, phi2


def pulley_stress_MPa(layout, statics, params, pulley):
    """Axial, bending and net stress at the base of one pulley, MPa (Eq. 9 of the paper).

    Tendons that do not pass the pulley contribute nothing (the paper's T2 = 0).
    """
    name = layout.pulleys[pulley].name
    h, w, depth = (params[f"{name}.{k}"] for k in ("height_mm", "width_mm", "depth_mm"))
    direction = statics.geometry.pulleys[pulley].direction
    axial, bending = 0.0, 0.0
    for tendon in passing_tendons(layout, pulley):
        path = statics.paths[tendon]
        phi1, phi2 = pulley_angles(path, pulley, direction)
        tension, ratio = statics.tensions_N[tendon], 1.0  # the paper's Eq. 9: one tension on both sides
        if statics.segment_factors is not None:  # friction: the segments arriving at Q and leaving S
            q = q_index(path, pulley)
            factors = statics.segment_factors[tendon]
            tension, ratio = tension * factors[q - 1], factors[q + 1] / factors[q - 1]  # ratio 1.0 exactly at mu = 0
        axial = axial + tension * (bk.cos(phi1) + ratio * bk.cos(phi2)) / (w * depth)
        bending = bending + h * tension * (bk.sin(phi1) - ratio * bk.sin(phi2)) * (w / 2) / (depth * w**3 / 12)
    return axial, bending, bk.fabs(axial) + bk.fabs(bending)


def state_outputs(layout, params, state, tension_N, fds_share, log_ratios=None):
    """Every reported quantity of one state, by column name (units in the names); ``log_ratios``
    (per tendon, each corner's log tension ratio) for a state of a release, else the pull's.

    Works on numbers and on CasADi symbols alike; the order of the keys is fixed by the layout.
    """
    st = evaluate(layout, params, state, tension_N, fds_share, log_ratios)
    out = {}
    for j, joint in enumerate(JOINTS):
        out[theta_column(joint)] = state[j] / RAD_PER_DEG
    out["rof_deg"] = (state[0] + state[1] + state[2]) / RAD_PER_DEG
    for t in layout.tendons:
        out[f"tension_{t.name}_N"] = st.tensions_N[t.name]
        if layout.friction:  # what friction leaves of it at the insertion
            out[f"tension_{t.name}_insertion_N"] = st.segment_tension_N(t.name, len(st.paths[t.name]) - 2)
    out.update(_beyond_the_paper(layout, params, state, st, fds_share))
    taut = {}
    for k, i in enumerate(layout.flexible):
        _, mu = st.flexible[k]
        taut[i] = is_taut(mu, state[3 + 2 * k])
    for t in layout.tendons:
        for j, joint in enumerate(JOINTS):
            if layout.spans(t, j):
                out[f"moment_arm_{t.name}_{joint}_mm"] = st.moment_arms_mm[t.name, j]
    out.update(_bowstringing(layout, st, taut))
    for i, pulley in enumerate(layout.pulleys):
        axial, bending, net = pulley_stress_MPa(layout, st, params, i)
        out[stress_column(pulley.name)] = net
        out[f"axial_stress_{pulley.name}_MPa"] = axial
        out[f"bending_stress_{pulley.name}_MPa"] = bending
    for k, i in enumerate(layout.flexible):
        name = layout.pulleys[i].name
        out[f"taut_{name}"] = bk.where(taut[i], 1.0, 0.0)
        out[f"tilt_{name}_deg"] = state[4 + 2 * k] / RAD_PER_DEG
        out[f"reach_{name}_mm"] = state[3 + 2 * k] * params[f"{name}.height_mm"]
    for j, joint in enumerate(JOINTS):
        out[f"contact_moment_{joint}_Nmm"] = st.contact_moment_Nmm[j]
    for t in layout.tendons:
        out[f"path_length_{t.name}_mm"] = path_length(st.paths[t.name])
    out["spring_energy_Nmm"] = spring_energy_Nmm(layout, params, state, st.geometry,
                                                 st.tensions_N[layout.tendons[0].name])
    out.update(pulley_gaps(layout, st.paths))
    return out


def _bowstringing(layout, st, taut) -> dict:
    """Bowstringing of each tendon at each joint it spans and the worst at each joint, mm."""
    out = {}
    for j, joint in enumerate(JOINTS):
        worst = None
        for t in layout.tendons:
            if layout.spans(t, j):
                start, end = spanning_chord(st.paths[t.name], j, taut)
                b = clamped_distance(st.geometry.joints[j], start, end)
                out[f"bowstringing_{t.name}_{joint}_mm"] = b
                worst = b if worst is None else bk.fmax(worst, b)
        if worst is not None:
            out[bowstringing_column(joint)] = worst
    return out


def _beyond_the_paper(layout, params, state, st, fds_share) -> dict:
    """With friction, where a release from this state starts to extend; with an extensor its
    tension; with loads or an extensor their joint moments."""
    out = {}
    if layout.friction:  # released from this state, the finger holds it down to this tension
        out["release_extends_N"] = release_onset_N(layout, params, st, fds_share)
    if layout.extensor is not None:
        out["extensor_tension_N"] = extensor_tension_N(layout, params, state, st.geometry,
                                                       st.tensions_N[layout.tendons[0].name])
    if st.external_moment_Nmm is not None:
        for j, joint in enumerate(JOINTS):
            out[f"external_moment_{joint}_Nmm"] = st.external_moment_Nmm[j]
    if st.contacts:
        total = 0.0
        for i, (gap, point, _, f) in enumerate(st.contacts):
            name = PHALANGES[i]
            out[f"contact_force_{name}_N"] = f
            out[f"contact_gap_{name}_mm"] = gap
            out[f"contact_at_{name}_mm"] = along_phalanx(st.geometry, i, point)
            total = total + f
        out["grasp_force_N"] = total
        out["fingertip_force_N"] = st.contacts[-1][3]  # the distal phalanx's
    return out


def pulley_gaps(layout, paths) -> dict:
    """``pulley_gap_{joint}_mm``: the shortest tendon between two pulleys across each joint
    (:func:`pulley_gap`), for the joints where there is one."""
    out = {}
    for j, joint in enumerate(JOINTS):
        gaps = [gap for t in layout.tendons if layout.spans(t, j)
                for gap in [pulley_gap(paths[t.name], j)] if gap is not None]
        if gaps:
            out[f"pulley_gap_{joint}_mm"] = gaps[0] if len(gaps) == 1 else bk.fmin(gaps[0], gaps[1])
    return out


def pulley_gap(path, joint):
    """Length of the tendon between two pulleys on either side of a joint, mm: where it reaches
    zero the pulleys' bars meet and block the joint. None where the segment spanning the joint
    does not run from a pulley to a pulley on the next phalanx."""
    k = spanning_index(path, joint)
    a, b = path[k], path[k + 1]
    if a.pulley is None or b.pulley is None or b.body != a.body + 1:
        return None
    return bk.norm(bk.sub(b.position, a.position))
