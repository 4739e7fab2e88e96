"""Many designs in one call: :func:`evaluate` returns a table of loading summaries.

Designs are grouped by layout (and step count). For each group the unloaded guess, its Newton
solve and the whole incremental loading run as CasADi functions mapped over the designs, one
call each, compiled to machine code where it pays (``compiled_function``: generated C, built
with the system's C compiler and cached on disk); the rest of each loading (unconverged steps,
lock tensions, the exact states at the requested tensions, the outputs) is the very code of
``simulate``, so a batch gives the numbers a single ``simulate`` gives.
"""

from __future__ import annotations

import math

import numpy as np

from tpsopt.control import checkpoint
from tpsopt.names import JOINTS
from tpsopt.settings import cores
from tpsopt.settings import current as run_settings
from tpsopt.solvers.actuation import end_values
from tpsopt.solvers.functions import evaluators, is_compiled, made_all, start_background, summary_spec
from tpsopt.solvers.loading import (
    CONTACT_MM,
    RESIDUAL_TOLERANCE,
    finish_loading,
    plan_loading,
    settle,
    tension_key,
    unloaded_state,
)

BATCH_ONLY = "not settled by the batch's loading (simulate would cut the steps)"


def evaluate(designs, tension_N: float | None = None, at=(), compile_code: bool | None = None,
             fallback: bool = True):
    """Load many designs from zero and tabulate their summaries, one row per design.

    Parameters
    ----------
    designs : sequence of Design
        Any layouts; grouped by layout internally.
    tension_N : float, optional
        Final tension, N, for every design (default each design's ``loading.tension_N``).
    at : sequence of float
        Further tensions (N) at which to report the ROF exactly.
    compile_code : bool, optional
        True: compile the mapped functions to machine code now (cached on disk); False: CasADi's
        virtual machine. Default: the compiled functions where the disk cache has them, else the
        virtual machine at once while a background process compiles them for the next batch of
        the layout (``TPSOPT_JIT`` forces either way).
    fallback : bool
        Finish a design the batch's fixed steps cannot settle as ``simulate`` does (smaller
        steps, far slower); without it such a design fails with ``BATCH_ONLY`` (a screen's choice).

    Returns
    -------
    pandas.DataFrame
        ``converged``, ``failure``, ``rof_{T}_deg`` per requested tension, ``lock_{joint}_N``,
        ``theta_{joint}_deg``, ``bowstringing_{joint}_mm``, ``bowstringing_mm`` and its joint,
        ``stress_{pulley}_MPa``, ``pulley_stress_MPa`` and its pulley, in the order of ``designs``.
    """
    import pandas as pd

    return pd.DataFrame(evaluate_rows(designs, tension_N, at, compile_code, fallback))


def evaluate_rows(designs, tension_N: float | None = None, at=(), compile_code: bool | None = None,
                  fallback: bool = True) -> list[dict]:
    """:func:`evaluate`'s rows as dicts, without pandas (a screen inside ``solve`` wants no import)."""
    plans = [plan_loading(d, tension_N, at) for d in designs]
    groups = {}
    for k, plan in enumerate(plans):
        groups.setdefault((plan.run.layout, len(plan.tensions), len(plan.at)), []).append(k)
    rows = [None] * len(plans)
    for (layout, steps, _), members in groups.items():
        for k, row in zip(members, _evaluate_group([plans[k] for k in members], layout, steps,
                                                   _compiling(compile_code), fallback), strict=True):
            rows[k] = row
    return rows


def _compiling(compile_code: bool | None) -> bool | None:
    """How a group of designs runs: True (compile now), False (the virtual machine) or None (the
    cache's compiled functions, else the virtual machine while they build in the background: a
    search that calls many small batches, such as differential evolution's generations, has them
    compiled from its second batch of a layout on); ``TPSOPT_JIT`` decides where ``compile_code`` does not."""
    return compile_code if compile_code is not None else run_settings().jit


