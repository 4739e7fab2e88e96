"""Results as text for the terminal: readable summaries and tables, one function per command."""

from __future__ import annotations

import numpy as np

from tpsopt.names import JOINTS


def format_summary(summary: dict) -> str:
    """A loading summary as a small readable table."""
    if summary.get("control") == "stroke":
        return format_stroke_summary(summary)
    lines = [summary["name"]]
    tensions = ", ".join(f"{k} {v:.3g} N" for k, v in summary["tensions_N"].items())
    lines.append(f"  loaded to {summary['tension_N']:g} N in the more loaded tendon ({tensions})")
    if summary["stiffness_from"].startswith("flexures"):
        k = "  ".join(f"{j} {v:.3f}" for j, v in summary["stiffness_Nmm_per_deg"].items())
        lines.append(f"  joint stiffness     {k} N mm/deg, from the flexures: K = E I / L")
    for t, left in summary.get("tension_at_insertion_N", {}).items():
        share = left / summary["tensions_N"][t] if summary["tensions_N"][t] else float("nan")
        lines.append(f"  friction leaves {left:.3g} N of the {t} tension at its insertion ({share:.0%})")
    for t, rof in summary["rof_deg"].items():
        lines.append(f"  ROF at {t:>5} N       {rof:7.1f} deg")
    lines += _external_lines(summary)
    lines += _state_lines(summary)
    needed = summary.get("tension_for_rof_N")
    if needed:
        lines.append(f"  tension for ROF     {'  '.join(f'{r} deg {t:.3f} N' for r, t in needed.items())} (actuator)")
    lines += _actuator_lines(summary)
    lines.append(f"  {summary['states']} states, largest equilibrium residual {summary['max_residual_Nmm']:.1e} N mm")
    release = summary.get("release")
    if release:
        lines.append(_release_line(release))
    return "\n".join(lines)


def format_stroke_summary(summary: dict) -> str:
    """A stroke-controlled loading's summary (``simulate --stroke``) as a small readable table."""
    lines = [summary["name"], f"  stroke-controlled to {summary['stroke_target_mm']:g} mm of the "
             f"{summary['driven_tendon']} (tension {summary['tension_N']:.3f} N there, at most "
             f"{summary['peak_tension_N']:.3f} N on the way)"]
    for s, rof in summary["rof_deg"].items():
        lines.append(f"  at {s:>6} mm         ROF {rof:7.1f} deg, tension {summary['tension_at_stroke_N'][s]:.3f} N")
    lines += _state_lines(summary)
    if summary["lock_stroke_mm"]:
        locks = "  ".join(f"{j} {s:.2f} mm" for j, s in summary["lock_stroke_mm"].items())
        lines.append(f"  locked at stroke    {locks}")
    for f in summary["folds"]:
        jump = (f"; tension control would jump to {f['jumps_to_stroke_mm']:.2f} mm ({f['jumps_to_rof_deg']:.1f} deg)"
                if f["jumps_to_stroke_mm"] is not None else "; tension control finds no equilibrium beyond it")
        lines.append(f"  fold (snap-through) at {f['stroke_mm']:.2f} mm, {f['tension_N']:.3f} N, "
                     f"ROF {f['rof_deg']:.1f} deg{jump}")
    lines += _actuator_lines(summary)
    lines.append(f"  {summary['states']} states, largest equilibrium residual {summary['max_residual_Nmm']:.1e} N mm")
    return "\n".join(lines)


def format_hand_summary(summary: dict) -> str:
    """A hand loading's summary (``simulate HAND.yaml``): each actuator, each finger and the object."""
    unit = "N" if summary["control"] == "tension" else "mm"
    targets = summary["tension_N" if unit == "N" else "stroke_mm"]
    lines = [summary["name"], f"  {summary['control']}-controlled to "
             + ", ".join(f"{a} {v:g} {unit}" for a, v in targets.items())]
    for name, a in summary.get("actuators", {}).items():
        lines += _hand_actuator_lines(name, a)
    for name, f in summary.get("fingers", {}).items():
        lines += _hand_finger_lines(name, f)
    g = summary.get("object")
    if g:
        force = ", ".join(f"{v:.3f}" for v in g["force_from_fingers_N"])
        lines.append(f"  object ({g['kind']} {g['diameter_mm']:g} mm): grasp force {g['grasp_force_N']:.3f} N, the "
                     f"fingers' push [{force}] N, held by its support")
        lines.append(f"  touch order: {' then '.join(summary['touch_order']) or 'no finger'}")
        for a, spread in summary["fingertip_touch_spread_mm"].items():
            lines.append(f"  fingertips on {a} touch within {spread:.3f} mm of its stroke of each other")
    lines.append(f"  {summary['states']} states")
    return "\n".join(lines)


