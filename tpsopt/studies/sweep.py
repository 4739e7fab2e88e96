"""Sweeps of the design space: ``python -m tpsopt sweep SWEEP.yaml``.

A sweep file is a design file whose values may be ranges: ``{grid: [low, high, n]}``,
``{uniform: [low, high]}``, ``{normal: [mean, sd]}`` (patient populations) or ``{choice: [...]}``
(a pulley's kind), with ``samples: {count, method: sobol | latin | random, seed}`` for the drawn
ones (the grid is crossed with the samples), ``tensions_N`` at which to report the ROF, and
``constraints`` (the catalogue's sweep filters, ``tpsopt.design.requirements.sweep_keys``) for
the best designs and the non-dominated set. Samples are evaluated in chunks (``tpsopt.solvers.batch.evaluate``); each
finished chunk is written whole, so an interrupted sweep resumes where it stopped. Values that
break a design rule are counted by reason, not fatal.
"""

from __future__ import annotations

import copy
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tpsopt.design import keypaths
from tpsopt.design import requirements as catalogue
from tpsopt.design.domain import KINDS
from tpsopt.design.errors import LIMITS, ConfigError, check_keys, number, show, whole
from tpsopt.design.schema import (
    DESIGN_KEYS,
    DESIGN_REQUIRED,
    MAX_DESIGNS,
    METHODS,
    RANGE_KINDS,
    SWEEP_KEYS,
    SWEEPABLE,
    read_design,
    read_yaml,
)
from tpsopt.design.spec import read_limits
from tpsopt.names import JOINTS, PHALANGES
from tpsopt.optimize.sobol import sobol

CHUNK = 1_000


