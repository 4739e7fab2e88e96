"""What each command writes into its result folder: CSV tables, JSON summaries, figures, all or
nothing (``tpsopt.output.atomic``). Imports matplotlib: only commands that write files use it."""

from __future__ import annotations

import multiprocessing
import os
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from tpsopt.control import checkpoint, signals_blocked, worker_signals
from tpsopt.names import JOINTS
from tpsopt.output import plots
from tpsopt.output.atomic import output_folder, write_json
from tpsopt.output.text import table2_markdown


def write_simulation(result, folder, after=None, held=None) -> None:
    """``curve.csv``, ``summary.json`` and ``flexion.png`` into ``folder``, all or nothing; the
    states ``after`` the loading (a release), if given, follow the loading's in the curve, and a
    ``held`` fingertip's (``tpsopt.solvers.pinch``) go to ``pinch.csv``."""
    with output_folder(folder) as out:
        if held is not None and len(held.tensions_N):
            held.curve.to_csv(out / "pinch.csv", index=False)
        curve = result.curve.copy()
        curve.insert(2, "converged", result.failure is None)
        if after is not None:
            rest = after.curve
            rest.insert(2, "converged", after.failure is None)
            curve = pd.concat([curve, rest], ignore_index=True)
        curve.to_csv(out / "curve.csv", index=False)
        write_json(out / "summary.json", result.summary)
        fig, axes = plt.subplots(1, 3, figsize=(11, 3.4), layout="constrained")
        stroke_control = result.summary.get("control") == "stroke"
        at = [] if stroke_control else [float(t) for t in result.summary["rof_deg"]]
        plots.plot_loading(curve, axes, at=at)  # a design file states no limit: none is drawn
        after_text = "; thin dashed: after the loading" if after is not None else ""
        what = "stroke-controlled" if stroke_control else f"dotted: the requested tensions{after_text}"
        fig.suptitle(f"{result.design.name} ({what})", fontsize="small")
        plots.save(fig, out / "flexion.png")
        write_force_stroke(result, out / "force-stroke.png")
        write_drawing(result, [result.summary["tension_N"]], out / "finger.png")


def write_hand_simulation(result, folder) -> None:
    """A hand's loading into ``folder``, all or nothing: ``curve.csv``, ``summary.json``,
    ``hand-side.png``, ``hand-palm.png`` and ``hand-loading.png`` (``tpsopt.output.hand_plots``)."""

    with output_folder(folder) as out:
        write_json(out / "summary.json", result.summary)
        _hand_files(result, out)


def write_hand_solve(solution, folder) -> None:
    """A solved hand problem into ``folder``, all or nothing: ``summary.json`` (the solution and
    its verifying loading), ``hand.yaml`` (the hand file at the optimum) and the loading's
    ``curve.csv`` and figures (:func:`write_hand_simulation`)."""
    import yaml

    with output_folder(folder) as out:
        write_json(out / "summary.json", solution.summary)
        data = solution.problem.hand_data(solution.ratios, solution.layout, solution.tension_N)
        for f in data["fingers"].values():  # a design file named from the problem's folder, from here
            if "design" in f:
                source = Path(solution.problem.hand.source).parent / f["design"]
                f["design"] = os.path.relpath(source.resolve(), Path(folder).resolve())
        text = (f"# {solution.problem.hand.name} at its solved ratio (python -m tpsopt solve): a tpsopt hand file\n"
                + yaml.safe_dump(data, sort_keys=False))
        (out / "hand.yaml").write_text(text)
        _hand_files(solution.verified, out)