def format_hand_solve(summary: dict) -> str:
    """A solved hand problem (``solve HAND-PROBLEM.yaml``): the ratio, IPOPT's status, the spread
    the program and the verifying loading found, and what the loading violates."""
    r, solver = summary["ratios"], summary["solver"]
    ratios = ", ".join(f"{v:.6f}" + (f" (in [{lo:g}, {hi:g}], from {s:g})" if lo < hi else " (fixed)")
                       for v, (lo, hi), s in zip(r["values"], r["bounds"], r["start"], strict=True))
    lines = [summary["name"], f"  {r['actuator']}'s ratios {ratios}",
             f"  IPOPT {solver['status']} in {solver['iterations']} iterations"]
    (sense, name), = summary["objective"].items()
    if name in ("tension", "stroke"):
        lines.append(f"  {sense} {name}: {summary['verified_value']:.6g} {summary['unit']} (the actuator's, at "
                     f"{summary['tension_N']:.6g} N, verified by the loading)")
    else:
        program = summary["program_value"] if name == "fingertip_touch_spread" else -summary["program_value"]
        lines.append(f"  {sense} {name.replace('_', ' ')}: {summary['verified_value']:.4g} {summary['unit']} "
                     f"verified by the loading (the program's {program:.4g})")
    lines += [f"  violates: {v}" for v in summary["violations"]]
    lines.append("  verified: " + ("yes" if summary["verified"] else "no"))
    return "\n".join([*lines, format_hand_summary(summary["hand"])])


def _hand_actuator_lines(name: str, a: dict) -> list[str]:
    tendons = ", ".join(f"{t['finger']} {t['tendon']} {t['tension_N']:.3g} N" for t in a["tendons"])
    lines = [f"  actuator {name} ({a['routing']}): tension {a['tension_N']:.3f} N, stroke {a['stroke_mm']:.2f} mm, "
             f"work {a['work_Nmm']:.1f} N mm; {tendons}"]
    if "limits" in a:
        short = "yes" if a["limits"]["meets"] else "no, " + "; ".join(a["limits"]["short_of"])
        lines.append(f"    within its limits: {short}")
    return lines


def _hand_finger_lines(name: str, f: dict) -> list[str]:
    angles = "  ".join(f"{j} {round(v, 6) + 0.0:5.1f}" for j, v in f["theta_deg"].items())  # no "-0.0"
    locks = ", ".join(f"{j} at {v['load_fraction']:.3f}" for j, v in f["locks"].items()) or "none"
    lines = [f"  finger {name:<8} ROF {f['rof_deg']:6.1f} deg ({angles}), Bw {f['bowstringing_mm']:.2f} mm at "
             f"{f['bowstringing_joint']}, stress {f['pulley_stress_MPa']:.2f} MPa; locked: {locks}"]
    if "grasp_force_N" in f:
        touch = f.get("touch")
        where = (f"first touch ({touch['phalanx']}) at " + ", ".join(f"{a} {s:.3f} mm" for a, s in
                                                                     touch["stroke_mm"].items())
                 if touch else "never touches the object")
        lines.append(f"    pushes {f['grasp_force_N']:.3f} N on the object; {where}")
    held = f.get("pinch")
    if held:
        verdict = (f"holds to {held['end_N']:.3g} N ({held['fingertip_normal_N']:.3g} N normal, friction needed "
                   f"{held['friction_needed']:.3g})" if held["holds"] else
                   f"slips at {held['slips_at_N']:.4g} N" if held["slips_at_N"] is not None else
                   f"lifts off at {held['lifts_off_at_N']:.4g} N" if held["lifts_off_at_N"] is not None else
                   f"stops: {held['failure']}")
        lines.append(f"    fingertip held by friction {held['friction']:g} from {held['onset_N']:.4g} N: {verdict}")
    return lines


