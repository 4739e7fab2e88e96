"""Problem files: a design file in which numeric design values may be free, plus an objective,
constraints, solver options and a multi-start. Validated into an immutable :class:`Problem`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from tpsopt.design import keypaths
from tpsopt.design.domain import INSERTION_DEFAULTS, PULLEY_DEFAULTS, Design, check_on_bone
from tpsopt.design.errors import LIMITS, ConfigError, check_keys, choice, number, show, whole
from tpsopt.design.schema import DESIGN_KEYS, placement_mm, read_band, read_design, read_yaml
from tpsopt.design.spec import RELEASE_KEYS, load_spec, on_finger, read_posture
from tpsopt.names import JOINTS, PHALANGES

OBJECTIVES = {"maximize": ("rof", "release_extends", "grasp_force"),
              "minimize": ("tension", "bowstringing", "pulley_stress")}
# The constraint bounds (each also a sweepable bound for ``pareto``), then the other constraint keys.
BOUND_KEYS = ("bowstringing_mm_max", "pulley_stress_MPa_max", "rof_deg_min", "tension_N_max", "release_extends_N_min",
              "residual_flexion_deg_max", "grasp_force_N_min", "fingertip_force_N_min", "pinch_force_N_min")
# A spec's requirements are constraints too (``check`` then tests exactly what was solved for),
# and ``spec:`` names a spec file whose requirements (and finger) the problem takes.
SPEC_KEYS = ("full_flexion_tension_N_max", "posture")
CONSTRAINT_KEYS = BOUND_KEYS + ("bowstringing_joints",) + SPEC_KEYS + ("spec",)
PROBLEM_KEYS = ("objective", "constraints", "solver", "starts", "robust", "pareto")
FREE_KEYS = ("free", "start")
# Where a value may be free: (section, key) patterns, by the YAML path's shape.
FREE_PULLEY_KEYS = ("at", "offset", "height_mm", "width_mm", "depth_mm", "friction")
FREE_INSERTION_KEYS = ("at", "offset", "height_mm", "width_mm")
FREE_LOADING_KEYS = ("fds_share", "tension_N")
FREE_EXTENSOR_KEYS = ("preload_N", "stiffness_N_per_mm", "moment_arm_mm")
# The physical range (``tpsopt.design.errors.RANGES``) that bounds each kind of free value.
FREE_RANGES = {"at": "position_mm", "offset": "offset_mm", "height_mm": "height_mm", "width_mm": "width_mm",
               "depth_mm": "depth_mm", "tension_N": "tension_N", "fds_share": "fds_share", "friction": "friction",
               "preload_N": "preload_N", "stiffness_N_per_mm": "stiffness_N_per_mm", "moment_arm_mm": "moment_arm_mm"}
# IPOPT options a problem may set under ``solver:``: (type, low, high) or (str, choices).
IPOPT_OPTIONS = {
    "tol": (float, 1e-14, 1e-2), "acceptable_tol": (float, 1e-14, 1.0), "constr_viol_tol": (float, 1e-14, 1.0),
    "dual_inf_tol": (float, 1e-14, 1e3), "compl_inf_tol": (float, 1e-14, 1.0), "acceptable_iter": (int, 0, 1000),
    "max_iter": (int, 0, 100_000), "max_cpu_time": (float, 1e-3, 1e6), "max_wall_time": (float, 1e-3, 1e6),
    "print_level": (int, 0, 12), "mu_init": (float, 1e-12, 1e3), "bound_push": (float, 1e-12, 1.0),
    "bound_frac": (float, 1e-12, 0.5), "max_soc": (int, 0, 100),
    "mu_strategy": (str, ("monotone", "adaptive")),
    "hessian_approximation": (str, ("exact", "limited-memory")),
    "nlp_scaling_method": (str, ("none", "gradient-based", "equilibration-based")),
    "linear_solver": (str, ("mumps",)),
    "warm_start_init_point": (str, ("yes", "no")),
}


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
    kind = FREE_RANGES[keypaths.parse(path)[-1]]
    low = number(bounds[0], f"{path}.free[0]", within=kind)
    high = number(bounds[1], f"{path}.free[1]", within=kind)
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
    found = []

    def start(node, path):
        _check_free_allowed(path)
        found.append(_free_value(node, path))
        return found[-1].start

    return keypaths.replace_nodes(data, _is_free, start), found


def _check_free_allowed(path: str) -> None:
    parts = [str(k) for k in keypaths.parse(path)]
    ok = (
        (len(parts) == 3 and parts[0] == "pulleys" and parts[2] in FREE_PULLEY_KEYS)
        or (len(parts) == 4 and parts[0] == "tendons" and parts[2] == "insertion" and parts[3] in FREE_INSERTION_KEYS)
        or (len(parts) == 2 and parts[0] == "loading" and parts[1] in FREE_LOADING_KEYS)
        or (len(parts) == 3 and parts[:2] == ["tendons", "extensor"] and parts[2] in FREE_EXTENSOR_KEYS)
    )
    if not ok:
        raise ConfigError(path, "cannot be free; free values are allowed for pulley at/offset/height_mm/width_mm/"
                          "depth_mm/friction, insertion at/offset/height_mm/width_mm, the extensor's preload_N/"
                          "stiffness_N_per_mm/moment_arm_mm, loading.fds_share and loading.tension_N")


def read_objective(data, path="objective") -> tuple[str, str]:
    check_keys(data, path, tuple(OBJECTIVES))
    if len(data) != 1:
        raise ConfigError(path, "needs exactly one of maximize: rof|release_extends|grasp_force or minimize: "
                          "tension|bowstringing|pulley_stress")
    sense, what = next(iter(data.items()))
    if what not in OBJECTIVES[sense]:
        raise ConfigError(f"{path}.{sense}", f"must be one of {', '.join(OBJECTIVES[sense])}; got {show(what)}")
    return sense, what


def read_constraints(data, path="constraints") -> dict:
    data = {} if data is None else data
    check_keys(data, path, CONSTRAINT_KEYS)
    out = {key: number(data[key], f"{path}.{key}", within=key) for key in BOUND_KEYS if key in data}
    if out.get("rof_deg_min") == 0:  # the program scales its row by the bound
        raise ConfigError(f"{path}.rof_deg_min", "must be greater than 0 (a ROF of at least 0 limits nothing: "
                          "leave it out)")
    if "full_flexion_tension_N_max" in data:
        out["full_flexion_tension_N_max"] = number(data["full_flexion_tension_N_max"],
                                                   f"{path}.full_flexion_tension_N_max", within="tension_N")
    if "posture" in data:
        out["posture"] = read_posture(data["posture"], f"{path}.posture")
    joints = data.get("bowstringing_joints", list(JOINTS))
    if not isinstance(joints, list) or not joints or any(j not in JOINTS for j in joints):
        raise ConfigError(f"{path}.bowstringing_joints", f"must be a list from MCP, PIP, DIP; got {show(joints)}")
    out["bowstringing_joints"] = tuple(joints)
    return out


def read_starts(data, path="starts") -> dict:
    data = {} if data is None else data
    check_keys(data, path, ("count", "seed", "grid", "screen"))
    count = whole(data.get("count", 4), f"{path}.count", 0, LIMITS["starts"])
    out = {}
    if "screen" in data:
        out["screen"] = whole(data["screen"], f"{path}.screen", 0, LIMITS["screen"])
    seed = whole(data.get("seed", 0), f"{path}.seed", 0, 2**32 - 1)
    grid = data.get("grid", True)
    if not isinstance(grid, bool):
        raise ConfigError(f"{path}.grid", f"must be true or false; got {show(grid)}")
    return {"count": count, "seed": seed, "grid": grid, **out}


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
        first = number(value[0], f"{path}.{key}[0]", within=key)
        last = number(value[1], f"{path}.{key}[1]", within=key)
        if key == "rof_deg_min" and min(first, last) <= 0:
            raise ConfigError(f"{path}.{key}", "must sweep ROFs greater than 0 (a ROF of at least 0 limits nothing)")
        out[key] = (first, last, whole(value[2], f"{path}.{key}[2]", 2, LIMITS["sweep_points"]))
    total = math.prod(points for _, _, points in out.values())
    if total > LIMITS["sweep_points"] * 5:
        raise ConfigError(path, f"asks for {total} points; at most {LIMITS['sweep_points'] * 5} in all")
    return out


def read_solver(data, path="solver") -> dict:
    """IPOPT options, each checked for its name, type and range."""
    data = {} if data is None else data
    if not isinstance(data, dict):
        raise ConfigError(path, f"must be a mapping of IPOPT options; got {show(data)}")
    out = {}
    for key, value in data.items():
        where = keypaths.join(path, str(key))
        if key not in IPOPT_OPTIONS:
            raise ConfigError(where, f"is not an IPOPT option tpsopt passes on; allowed: {', '.join(IPOPT_OPTIONS)}")
        kind, *allowed = IPOPT_OPTIONS[key]
        if kind is str:
            out[key] = choice(value, where, allowed[0])
        elif kind is int:
            out[key] = whole(value, where, *allowed)
        else:
            out[key] = number(value, where, minimum=allowed[0], maximum=allowed[1])
    return out


def _check_free_positions(problem_data, design, free) -> None:
    """Free positions and offsets keep their pulley or insertion on bone at both bounds, and a
    start given as P, C or D lies within the bounds."""
    finger = design.finger
    for fv in free:
        parts = keypaths.parse(fv.path)
        key = parts[-1]
        if parts[0] == "loading" or key not in ("at", "offset"):
            continue
        node = problem_data
        for part in parts[:-1]:
            node = node[part]
        phalanx = PHALANGES.index(node["phalanx"])
        if key == "offset":
            if node.get("at") not in ("P", "D"):
                raise ConfigError(fv.path, "a free offset needs at: P or D")
            positions = [placement_mm(node["at"], e, finger, phalanx, fv.path) for e in (fv.low, fv.high)]
        else:
            positions = [fv.low, fv.high]
        for x in positions:
            check_on_bone(x, f"{fv.path}.free", finger, phalanx)
        if key == "at" and isinstance(fv.start, str):
            defaults = INSERTION_DEFAULTS if parts[0] == "tendons" else PULLEY_DEFAULTS
            x = placement_mm(fv.start, node.get("offset", defaults["offset"]), finger, phalanx, fv.path)
            if not fv.low <= x <= fv.high:
                raise ConfigError(f"{fv.path}.start", f"{fv.start} puts it at {x:g} mm, outside the free bounds "
                                  f"[{fv.low:g}, {fv.high:g}]")


def _with_spec(data, constraints: dict, design: Design, source: str):
    """The problem's constraints with a spec file's requirements, and its design on the spec's finger."""
    where = "constraints.spec"
    given = data["constraints"]["spec"]
    if not isinstance(given, str) or not given:
        raise ConfigError(where, f"must be the path of a spec file (relative to the problem file); got {show(given)}")
    path = Path(source).parent / given if source else Path(given)
    if not path.is_file():
        raise ConfigError(where, f"no spec file {str(path)!r}")
    try:
        spec = load_spec(path)
    except ConfigError as exc:
        raise ConfigError(where, f"{path}: {exc}") from None
    tension = (data.get("loading") or {}).get("tension_N", design.loading.tension_N)
    if isinstance(tension, dict) or abs(design.loading.tension_N - spec.tension_N) > 1e-12:
        raise ConfigError("loading.tension_N", f"must be the spec's tension_N ({spec.tension_N:g} N), fixed, so that "
                          "the problem is solved at the tension the spec is checked at")
    release = [k for k in RELEASE_KEYS if k in spec.requirements and k not in BOUND_KEYS]
    if release:
        raise ConfigError(where, f"{path}: {', '.join(release)} is tested by `check` (a release simulated "
                          "step by step); `solve` cannot optimise for it (release_extends_N_min it can): give a "
                          "spec without it")
    out = dict(constraints)
    for key, value in spec.requirements.items():
        if key == "bowstringing_joints":
            if "bowstringing_joints" in data["constraints"] and tuple(value) != constraints[key]:
                raise ConfigError("constraints.bowstringing_joints", "differs from the spec's; give it in one place")
            out[key] = tuple(value)
        elif key in data["constraints"]:
            raise ConfigError(f"constraints.{key}", "is in the spec too; give it in one place")
        else:
            out[key] = value
    return out, on_finger(design, spec.finger)