def _hand_files(result, out) -> None:
    """A hand loading's ``curve.csv`` and its figures into the folder being written."""
    from tpsopt.output import hand_plots

    curve = result.curve.copy()
    curve.insert(2, "converged", result.failure is None)
    curve.to_csv(out / "curve.csv", index=False)
    what = f"{result.hand.name}, at the end of its loading"
    shapes = hand_plots.shape_pairs(result)  # once for both views
    ax = hand_plots.draw_hand_side(result, shapes=shapes)
    ax.set_title(f"{what}: from the side (dotted: at rest)", fontsize="small")
    plots.save(ax, out / "hand-side.png")
    ax = hand_plots.draw_hand_palm(result, shapes=shapes)
    ax.set_title(f"{what}: from the palm (outlined: at rest)", fontsize="small")
    plots.save(ax, out / "hand-palm.png")
    fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), layout="constrained")
    hand_plots.plot_hand_loading(result, axes)
    fig.suptitle(f"{result.hand.name} ({result.hand.control}-controlled; thin lines: each finger's first touch)",
                 fontsize="small")
    plots.save(fig, out / "hand-loading.png")


def write_force_stroke(result, path) -> None:
    """``force-stroke.png``: the actuator's view of a loading (``tpsopt.output.plots.plot_force_stroke``)."""
    actuator = result.design.actuator
    fig, ax = plt.subplots(figsize=(5.5, 3.8), layout="constrained")
    plots.plot_force_stroke(result.curve, ax, actuator.force_N if actuator else None,
                            actuator.travel_mm if actuator else None, result.summary.get("folds", ()))
    ax.set_title(f"{result.design.name}: force and stroke", fontsize="small")
    plots.save(fig, path)


def write_fit(result, path) -> Path:
    """The fitted design file at ``path`` and its measured-against-fitted plot beside it
    (``<stem>.png``), each whole or not at all; returns the plot's path."""
    from tpsopt.output.atomic import write_file_atomic

    figure = Path(path).with_suffix(".png")
    ax = plots.plot_fit(result.fitted)
    ax.set_title(f"{result.design.name}: measured against fitted", fontsize="small")
    write_file_atomic(figure, lambda tmp: plots.save(ax, tmp, format="png"))
    result.design.to_yaml(path)
    return figure


def write_drawing(result, tensions, path) -> None:
    """A drawing of the finger at the given tensions (overlaid) into ``path``."""
    from tpsopt.output.shapes import shapes_at_tensions

    ax = plots.draw_finger(shapes_at_tensions(result, tensions), title=result.design.name)
    plots.save(ax, path)


_JOBS: list = []  # render_all's jobs, inherited by its forked workers


def _render_job(index: int) -> None:
    _render(_JOBS[index])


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
        # The workers inherit the jobs by forking and get only their indices through the pipe:
        # with the figures' data in the pipe, a SIGTERM that killed the workers left the pool's
        # task thread blocked on a full pipe, and Pool.terminate() waiting for it forever.
        _JOBS[:] = jobs
        with signals_blocked():
            pool = multiprocessing.get_context("fork").Pool(workers, initializer=worker_signals)
        try:
            pending = pool.map_async(_render_job, range(len(jobs)), chunksize=1)
            while not pending.ready():
                pending.wait(0.05)
                checkpoint()  # an interrupt ends the workers too
            pending.get()
            pool.close()
        finally:
            pool.terminate()
            pool.join()
            _JOBS.clear()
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
                     **{f"start_{k}": v for k, v in s.start_values.items()}})
    return pd.DataFrame(rows)


