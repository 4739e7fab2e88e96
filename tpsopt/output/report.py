"""Results to text and files: readable summaries, and the files a run writes into its folder."""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from tpsopt.names import JOINTS
from tpsopt.output import plots
from tpsopt.output.folders import output_folder, write_json


def format_summary(summary: dict) -> str:
    """A loading summary as a small readable table."""
    lines = [summary["name"]]
    tensions = ", ".join(f"{k} {v:.3g} N" for k, v in summary["tensions_N"].items())
    lines.append(f"  loaded to {summary['tension_N']:g} N in the more loaded tendon ({tensions})")
    if summary["stiffness_from"].startswith("flexures"):
        k = "  ".join(f"{j} {v:.3f}" for j, v in summary["stiffness_Nmm_per_deg"].items())
        lines.append(f"  joint stiffness     {k} N mm/deg, from the flexures: K = E I / L")
    for t, rof in summary["rof_deg"].items():
        lines.append(f"  ROF at {t:>5} N       {rof:7.1f} deg")
    angles = "  ".join(f"{j} {a:.1f}" for j, a in summary["theta_deg"].items())
    lines.append(f"  joint angles (deg)  {angles}")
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
    lines.append(f"  {summary['states']} states, largest equilibrium residual {summary['max_residual_Nmm']:.1e} N mm")
    return "\n".join(lines)


def write_simulation(result, folder) -> None:
    """``curve.csv``, ``summary.json`` and ``flexion.png`` into ``folder``, all or nothing."""
    with output_folder(folder) as out:
        curve = result.curve.copy()
        curve.insert(2, "converged", result.failure is None)
        curve.to_csv(out / "curve.csv", index=False)
        write_json(out / "summary.json", result.summary)
        fig, axes = plt.subplots(1, 2, figsize=(9, 3.4), layout="constrained")
        plots.plot_curve(result.curve, ax=axes[0], label=result.design.name)
        axes[0].set_title(result.design.name, fontsize="small")
        plots.plot_joint_angles(result.curve, ax=axes[1])
        plots.save(fig, out / "flexion.png")
        write_drawing(result, [result.summary["tension_N"]], out / "finger.png")


def write_drawing(result, tensions, path) -> None:
    """A drawing of the finger at the given tensions (overlaid) into ``path``."""
    from tpsopt.output.drawing import shapes_at_tensions

    ax = plots.draw_finger(shapes_at_tensions(result, tensions))
    ax.set_title(result.design.name, fontsize="small")
    plots.save(ax, path)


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
            flag = " !" if pd.isna(q.within_tolerance) else ("" if q.within_tolerance else " x")
            where = q.quantity.split(" at ")[1].split(" (")[0] if q.quantity[:2] in ("Bw", "PS") else ""
            cells.append(f"{q.paper:.{digits - 1}f} / {q.tpsopt:.{digits}f}{flag} {where}".rstrip())
        lines.append(f"| {n} | {group['config'].iloc[0]} | " + " | ".join(cells) + " |")
    return head + "\n".join(lines) + "\n"


def _render(job) -> None:
    from tpsopt.output import figures

    name, args, path = job
    fig = getattr(figures, name)(*args)
    if path.stem in VECTOR_FIGURES:
        fig.savefig(path.with_suffix(".svg"), metadata={"Date": None})
    plots.save(fig, path)


# Figures also written as SVG, for print: the paper's main comparison figures.
VECTOR_FIGURES = ("fdp_flexion", "c_and_a_pulleys")


def render_all(jobs) -> None:
    """Draw and save figures (``(figures function, args, path)``) on every core: matplotlib is the
    slow part of ``reproduce``. Falls back to one process where forking is not available."""
    workers = min(len(jobs), os.cpu_count() or 1)
    if workers > 1 and "fork" in multiprocessing.get_all_start_methods():
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork")) as pool:
            list(pool.map(_render, jobs))
    else:
        for job in jobs:
            _render(job)


