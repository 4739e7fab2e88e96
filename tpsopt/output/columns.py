"""What each column of the results tables (``curve.csv``, ``starts.csv``, ``pareto.csv``, a
sweep's ``results.csv``, the paper's and the FEM's tables) and each key of a ``summary.json``
means, by the pattern of its name (units in the names: mm, N, deg, MPa, N mm). The reference
pages are made from it, and a column no pattern explains stops the documentation's build."""

from __future__ import annotations

import re

J = r"(?P<joint>MCP|PIP|DIP)"
T = r"(?P<tendon>FDP|FDS)"
P = r"(?P<pulley>[A-Za-z][A-Za-z0-9_]*)"

# (pattern of the whole name, meaning; {joint}, {tendon}, {pulley}, {rest} filled from the match)
COLUMNS = (
    # a loading's curve, state by state
    (r"tension_N", "the actuator tension of the more loaded tendon at this state, N"),
    (r"event", "what happened at this state: a step, a joint locking, a requested tension, release, reload"),
    (r"converged", "whether the equilibrium converged"),
    (rf"theta_{J}_deg", "the {joint} joint angle, deg"),
    (r"rof_deg", "range of flexion: the sum of the joint angles, deg"),
    (rf"tension_{T}_N", "the {tendon} tendon's tension, N"),
    (rf"moment_arm_{T}_{J}_mm", "the {tendon}'s moment arm about the {joint} joint, mm"),
    (rf"bowstringing_{T}_{J}_mm", "the {tendon}'s bowstringing at the {joint} joint (distance from the joint "
                                  "centre), mm"),
    (rf"bowstringing_{J}_mm", "bowstringing at the {joint} joint, the larger of the tendons', mm"),
    (rf"(?P<part>axial_|bending_|)stress_{P}_MPa", "{part}stress in pulley {pulley}, MPa"),
    (rf"taut_{P}", "whether flexible pulley {pulley}'s loop is taut"),
    (rf"tilt_{P}_deg", "flexible pulley {pulley}'s tilt, deg"),
    (rf"reach_{P}_mm", "flexible pulley {pulley}'s reach (bar above the bone), mm"),
    (rf"contact_moment_{J}_Nmm", "the joint moment of the object's pushes at the {joint} joint, N mm"),
    (rf"external_moment_{J}_Nmm", "the joint moment of the fixed loads at the {joint} joint, N mm"),
    (rf"path_length_{T}_mm", "the {tendon}'s path length from the ground pulley to its insertion, mm"),
    (r"spring_energy_Nmm", "energy stored in the joint springs, N mm"),
    (r"stored_energy_Nmm", "energy stored in the joint springs (and the extensor), N mm"),
    (rf"pulley_gap_{J}_mm", "the gap between the pulleys on either side of the {joint} joint (0: they meet), mm"),
    (rf"excursion_{T}_mm", "the {tendon}'s excursion: its path's shortening from 0 N, mm"),
    (rf"stroke_{T}_mm", "the actuator's stroke on the {tendon}: excursion plus cable and sheath stretch, mm"),
    (r"stroke_mm", "the actuator's stroke, mm"),
    (r"work_Nmm", "the actuator's work from 0 N, N mm"),
    (rf"locked_{J}", "whether the {joint} joint is at its limit"),
    (rf"lock_{J}_N", "the tension at which the {joint} joint locks, N (empty: it does not)"),
    (r"extensor_tension_N", "the extensor's tension, N"),
    # solve's starts, pareto's points
    (r"start", "the start's label (given, grid, random, screen, repaired, polished, tie-break, percentile)"),
    (r"ipopt_status", "IPOPT's return status"),
    (r"iterations", "IPOPT's iterations"),
    (r"objective", "the objective's value (the loading's where it verified)"),
    (r"verified_objective", "the objective of the design loaded from zero"),
    (r"verified", "whether the design, loaded from zero, meets every limit"),
    (r"program_objective", "the program's objective value"),
    (r"program_(?P<rest>.+)", "the program's (IPOPT's) value of {rest}"),
    (r"verified_(?P<rest>.+)", "{rest} of the design loaded from zero (worst over the scenarios)"),
    (r"complementarity_residual", "the largest joint-limit complementarity product at the optimum"),
    (r"note", "why a start or point did not count, or what it did"),
    (r"start_(?P<rest>.+)", "the start's free value {rest}, in its key's units"),
    (r"bound_(?P<rest>.+)", "the bound {rest} of this point of the front"),
    (r"status", "the point's or start's outcome"),
    (r"non_dominated", "whether no other verified point is at least as good in every objective"),
    (r"objective_(?P<rest>.+)", "the objective {rest} at this point"),
    (r"design_(?P<rest>.+)", "the design value {rest} (positions in mm from the proximal joint)"),
    (r"design", "the design's name"),
    # sweeps
    (r"sample", "the sample's index in the sweep"),
    (r"value:(?P<rest>.+)", "the swept value at {rest}, in its key's units"),
    (r"invalid", "why the sample is not a valid design (empty: valid)"),
    (r"name", "the design's name"),
    (r"failure", "why the loading failed (empty: it did not)"),
    (r"rof_(?P<rest>[0-9.]+)(N)?_deg", "the ROF at {rest} N, deg"),
    (r"rof_at_tension_deg", "the ROF at the design's loading tension, deg"),
    (r"bowstringing_mm", "the largest bowstringing over the joints limited, mm"),
    (r"bowstringing_joint", "the joint where the bowstringing is largest"),
    (r"pulley_stress_MPa", "the largest pulley stress, MPa"),
    (r"pulley_stress_at", "the pulley where the stress is largest"),
    (r"(?P<rest>grasp_force_N|fingertip_force_N|pinch_force_N|residual_flexion_deg|release_extends_N)",
     "{rest} (see the requirements reference)"),
    # the paper's tables
    (r"row", "Table 2's row"),
    (r"config", "the configuration's code (P/C/D per pulley, ~ flexible)"),
    (r"quantity", "the quantity compared"),
    (r"paper", "the paper's value"),
    (r"tpsopt", "tpsopt's value"),
    (r"difference", "tpsopt's value minus the paper's"),
    (r"tolerance", "the tolerance of the comparison (the paper's rounding)"),
    (r"contact_force_(?P<phalanx>proximal|middle|distal)_N", "the object's push on the {phalanx} phalanx, N"),
    (r"contact_gap_(?P<phalanx>proximal|middle|distal)_mm", "the gap between the {phalanx} phalanx and the object, "
                                                            "mm"),
    (r"contact_at_(?P<phalanx>proximal|middle|distal)_mm", "where the object touches (or is nearest) the {phalanx} "
                                                           "phalanx, mm along it from its proximal joint"),
    (r"within_tolerance", "whether the difference is within the tolerance"),
    (r"claim", "a claim in the paper's text"),
    (r"agrees", "whether tpsopt's model agrees with the claim"),
    (r"study", "the paper's study the design belongs to"),
    (r"file", "the design file"),
    # the FEM
    (rf"(?P<which>fem|prbm|difference)_theta_{J}_deg", "{which} {joint} angle, deg (difference: FEM minus PRBM)"),
    (r"(?P<which>fem|prbm|difference)_rof_deg", "{which} ROF, deg (difference: FEM minus PRBM)"),
    (r"load", "the FEM's load step"),
    (r"residual", "the Newton residual at the end of the step"),
    (r"cut", "how many times the step was cut"),
)
_COMPILED = tuple((re.compile(f"^{p}$"), m) for p, m in COLUMNS)