def write_solve(result, folder) -> None:
    """``design.yaml``, ``summary.json``, ``starts.csv``, the drawing and the curves, all or nothing."""
    import yaml

    best = result.best
    with output_folder(folder) as out:
        (out / "design.yaml").write_text(f"# The optimum of {result.problem.source or result.problem.name}, "
                                         "as a plain design file.\n" + yaml.safe_dump(best.design.to_dict(),
                                                                                     sort_keys=False))
        # timings vary from run to run: in the terminal and --json, not in the committed file
        summary = {k: v for k, v in result.summary.items() if k != "solve_seconds"}
        if summary.get("screen"):
            summary["screen"] = {k: v for k, v in summary["screen"].items() if k != "seconds"}
        write_json(out / "summary.json", summary)
        starts_table(result).to_csv(out / "starts.csv", index=False)
        write_drawing(best.result, [best.design.loading.tension_N], out / "finger.png")
        fig, ax = plt.subplots(figsize=(5.6, 3.8), layout="constrained")
        if len(result.start_result.tensions_N):
            plots.plot_curve(result.start_result.curve, ax=ax, label=_start_label(result), ls="--", color="0.4")
        if len(best.scenario_results) > 1:
            plots.plot_band([r.curve for r in best.scenario_results], ax=ax, color="tab:blue",
                            label=f"optimum, {len(best.scenario_results)} scenarios ({_scenarios_label(result)})")
        plots.plot_curve(best.result.curve, ax=ax, label="optimum (verified), nominal finger", color="tab:blue")
        plots.lock_key(ax)
        ax.legend(fontsize="x-small")
        ax.set_title(result.problem.name, fontsize="small")
        plots.save(fig, out / "flexion.png")
        if len(result.problem.robust.get("sizes", ())) > 1:
            _write_population(result, out / "population.png")


def _write_population(result, path) -> None:
    """ROF, bowstringing and stroke against hand length (or size), one layout on every hand."""
    from tpsopt.design import requirements as catalogue

    robust = result.summary["robust"]
    limits = {catalogue.CATALOGUE[k].quantity: v for k, v in result.problem.constraints.items()
              if k in catalogue.CATALOGUE and catalogue.CATALOGUE[k].solve == "bound"}
    fig, axes = plt.subplots(1, 3, figsize=(10, 3.2), layout="constrained")
    plots.plot_population(robust["scenarios"], axes, limits)
    fig.suptitle(f"{result.problem.name}: one layout on every hand of the population", fontsize="small")
    plots.save(fig, path)


def _scenarios_label(result) -> str:
    robust = result.problem.robust
    parts = [f"stiffness x {robust['stiffness_band'][0]:g}..{robust['stiffness_band'][1]:g}"] \
        if "stiffness_band" in robust else []
    parts += [f"sizes {', '.join(f'{s:g}' for s in robust['sizes'])}"] if "sizes" in robust else []
    return "; ".join(parts)


def _start_label(result) -> str:
    """"start design", saying which constraints it breaks: an infeasible start is not a rival."""
    from tpsopt.design import requirements as catalogue
    from tpsopt.optimize.verification import verified_metrics

    start = result.start_result
    if start.failure:
        return "start design (its loading failed)"
    metrics = verified_metrics(result.problem, start)
    broken = catalogue.violations(result.problem.constraints, metrics)
    if not broken:
        return "start design (feasible)"
    parts = [f"{e.short or e.quantity} {metrics[e.quantity]:.1f} {e.unit} vs {result.problem.constraints[k]:g}"
             for k in broken for e in [catalogue.requirement(k)] if e.quantity in metrics]
    return "start design, infeasible: " + ", ".join(parts)