def write_reproduction(study, reference, folder) -> str:
    """Everything ``reproduce`` writes, into ``folder`` all or nothing; returns the printed report."""
    from tpsopt.studies import paper

    table2 = paper.table2_comparison(study, reference)
    configs = paper.configurations(study)
    claims = paper.claims(study)
    text = paper.summary_text(table2, claims, configs)
    by_folder = {name: {stem: r.curve for stem, r in study.folder(name).items()} for name in paper.STUDIES}

    def named(folder_name):
        return {study.get(f"{folder_name}/{stem}.yaml").design.name: c for stem, c in by_folder[folder_name].items()}

    with output_folder(folder) as out:
        table2.to_csv(out / "table2.csv", index=False)
        (out / "table2.md").write_text(table2_markdown(table2))
        configs.to_csv(out / "configurations.csv", index=False)
        claims.to_csv(out / "claims.csv", index=False)
        (out / "report.txt").write_text(text + "\n")
        jobs = [("fdp_grid", (by_folder["fdp-grid"], y), out / f"{name}.png")
                for y, name in (("rof_deg", "fdp_flexion"), ("bowstringing_max_mm", "fdp_bowstringing"),
                                ("stress_max_MPa", "fdp_stress"))]
        jobs.append(("fds_grid", (by_folder["fds-grid"],), out / "fds.png"))
        jobs.append(("studies", ({"C-pulley height (e = 4 mm)": named("c-pulley-height"),
                                  "C-pulley location (h_c = 2 mm)": named("c-pulley-location"),
                                  "A-pulley width": named("a-pulley-width"),
                                  "A-pulley height": named("a-pulley-height")},), out / "c_and_a_pulleys.png"))
        jobs.append(("studies", ({"combined actuation": named("combined"),
                                  "literature designs": named("literature")},), out / "combined_and_literature.png"))
        render_all(jobs)
        recommended = study.get("combined/CD~=CD~=C-both.yaml")
        write_drawing(recommended, [2.0, 4.0, 6.4], out / "finger_recommended.png")
    return text


def starts_table(result) -> pd.DataFrame:
    """One row per start: IPOPT status, iterations, the program's and the verified objective."""
    rows = []
    for s in result.starts:
        rows.append({"start": s.label, "ipopt_status": s.status, "iterations": s.iterations,
                     "objective": s.objective, "verified_objective": s.verified.get("objective"),
                     "verified": s.is_verified,
                     **{f"program_{k}": v for k, v in s.program.items()},
                     **{f"verified_{k}": v for k, v in s.verified.items() if k != "objective"},
                     "complementarity_residual": s.complementarity, "note": s.note,
                     **{f"start_{k}": v for k, v in s.values.items()}})
    return pd.DataFrame(rows)


def format_solve(summary: dict) -> str:
    """The final table of ``solve``: objective, constraints with margins, design values."""
    if not summary["verified"]:
        lines = [f"{summary['name']}: no verified optimum ({summary['starts']} starts)"]
        worst = summary.get("least_infeasible")
        if worst:
            broken = ", ".join(f"{k} by {v:.3g}" for k, v in worst["violations"].items()) or "none"
            lines.append(f"  least infeasible verified point ({worst['start']}): ROF {worst['rof_deg']:.1f} deg, "
                         f"Bw {worst['bowstringing_mm']:.2f} mm, PS {worst['pulley_stress_MPa']:.2f} MPa; "
                         f"violates {broken}")
        return "\n".join(lines)
    o = summary["objective"]
    unit = {"rof": "deg", "tension": "N", "bowstringing": "mm", "pulley_stress": "MPa"}[o["quantity"]]
    lines = [f"{summary['name']}: {o['sense']} {o['quantity']} = {o['value']:.2f} {unit} (verified by loading "
             f"from zero; IPOPT {summary['ipopt_status']}, {summary['iterations']} iterations, complementarity "
             f"residual {summary['complementarity_residual']:.1e})"]
    if summary["tie_break"]:
        lines.append(f"  {summary['tie_break']}")
    lines.append(f"  ROF {summary['rof_deg']:.1f} deg at {summary['tension_N']:.3g} N, "
                 f"Bw {summary['bowstringing_mm']:.2f} mm, PS {summary['pulley_stress_MPa']:.2f} MPa")
    if summary["margins"]:
        lines.append("  constraint margins: " + ", ".join(f"{k} {v:+.3f}" for k, v in summary["margins"].items()))
    lines.append("  design: " + ", ".join(f"{k} = {v:.2f}" for k, v in summary["design"].items()))
    lines.append(f"  {summary['verified_starts']} of {summary['starts']} starts verified, "
                 f"{summary['solve_seconds']:.2f} s")
    return "\n".join(lines)