def _check_release_bound(design: Design, objective, constraints: dict, pareto: dict) -> None:
    """A release bound or objective needs the model's friction terms (the release holds by friction)."""
    if design.has_friction:
        return
    for where, keys in (("constraints", constraints), ("pareto.vary", pareto.get("vary", {}))):
        if "release_extends_N_min" in keys:
            raise ConfigError(f"{where}.release_extends_N_min", "needs the friction model: give the pulleys' friction "
                              "or finger.ground_friction (0 for a release without friction)")
    if objective[1] == "release_extends":
        raise ConfigError("objective.maximize", "release_extends needs the friction model: give the pulleys' "
                          "friction or finger.ground_friction (0 for a release without friction)")


def _check_least_tension(objective, constraints: dict, paths: set) -> None:
    """The least tension needs the tension free and something that takes tension: a ROF, a grasp."""
    if objective != ("minimize", "tension"):
        return
    if "loading.tension_N" not in paths:
        raise ConfigError("loading.tension_N", "must be free ({free: [low, high]}) to minimize the tension")
    if not any(k in constraints for k in ("rof_deg_min", "grasp_force_N_min", "fingertip_force_N_min",
                                          "pinch_force_N_min")):
        raise ConfigError("constraints.rof_deg_min", "is required to minimize the tension (or, with an object, "
                          "grasp_force_N_min, fingertip_force_N_min or pinch_force_N_min)")


