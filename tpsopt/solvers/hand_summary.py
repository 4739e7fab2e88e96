"""A hand loading's results from its states (``tpsopt.solvers.hand``): each finger's outputs,
each actuator's tension, stroke and work, and the JSON-ready summary (per finger, per actuator,
the object, and where each finger first touched the object, found on the hand's equations)."""

from __future__ import annotations

import numpy as np

from tpsopt.model.contact import PHALANX_COUNT, contact_index
from tpsopt.names import JOINTS, PHALANGES, bowstringing_column, stress_column, theta_column
from tpsopt.solvers.actuation import actuator_check, path_integral
from tpsopt.solvers.functions import contact_function
from tpsopt.solvers.loading import RESIDUAL_TOLERANCE
from tpsopt.solvers.newton import crossing

TOUCH_N = 1e-9  # a push below this is no touch (the contact unknowns converge to ~1e-12 N when clear)


def summarize_hand(result) -> dict:
    """The summary of :func:`tpsopt.solvers.hand.simulate_hand`'s result."""
    hand, run = result.hand, result.run
    out = {"name": hand.name, "control": hand.control,
           ("tension_N" if hand.control == "tension" else "stroke_mm"): dict(hand.targets),
           "steps": hand.steps, "states": len(result.events), "converged": result.failure is None,
           "failure": result.failure}
    if not len(result.lam):
        return out
    touches = {f.name: touch_events(result, f) for f in run.fingers if f.layout.contact}
    out["actuators"] = {a.name: _actuator_entry(result, a, -1) for a in hand.actuators}
    out["fingers"] = {f.name: _finger_entry(result, f, touches.get(f.name)) for f in run.fingers}
    if hand.grasped is not None:
        out["object"] = _object_entry(result)
        order = sorted(((t["touch"]["load_fraction"], name) for name, t in touches.items() if t.get("touch")))
        out["first_touch"] = order[0][1] if order else None
        out["touch_order"] = [name for _, name in order]
        out["fingertip_touch_spread_mm"] = touch_spread(hand, touches)
    return out


def _actuator_entry(result, a, k: int) -> dict:
    columns = result.actuators[a.name]
    entry = {"routing": a.routing, "tension_N": float(columns["tension_N"][k]),
             "stroke_mm": float(columns["stroke_mm"][k]), "work_Nmm": float(columns["work_Nmm"][k]),
             "tendons": []}
    for i, b in enumerate(a.branches):
        y = result.outputs[b.finger]
        entry["tendons"].append({"finger": b.finger, "tendon": b.tendon,
                                 "tension_N": float(y[f"tension_{b.tendon}_N"][k]),
                                 "excursion_mm": float(y[f"excursion_{b.tendon}_mm"][k]),
                                 **({"ratio": a.ratios[i]} if a.ratios else {})})
    if a.friction:
        entry["friction"] = {"coefficient": a.friction, "wrap_deg": a.wrap_deg}
    if a.cable.force_N is not None or a.cable.travel_mm is not None:
        entry["limits"] = actuator_check(a.cable, float(np.max(columns["tension_N"])),
                                         float(np.max(columns["stroke_mm"])))
    return entry


def _finger_entry(result, f, touch) -> dict:
    y, k = result.outputs[f.name], -1
    names = f.run.evaluators.output_names
    bw = {j: float(y[bowstringing_column(j)][k]) for j in JOINTS if bowstringing_column(j) in names}
    stress = {p.name: float(y[stress_column(p.name)][k]) for p in f.layout.pulleys}
    entry = {"base_mm": list(f.base_mm), "theta_deg": {j: float(y[theta_column(j)][k]) for j in JOINTS},
             "rof_deg": float(y["rof_deg"][k]),
             "bowstringing_mm": max(bw.values()), "bowstringing_joint": max(bw, key=bw.get),
             "pulley_stress_MPa": max(stress.values()) if stress else 0.0,
             "pulley_stress_at": max(stress, key=stress.get) if stress else None,
             "tensions_N": {t.name: float(y[f"tension_{t.name}_N"][k]) for t in f.layout.tendons},
             "excursion_mm": {t.name: float(y[f"excursion_{t.name}_mm"][k]) for t in f.layout.tendons},
             "locks": _locks(result, f)}
    if f.name in result.run.pinches:
        entry["pinch"] = result.run.pinches[f.name]
    if f.layout.contact:
        entry["contacts_N"] = {p: float(y[f"contact_force_{p}_N"][k]) for p in PHALANGES}
        entry["grasp_force_N"] = float(y["grasp_force_N"][k])
        entry.update(touch or {})
    return entry


def _locks(result, f) -> dict:
    """Where each of the finger's joints locked: the load fraction and the actuators' strokes there."""
    out = {}
    for k, event in enumerate(result.events):
        parts = event.split()
        if parts[0] == "lock" and parts[1] == f.name:
            out[parts[2]] = {"load_fraction": float(result.lam[k]), **_drive_state(result, k)}
    return out


def _drive_state(result, k: int) -> dict:
    return {"stroke_mm": {a: float(c["stroke_mm"][k]) for a, c in result.actuators.items()},
            "tension_N": {a: float(c["tension_N"][k]) for a, c in result.actuators.items()}}