def write_solve(result, folder) -> None:
    """``design.yaml``, ``summary.json``, ``starts.csv``, the drawing and the curves, all or nothing."""
    import yaml

    best = result.best
    with output_folder(folder) as out:
        (out / "design.yaml").write_text(f"# The optimum of {result.problem.source or result.problem.name}, "
                                         "as a plain design file.\n" + yaml.safe_dump(best.design.to_dict(),
                                                                                     sort_keys=False))
        write_json(out / "summary.json", result.summary)
        starts_table(result).to_csv(out / "starts.csv", index=False)
        write_drawing(best.result, [best.design.loading.tension_N], out / "finger.png")
        fig, ax = plt.subplots(figsize=(5, 3.6), layout="constrained")
        plots.plot_curve(result.start_result.curve, ax=ax, label="start design", ls="--", color="0.4")
        plots.plot_curve(best.result.curve, ax=ax, label="optimum", color="tab:blue")
        ax.legend(fontsize="small")
        ax.set_title(result.problem.name, fontsize="small")
        plots.save(fig, out / "flexion.png")


def write_pareto(result, folder) -> None:
    """``pareto.csv``, ``front.png`` (with the P/C/D grid where the problem has one), ``gallery.png``."""
    from tpsopt.optimize.pareto import BOUND_QUANTITY, OBJECTIVE_QUANTITY
    from tpsopt.output.drawing import shapes_at_tensions

    table = result.table
    objective = "verified_" + OBJECTIVE_QUANTITY[result.problem.objective[1]]
    quantities = ["verified_" + BOUND_QUANTITY[k][0] for k in result.vary]
    with output_folder(folder) as out:
        table.to_csv(out / "pareto.csv", index=False)
        if len(result.grid):
            result.grid.to_csv(out / "grid.csv", index=False)
        if len(quantities) == 1:
            ax = plots.plot_front(table, quantities[0], objective, result.grid if len(result.grid) else None)
        else:
            ax = plots.plot_front_2d(table, quantities[0], quantities[1], objective)
        ax.set_title(f"{result.problem.name}: {result.problem.objective[0]} {result.problem.objective[1]}",
                     fontsize="small")
        plots.save(ax, out / "front.png")
        front = [s for (_, s), keep in zip(result.points, table["non_dominated"], strict=True) if keep]
        picks = [front[i] for i in sorted({round(k) for k in np.linspace(0, len(front) - 1, min(4, len(front)))})]
        if picks:
            fig, axes = plt.subplots(1, len(picks), figsize=(3.6 * len(picks), 3.8), squeeze=False)
            for ax, s in zip(axes[0], picks, strict=True):
                plots.draw_finger(shapes_at_tensions(s.result, [s.design.loading.tension_N]), ax=ax, annotate=False)
                ax.set_title(f"ROF {s.verified['rof_deg']:.0f} deg, Bw {s.verified['bowstringing_mm']:.1f} mm, "
                             f"PS {s.verified['pulley_stress_MPa']:.1f} MPa", fontsize="x-small")
                ax.legend().remove()
            fig.tight_layout()
            plots.save(fig, out / "gallery.png")