def write_pareto(result, folder) -> None:
    """``pareto.csv``, ``front.png`` (with the P/C/D grid where the problem has one), ``gallery.png``."""
    from tpsopt.design import requirements as catalogue
    from tpsopt.output.shapes import shapes_at_tensions

    table = result.table
    objective = "verified_" + result.problem.objective.quantity
    quantities = ["verified_" + catalogue.requirement(k).quantity for k in result.vary]
    with output_folder(folder) as out:
        table.to_csv(out / "pareto.csv", index=False)
        if len(result.grid):
            result.grid.to_csv(out / "grid.csv", index=False)
        if len(quantities) == 1:
            from tpsopt.output.views import plot_front

            ax = plot_front(result)
        else:
            ax = plots.plot_front_2d(table, quantities[0], quantities[1], objective)
        ax.set_title(f"{result.problem.name}: {result.problem.objective.sense} {result.problem.objective.name}",
                     fontsize="small")
        plots.save(ax, out / "front.png")
        front = [s for (_, s), keep in zip(result.points, table["non_dominated"], strict=True) if keep]
        picks = [front[i] for i in sorted({round(k) for k in np.linspace(0, len(front) - 1, min(4, len(front)))})]
        if picks:  # the front's designs on one scale, each named by its values
            shapes = [shapes_at_tensions(s.result, [s.design.loading.tension_N]) for s in picks]
            limits = plots.finger_extent(shapes)
            fig, axes = plt.subplots(1, len(picks), figsize=(3.9 * len(picks), 4.5), squeeze=False,
                                     layout="constrained")
            for ax, s, shape in zip(axes[0], picks, shapes, strict=True):
                plots.draw_finger(shape, ax=ax, annotate=False, key=False, limits=limits,
                                  title=f"ROF {s.verified['rof_deg']:.0f} deg, Bw {s.verified['bowstringing_mm']:.2f} "
                                        f"mm, PS {s.verified['pulley_stress_MPa']:.1f} MPa")
            plots.save(fig, out / "gallery.png")


def write_engine_check(design, engine: str, text: str, tension_N, path) -> None:
    """tpsopt's finger at its equilibrium with the exported model's sites (``engine`` "mjcf": MuJoCo
    computes them; "osim": OpenSim does, in a process of its own) at the same joint angles."""
    import tempfile

    from tpsopt.output.mjcf import mujoco_site_positions
    from tpsopt.output.osim import run_opensim
    from tpsopt.output.shapes import shapes_at_tensions
    from tpsopt.output.sites import tendon_site_names
    from tpsopt.solvers.loading import simulate
    from tpsopt.solvers.model_inputs import layout_of

    tension = tension_N or design.loading.tension_N
    result = simulate(design, tension_N=tension)
    theta = [result.summary["theta_deg"][j] for j in JOINTS]
    layout = layout_of(design)
    paths = {t.name: tendon_site_names(layout, t) for t in layout.tendons}
    if engine == "mjcf":
        sites, name, engine_name = mujoco_site_positions(text, theta), "MuJoCo's sites", "MuJoCo"
    else:
        with tempfile.TemporaryDirectory() as tmp:
            model = Path(tmp) / "model.osim"
            model.write_text(text)
            answer = run_opensim({"model": str(model), "poses_deg": [theta]})
        sites = {site: np.array(p[:2]) * 1e3 for tendon in answer["paths"].values()
                 for key, p in tendon["points_m"][0].items() for site in [key.split("-", 1)[1]]}
        name, engine_name = "OpenSim's path points", "OpenSim"
    ax = plots.draw_finger(shapes_at_tensions(result, [tension]), annotate=False, key=False,
                           title=f"{design.name}\ntpsopt at {tension:g} N; {name} (+) at the same angles")
    plots.draw_sites(sites, paths, ax, label=name, engine=engine_name)
    plots.save(ax, path)


def write_fem(design, runs: dict, folder) -> None:
    """``fem_vs_prbm.csv`` per run and ``fem_vs_prbm.png``: ROF and joint angles against tension,
    with bands over the runs when there are several (e.g. a tolerance band of strip thickness)."""
    with output_folder(folder) as out:
        for label, (table, fem) in runs.items():
            suffix = "" if label == "nominal" else f"_{label}"
            table.to_csv(out / f"fem_vs_prbm{suffix}.csv", index=False)
            # every Newton-Raphson solve: its load, iterations, final residual, and whether the step was cut
            pd.DataFrame(fem.log.steps).to_csv(out / f"fem_newton{suffix}.csv", index=False)
        fig, axes = plt.subplots(1, 3, figsize=(13, 3.9), layout="constrained")
        plots.plot_fem_comparison({k: v[0] for k, v in runs.items()}, axes, design.finger.limits_deg)
        fig.suptitle(design.name, fontsize="small")
        plots.save(fig, out / "fem_vs_prbm.png")
