"""Problem files: a design file in which numeric design values may be free, plus an objective,
constraints, solver options and a multi-start. Validated into an immutable :class:`Problem`."""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path

from tpsopt.design import keypaths
from tpsopt.design.domain import Design
from tpsopt.design.errors import ConfigError, check_keys, number, show
from tpsopt.design.schema import read_band, read_design, read_yaml
from tpsopt.names import JOINTS

OBJECTIVES = {"maximize": ("rof",), "minimize": ("tension", "bowstringing", "pulley_stress")}
# The constraint bounds (each also a sweepable bound for ``pareto``), then the other constraint keys.
BOUND_KEYS = ("bowstringing_mm_max", "pulley_stress_MPa_max", "rof_deg_min", "tension_N_max")
CONSTRAINT_KEYS = BOUND_KEYS + ("bowstringing_joints",)
PROBLEM_KEYS = ("objective", "constraints", "solver", "starts", "robust", "pareto")
FREE_KEYS = ("free", "start")
# Where a value may be free: (section, key) patterns, by the YAML path's shape.
FREE_PULLEY_KEYS = ("at", "offset", "height_mm", "width_mm", "depth_mm")
FREE_INSERTION_KEYS = ("at", "offset", "height_mm", "width_mm")
FREE_LOADING_KEYS = ("fds_share", "tension_N")


@dataclass(frozen=True)
class FreeValue:
    """A free design value: its YAML key path, bounds and start, in the key's units (mm, N, -)."""

    path: str
    low: float
    high: float
    start: float | str


@dataclass(frozen=True)
class Problem:
    """A validated design problem: the start design, its free values, objective and constraints."""

    name: str
    design: Design
    free: tuple[FreeValue, ...]
    objective: tuple[str, str]
    constraints: dict = field(default_factory=dict)
    solver: dict = field(default_factory=dict)
    starts: dict = field(default_factory=dict)
    source: str = ""
    raw: dict = field(default_factory=dict, compare=False, repr=False)
    robust: dict = field(default_factory=dict)
    pareto: dict = field(default_factory=dict)


def _is_free(node) -> bool:
    return isinstance(node, dict) and "free" in node


def _free_value(node, path) -> FreeValue:
    check_keys(node, path, FREE_KEYS, required=("free",))
    bounds = node["free"]
    if not isinstance(bounds, list | tuple) or len(bounds) != 2:
        raise ConfigError(f"{path}.free", f"must be [low, high]; got {show(bounds)}")
    low = number(bounds[0], f"{path}.free[0]")
    high = number(bounds[1], f"{path}.free[1]")
    if not low < high:
        raise ConfigError(f"{path}.free", f"needs low < high; got [{low:g}, {high:g}]")
    start = node.get("start")
    if start is None:
        start = (low + high) / 2
    elif not isinstance(start, str):
        start = number(start, f"{path}.start", minimum=low, maximum=high)
    return FreeValue(path, low, high, start)


def _substitute(data) -> tuple[dict, list[FreeValue]]:
    """Replace each ``{free: ...}`` by its start value; return the data and the free values found."""
    data = copy.deepcopy(data)
    found = []

    def visit(node, path):
        items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else []
        for key, value in list(items):
            sub = keypaths.join(path, key)
            if _is_free(value):
                _check_free_allowed(sub)
                fv = _free_value(value, sub)
                found.append(fv)
                node[key] = fv.start
            else:
                visit(value, sub)

    visit(data, "")
    return data, found


def _check_free_allowed(path: str) -> None:
    parts = [str(k) for k in keypaths.parse(path)]
    ok = (
        (len(parts) == 3 and parts[0] == "pulleys" and parts[2] in FREE_PULLEY_KEYS)
        or (len(parts) == 4 and parts[0] == "tendons" and parts[2] == "insertion" and parts[3] in FREE_INSERTION_KEYS)
        or (len(parts) == 2 and parts[0] == "loading" and parts[1] in FREE_LOADING_KEYS)
    )
    if not ok:
        raise ConfigError(path, "cannot be free; free values are allowed for pulley at/offset/height_mm/width_mm/"
                          "depth_mm, insertion at/offset/height_mm/width_mm, loading.fds_share and loading.tension_N")


def read_objective(data, path="objective") -> tuple[str, str]:
    check_keys(data, path, tuple(OBJECTIVES))
    if len(data) != 1:
        raise ConfigError(path, "needs exactly one of maximize: rof or minimize: tension|bowstringing|pulley_stress")
    sense, what = next(iter(data.items()))
    if what not in OBJECTIVES[sense]:
        raise ConfigError(f"{path}.{sense}", f"must be one of {', '.join(OBJECTIVES[sense])}; got {show(what)}")
    return sense, what