def format_fit(result) -> str:
    """A fit's estimates with their 95 % intervals, the residuals and the warnings."""
    lines = [f"{result.design.name}: fit {'converged' if result.converged else 'did not converge'} (IPOPT "
             f"{result.status}, {result.iterations} iterations)",
             f"  {'parameter':<30}{'start':>10}{'estimate':>12}{'95% interval':>26}"]
    for k, v in result.estimate.items():
        lo, hi = result.interval[k]
        lines.append(f"  {k:<30}{result.start[k]:>10.4g}{v:>12.6g}   [{lo:.6g}, {hi:.6g}]")
    rms = "  ".join(f"{k} {v:.3g}" for k, v in result.rms.items())
    loaded = "  ".join(f"{k} {v:.3g}" for k, v in result.loaded_rms.items())
    lines.append(f"  residual RMS        {rms} (loaded from zero: {loaded or 'none'})")
    lines.append(f"  condition number of the scaled sensitivities {result.condition:.3g}")
    lines += [f"  warning: {w}" for w in result.warnings]
    return "\n".join(lines)


def _actuator_lines(summary: dict) -> list[str]:
    """Excursion, stroke, work and where it went; the actuator's limits where given."""
    excursion = "  ".join(f"{t} {e:.2f}" for t, e in summary["excursion_mm"].items())
    lines = [f"  excursion (mm)      {excursion}   stroke {summary['stroke_mm']:.2f} mm"]
    strokes = summary.get("stroke_for_rof_mm")
    if strokes:
        lines.append(f"  stroke for ROF      {'  '.join(f'{r} deg {s:.2f} mm' for r, s in strokes.items())}")
    lost = f", dissipated {summary['dissipated_Nmm']:.1f}" if "dissipated_Nmm" in summary else ""
    lines.append(f"  work {summary['work_Nmm']:.1f} N mm: stored {summary['stored_energy_Nmm']:.1f}{lost} "
                 f"(balance {summary['energy_balance_Nmm']:.1e})")
    actuator = summary.get("actuator")
    if actuator:
        limits = ", ".join(f"{v:.4g} {u}" for v, u in ((actuator["delivers_N"], "N"),
                                                       (actuator["delivers_mm"], "mm")) if v is not None)
        verdict = "meets it" if actuator["meets"] else "short of: " + "; ".join(actuator["short_of"])
        lines.append(f"  actuator            {limits}: {verdict}")
    return lines


def _state_lines(summary: dict) -> list[str]:
    """The final state: joint angles, locks, bowstringing and stress with the critical ones, taut pulleys."""
    angles = "  ".join(f"{j} {a:.1f}" for j, a in summary["theta_deg"].items())
    lines = [f"  joint angles (deg)  {angles}"]
    if summary["lock_tension_N"]:
        locks = "  ".join(f"{j} at {t:.2f} N" for j, t in summary["lock_tension_N"].items())
        lines.append(f"  locked              {locks}")
    by_joint = "  ".join(f"{j} {b:.2f}" for j, b in summary["bowstringing_by_joint_mm"].items())
    lines.append(f"  bowstringing (mm)   {by_joint}   critical {summary['bowstringing_mm']:.2f} at "
                 f"{summary['bowstringing_joint']}")
    if summary["stress_by_pulley_MPa"]:
        by_pulley = "  ".join(f"{p} {s:.2f}" for p, s in summary["stress_by_pulley_MPa"].items())
        lines.append(f"  pulley stress (MPa) {by_pulley}   critical {summary['pulley_stress_MPa']:.2f} at "
                     f"{summary['pulley_stress_at']}")
    if summary["taut"]:
        lines.append("  flexible pulleys    " + "  ".join(f"{p} {'taut' if t else 'slack'}"
                                                      for p, t in summary["taut"].items()))
    return lines


CONTACT_SHOWN_N = 1e-6  # a push below this is listed as no contact (the relaxation leaves ~1e-8 N)


