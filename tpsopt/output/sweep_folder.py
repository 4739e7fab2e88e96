"""Running a sweep into its folder: chunks evaluated on local processes or a Dask cluster, each
written whole as it finishes (Parquet) so that a second run resumes, then the merged table,
``summary.json`` and the plots.

    out/chunks/chunk-000012.parquet    one per chunk of CHUNK designs
    out/results.parquet                every design (also results.csv for sweeps of up to 20,000)
    out/summary.json                   counts, reasons, best designs, the non-dominated set
    out/rof_vs_bowstringing.png        ROF against Bw coloured by PS, the non-dominated set marked
    out/rof_distribution.png           for populations (normal ranges): ROF histogram, percentiles
"""

from __future__ import annotations

import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from tpsopt.control import checkpoint, die_with_parent, worker_signals
from tpsopt.output.atomic import output_folder, write_file_atomic, write_json
from tpsopt.settings import THREAD_VARIABLES
from tpsopt.studies.sweep import CHUNK, Sweep, evaluate_chunk, reason, unit_samples

CSV_UP_TO = 20_000


def chunk_path(out: Path, chunk: int) -> Path:
    return out / "chunks" / f"chunk-{chunk:06d}.parquet"


def run_chunk(sweep: Sweep, chunk: int, chunk_size: int, out: str, key: str = "") -> tuple[int, int, float]:
    """Evaluate one chunk and write it whole, with its identity (the sweep's ``fingerprint``, the
    chunk and its samples) in the Parquet metadata and its SHA-256 digest beside it; (chunk,
    designs, CPU seconds). Runs in a worker."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    started = time.process_time()
    table = evaluate_chunk(sweep, chunk, chunk_size)
    path = chunk_path(Path(out), chunk)
    path.parent.mkdir(parents=True, exist_ok=True)
    arrow = pa.Table.from_pandas(table, preserve_index=False)
    arrow = arrow.replace_schema_metadata({**(arrow.schema.metadata or {}),
                                           CHUNK_IDENTITY: _identity(key or fingerprint(sweep, chunk_size), chunk,
                                                                     chunk_size, sweep)})
    write_file_atomic(path, lambda tmp: pq.write_table(arrow, tmp))
    write_file_atomic(_digest_path(path), lambda tmp: Path(tmp).write_text(_digest(path) + "\n"))
    return chunk, len(table), time.process_time() - started


CHUNK_IDENTITY = b"tpsopt_chunk"


def _identity(key: str, chunk: int, chunk_size: int, sweep: Sweep) -> bytes:
    first = chunk * chunk_size
    return f"{key} chunk {chunk} samples {first}-{min(first + chunk_size, sweep.size) - 1}".encode()


def _digest_path(path: Path) -> Path:
    return path.with_suffix(".sha256")


def _digest(path: Path) -> str:
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


def chunk_fault(sweep: Sweep, out: Path, chunk: int, chunk_size: int, key: str) -> str:
    """Why a chunk on disk cannot be merged ("missing", "damaged", "from another sweep"), or "".
    A chunk is used only if its digest matches and its metadata names this sweep and its samples."""
    import pyarrow.parquet as pq

    path = chunk_path(out, chunk)
    if not path.is_file():
        return "missing"
    try:
        whole = _digest_path(path).read_text().strip() == _digest(path)
        metadata = pq.read_schema(path).metadata or {} if whole else {}
    except (OSError, ValueError) as exc:  # pyarrow's ArrowInvalid is a ValueError
        return f"unreadable ({type(exc).__name__})"
    if not whole:
        return "damaged (its digest differs or is missing)"
    if metadata.get(CHUNK_IDENTITY) != _identity(key, chunk, chunk_size, sweep):
        return "from another sweep"
    return ""


def fingerprint(sweep: Sweep, chunk_size: int) -> str:
    """What the chunks on disk were computed for: the sweep's definition, the chunk size,
    tpsopt's version and the first drawn points (so that a change of the sampler is a new sweep).
    A second run resumes only the same sweep."""
    import hashlib
    import json
    from importlib.metadata import version

    first = np.arange(min(sweep.count, 64))
    points = hashlib.sha256(np.round(unit_samples(sweep, first), 12).tobytes()).hexdigest() if sweep.drawn else ""
    text = json.dumps([repr(sweep.data), [repr(r) for r in sweep.ranges], sweep.count, sweep.method, sweep.seed,
                       sweep.tensions_N, chunk_size, version("tpsopt"), points], sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _claim_chunks(sweep: Sweep, out: Path, chunk_size: int) -> str:
    from tpsopt.design.errors import ConfigError

    marker = out / "chunks" / "sweep.txt"
    key = fingerprint(sweep, chunk_size)
    if marker.is_file() and marker.read_text().strip() != key:
        raise ConfigError("", f"{out / 'chunks'} holds chunks of another sweep (or another tpsopt version); "
                          "give another --out, or delete that folder to start again")
    marker.parent.mkdir(parents=True, exist_ok=True)
    if not marker.is_file():
        write_file_atomic(marker, lambda tmp: Path(tmp).write_text(key + "\n"))
    return key


CHUNK_COMPILE_FROM = 200


def _compile_first(sweep: Sweep) -> None:
    """Compile what the chunks call (the batch's summary function and the loading's functions) in
    this process, once, before the workers start: they then load it from the disk cache."""
    from tpsopt.design.schema import read_design
    from tpsopt.solvers.functions import compile_layout
    from tpsopt.solvers.loading import CONTACT_MM, RESIDUAL_TOLERANCE, plan_loading

    design = read_design(sweep.data, name=sweep.name)
    plan = plan_loading(design, at=sweep.tensions_N)  # (the batch's summary and a design that falls back)
    compile_layout(plan.run.layout, design.loading.steps, (len(plan.at), RESIDUAL_TOLERANCE, CONTACT_MM))


def _worker_setup(parent: int):
    worker_signals()
    die_with_parent(parent)
    for name in THREAD_VARIABLES:  # one BLAS thread per worker: the cores are the workers'
        os.environ[name] = "1"


def run_sweep(sweep: Sweep, out, workers: int | None = None, scheduler: str | None = None,
              chunk_size: int = CHUNK, progress=None) -> dict:
    """Evaluate every chunk not yet on disk, then merge and summarize into ``out``.

    ``scheduler``: None for local processes (``workers``, default one per core), ``"local"`` for
    a Dask LocalCluster, or the address of a running Dask scheduler (``tcp://host:8786``).
    ``progress(designs_done, designs_to_do)`` is called as chunks finish. Returns the summary.
    """
    out = Path(out)
    with _locked(out):
        return _run_locked(sweep, out, workers, scheduler, chunk_size, progress)


@contextmanager
def _locked(out: Path):
    """The sweep folder for this run alone: a lock (``fcntl.flock``) on ``chunks/.lock`` held while
    it runs; a second sweep into the same folder is refused, not mixed in."""
    import fcntl

    from tpsopt.design.errors import ConfigError

    (out / "chunks").mkdir(parents=True, exist_ok=True)
    with open(out / "chunks" / ".lock", "a+") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise ConfigError("--out", f"{out} is in use by another sweep running now; wait for it to end or "
                              "give another --out") from None
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _run_locked(sweep: Sweep, out: Path, workers, scheduler, chunk_size: int, progress) -> dict:
    key = _claim_chunks(sweep, out, chunk_size)
    chunks = range(-(-sweep.size // chunk_size))
    todo = []
    for c in chunks:
        fault = chunk_fault(sweep, out, c, chunk_size, key)
        if fault and fault != "missing":
            print(f"note: chunk {c} on disk is {fault}; computing it again", file=sys.stderr)
            chunk_path(out, c).unlink(missing_ok=True)
        if fault:
            todo.append(c)
    started, designs = time.perf_counter(), 0
    if todo and sweep.size > CHUNK_COMPILE_FROM:
        _compile_first(sweep)  # once here, not in every worker at once
    if todo:
        runner = _dask if scheduler else _processes
        total = sum(min(chunk_size, sweep.size - c * chunk_size) for c in todo)
        for _, n, _ in runner(sweep, todo, chunk_size, out, workers, scheduler, key):
            designs += n
            if progress:
                progress(designs, total)
    summary = merge(sweep, out, chunk_size)
    summary["resumed_chunks"] = len(chunks) - len(todo)
    summary["seconds"] = time.perf_counter() - started
    return summary


def _processes(sweep, todo, chunk_size, out, workers, _, key):
    import multiprocessing

    workers = max(1, min(workers or os.cpu_count() or 1, len(todo)))
    if workers == 1:
        for chunk in todo:
            checkpoint()
            yield run_chunk(sweep, chunk, chunk_size, str(out), key)
        return
    saved = {name: os.environ.get(name) for name in THREAD_VARIABLES}
    os.environ.update({name: "1" for name in THREAD_VARIABLES})
    try:
        pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=_worker_setup, initargs=(os.getpid(),))
        futures = [pool.submit(run_chunk, sweep, chunk, chunk_size, str(out), key) for chunk in todo]
        try:
            for future in as_completed(futures):
                checkpoint()
                yield future.result()
        except BaseException:
            _stop(pool)
            raise
        pool.shutdown()
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def _stop(pool) -> None:
    """End a pool's running chunks now: the queue is dropped first, then the workers terminated, and
    the pool's manager thread is waited for (so that it has nothing left to report)."""
    processes = list(pool._processes.values())  # noqa: SLF001 (end the running chunks now)
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(timeout=10)
    thread = getattr(pool, "_executor_manager_thread", None)
    if thread is not None:
        thread.join(timeout=10)


def _dask(sweep, todo, chunk_size, out, workers, scheduler, key):
    from distributed import Client, LocalCluster
    from distributed import as_completed as dask_completed

    cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                           dashboard_address=None) if scheduler == "local" else None
    client = Client(cluster if cluster is not None else scheduler)
    try:
        futures = [client.submit(run_chunk, sweep, chunk, chunk_size, str(out), key, pure=False) for chunk in todo]
        for future in dask_completed(futures):
            checkpoint()
            yield future.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def merge(sweep: Sweep, out: Path, chunk_size: int = CHUNK) -> dict:
    """Merge the chunks into ``results.parquet``, summarize, plot; all or nothing."""
    import pandas as pd

    files = [chunk_path(out, c) for c in range(-(-sweep.size // chunk_size))]
    table = pd.concat([pd.read_parquet(f) for f in files], ignore_index=True).sort_values("sample")
    summary = summarize(sweep, table)
    with output_folder(out / "merged") as staging:
        table.to_parquet(staging / "results.parquet", index=False)
        if len(table) <= CSV_UP_TO:
            table.to_csv(staging / "results.csv", index=False)
        write_json(staging / "summary.json", summary)
        _plots(sweep, table, summary, staging)
    for item in (out / "merged").iterdir():
        os.replace(item, out / item.name)
    (out / "merged").rmdir()
    return summary


OBJECTIVES = {"max_rof": ("rof", False), "min_bowstringing": ("bowstringing_mm", True),
              "min_pulley_stress": ("pulley_stress_MPa", True)}


def _rof_label(rof: str) -> str:
    return "ROF at each design's tension (deg)" if rof == "rof_deg" else f"ROF at {rof[4:-4]} N (deg)"


def _rof_column(sweep: Sweep, table) -> str:
    """The ROF every design has: at the highest of the sweep's tensions, or with a swept loading
    tension at each design's own (``rof_deg``)."""
    if sweep.swept_tension:
        return "rof_deg"
    columns = [c for c in table if c.startswith("rof_") and c.endswith("_deg") and c != "rof_deg"]
    return max(columns, key=lambda c: float(c[4:-4]))


def feasible(sweep: Sweep, table):
    """Converged designs within the sweep's constraints."""
    from tpsopt.design import requirements as catalogue

    ok = table["converged"].fillna(False).astype(bool)
    for key, limit in sweep.constraints.items():
        entry = catalogue.requirement(key)
        ok &= table[entry.quantity] <= limit + 1e-9 if entry.upper else table[entry.quantity] >= limit - 1e-9
    return table[ok]


def non_dominated(points: np.ndarray) -> np.ndarray:
    """Mask of the rows of ``points`` (columns to minimize) that no other row dominates. In
    lexicographic order a point can be dominated only by one before it, so one pass against the
    front found so far suffices."""
    keep = np.zeros(len(points), dtype=bool)
    front = np.zeros((0, points.shape[1]))
    for i in np.lexsort(points.T[::-1]):
        p = points[i]
        if not (np.all(front <= p, axis=1) & np.any(front < p, axis=1)).any():
            front = np.vstack([front, p])
            keep[i] = True
    return keep


def summarize(sweep: Sweep, table) -> dict:
    """Counts (designs, invalid by reason, failed by reason), the best design per objective
    within the constraints, and the non-dominated set (ROF up, Bw and PS down)."""
    rof = _rof_column(sweep, table) if any(c.startswith("rof_") for c in table) else None
    invalid = table["invalid"].dropna().value_counts().to_dict()
    evaluated = table[table["invalid"].isna()]
    failed = evaluated[~evaluated["converged"].astype(bool)]["failure"].fillna("").astype(str).map(reason)
    ok = feasible(sweep, evaluated) if rof else evaluated.iloc[:0]
    summary = {"name": sweep.name, "designs": int(len(table)), "invalid": int(sum(invalid.values())),
               "invalid_by_reason": {str(k): int(v) for k, v in invalid.items()},
               "evaluated": int(len(evaluated)), "failed": int(len(failed)),
               "failed_by_reason": {str(k): int(v) for k, v in failed.value_counts().items()},
               "constraints": dict(sweep.constraints), "feasible": int(len(ok)), "rof_column": rof,
               "ranges": [{"path": r.path, "kind": r.kind, "args": list(r.args)} for r in sweep.ranges],
               "samples": {"count": sweep.count, "method": sweep.method, "seed": sweep.seed}}
    if len(ok):
        summary.update(_best(ok, rof))
    if any(r.kind == "normal" for r in sweep.ranges) and len(evaluated) and rof:
        values = evaluated.loc[evaluated["converged"].astype(bool), rof]
        summary["rof_percentiles_deg"] = {f"p{q}": float(np.percentile(values, q)) for q in (5, 50, 95)}
    return summary


def _best(ok, rof: str) -> dict:
    """The best feasible design per objective and the non-dominated set (ROF up, Bw and PS down)."""
    best = {}
    for name, (column, less) in OBJECTIVES.items():
        column = rof if column == "rof" else column
        row = ok.loc[ok[column].idxmin() if less else ok[column].idxmax()]
        best[name] = _plain_row(row)
    points = np.column_stack([-ok[rof].to_numpy(), ok["bowstringing_mm"].to_numpy(),
                              ok["pulley_stress_MPa"].to_numpy()])
    mask = non_dominated(points)
    return {"best": best, "non_dominated": {"count": int(mask.sum()), "samples": [int(s) for s in ok["sample"][mask]]}}


def _plain_row(row) -> dict:
    return {k: (None if isinstance(v, float) and not np.isfinite(v) else v.item() if hasattr(v, "item") else v)
            for k, v in row.items()}


def _plots(sweep: Sweep, table, summary, folder: Path) -> None:
    import matplotlib.pyplot as plt

    from tpsopt.output import plots

    rof = summary.get("rof_column")
    ok = table[table["invalid"].isna() & table["converged"].fillna(False).astype(bool)] if rof else table.iloc[:0]
    if not len(ok):
        return
    fig, ax = plt.subplots(figsize=(7.6, 4.6), layout="constrained")
    shown = ok.sample(min(len(ok), 20_000), random_state=0) if len(ok) > 20_000 else ok
    dots = ax.scatter(shown["bowstringing_mm"], shown[rof], c=shown["pulley_stress_MPa"], s=3, cmap="viridis",
                      label=f"designs ({len(shown):,} of {len(ok):,} shown)" if len(shown) < len(ok) else "designs")
    fig.colorbar(dots, ax=ax, label="pulley stress (MPa)")
    front = ok[ok["sample"].isin(summary.get("non_dominated", {}).get("samples", []))]
    ax.scatter(front["bowstringing_mm"], front[rof], s=16, facecolors="none", edgecolors="tab:red",
               label="non-dominated (ROF, Bw, PS; within the constraints)")
    from tpsopt.design import requirements as catalogue

    for key, limit in sweep.constraints.items():  # the limit on the figure's x axis
        if catalogue.requirement(key).quantity == "bowstringing_mm":
            ax.axvline(limit, color="0.3", ls="--", lw=0.8, label=f"Bw limit ({limit:g} mm)")
    ax.set_xlabel("bowstringing (mm)")
    ax.set_ylabel(_rof_label(rof))
    ax.set_title(f"{sweep.name}: {summary['evaluated']:,} designs evaluated", fontsize="small")
    ax.legend(fontsize="x-small", loc="lower right")
    ax.grid(True, alpha=0.3)
    plots.save(fig, folder / "rof_vs_bowstringing.png")
    if "rof_percentiles_deg" in summary:
        fig, ax = plt.subplots(figsize=(6.4, 3.8), layout="constrained")
        ax.hist(ok[rof], bins=50, color="0.6", label="designs (patients)")
        for name, value in summary["rof_percentiles_deg"].items():
            ax.axvline(value, color="tab:red", ls={"p5": ":", "p50": "-", "p95": "--"}[name], lw=1,
                       label=f"{name[1:]}th percentile: {value:.1f} deg")
        ax.set_xlabel(_rof_label(rof))
        ax.set_ylabel("designs (-)")
        ax.set_title(f"{sweep.name}: ROF over the population", fontsize="small")
        ax.legend(fontsize="x-small")
        plots.save(fig, folder / "rof_distribution.png")