def read_constraints(data, path="constraints") -> dict:
    data = {} if data is None else data
    check_keys(data, path, CONSTRAINT_KEYS)
    out = {}
    for key in ("bowstringing_mm_max", "pulley_stress_MPa_max", "tension_N_max"):
        if key in data:
            out[key] = number(data[key], f"{path}.{key}", positive=True)
    if "rof_deg_min" in data:
        out["rof_deg_min"] = number(data["rof_deg_min"], f"{path}.rof_deg_min", minimum=0.0)
    joints = data.get("bowstringing_joints", list(JOINTS))
    if not isinstance(joints, list) or not joints or any(j not in JOINTS for j in joints):
        raise ConfigError(f"{path}.bowstringing_joints", f"must be a list from MCP, PIP, DIP; got {show(joints)}")
    out["bowstringing_joints"] = tuple(joints)
    return out


def read_starts(data, path="starts") -> dict:
    data = {} if data is None else data
    check_keys(data, path, ("count", "seed", "grid"))
    count = data.get("count", 4)
    seed = data.get("seed", 0)
    for key, value in (("count", count), ("seed", seed)):
        if isinstance(value, bool) or not isinstance(value, int) or value < 0:
            raise ConfigError(f"{path}.{key}", f"must be a whole number of at least 0; got {show(value)}")
    grid = data.get("grid", True)
    if not isinstance(grid, bool):
        raise ConfigError(f"{path}.grid", f"must be true or false; got {show(grid)}")
    return {"count": count, "seed": seed, "grid": grid}


def read_vary(data, path) -> dict:
    """Sweeps ``{constraint: [first, last, points]}`` for ``pareto``; at most two."""
    if not isinstance(data, dict) or not 1 <= len(data) <= 2:
        raise ConfigError(path, "must map one or two constraint bounds to [first, last, points]")
    out = {}
    for key, value in data.items():
        if key not in BOUND_KEYS:
            raise ConfigError(f"{path}.{key}", f"must be {', '.join(BOUND_KEYS[:-1])} or {BOUND_KEYS[-1]}")
        if not isinstance(value, list) or len(value) != 3:
            raise ConfigError(f"{path}.{key}", f"must be [first, last, points]; got {show(value)}")
        first, last = number(value[0], f"{path}.{key}[0]"), number(value[1], f"{path}.{key}[1]")
        points = value[2]
        if isinstance(points, bool) or not isinstance(points, int) or points < 2:
            raise ConfigError(f"{path}.{key}[2]", f"must be a whole number of at least 2; got {show(points)}")
        out[key] = (first, last, points)
    return out


def read_problem(data, *, name="problem", source="") -> Problem:
    """Validate a problem from parsed YAML; errors name the key path."""
    check_keys(data, "", ("name", "finger", "pulleys", "tendons", "loading") + PROBLEM_KEYS,
                required=("tendons", "objective"))
    substituted, free = _substitute(data)
    design = read_design(substituted, name=name, source=source, extra_keys=PROBLEM_KEYS)
    objective = read_objective(data["objective"])
    constraints = read_constraints(data.get("constraints"))
    paths = {f.path for f in free}
    if objective == ("minimize", "tension") and "loading.tension_N" not in paths:
        raise ConfigError("loading.tension_N", "must be free ({free: [low, high]}) to minimize the tension")
    if objective == ("minimize", "tension") and "rof_deg_min" not in constraints:
        raise ConfigError("constraints.rof_deg_min", "is required to minimize the tension")
    if "loading.fds_share" in paths and len(design.tendons) != 2:
        raise ConfigError("loading.fds_share", "can be free only with both tendons")
    solver = data.get("solver") or {}
    if not isinstance(solver, dict):
        raise ConfigError("solver", f"must be a mapping of IPOPT options; got {show(solver)}")
    if not free:
        raise ConfigError("", "no free value: mark at least one design value as {free: [low, high]}")
    robust = data.get("robust") or {}
    check_keys(robust, "robust", ("stiffness_band",))
    robust = {"stiffness_band": read_band(robust["stiffness_band"], "robust.stiffness_band")} if robust else {}
    pareto = data.get("pareto") or {}
    check_keys(pareto, "pareto", ("vary",), required=("vary",) if pareto else ())
    pareto = {"vary": read_vary(pareto["vary"], "pareto.vary")} if pareto else {}
    return Problem(design.name, design, tuple(free), objective, constraints, dict(solver),
                   read_starts(data.get("starts")), source, data, robust, pareto)


def load_problem(path) -> Problem:
    """Read and validate a problem file (see the README's schema)."""
    return read_problem(read_yaml(path), name=Path(path).stem, source=str(path))