def _check_grasp(design: Design, objective, constraints: dict, pareto: dict) -> None:
    """A grasp force objective or bound needs an object to grasp."""
    for where, keys in (("constraints", constraints), ("pareto.vary", pareto.get("vary", {}))):
        if "pinch_force_N_min" in keys and (design.grasped is None or not design.grasped.friction > 0):
            raise ConfigError(f"{where}.pinch_force_N_min", "needs an object with friction (object.friction > 0): "
                              "the fingertip is held where it touches by friction")
    if design.grasped is not None:
        return
    for where, keys in (("constraints", constraints), ("pareto.vary", pareto.get("vary", {}))):
        for key in ("grasp_force_N_min", "fingertip_force_N_min"):
            if key in keys:
                raise ConfigError(f"{where}.{key}", "needs an object (object: {kind: cylinder|plane, ...})")
    if objective[1] == "grasp_force":
        raise ConfigError("objective.maximize", "grasp_force needs an object (object: {kind: cylinder|plane, ...})")


def _check_residual_bound(design: Design, constraints: dict, pareto: dict) -> None:
    """A bound on the flexion at 0 N needs something that moves the finger there."""
    for where, keys in (("constraints", constraints), ("pareto.vary", pareto.get("vary", {}))):
        if "residual_flexion_deg_max" in keys and design.extensor is None and not design.loads:
            raise ConfigError(f"{where}.residual_flexion_deg_max", "needs an extensor (tendons.extensor) or loads: "
                              "without them the ROF at 0 N is the sum of the neutral angles, fixed")