# A hand's curve (``simulate HAND.yaml``): its own columns, and every finger's and actuator's
# prefixed with its name (``index.rof_deg``, ``motor.stroke_mm``).
HAND_COLUMNS = {
    "load_fraction": "the fraction of the actuators' targets (tension or stroke) at this state",
    "object.force_x_N": "the fingers' total push on the object along x (distal), N",
    "object.force_y_N": "the fingers' total push on the object along y (dorsal), N",
    "object.force_z_N": "the fingers' total push on the object along z (across the hand), N",
    "object.grasp_force_N": "the sum of the magnitudes of the fingers' pushes on the object, N",
}
ACTUATOR_COLUMNS = {"tension_N": "its tension, N", "stroke_mm": "its stroke (the routing's weighted sum of the "
                    "tendons' excursions, plus its cable's stretch), mm", "work_Nmm": "its work so far, N mm"}


def hand_meaning(column: str, actuators=()) -> str | None:
    """What a hand curve's column means (``actuators``: the actuators' names), or None."""
    if column in HAND_COLUMNS:
        return HAND_COLUMNS[column]
    owner, _, rest = column.partition(".")
    if owner in actuators and rest in ACTUATOR_COLUMNS:
        return f"actuator {owner}: {ACTUATOR_COLUMNS[rest]}"
    if rest.startswith("excursion_"):
        return f"finger {owner}: how much the {rest.split('_')[1]} has shortened from rest, mm"
    inner = meaning(rest) if rest else None
    return f"finger {owner}: {inner}" if inner else None


def meaning(column: str) -> str | None:
    """What a column means (the first pattern that matches its whole name), or None."""
    for pattern, text in _COMPILED:
        match = pattern.match(column)
        if match:
            return text.format(**{k: (v or "").replace("_", " ") if k == "part" else (v or "")
                                  for k, v in match.groupdict().items()})
    return None