def _external_lines(summary: dict) -> list[str]:
    """With an extensor or loads: the ROF they leave at 0 N and their joint moments."""
    if "residual_flexion_deg" not in summary:
        return []
    extensor = ""
    if "extensor_tension_N" in summary:
        least, most = summary["extensor_tension_range_N"]
        extensor = f", extensor at {summary['extensor_tension_N']:.3g} N ({least:.3g} to {most:.3g} N over the motion)"
    moments = "  ".join(f"{j} {m:.2f}" for j, m in summary["external_moment_Nmm"].items())
    lines = [f"  ROF at     0 N       {summary['residual_flexion_deg']:7.1f} deg (with no pull)",
             f"  external moments    {moments} N mm (flexing){extensor}"]
    if "contacts" in summary:
        touching = "  ".join(f"{p} {c['force_N']:.3g} N at {c['at_mm']:.1f} mm" for p, c in summary["contacts"].items()
                             if c["force_N"] > CONTACT_SHOWN_N) or "none"
        lines.append(f"  grasp force         {summary['grasp_force_N']:.3g} N (normal, frictionless): {touching}")
        if "pinch" in summary:
            lines.append(_pinch_line(summary["pinch"]))
        if summary.get("grasp_share_N"):
            parts = "  ".join(f"{k} {v:.3g} N" for k, v in summary["grasp_share_N"].items())
            lines.append(f"  grasp from          {parts}")
    return lines


def _pinch_line(p: dict) -> str:
    """The fingertip held where it touched (friction): its force at the end, and whether it holds."""
    if p["onset_N"] is None:
        return "  fingertip held     it does not touch the object"
    end = (f"at {p['end_N']:.3g} N it pushes {p['fingertip_normal_N']:.3g} N, {p['fingertip_tangential_N']:+.3g} N "
           f"along the surface (needs friction {p['friction_needed']:.3g} of {p['friction']:g})")
    if p["holds"]:
        verdict = "holds"
    elif p["slips_at_N"] is not None:
        verdict = f"slips at {p['slips_at_N']:.4g} N"
    elif p["lifts_off_at_N"] is not None:
        verdict = f"lifts off at {p['lifts_off_at_N']:.4g} N"
    else:
        verdict = p["failure"]
    return f"  fingertip held     from {p['onset_N']:.4g} N where it touched: {end}; {verdict}"


def _release_line(release: dict) -> str:
    """What followed the loading: where the finger starts to extend, the hysteresis, what is left."""
    then = ", ".join(f"{t:g}" for t in release["then_tensions_N"])
    if release["release_failure"]:
        return f"  then to {then} N: {release['release_failure']}"
    parts = [f"ROF up to {release['hysteresis_deg']:.1f} deg above the loading's at equal tension (hysteresis)"]
    if release["extends_below_N"] is not None:
        parts.insert(0, f"the finger holds until {release['extends_below_N']:.3g} N")
    if release["residual_flexion_deg"] is not None:
        parts.append(f"{round(release['residual_flexion_deg'], 1) + 0.0:.1f} deg left at 0 N")
    return f"  then to {then} N: " + ", ".join(parts)


def table2_markdown(table2) -> str:
    """Table 2 as "paper / tpsopt" per quantity, one line per row, in Markdown.

    A flag marks a value outside tolerance (x) or not comparable (!, the paper's flexible-pulley stresses).
    """
    head = ("| row | design | ROF at 5 N (deg) | ROF at 8 N, rows 1-2 at 6.4 N (deg) | Bw (mm) | PS (MPa) |\n"
            "|---|---|---|---|---|---|\n")
    lines = []
    for n, group in table2.groupby("row", sort=True):
        cells = []
        for q, digits in zip(group.itertuples(), (1, 1, 2, 2), strict=True):
            unknown = q.within_tolerance is None or q.within_tolerance != q.within_tolerance  # None or NaN
            flag = " !" if unknown else ("" if q.within_tolerance else " x")
            where = q.quantity.split(" at ")[1].split(" (")[0] if q.quantity[:2] in ("Bw", "PS") else ""
            cells.append(f"{q.paper:.{digits - 1}f} / {q.tpsopt:.{digits}f}{flag} {where}".rstrip())
        lines.append(f"| {n} | {group['config'].iloc[0]} | " + " | ".join(cells) + " |")
    return head + "\n".join(lines) + "\n"