def read_problem(data, *, name="problem", source="") -> Problem:
    """Validate a problem from parsed YAML; errors name the key path."""
    check_keys(data, "", DESIGN_KEYS + PROBLEM_KEYS,
                required=("tendons", "objective"))
    substituted, free = _substitute(data)
    design = read_design(substituted, name=name, source=source, extra_keys=PROBLEM_KEYS)
    objective = read_objective(data["objective"])
    constraints = read_constraints(data.get("constraints"))
    if "spec" in (data.get("constraints") or {}):
        constraints, design = _with_spec(data, constraints, design, source)
    paths = {f.path for f in free}
    _check_least_tension(objective, constraints, paths)
    _check_free_positions(data, design, free)
    if "bowstringing_joints" in (data.get("constraints") or {}) and "bowstringing_mm_max" not in constraints \
            and objective[1] != "bowstringing":
        raise ConfigError("constraints.bowstringing_joints", "limits nothing without bowstringing_mm_max (or "
                          "minimize: bowstringing); add the limit or remove the key")
    if "loading.fds_share" in paths and len(design.tendons) != 2:
        raise ConfigError("loading.fds_share", "can be free only with both tendons")
    solver = read_solver(data.get("solver"))
    if not free:
        raise ConfigError("", "no free value: mark at least one design value as {free: [low, high]}")
    robust = data.get("robust") or {}
    check_keys(robust, "robust", ("stiffness_band",))
    robust = {"stiffness_band": read_band(robust["stiffness_band"], "robust.stiffness_band")} if robust else {}
    pareto = data.get("pareto") or {}
    check_keys(pareto, "pareto", ("vary",), required=("vary",) if pareto else ())
    pareto = {"vary": read_vary(pareto["vary"], "pareto.vary")} if pareto else {}
    _check_release_bound(design, objective, constraints, pareto)
    _check_residual_bound(design, constraints, pareto)
    _check_grasp(design, objective, constraints, pareto)
    return Problem(design.name, design, tuple(free), objective, constraints, dict(solver),
                   read_starts(data.get("starts")), source, data, robust, pareto)


def load_problem(path) -> Problem:
    """Read and validate a problem file (see the README's schema).

    Returns
    -------
    Problem
        The start design, free values (key paths, bounds, starts), objective, constraints.

    Raises
    ------
    ConfigError
        With a one-line message naming the key path and what is allowed.
    """
    return read_problem(read_yaml(path, "problem"), name=Path(path).stem, source=str(path))