def touch_events(result, f) -> dict:
    """Where the finger first touches the object (any phalanx) and where its fingertip (distal
    phalanx) does: the load fraction to 1e-9 (``tpsopt.solvers.newton.crossing`` on the least of gap -
    push over the phalanges, positive before the touch and not after), with the actuators' strokes and
    tensions there."""
    run, out = result.run, {}
    contacts = contact_function(f.layout)
    for key, phalanges in (("touch", list(range(PHALANX_COUNT))), ("fingertip_touch", [PHALANX_COUNT - 1])):
        rows = [f.start + contact_index(f.layout, i) for i in phalanges]

        def measure(z, rows=rows, phalanges=phalanges):
            gaps = np.asarray(contacts(z[f.start: f.stop], f.run.p)).ravel()[[5 * i for i in phalanges]]
            return float(np.min(gaps - z[rows]))

        touching = (result.states[rows] > TOUCH_N).any(axis=0)
        if not touching.any():
            continue
        k = int(np.argmax(touching))
        lam, z = 0.0, result.states[:, 0]
        if k:
            lock = result.locked[:, k - 1]
            found = crossing(lambda z, t, lock=lock: run.solve(z, t, lock), result.states[:, k - 1],
                             float(result.lam[k - 1]), float(result.lam[k]), measure, RESIDUAL_TOLERANCE)
            lam, z = found if found is not None else (float(result.lam[k]), result.states[:, k])
        first = [PHALANGES[i] for i, r in zip(phalanges, rows, strict=True) if z[r] > TOUCH_N]
        gaps = np.asarray(contacts(z[f.start: f.stop], f.run.p)).ravel()[[5 * i for i in phalanges]]
        out[key] = {"load_fraction": float(lam), "phalanx": first[0] if first else PHALANGES[phalanges[
            int(np.argmin(gaps))]], **_strokes_at(result, z)}
    return out


def _strokes_at(result, z) -> dict:
    """The actuators' strokes (mm) and tensions (N) at one hand state."""
    run = result.run
    column = np.asarray(z)[:, None]
    columns = actuator_columns(run, np.zeros(1), column, finger_outputs(run, column), ("start",))
    return {"stroke_mm": {a: float(c["stroke_mm"][0]) for a, c in columns.items()},
            "tension_N": {a: float(c["tension_N"][0]) for a, c in columns.items()}}


def touch_spread(hand, touches) -> dict:
    """Per actuator driving two or more fingers, all of whose fingertips touched: the spread of the
    actuator's stroke at their fingertip touches, mm (0: they close together)."""
    out = {}
    for a in hand.actuators:
        fingers = sorted({b.finger for b in a.branches})
        strokes = [touches.get(f, {}).get("fingertip_touch", {}).get("stroke_mm", {}).get(a.name) for f in fingers]
        if len(fingers) > 1 and all(s is not None for s in strokes):
            out[a.name] = float(max(strokes) - min(strokes))
    return out


def _object_entry(result) -> dict:
    g, forces = result.hand.grasped, result.object_forces
    total, moment = forces["force_N"][:, -1], forces["moment_Nmm"][:, -1]
    return {"kind": g.kind, "diameter_mm": g.diameter_mm, "centre_mm": [float(v) for v in result.hand.object_centre_mm],
            "force_from_fingers_N": [float(v) for v in total], "grasp_force_N": float(forces["grasp_force_N"][-1]),
            "moment_about_centre_Nmm": [float(v) for v in moment],
            "support_reaction_N": [float(-v) for v in total], "support_moment_Nmm": [float(-v) for v in moment],
            "contacts": {f: [{"phalanx": p, "force_N": [float(v) for v in c["force_N"][i, :, -1]],
                              "at_mm": [float(v) for v in c["at_mm"][i, :, -1]]} for i, p in enumerate(PHALANGES)
                             if np.linalg.norm(c["force_N"][i, :, -1]) > TOUCH_N]
                         for f, c in forces["contacts"].items()}}


def finger_outputs(run, states) -> dict:
    """Each finger's named outputs at the hand's states, and each tendon's excursion (mm)."""
    out = {}
    tensions = states[run.size - len(run.actuators):]
    for f, drive in zip(run.fingers, run.drives, strict=True):
        pulls = np.zeros((len(f.layout.tendons), states.shape[1]))
        for k, d in enumerate(drive):
            if d:
                pulls[k] = d[1] * tensions[d[0]]
        names = [t.name for t in f.layout.tendons]
        tension = pulls.max(axis=0)
        share = (pulls[names.index("FDS")] / np.maximum(pulls.sum(axis=0), 1e-300) if len(names) == 2 else
                 np.full(states.shape[1], 1.0 if names == ["FDS"] else 0.0))
        if len(names) == 2:
            share = np.where(pulls.sum(axis=0) > 0, share, f.run.share)
        y = np.asarray(f.run.evaluators.outputs(states[f.start: f.stop], f.run.p, tension[None, :], share[None, :]))
        columns = dict(zip(f.run.evaluators.output_names, y, strict=True))
        for t, length0 in zip(f.layout.tendons, run.finger_lengths0(f), strict=True):
            columns[f"excursion_{t.name}_mm"] = length0 - columns[f"path_length_{t.name}_mm"]
        out[f.name] = columns
    return out


def actuator_columns(run, lam, states, outputs, events) -> dict:
    """Per actuator: its tension (N), its stroke (mm: the routing's weighted sum of the tendons'
    excursions plus its cable's stretch) and its work (N mm, the integral of tension over stroke)."""
    out = {}
    tensions = states[run.size - len(run.actuators):]
    for i, a in enumerate(run.hand.actuators):
        stroke = run.compliance[i] * tensions[i]
        for b in a.branches:
            stroke = stroke + b.stroke_weight * outputs[b.finger][f"excursion_{b.tendon}_mm"]
        work = path_integral(lam, tensions[i], stroke, events) if len(lam) > 1 else np.zeros(len(lam))
        out[a.name] = {"tension_N": tensions[i], "stroke_mm": stroke, "work_Nmm": work}
    return out