def format_pareto(result) -> str:
    t = result.table
    lines = [f"{result.problem.name}: {len(t)} points, {int(t['verified'].sum())} verified, "
             f"{int(t['non_dominated'].sum())} on the front ({result.seconds:.1f} s)"]
    cols = [c for c in t if c.startswith("bound_")] + [c for c in t if c.startswith("objective_")] + [
        "verified_bowstringing_mm", "verified_pulley_stress_MPa", "verified", "non_dominated", "status"]
    lines.append(t[cols].to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    lines.append("  verified: loaded from zero, and meets its bounds (an unverified point is not a result); "
                 "non_dominated: on the front")
    return "\n".join(lines)


def largest_difference(table, up_to_rof_deg: float) -> tuple[float, float]:
    """Largest |PRBM - FEM| ROF difference (deg) while the FEM's ROF is at most ``up_to_rof_deg``, and where."""
    part = table[table["fem_rof_deg"] <= up_to_rof_deg]
    k = int(np.argmax(np.abs(part["difference_rof_deg"].to_numpy())))
    return float(part["difference_rof_deg"].iloc[k]), float(part["tension_N"].iloc[k])


def format_fem(design, table, fem, up_to_rof_deg: float) -> str:
    f = design.finger
    stiffness = ", ".join(f"{j} {k:.3f}" for j, k in zip(JOINTS, f.stiffness_Nmm_per_deg, strict=True))
    steps = fem.log.steps
    worst, at = largest_difference(table, up_to_rof_deg)
    last = table.iloc[-1]
    lines = [f"{design.name}: FEM ({len(steps)} Newton solves, {sum(s['cut'] for s in steps)} cut steps, "
             f"at most {max(s['iterations'] for s in steps)} iterations, largest final residual "
             f"{max(s['residual'] for s in steps if not s['cut']):.1e}); {fem.stopped}",
             f"  PRBM stiffness K = E I / L (N mm/deg): {stiffness}",
             f"  at {last['tension_N']:.3g} N: ROF FEM {last['fem_rof_deg']:.1f} deg, "
             f"PRBM {last['prbm_rof_deg']:.1f} deg",
             f"  largest PRBM - FEM difference up to {up_to_rof_deg:g} deg of FEM ROF: {worst:+.2f} deg "
             f"(at {at:.3g} N)"]
    return "\n".join(lines)


def format_sweep(summary: dict) -> str:
    """A sweep's counts, reasons and best designs."""
    lines = [f"{summary['name']}: {summary['designs']:,} designs, {summary['evaluated']:,} evaluated, "
             f"{summary['invalid']:,} invalid, {summary['failed']:,} failed, {summary['feasible']:,} within the "
             f"constraints ({summary['seconds']:.1f} s; {summary['resumed_chunks']} chunks were on disk already)"]
    for reason, count in list(summary["invalid_by_reason"].items())[:5]:
        lines.append(f"  invalid {count:>7,}: {reason}")
    for reason, count in list(summary["failed_by_reason"].items())[:5]:
        lines.append(f"  failed  {count:>7,}: {reason}")
    rof = summary.get("rof_column")
    for name, row in summary.get("best", {}).items():
        values = ", ".join(f"{k[len('value:'):]} = {v:.2f}" for k, v in row.items()
                           if k.startswith("value:") and isinstance(v, float))
        lines.append(f"  {name:18s} ROF {row[rof]:.1f} deg, Bw {row['bowstringing_mm']:.2f} mm, "
                     f"PS {row['pulley_stress_MPa']:.2f} MPa ({values})")
    if "non_dominated" in summary:
        lines.append(f"  non-dominated (ROF, Bw, PS): {summary['non_dominated']['count']} designs")
    if "rof_percentiles_deg" in summary:
        lines.append("  ROF percentiles " + ", ".join(f"{k[1:]}th {v:.1f} deg"
                                                     for k, v in summary["rof_percentiles_deg"].items()))
    return "\n".join(lines)


def _fmt(values: dict, digits: int = 2) -> str:
    return "  ".join(f"{k} {v:.{digits}f}" for k, v in values.items())


def _failed_lines(summary: dict) -> list[str]:
    lines = [f"{summary['name']}: no verified optimum ({summary['starts']} starts)"]
    worst = summary.get("least_infeasible")
    if worst:
        broken = ", ".join(f"{k} by {v:.3g}" for k, v in worst["violations"].items()) or "none"
        lines.append(f"  least infeasible verified point ({worst['start']}): ROF {worst['rof_deg']:.1f} deg, "
                     f"Bw {worst['bowstringing_mm']:.2f} mm, PS {worst['pulley_stress_MPa']:.2f} MPa; "
                     f"violates {broken}")
    return lines


def _loading_lines(summary: dict) -> list[str]:
    load = summary["loading"]
    locks = ", ".join(f"{j} at {t:.2f} N" for j, t in load["lock_tension_N"].items())
    lines = [f"  ROF {summary['rof_deg']:.1f} deg at {summary['tension_N']:.3g} N; "
             + (f"locked {locks}" if locks else "no joint locked")]
    if "robust" in summary and "nominal" in summary["robust"]:
        r = summary["robust"]
        corner, size = r["worst_stiffness_multipliers"], r["worst_size"]
        over = [f"stiffness x {r['stiffness_band'][0]:g}..{r['stiffness_band'][1]:g}"] \
            if r["stiffness_band"] != [1.0, 1.0] else []
        if "hand_lengths_mm" in r:
            over.append(f"hands of {', '.join(f'{h:.0f}' for h in r['hand_lengths_mm'])} mm")
        elif r["sizes"] != [1.0]:
            over.append(f"hand sizes x {', '.join(f'{s:g}' for s in r['sizes'])}")
        lines.append(f"  {', '.join(over)}:  nominal / worst case (where: stiffness multipliers MCP PIP DIP, size)")
        for q, label in (("rof_deg", "ROF (deg)"), ("bowstringing_mm", "Bw (mm)"),
                         ("pulley_stress_MPa", "PS (MPa)")):
            lines.append(f"    {label:10s} {r['nominal'][q]:8.2f} / {r['worst_case'][q]:8.2f}   "
                         f"({' '.join(f'{m:g}' for m in corner[q])}, x{size[q]:g})")
        lines += _population_lines(r)
        lines.append("  (the per-joint values below are the nominal finger's)")
    lines.append(f"  bowstringing (mm)   {_fmt(load['bowstringing_by_joint_mm'])}   critical "
                 f"{load['bowstringing_by_joint_mm'][load['bowstringing_joint']]:.2f} at {load['bowstringing_joint']}")
    if load.get("stress_by_pulley_MPa"):
        lines.append(f"  pulley stress (MPa) {_fmt(load['stress_by_pulley_MPa'])}   critical "
                     f"{load['stress_by_pulley_MPa'][load['pulley_stress_at']]:.2f} at {load['pulley_stress_at']}")
    return lines


def _population_lines(robust: dict) -> list[str]:
    """Each hand size's values side by side (nominal stiffness), smallest hand first."""
    rows = sorted((s for s in robust["scenarios"] if s["stiffness_multipliers"] == [1.0, 1.0, 1.0]),
                  key=lambda s: s["size"])
    if len(rows) < 2:
        return []
    by_hand = "hand_length_mm" in rows[0]
    lines = [f"    {'hand (mm)' if by_hand else 'size':>10s} {'ROF (deg)':>10s} {'Bw (mm)':>8s} {'PS (MPa)':>9s} "
             f"{'stroke (mm)':>12s}"]
    for s in rows:
        where = f"{s['hand_length_mm']:10.1f}" if by_hand else f"{s['size']:10.3g}"
        lines.append(f"    {where} {s['rof_deg']:10.2f} {s['bowstringing_mm']:8.2f} {s['pulley_stress_MPa']:9.2f} "
                     f"{s.get('stroke_mm', float('nan')):12.2f}")
    return lines


def _binding_lines(summary: dict) -> list[str]:
    from tpsopt.design.requirements import ACTIVE  # (the catalogue: where a report needs it, not in a simulate)

    b = summary["binding"]
    lines = []
    if b["constraints"]:
        lines.append(f"  {'constraint':24s} {'limit':>9s} {'value':>11s} {'margin':>11s}")
        for key, c in b["constraints"].items():
            lines.append(f"  {key:24s} {c['limit']:9.3f} {c['value']:11.5f} {c['margin']:+11.5f}"
                         f"{'  active' if c['active'] else ''}")
    for r in summary.get("spec_requirements", []):
        active = r["margin"] <= ACTIVE * max(abs(r["limit"]), 1.0)
        lines.append(f"  {r['requirement'] + ' (' + r['unit'] + ')':24s} {r['limit']:9.3f} {r['value']:11.5f} "
                     f"{r['margin']:+11.5f}{'  active' if active else ''}")
    for path, f in b["free_at_bounds"].items():
        lines.append(f"  {path} = {f['value']:.2f}, at its {f['bound']} bound")
    return lines


def _confidence_lines(summary: dict) -> list[str]:
    from tpsopt.design import requirements as catalogue

    a, quantity = summary["agreement"], summary["objective"]["quantity"]
    unit = catalogue.OBJECTIVES[quantity].unit
    lines = [f"  starts: {summary['verified_starts']} of {summary['starts']} verified; {a['starts_at_best']} reached "
             f"the best within {a['tie_tolerance']:g} {unit}"]
    planned = summary.get("multistart") or {}
    if planned.get("stopped_early"):
        lines[-1] += (f" (stopped after {planned['run']} of {planned['planned']} planned starts: "
                      f"{planned['agree']} agreed on the best)")
    screen = summary.get("screen")
    if screen and screen["samples"]:
        best = "none feasible" if screen["best_objective"] is None else f"best {screen['best_objective']:.2f} {unit}"
        lines[-1] += (f"; screen: {screen['samples']} Sobol samples, {screen['feasible']} feasible, {best}, "
                      f"{screen['starts']} starts")
    t = summary["tie_break"]
    if t:
        lines.append(f"  tie-break: within {t['tolerance']:g} {unit} of the best ({t['best_objective']:.3f} {unit}), "
                     f"the least pulley stress: {t['stress_MPa']:.2f} vs {t['best_stress_MPa']:.2f} MPa, giving up "
                     f"{t['gave_up']:.4f} {unit}")
    lines += [f"  warning: {w}" for w in summary["warnings"]]
    return lines


def format_solve(summary: dict) -> str:
    """The final table of ``solve``: objective, the loading, what binds, how sure it is, the design."""
    from tpsopt.design import requirements as catalogue

    if not summary["verified"]:
        return "\n".join(_failed_lines(summary) + [f"  warning: {w}" for w in summary["warnings"]])
    o = summary["objective"]
    unit = catalogue.OBJECTIVES[o["quantity"]].unit
    how = (f"IPOPT {summary['ipopt_status']}, {summary['iterations']} iterations, complementarity residual "
           f"{summary['complementarity_residual']:.1e}") if summary["status"] == "verified optimum" else \
        summary["status"].removeprefix("verified ").replace("screened design", "the screened design as it is")
    over = "" if o.get("percentile") is None else f"percentile {o['percentile']:g} over the hands; "
    lines = [f"{summary['name']}: {o['sense']} {o['quantity']} = {o['value']:.3f} {unit} ({over}verified by "
             f"loading from zero; {how})"]
    lines += _loading_lines(summary) + _binding_lines(summary)
    release = summary.get("release")
    if release and not release["release_failure"]:
        limit = next((v for k, v in summary["constraints"].items()
                      if k in catalogue.CATALOGUE and catalogue.requirement(k).stage == "release"), None)
        shown = f" (limit {limit:g} N)" if limit is not None else ""
        lines.append(f"  released step by step: it holds until {release['extends_below_N']:.6g} N{shown}, "
                     f"ROF up to {release['hysteresis_deg']:.1f} deg above the loading's at equal tension")
    lines += _confidence_lines(summary)
    lines.append("  design: " + ", ".join(f"{k} = {v:.2f}" for k, v in summary["design"].items()))
    if "solve_seconds" in summary:
        lines.append(f"  {summary['solve_seconds']:.2f} s")
    return "\n".join(lines)


def format_check(result) -> str:
    """A pass/fail table, one row per requirement, with the suggested change under each failure."""
    band = f", worst case over stiffness x {result.band[0]:g}..{result.band[1]:g}" if result.band else ""
    lines = [f"{result.design.name} against {result.spec.name}{band}: {'PASS' if result.passed else 'FAIL'}",
             f"  {'requirement':44s} {'value':>9s} {'limit':>9s} {'margin':>9s}  result"]
    for r in result.requirements:
        value = "not reached" if r.value == float("inf") else f"{r.value:9.2f}"
        shown = "" if r.value == float("inf") else f"{r.margin:+9.2f}"
        lines.append(f"  {r.name + ' (' + r.unit + ')':44s} {value:>9s} {r.limit:9.2f} {shown:>9s}  "
                     f"{'pass' if r.passed else 'FAIL'}")
        if r.suggestion:
            lines += [f"      {line}" for line in suggestion_lines(r)]
    return "\n".join(lines)


def suggestion_lines(requirement) -> list[str]:
    """A failing requirement's suggestion: the change, its simulated effect and what it costs."""
    s = requirement.suggestion
    if not s.get("parameter"):
        return [f"suggestion: {s['change']}"]
    outcome = "fixes it" if s["fixes"] else "improves it"
    lines = [f"suggestion: {s['change']}; simulated: {s['simulated_value']:.2f} {requirement.unit}, {outcome}"]
    broken = s.get("breaks") or []
    if broken:
        lines.append("  but it breaks " + "; ".join(broken))
    return lines