def _evaluate_group(plans, layout, steps, compile_code, fallback=True):
    """One layout's designs: the whole loading and summary of each as one mapped call of
    ``summary_function`` (``_compiling``'s way); a design it cannot settle goes ``simulate``'s way."""
    m = len(plans[0].at)
    (summary, names), = made_all([summary_spec(layout, steps, m, RESIDUAL_TOLERANCE, CONTACT_MM)], compile_code)
    start_background()
    n = len(plans)
    # in the virtual machine (no compiler, TPSOPT_JIT=0, a layout's first batch) on every core:
    # the orthosis screen 1.6x faster on two free cores (not while the background build has one);
    # compiled, one thread (1.2x the wall for 1.1x the CPU, and a sweep's processes have the cores)
    threads = 1 if is_compiled(summary) else cores()
    ok, rof, locks, outputs, start = (np.asarray(a) for a in _map(summary, n, threads)(
        *plan_columns(plans), np.hstack([np.array([plan.at]) for plan in plans]),
        np.array([[plan.target for plan in plans]])))
    rows, made = [], _Rows(layout, names)
    settled = (ok[0] > 0) & np.isfinite(outputs).all(axis=0) & np.isfinite(rof).all(axis=0)  # (all at once)
    for i, plan in enumerate(plans):
        checkpoint()
        if settled[i]:
            rows.append(made.row(plan, rof[:, i], locks[:, i], outputs[:, i], start[:, i]))
            continue
        if not fallback:
            rows.append(_row(plan, None, BATCH_ONLY))
            continue
        # the rest of this loading calls the same (compiled or not) functions: made only where needed
        plan.run.evaluators = evaluators(layout, compile_code)
        x_start, r_start = unloaded_state(plan.run, plan.design)
        if r_start > RESIDUAL_TOLERANCE or not math.isfinite(r_start):
            rows.append(_row(plan, None, f"no unloaded equilibrium found (residual {r_start:.1e})"))
            continue
        result = finish_loading(plan, x_start, settle(plan.run, x_start, plan.tensions), steps_recorded=False)
        rows.append(_row(plan, result, result.failure))
    return rows


# Columns a row has past the paper's model: with friction, with an object.
def plan_columns(plans) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Planned loadings of one layout as a mapped function's inputs, a column per design: the
    parameters, the FDS shares (1 x n) and the step tensions (N; 1 x steps each, side by side)."""
    return (np.column_stack([plan.run.p for plan in plans]), np.array([[plan.run.share for plan in plans]]),
            np.hstack([plan.tensions[None, :] for plan in plans]))


BATCH_EXTRAS = ("release_extends_N", "grasp_force_N", "fingertip_force_N")


class _Rows:
    """A layout's table rows from ``summary_function``'s numbers, as :func:`_row` makes them from a
    summary: the columns' names and the outputs' indices found once per layout, not per design (a
    sweep makes a row per design)."""

    def __init__(self, layout, names):
        index = {n: k for k, n in enumerate(names)}
        self.layout, self.rof = layout, {}  # (the requested tensions' keys: a design's target is among them)
        self.locks = [f"lock_{j}_N" for j in JOINTS]
        self.theta = [(f"theta_{j}_deg", index[f"theta_{j}_deg"]) for j in JOINTS]
        self.bw = [(j, f"bowstringing_{j}_mm", index[f"bowstringing_{j}_mm"]) for j in JOINTS
                   if f"bowstringing_{j}_mm" in index]
        self.stress = [(p.name, f"stress_{p.name}_MPa", index[f"stress_{p.name}_MPa"]) for p in layout.pulleys]
        self.extras = [(k, index[k]) for k in BATCH_EXTRAS if k in index]
        # what the actuator's columns read of the unloaded and the final state (``end_values``)
        ends = ["spring_energy_Nmm", *[f"{kind}_{t.name}_{u}" for t in layout.tendons
                                       for kind, u in (("tension", "N"), ("path_length", "mm"))]]
        self.ends = [(n, index[n]) for n in ends]
        self.extensor = index.get("extensor_tension_N")

    def row(self, plan, rof, locks, y, y0) -> dict:
        """One design's row (``y`` its outputs at the target, ``y0`` at the unloaded state)."""
        values = y.tolist()  # (Python floats in one call: the same numbers as float() of each)
        row = {"name": plan.design.name, "converged": True, "failure": None}
        at = tuple(plan.at)
        if at not in self.rof:
            self.rof[at] = [f"rof_{tension_key(t)}_deg" for t in at]
        row.update(zip(self.rof[at], rof.tolist(), strict=True))
        row.update(zip(self.locks, locks.tolist(), strict=True))
        row.update((key, values[k]) for key, k in self.theta)
        _with_worst(row, self.bw, values, "bowstringing_mm", "bowstringing_joint")
        _with_worst(row, self.stress, values, "pulley_stress_MPa", "pulley_stress_at")
        row.update((key, values[k]) for key, k in self.extras)
        start = y0.tolist()
        ends = end_values(self.layout, plan.design.compliance_mm_per_N, plan.design.loading.fds_share,
                          {n: start[k] for n, k in self.ends}, {n: values[k] for n, k in self.ends})
        row.update((k, float(ends[k])) for k in ACTUATOR_COLUMNS if k in ends)
        if self.extensor is not None:  # the extensor's least and greatest tension: its unloaded and final
            tensions = [start[self.extensor], values[self.extensor]]
            row.update(extensor_least_tension_N=min(tensions), extensor_greatest_tension_N=max(tensions))
        return row