@dataclass(frozen=True)
class Range:
    """One swept value: its key path, kind and arguments (in the key's units)."""

    path: str
    kind: str
    args: tuple


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: the base data (ranges replaced by a representative value), the ranges,
    the sampling and what to report."""

    name: str
    data: dict
    ranges: tuple[Range, ...]
    count: int
    method: str
    seed: int
    tensions_N: tuple[float, ...]
    constraints: dict = field(default_factory=dict)
    source: str = ""

    @property
    def grid(self) -> list[Range]:
        return [r for r in self.ranges if r.kind == "grid"]

    @property
    def drawn(self) -> list[Range]:
        return [r for r in self.ranges if r.kind != "grid"]

    @property
    def swept_tension(self) -> bool:
        """Whether the loading tension is one of the swept values (then each design's ROF is at its own)."""
        return any(r.path == "loading.tension_N" for r in self.ranges)

    @property
    def size(self) -> int:
        """How many designs the sweep evaluates."""
        return math.prod(int(r.args[2]) for r in self.grid) * (self.count if self.drawn else 1)


def _kinds(args, where) -> tuple:
    if not isinstance(args, list) or not args or any(not isinstance(a, str) or a not in KINDS for a in args):
        raise ConfigError(where, f"must be a non-empty list of pulley kinds ({', '.join(KINDS)}); got {show(args)}")
    return tuple(args)


def _range(node, path, kind_path: bool) -> Range:
    """A range of values; ``choice`` (of pulley kinds) only where a pulley's kind is swept, and
    numbers everywhere else."""
    check_keys(node, path, RANGE_KINDS)
    if len(node) != 1:
        raise ConfigError(path, f"must be one range ({' or '.join(RANGE_KINDS)}); got {', '.join(node)}")
    (kind, args), = node.items()
    where = keypaths.join(path, kind)
    if kind_path != (kind == "choice"):
        raise ConfigError(where, "a pulley's kind is swept as {choice: [annular, flexible, ...]}, every other value "
                          "as {grid: ...}, {uniform: ...} or {normal: ...}")
    if kind == "choice":
        return Range(path, kind, _kinds(args, where))
    count = 3 if kind == "grid" else 2
    if not isinstance(args, list) or len(args) != count:
        form = {"grid": "[low, high, points]", "uniform": "[low, high]", "normal": "[mean, sd]"}[kind]
        raise ConfigError(where, f"must be {form}; got {show(args)}")
    values = [number(a, f"{where}[{i}]") for i, a in enumerate(args[:2])]
    if kind == "grid":
        values.append(whole(args[2], f"{where}[2]", 1, 10_000))
    if kind in ("grid", "uniform") and not values[0] <= values[1]:
        raise ConfigError(where, f"needs low <= high; got [{values[0]:g}, {values[1]:g}]")
    if kind == "normal" and values[1] < 0:
        raise ConfigError(f"{where}[1]", f"a standard deviation must be at least 0; got {values[1]:g}")
    return Range(path, kind, tuple(values))


def _representative(r: Range):
    return r.args[0] if r.kind == "choice" else (r.args[0] + r.args[1]) / 2 if r.kind != "normal" else r.args[0]


def read_sweep(data, *, name="sweep", source="") -> Sweep:
    """Validate a sweep from parsed YAML; errors name the key path."""
    check_keys(data, "", DESIGN_KEYS + SWEEP_KEYS, required=DESIGN_REQUIRED)
    ranges = []

    def representative(node, path):
        r = _range(node, path, _target(data, path).startswith("kind:"))  # a path tpsopt can sweep
        ranges.append(r)
        return _representative(r)

    base = keypaths.replace_nodes(data, lambda v: isinstance(v, dict) and v and set(v) <= set(RANGE_KINDS),
                                  representative, skip=SWEEP_KEYS)
    if not ranges:
        raise ConfigError("", "no range: mark at least one value as {grid: ...}, {uniform: ...}, {normal: ...} or "
                          "{choice: [...]}")
    samples = data.get("samples") or {}
    check_keys(samples, "samples", ("count", "method", "seed"))
    method = samples.get("method", "sobol")
    if method not in METHODS:
        raise ConfigError("samples.method", f"must be one of {', '.join(METHODS)}; got {show(method)}")
    count = whole(samples.get("count", 1000), "samples.count", 1, MAX_DESIGNS)
    seed = whole(samples.get("seed", 0), "samples.seed", 0, 2**32 - 1)
    tensions = data.get("tensions_N", [])
    if not isinstance(tensions, list) or len(tensions) > LIMITS["tensions"]:
        raise ConfigError("tensions_N", f"must be a list of at most {LIMITS['tensions']} tensions in N")
    tensions = tuple(number(t, f"tensions_N[{i}]", within="tension_N") for i, t in enumerate(tensions))
    constraints = data.get("constraints") or {}
    check_keys(constraints, "constraints", catalogue.sweep_keys())
    constraints = read_limits(constraints, "constraints", catalogue.sweep_keys())
    design_data = {k: v for k, v in base.items() if k not in SWEEP_KEYS}
    design = read_design(design_data, name=name, source=source)  # the representative design must be valid
    for key in constraints:
        lack = catalogue.missing(key, design, solving=True)  # a batch measures what solve does
        if lack:
            raise ConfigError(f"constraints.{key}", lack)
    sweep = Sweep(design_data.get("name", name), design_data, tuple(ranges), count, method, seed, tensions,
                  constraints, source)
    if sweep.size > MAX_DESIGNS:
        raise ConfigError("samples.count", f"the sweep has {sweep.size} designs; at most {MAX_DESIGNS}")
    return sweep


def load_sweep(path) -> Sweep:
    """Read and validate a sweep file (every key: the documentation's file reference, docs/reference).

    Raises
    ------
    ConfigError
        With a one-line message naming the key path and what is allowed.
    """
    return read_sweep(read_yaml(path, "sweep"), name=Path(path).stem, source=str(path))


# A swept key's design value (``Design.with_values``'s name after the part's own name).
PULLEY_SWEEP_KEYS = {k: "at_mm" if k == "at" else k for k in SWEEPABLE["pulleys[]"] if k != "kind"}
INSERTION_SWEEP_KEYS = {k: "at_mm" if k == "at" else k for k in SWEEPABLE["insertion"]}


HAND_LENGTH = "hand:length_mm"  # a swept hand: the finger from it scaled (``with_size``), not one value


def _finger_target(parts, path) -> str:
    if list(parts) == ["finger", "ground_friction"]:
        return "ground_friction"
    if list(parts) == ["finger", "hand", "length_mm"]:
        return HAND_LENGTH
    if len(parts) == 3 and isinstance(parts[2], int) and parts[2] < 3:
        names = {"lengths_mm": [f"length_{p}_mm" for p in PHALANGES],
                 "stiffness_Nmm_per_deg": [f"stiffness_{j}_Nmm_per_deg" for j in JOINTS],
                 "neutral_deg": [f"neutral_{j}_deg" for j in JOINTS]}.get(parts[1])
        if names:
            return names[parts[2]]
    _cannot_sweep(path)


def _cannot_sweep(path):
    raise ConfigError(path, "cannot be swept; sweep pulley at/height_mm/width_mm/depth_mm/kind/friction, insertion "
                      "at/height_mm/width_mm, finger.lengths_mm[i]/stiffness_Nmm_per_deg[i]/neutral_deg[i]/"
                      "ground_friction/hand.length_mm, loading.tension_N/fds_share")


def _target(data, path) -> str:
    """The design value (``Design.with_values`` name, or ``kind:`` for a pulley's kind) a path sets."""
    parts = keypaths.parse(path)
    if parts[0] == "pulleys" and len(parts) == 3:
        if parts[2] == "kind":
            return f"kind:{parts[1]}"
        if parts[2] in PULLEY_SWEEP_KEYS:
            return f"{data['pulleys'][parts[1]]['name']}.{PULLEY_SWEEP_KEYS[parts[2]]}"
    if parts[0] == "tendons" and len(parts) == 4 and parts[2] == "insertion":
        key = INSERTION_SWEEP_KEYS.get(parts[3])
        if key:
            return f"{parts[1]}.insertion.{key}"
    if parts[0] == "loading" and len(parts) == 2 and parts[1] in SWEEPABLE["loading"]:
        return parts[1]
    if parts[0] == "finger":
        return _finger_target(parts, path)
    _cannot_sweep(path)


def samples(sweep: Sweep, start: int = 0, stop: int | None = None) -> list[dict]:
    """Values (by key path) of the sweep's designs ``start`` to ``stop``, reproducibly: the grid
    crossed with the drawn samples (the same for every chunk and worker)."""
    stop = sweep.size if stop is None else min(stop, sweep.size)
    grids = [np.linspace(r.args[0], r.args[1], int(r.args[2])) for r in sweep.grid]
    per_grid = sweep.count if sweep.drawn else 1
    needed = np.unique(np.arange(start, stop) % per_grid) if sweep.drawn else np.zeros(0, dtype=int)
    draws = dict(zip(needed.tolist(), unit_samples(sweep, needed), strict=True)) if sweep.drawn else {}
    out = []
    for k in range(start, stop):
        g, d = divmod(k, per_grid)
        values = {}
        for r, axis in zip(sweep.grid, grids, strict=True):
            g, index = divmod(g, len(axis))
            values[r.path] = float(axis[index])
        for r, u in zip(sweep.drawn, draws[d] if draws else [], strict=False):
            values[r.path] = _from_unit(r, u)
        out.append(values)
    return out


def unit_samples(sweep: Sweep, indices=None) -> np.ndarray:
    """The sweep's ``count`` points in the unit cube (one coordinate per drawn range), or those
    at ``indices``. Sobol points are computed from their indices alone (a chunk computes only its
    own); random and Latin hypercube points need the whole set, drawn and then indexed."""
    dims = len(sweep.drawn)
    if sweep.method == "sobol":  # the screen's sampler (scipy's direction numbers, without scipy.stats)
        return sobol(dims, sweep.count, sweep.seed, indices=indices)
    if sweep.method == "random":
        points = np.random.default_rng(sweep.seed).random((sweep.count, dims))
    else:
        from scipy.stats import qmc

        points = qmc.LatinHypercube(d=dims, seed=sweep.seed).random(sweep.count)
    return points if indices is None else points[np.asarray(indices, dtype=int)]


def _from_unit(r: Range, u: float):
    if r.kind == "uniform":
        return float(r.args[0] + u * (r.args[1] - r.args[0]))
    if r.kind == "normal":
        from scipy.stats import norm

        return float(r.args[0] + r.args[1] * norm.ppf(min(max(u, 1e-12), 1 - 1e-12)))
    return r.args[min(int(u * len(r.args)), len(r.args) - 1)]


# the numbers of a message (not those of names and key paths: A2, pulleys[0]), so that reasons group
_NUMBER = re.compile(r"(?<![\w\[.])-?\d+(\.\d+)?(e[-+]?\d+)?")


def reason(message: str) -> str:
    """A message with its numbers replaced by #, up to its first ';': messages that differ only in
    their numbers count as one reason."""
    return _NUMBER.sub("#", message).split(";")[0]


def designs(sweep: Sweep, values_list: list[dict]):
    """The designs of sampled values, and the reasons (one line each) of those that break a
    design rule: ``(designs, reasons)`` with None in ``designs`` where a reason is given."""
    base = read_design(sweep.data, name=sweep.name, source=sweep.source)
    targets = {r.path: _target(sweep.data, r.path) for r in sweep.ranges}
    out, reasons = [], []
    for values in values_list:
        try:
            kinds = {targets[p]: v for p, v in values.items() if targets[p].startswith("kind:")}
            design = base
            if kinds:
                data = copy.deepcopy(sweep.data)
                for target, kind in kinds.items():
                    data["pulleys"][int(target.split(":")[1])]["kind"] = kind
                design = read_design(data, name=sweep.name, source=sweep.source)
            hand = next((v for p, v in values.items() if targets[p] == HAND_LENGTH), None)
            if hand is not None:  # the same layout on this hand: every length along it scales
                design = _on_hand(design, hand)
            design = design.with_values({targets[p]: v for p, v in values.items()
                                         if not targets[p].startswith("kind:") and targets[p] != HAND_LENGTH})
            out.append(design)
            reasons.append(None)
        except ConfigError as exc:
            out.append(None)
            reasons.append(reason(str(exc)))
    return out, reasons


def _on_hand(design, hand_length_mm: float):
    """The design on a hand this long (mm): its finger from a hand (``finger.hand``) scaled to it."""
    from tpsopt.design.domain import with_size
    from tpsopt.design.errors import RANGES

    number(hand_length_mm, "finger.hand.length_mm", within="hand_length_mm")
    scale = hand_length_mm / design.finger.hand_length_mm
    low, high = RANGES["size"]
    if not low <= scale <= high:
        raise ConfigError("finger.hand.length_mm", f"must be {low:g} to {high:g} times the representative hand's "
                          f"({design.finger.hand_length_mm:g} mm); got {hand_length_mm:.1f}")
    return with_size(design, scale)


def evaluate_chunk(sweep: Sweep, chunk: int, chunk_size: int = CHUNK):
    """One chunk's table: the sampled values, then each design's summary (or its reason)."""
    import pandas as pd

    from tpsopt.solvers.batch import evaluate

    start = chunk * chunk_size
    values = samples(sweep, start, start + chunk_size)
    built, reasons = designs(sweep, values)
    valid = [i for i, d in enumerate(built) if d is not None]
    table = evaluate([built[i] for i in valid], at=sweep.tensions_N) if valid else pd.DataFrame()
    table.index = valid
    if sweep.swept_tension and valid:  # each design's ROF at its own loading tension, one column for all
        from tpsopt.solvers.loading import tension_key

        table["rof_deg"] = [table.at[i, f"rof_{tension_key(built[i].loading.tension_N)}_deg"] for i in valid]
    head = pd.DataFrame({"sample": range(start, start + len(values)),
                         **{f"value:{r.path}": [v[r.path] for v in values] for r in sweep.ranges}, "invalid": reasons})
    return pd.concat([head, table.reindex(range(len(values)))], axis=1)