def format_pareto(result) -> str:
    t = result.table
    lines = [f"{result.problem.name}: {len(t)} points, {int(t['verified'].sum())} verified, "
             f"{int(t['non_dominated'].sum())} on the front ({result.seconds:.1f} s)"]
    cols = [c for c in t if c.startswith("bound_")] + ["objective", "verified_bowstringing_mm",
                                                       "verified_pulley_stress_MPa", "non_dominated"]
    lines.append(t[cols].to_string(index=False, float_format=lambda v: f"{v:.2f}"))
    return "\n".join(lines)


def format_check(result) -> str:
    """A pass/fail table, one row per requirement, with the suggested change under each failure."""
    band = f", worst case over stiffness x {result.band[0]:g}..{result.band[1]:g}" if result.band else ""
    lines = [f"{result.design.name} against {result.spec.name}{band}: {'PASS' if result.passed else 'FAIL'}",
             f"  {'requirement':44s} {'value':>9s} {'limit':>9s} {'margin':>9s}  result"]
    for r in result.requirements:
        value = "not reached" if r.value == float("inf") else f"{r.value:9.2f}"
        margin = "" if r.value == float("inf") else f"{r.margin:+9.2f}"
        lines.append(f"  {r.name + ' (' + r.unit + ')':44s} {value:>9s} {r.limit:9.2f} {margin:>9s}  "
                     f"{'pass' if r.passed else 'FAIL'}")
        if r.suggestion:
            s = r.suggestion
            outcome = ""
            if s.get("parameter"):
                outcome = (f"; simulated: {s['simulated_value']:.2f} {r.unit}"
                           f"{', fixes it' if s['fixes'] else ', improves it'}")
            lines.append(f"      suggestion: {s['change']}{outcome}")
    return "\n".join(lines)


def write_mujoco_check(design, text, tension_N, path) -> None:
    """tpsopt's finger at its equilibrium with MuJoCo's sites and tendon paths at the same angles."""
    from tpsopt.design.schema import passes
    from tpsopt.output.drawing import shapes_at_tensions
    from tpsopt.output.mjcf import mujoco_site_positions
    from tpsopt.solvers.loading import simulate

    tension = tension_N or design.loading.tension_N
    result = simulate(design, tension_N=tension)
    theta = [result.summary["theta_deg"][j] for j in JOINTS]
    sites = mujoco_site_positions(text, theta)
    paths = {}
    for name, ins in design.tendons:
        order = ["ground"] + [f"{p.name}_{c}" for p in design.pulleys if passes(p, ins) for c in ("Q", "S")]
        paths[name] = order + [f"{name}_insertion"]
    ax = plots.draw_finger(shapes_at_tensions(result, [tension]), annotate=False)
    plots.draw_sites(sites, paths, ax)
    ax.set_title(f"{design.name}\ntpsopt at {tension:g} N; MuJoCo's sites (+) at the same angles", fontsize="x-small")
    plots.save(ax, path)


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


def write_fem(design, runs: dict, folder) -> None:
    """``fem_vs_prbm.csv`` per run and ``fem_vs_prbm.png``: ROF and joint angles against tension,
    with bands over the runs when there are several (e.g. a tolerance band of strip thickness)."""
    with output_folder(folder) as out:
        for label, (table, fem) in runs.items():
            suffix = "" if label == "nominal" else f"_{label}"
            table.to_csv(out / f"fem_vs_prbm{suffix}.csv", index=False)
            # every Newton-Raphson solve: its load, iterations, final residual, and whether the step was cut
            pd.DataFrame(fem.log.steps).to_csv(out / f"fem_newton{suffix}.csv", index=False)
        fig, axes = plt.subplots(1, 2, figsize=(9.5, 3.8))
        fig.subplots_adjust(left=0.08, right=0.98, bottom=0.14, top=0.88, wspace=0.25)
        plots.plot_fem_comparison({k: v[0] for k, v in runs.items()}, axes)
        fig.suptitle(design.name, fontsize="small")
        plots.save(fig, out / "fem_vs_prbm.png")