def _with_worst(row: dict, items, values: list, total: str, where: str) -> None:
    """Each of ``items`` ((name, column, index) of ``values``) into ``row``, then the greatest under
    ``total`` and its name under ``where`` (the first of equals; 0 and None where there are none)."""
    found = {name: values[k] for name, _, k in items}
    row.update((key, values[k]) for _, key, k in items)
    worst = max(found, key=found.get) if found else None
    row[total], row[where] = found[worst] if found else 0.0, worst


# The actuator's columns of a row (``tpsopt.solvers.actuation``): the work without friction only
# (with it, the work depends on the path: ``simulate`` integrates it).
ACTUATOR_COLUMNS = ("stroke_mm", "work_Nmm")


_MAPS: dict = {}


def _map(fn, n: int, threads: int = 1):
    """``fn.map(n)`` (on ``threads`` threads, CasADi's own: each design's evaluation is
    independent, the same doubles), kept: building a map of thousands is not free, and chunks
    repeat sizes."""
    key = (id(fn), n, threads)
    if key not in _MAPS:
        if len(_MAPS) > 256:
            _MAPS.clear()
        _MAPS[key] = (fn, fn.map(n, "thread", threads) if threads > 1 else fn.map(n))
    return _MAPS[key][1]


def _row(plan, result, failure) -> dict:
    """One table row: a design's summary flattened into columns with units in their names."""
    row = {"name": plan.design.name, "converged": failure is None, "failure": failure}
    if result is None or not len(result.tensions_N):
        return row
    s = result.summary
    row.update({f"rof_{tension_key(t)}_deg": s["rof_deg"].get(tension_key(t), math.nan) for t in plan.at})
    row.update({f"lock_{j}_N": s["lock_tension_N"].get(j, math.nan) for j in JOINTS})
    row.update({f"theta_{j}_deg": v for j, v in s["theta_deg"].items()})
    row.update({f"bowstringing_{j}_mm": v for j, v in s["bowstringing_by_joint_mm"].items()})
    row.update(bowstringing_mm=s["bowstringing_mm"], bowstringing_joint=s["bowstringing_joint"])
    row.update({f"stress_{name}_MPa": v for name, v in s["stress_by_pulley_MPa"].items()})
    row.update(pulley_stress_MPa=s["pulley_stress_MPa"], pulley_stress_at=s["pulley_stress_at"])
    row.update({k: s[k] for k in BATCH_EXTRAS if k in s})
    row.update({k: s[k] for k in ACTUATOR_COLUMNS if k in s and (k != "work_Nmm" or not plan.run.layout.friction)})
    if "extensor_tension_N" in result.output_names:
        path = result.column("extensor_tension_N")
        row.update(extensor_least_tension_N=float(path.min()), extensor_greatest_tension_N=float(path.max()))
    return row
