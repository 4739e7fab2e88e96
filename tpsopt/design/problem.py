"""Problem files: a design file in which numeric design values may be free, plus an objective,
constraints, solver options and a multi-start. Validated into an immutable :class:`Problem`."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

from tpsopt.design import keypaths
from tpsopt.design import requirements as catalogue
from tpsopt.design.domain import INSERTION_DEFAULTS, PULLEY_DEFAULTS, Design, check_on_bone, stiffness_band_corners
from tpsopt.design.errors import LIMITS, RANGES, ConfigError, check_keys, choice, number, show, whole
from tpsopt.design.requirements import Objective
from tpsopt.design.schema import DESIGN_KEYS, DESIGN_REQUIRED, placement_mm, read_band, read_design, read_yaml
from tpsopt.design.spec import load_spec, on_finger, read_joints, read_limits, read_posture
from tpsopt.names import PHALANGES

# Besides the catalogue's bounds and cases (``tpsopt.design.requirements``): the joints the
# bowstringing limit covers, a spec's grasp posture, and ``spec:``, a spec file whose requirements
# (and finger) the problem takes (``check`` then tests exactly what was solved for).
OTHER_CONSTRAINT_KEYS = ("bowstringing_joints", "posture", "spec")


def constraint_keys() -> tuple[str, ...]:
    """Every key a problem's ``constraints`` may hold."""
    return (*catalogue.bound_keys(), *catalogue.case_keys(), *OTHER_CONSTRAINT_KEYS)


PROBLEM_KEYS = ("objective", "constraints", "solver", "starts", "robust", "population", "pareto")
PROBLEM_REQUIRED = (*DESIGN_REQUIRED, "objective")
FREE_KEYS = ("free", "start")
# Where a value may be free: (section, key) patterns, by the YAML path's shape.
FREE_PULLEY_KEYS = ("at", "at_fraction", "offset", "height_mm", "width_mm", "depth_mm", "friction")
FREE_INSERTION_KEYS = ("at", "at_fraction", "offset", "height_mm", "width_mm")
FREE_LOADING_KEYS = ("fds_share", "tension_N")
FREE_EXTENSOR_KEYS = ("preload_N", "stiffness_N_per_mm", "moment_arm_mm", "spool_ratio")
# The physical range (``tpsopt.design.errors.RANGES``) that bounds each kind of free value.
FREE_RANGES = {"at": "position_mm", "at_fraction": "fraction", "offset": "offset_mm", "height_mm": "height_mm",
               "width_mm": "width_mm", "depth_mm": "depth_mm", "tension_N": "tension_N", "fds_share": "fds_share",
               "friction": "friction", "preload_N": "preload_N", "stiffness_N_per_mm": "stiffness_N_per_mm",
               "moment_arm_mm": "moment_arm_mm", "spool_ratio": "spool_ratio"}
# tpsopt's IPOPT options, which a problem's ``solver:`` is merged over ("sb": no banner).
DEFAULT_IPOPT = {"tol": 1e-9, "acceptable_tol": 1e-6, "max_iter": 400, "print_level": 0, "sb": "yes",
                 "mu_strategy": "adaptive"}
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
    """A free design value: its YAML key path, bounds and start, in the key's units (mm, N, -), and
    the model value it sets (``target``: a parameter name, ``tension_N`` or ``fds_share``) as
    ``base + gain * value`` (a free offset of a D placement is ``length - offset``); a position's
    ``phalanx`` and, for a start given as P, C or D, the ``offset`` it is placed with (mm)."""

    path: str
    low: float
    high: float
    start: float | str
    target: str = ""
    base: float = 0.0
    gain: float = 1.0
    phalanx: int | None = None
    offset: float | None = None


@dataclass(frozen=True)
class Problem:
    """A validated design problem: the start design, its free values, objective and constraints."""

    name: str
    design: Design
    free: tuple[FreeValue, ...]
    objective: Objective
    constraints: dict = field(default_factory=dict)
    solver: dict = field(default_factory=dict)
    starts: dict = field(default_factory=dict)
    source: str = ""
    robust: dict = field(default_factory=dict)
    pareto: dict = field(default_factory=dict)


def scenarios_of(problem: Problem) -> list[tuple[float, float, float, float]]:
    """The problem's scenarios (``stiffness_band_corners``): the nominal finger first, then its
    stiffness band's corners on each hand size of its population."""
    return stiffness_band_corners(problem.robust.get("stiffness_band"), problem.robust.get("sizes", ()))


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


def substitute_free(data) -> tuple[dict, list[FreeValue]]:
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
        raise ConfigError(path, "cannot be free; free values are allowed for pulley at/at_fraction/offset/height_mm/"
                          "width_mm/depth_mm/friction, insertion at/at_fraction/offset/height_mm/width_mm, the "
                          "extensor's preload_N/stiffness_N_per_mm/moment_arm_mm/spool_ratio, loading.fds_share and "
                          "loading.tension_N")


def read_objective(data, path="objective") -> Objective:
    """The catalogue's objective a problem names (``maximize: rof``, ``minimize: tension``, ...)."""
    senses = {"maximize": [], "minimize": []}
    for o in catalogue.OBJECTIVES.values():
        senses[o.sense].append(o.name)
    check_keys(data, path, tuple(senses))
    if len(data) != 1:
        raise ConfigError(path, "needs exactly one of " + " or ".join(f"{s}: {'|'.join(n)}" for s, n in senses.items()))
    sense, what = next(iter(data.items()))
    if what not in senses[sense]:
        raise ConfigError(f"{path}.{sense}", f"must be one of {', '.join(senses[sense])}; got {show(what)}")
    return catalogue.OBJECTIVES[what]


def read_constraints(data, objective: Objective | None = None, path="constraints") -> dict:
    """The catalogue's bounds and cases, a posture and the bowstringing joints (which limit nothing
    without a bowstringing bound, unless the bowstringing is the objective)."""
    data = {} if data is None else data
    check_keys(data, path, constraint_keys())
    out = read_limits(data, path, (*catalogue.bound_keys(), *catalogue.case_keys()))
    rof = catalogue.by_quantity("rof_deg").key
    if out.get(rof) == 0:  # the program scales its row by the bound
        raise ConfigError(f"{path}.{rof}", "must be greater than 0 (a ROF of at least 0 limits nothing: leave it out)")
    if "posture" in data:
        out["posture"] = read_posture(data["posture"], f"{path}.posture")
    # the joints may limit the objective's bowstringing, or a spec's limit
    elsewhere = "spec" in data or (objective is not None and objective.quantity == "bowstringing_mm")
    out["bowstringing_joints"] = read_joints(data, path, limited_elsewhere=elsewhere)
    return out


def read_starts(data, path="starts", free=()) -> dict:
    """``starts``: random ``count`` and ``seed``, the P/C/D ``grid``, the ``screen`` size,
    ``values``: starts given as free values by key path (tried first; ``explore`` saves its design
    as one), and ``agree``: how many verified starts at the best end the multi-start (0: none)."""
    data = {} if data is None else data
    check_keys(data, path, ("count", "seed", "grid", "screen", "values", "agree"))
    count = whole(data.get("count", 4), f"{path}.count", 0, LIMITS["starts"])
    out = {}
    if "screen" in data:
        out["screen"] = whole(data["screen"], f"{path}.screen", 0, LIMITS["screen"])
    if "agree" in data:
        out["agree"] = whole(data["agree"], f"{path}.agree", 0, LIMITS["starts"])
    seed = whole(data.get("seed", 0), f"{path}.seed", 0, 2**32 - 1)
    grid = data.get("grid", True)
    if not isinstance(grid, bool):
        raise ConfigError(f"{path}.grid", f"must be true or false; got {show(grid)}")
    if "values" in data:
        out["values"] = read_start_values(data["values"], f"{path}.values", free)
    return {"count": count, "seed": seed, "grid": grid, **out}


def read_start_values(data, path: str, free) -> tuple[dict, ...]:
    """Given starts: a list of mappings from free values' key paths to numbers within their bounds."""
    bounds = {fv.path: (fv.low, fv.high) for fv in free}
    if not isinstance(data, list) or not 1 <= len(data) <= LIMITS["starts"]:
        raise ConfigError(path, f"must be a list of starts, each a mapping of free values by key path, like "
                          f"[{{{next(iter(bounds), 'pulleys[0].at')}: 12.0}}]; got {show(data)}")
    out = []
    for k, start in enumerate(data):
        check_keys(start, f"{path}[{k}]", tuple(bounds))
        out.append({key: number(v, f"{path}[{k}].{key}", minimum=bounds[key][0], maximum=bounds[key][1])
                    for key, v in start.items()})
    return tuple(out)


def read_vary(data, path) -> dict:
    """Sweeps ``{constraint: [first, last, points]}`` for ``pareto``; at most two."""
    if not isinstance(data, dict) or not 1 <= len(data) <= 2:
        raise ConfigError(path, "must map one or two constraint bounds to [first, last, points]")
    out, keys = {}, catalogue.bound_keys()
    for key, value in data.items():
        if key not in keys:
            raise ConfigError(f"{path}.{key}", f"must be {', '.join(keys[:-1])} or {keys[-1]}")
        if not isinstance(value, list | tuple) or len(value) != 3:
            raise ConfigError(f"{path}.{key}", f"must be [first, last, points]; got {show(value)}")
        span = catalogue.requirement(key).span
        first = number(value[0], f"{path}.{key}[0]", within=span)
        last = number(value[1], f"{path}.{key}[1]", within=span)
        if catalogue.requirement(key).quantity == "rof_deg" and min(first, last) <= 0:
            raise ConfigError(f"{path}.{key}", "must sweep ROFs greater than 0 (a ROF of at least 0 limits nothing)")
        out[key] = (first, last, whole(value[2], f"{path}.{key}[2]", 2, LIMITS["sweep_points"]))
    total = math.prod(points for _, _, points in out.values())
    if total > LIMITS["sweep_points"] * 5:
        raise ConfigError(path, f"asks for {total} points; at most {LIMITS['sweep_points'] * 5} in all")
    return out


def vary_for(problem: Problem, data, path="vary") -> dict:
    """The bounds a ``pareto`` of this problem sweeps (``read_vary``), each one the design can have."""
    vary = read_vary(data, path)
    for key in vary:
        lack = catalogue.missing(key, problem.design, solving=True)
        if lack:
            raise ConfigError(f"{path}.{key}", lack)
    return vary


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


def _node(data, parts):
    for part in parts:
        data = data[part]
    return data


def with_target(fv: FreeValue, data, design: Design) -> FreeValue:
    """The free value with the model value it sets (see :class:`FreeValue`), read from the problem's
    YAML (``data``) and its validated start design; free positions and offsets keep their pulley or
    insertion on bone at both bounds, and a start given as P, C or D lies within the bounds."""
    parts = keypaths.parse(fv.path)
    if parts[0] == "loading":
        return replace(fv, target=parts[1])
    if tuple(parts[:2]) == ("tendons", "extensor"):
        return replace(fv, target=f"extensor.{parts[2]}")
    node = _node(data, parts[:-1])
    if parts[0] == "pulleys":
        prefix, defaults = node["name"], PULLEY_DEFAULTS
    else:
        prefix, defaults = f"{parts[1]}.insertion", INSERTION_DEFAULTS
    key, finger = parts[-1], design.finger
    phalanx = PHALANGES.index(node["phalanx"])
    if key == "offset":
        if node.get("at") not in ("P", "D"):
            raise ConfigError(fv.path, "a free offset needs at: P or D")
        for e in (fv.low, fv.high):
            check_on_bone(placement_mm(node["at"], e, finger, phalanx, fv.path), f"{fv.path}.free", finger, phalanx)
        base, gain = (0.0, 1.0) if node["at"] == "P" else (finger.lengths_mm[phalanx], -1.0)
        return replace(fv, target=f"{prefix}.at_mm", base=base, gain=gain, phalanx=phalanx)
    if key == "at_fraction":  # mm = fraction * the phalanx's length
        length = finger.lengths_mm[phalanx]
        for share in (fv.low, fv.high):
            check_on_bone(share * length, f"{fv.path}.free", finger, phalanx)
        return replace(fv, target=f"{prefix}.at_mm", gain=length, phalanx=phalanx)
    if key != "at":
        return replace(fv, target=f"{prefix}.{key}", phalanx=phalanx)
    for x in (fv.low, fv.high):
        check_on_bone(x, f"{fv.path}.free", finger, phalanx)
    offset = node.get("offset", defaults["offset"])
    if isinstance(fv.start, str):
        x = placement_mm(fv.start, offset, finger, phalanx, fv.path)
        if not fv.low <= x <= fv.high:
            raise ConfigError(f"{fv.path}.start", f"{fv.start} puts it at {x:g} mm, outside the free bounds "
                              f"[{fv.low:g}, {fv.high:g}]")
    return replace(fv, target=f"{prefix}.at_mm", phalanx=phalanx, offset=offset)


def _spec_file(data, source: str):
    """The spec file a problem's ``constraints.spec`` names (relative to the problem file), read."""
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
    return path, spec


def _with_spec(data, constraints: dict, design: Design, source: str):
    """The problem's constraints with a spec file's requirements, and its design on the spec's finger."""
    where = "constraints.spec"
    path, spec = _spec_file(data, source)
    tension = (data.get("loading") or {}).get("tension_N", design.loading.tension_N)
    if isinstance(tension, dict) or abs(design.loading.tension_N - spec.tension_N) > 1e-12:
        raise ConfigError("loading.tension_N", f"must be the spec's tension_N ({spec.tension_N:g} N), fixed, so that "
                          "the problem is solved at the tension the spec is checked at")
    checked_only = [k for k in spec.requirements if k in catalogue.CATALOGUE and not catalogue.requirement(k).solve]
    if checked_only:
        raise ConfigError(where, f"{path}: {', '.join(checked_only)} is tested by `check` only (simulated step by "
                          f"step); `solve` cannot optimise for it (it can bound {', '.join(catalogue.bound_keys())}): "
                          "give a spec without it")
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


def _check_needs(design: Design, objective: Objective, constraints: dict, pareto: dict) -> None:
    """Each bound, swept bound and the objective: what the catalogue says it needs of the design."""
    for where, keys in (("constraints", constraints), ("pareto.vary", pareto.get("vary", {}))):
        for key in keys:
            lack = catalogue.missing(key, design, solving=True)
            if lack:
                raise ConfigError(f"{where}.{key}", lack)
    lack = catalogue.missing(objective.name, design, solving=True)
    if lack:
        raise ConfigError(f"objective.{objective.sense}", f"{objective.name} {lack}")


def _check_least_tension(objective: Objective, constraints: dict, paths: set) -> None:
    """The least tension needs the tension free and something that takes tension: a ROF, a grasp."""
    if objective.quantity != "tension_N":
        return
    if "loading.tension_N" not in paths:
        raise ConfigError("loading.tension_N", "must be free ({free: [low, high]}) to minimize the tension")
    takes = [k for k, r in catalogue.CATALOGUE.items() if r.takes_tension and r.solve == "bound"]
    if not any(k in constraints for k in takes):
        raise ConfigError(f"constraints.{takes[0]}", f"is required to minimize the tension (or, with an object, "
                          f"{', '.join(takes[1:-1])} or {takes[-1]})")


def read_problem(data, *, name="problem", source="") -> Problem:
    """Validate a problem from parsed YAML; errors name the key path."""
    check_keys(data, "", DESIGN_KEYS + PROBLEM_KEYS, required=PROBLEM_REQUIRED)
    substituted, free = substitute_free(data)
    design = read_design(substituted, name=name, source=source, extra_keys=PROBLEM_KEYS)
    objective = read_objective(data["objective"])
    constraints = read_constraints(data.get("constraints"), objective)
    if "spec" in (data.get("constraints") or {}):
        constraints, design = _with_spec(data, constraints, design, source)
    free = [with_target(fv, data, design) for fv in free]
    paths = {f.path for f in free}
    _check_least_tension(objective, constraints, paths)
    if "loading.fds_share" in paths and len(design.tendons) != 2:
        raise ConfigError("loading.fds_share", "can be free only with both tendons")
    solver = read_solver(data.get("solver"))
    if not free:
        raise ConfigError("", "no free value: mark at least one design value as {free: [low, high]}")
    robust = data.get("robust") or {}
    check_keys(robust, "robust", ("stiffness_band",))
    robust = {"stiffness_band": read_band(robust["stiffness_band"], "robust.stiffness_band")} if robust else {}
    robust.update(read_population(data.get("population"), design=design))
    _check_percentile(objective, robust)
    pareto = data.get("pareto") or {}
    check_keys(pareto, "pareto", ("vary",), required=("vary",) if pareto else ())
    pareto = {"vary": read_vary(pareto["vary"], "pareto.vary")} if pareto else {}
    _check_needs(design, objective, constraints, pareto)
    return Problem(design.name, design, tuple(free), objective, constraints, dict(solver),
                   read_starts(data.get("starts"), free=free), source, robust, pareto)


# Objectives with one value per scenario, of which a population's percentile can be taken.
PERCENTILE_OBJECTIVES = ("rof", "stroke", "work")


def _check_percentile(objective: Objective, robust: dict) -> None:
    if "objective_percentile" in robust and objective.name not in PERCENTILE_OBJECTIVES:
        raise ConfigError("population.objective_percentile", f"applies to an objective with a value on each hand "
                          f"({', '.join(PERCENTILE_OBJECTIVES)}); {objective.name} is held on every hand: leave "
                          "it out")


def hand_groups(problem: Problem) -> list[list[int]]:
    """The scenarios (indices into ``scenarios_of``) of each hand of the problem's population, in
    the order of its sizes (a hand's stiffness band corners with it); [] without a population."""
    scenarios = scenarios_of(problem)
    return [[i for i, m in enumerate(scenarios) if m[3] == s] for s in problem.robust.get("sizes", ())]


def worse_hands(count: int, percentile: float, sense: str) -> int:
    """How many of ``count`` hands do worse than the ``percentile`` of their values (the inverted
    CDF, a hand's own value, as ``numpy.percentile(..., method="inverted_cdf")``): its index once
    the values are sorted from worst to best."""
    ascending = min(max(math.ceil(percentile / 100 * count) - 1, 0), count - 1)
    return ascending if sense == "maximize" else count - 1 - ascending


def worst_of_objective(problem: Problem):
    """``min`` for an objective maximised, ``max`` for one minimised."""
    return min if problem.objective.sense == "maximize" else max


def hand_objectives(problem: Problem, per_scenario: list[dict]) -> list[float]:
    """Each hand's objective (its worst over its stiffness band), in the order of the sizes."""
    worst, quantity = worst_of_objective(problem), problem.objective.quantity
    return [worst(per_scenario[i][quantity] for i in group) for group in hand_groups(problem)]


def objective_of(problem: Problem, per_scenario: list[dict]) -> float:
    """The problem's objective from each scenario's metrics (``scenarios_of`` order): the worst over
    the scenarios, or with ``population.objective_percentile: P`` the P-th percentile over the
    population's hands of each hand's worst (over its stiffness band)."""
    objective, percentile = problem.objective, problem.robust.get("objective_percentile")
    if percentile is None:
        return worst_of_objective(problem)(m[objective.quantity] for m in per_scenario)
    hands = sorted(hand_objectives(problem, per_scenario), reverse=objective.sense == "minimize")  # worst first
    return hands[worse_hands(len(hands), percentile, objective.sense)]


def read_population(data, path="population", design: Design | None = None) -> dict:
    """The hand sizes a design must serve: ``population: {sizes: [0.9, 1.0, 1.1]}``, scale factors of
    its finger's lengths (``tpsopt.design.domain.with_size``), or ``population: {hand_length_mm: ...}``
    for a finger from a hand (``finger.hand``): a list of hand lengths (mm), or a stated
    distribution, ``{normal: {mean: 182, sd: 12}, percentiles: [5, 50, 95]}`` or ``{normal: ...}``
    / ``{uniform: {low: 160, high: 205}}`` with ``samples: N, seed: S``. 1 to 20 sizes, 0.5 to 2
    times the design's; crossed with ``robust.stiffness_band`` where both are given. With
    ``objective_percentile: P`` (0 to 100) the objective is its P-th percentile over the hands
    (``objective_of``), not the worst. {} without one."""
    if data is None:
        return {}
    check_keys(data, path, ("sizes", "hand_length_mm", "objective_percentile"))
    if len(set(data) - {"objective_percentile"}) != 1:
        raise ConfigError(path, "give one of sizes (factors of the finger's lengths) or hand_length_mm (mm)")
    percentile = {} if "objective_percentile" not in data else \
        {"objective_percentile": number(data["objective_percentile"], f"{path}.objective_percentile", minimum=0,
                                        maximum=100)}
    if "sizes" in data:
        return {"sizes": read_sizes(data["sizes"], f"{path}.sizes"), **percentile}
    return {**hand_sizes(data["hand_length_mm"], f"{path}.hand_length_mm", design), **percentile}


def hand_sizes(data, where: str, design: Design | None) -> dict:
    """Hand lengths (``read_hand_lengths``) as size factors of the design's hand (``finger.hand``):
    ``{"sizes": ..., "hand_lengths_mm": ...}``; ``where`` names the value in errors."""
    base = design.finger.hand_length_mm if design is not None else None
    if base is None:
        raise ConfigError(where, "needs a finger from a hand (finger: {hand: {length_mm: ...}, digit: ...}); for "
                          "another finger give size factors (population.sizes, --population)")
    lengths = read_hand_lengths(data, where)
    low, high = RANGES["size"]
    for k, length in enumerate(lengths):
        if not low <= length / base <= high:
            raise ConfigError(f"{where}[{k}]", f"must be {low:g} to {high:g} times the design's hand "
                              f"({base:g} mm): {low * base:.0f} to {high * base:.0f} mm; got {length:.1f}")
    return {"sizes": read_sizes([length / base for length in lengths], where), "hand_lengths_mm": lengths}


def read_hand_lengths(data, path: str) -> tuple[float, ...]:
    """Hand lengths (mm): a list, or a normal or uniform distribution's percentiles or seeded samples
    (``tpsopt.design.anthropometry``); each within ``RANGES['hand_length_mm']``."""
    values = data if isinstance(data, list | tuple) else _distribution_lengths(data, path)
    if not isinstance(values, list | tuple) or not 1 <= len(values) <= 20:
        raise ConfigError(path, f"must be 1 to 20 hand lengths (mm), like [170, 189, 205]; got {show(values)}")
    return tuple(number(v, f"{path}[{k}]", within="hand_length_mm") for k, v in enumerate(values))


def _distribution_lengths(data, path: str) -> tuple[float, ...]:
    """``{normal: {mean, sd}, percentiles: [...]}`` or ``{normal | uniform: ..., samples: N, seed: S}``."""
    from tpsopt.design import anthropometry

    check_keys(data, path, ("normal", "uniform", "percentiles", "samples", "seed"))
    kinds = [k for k in ("normal", "uniform") if k in data]
    if len(kinds) != 1:
        raise ConfigError(path, "give one distribution, normal: {mean: ..., sd: ...} or uniform: {low: ..., "
                          "high: ...} (mm), with percentiles: [...] (normal) or samples: N and seed: S")
    kind = kinds[0]
    keys = ("mean", "sd") if kind == "normal" else ("low", "high")
    check_keys(data[kind], f"{path}.{kind}", keys, required=keys)
    parameters = {k: number(data[kind][k], f"{path}.{kind}.{k}", positive=True) for k in keys}
    if kind == "uniform" and not parameters["low"] < parameters["high"]:
        raise ConfigError(f"{path}.uniform", "needs low < high")
    if ("percentiles" in data) == ("samples" in data):
        raise ConfigError(path, "give percentiles: [5, 50, 95] or samples: N (with seed: S), one of them")
    if "samples" in data:
        seed = whole(data.get("seed", 0), f"{path}.seed", 0, 2**32 - 1)
        return anthropometry.sampled(kind, parameters, whole(data["samples"], f"{path}.samples", 1, 20), seed)
    if kind != "normal":
        raise ConfigError(f"{path}.percentiles", "are of a normal distribution; for uniform give samples")
    shares = data["percentiles"]
    if not isinstance(shares, list) or not shares:
        raise ConfigError(f"{path}.percentiles", f"must be a list of percentiles, like [5, 50, 95]; got {show(shares)}")
    shares = [number(p, f"{path}.percentiles[{k}]", minimum=0.1, maximum=99.9) for k, p in enumerate(shares)]
    return anthropometry.normal_percentiles(parameters["mean"], parameters["sd"], shares)


def read_sizes(sizes, path: str) -> tuple[float, ...]:
    """Hand sizes: 1 to 20 distinct factors of the finger's lengths, each within ``RANGES['size']``."""
    if not isinstance(sizes, list | tuple) or not 1 <= len(sizes) <= 20:
        raise ConfigError(path, f"must be a list of 1 to 20 size factors of the finger's lengths, like "
                          f"[0.9, 1.0, 1.1]; got {show(sizes)}")
    values = tuple(number(s, f"{path}[{k}]", within="size") for k, s in enumerate(sizes))
    if len(set(values)) != len(values):
        raise ConfigError(path, "has a size twice")
    return values


def load_problem(path, data: dict | None = None) -> Problem:
    """Read and validate a problem file (every key: the documentation's file reference, docs/reference);
    ``data``: the file already parsed (``read_yaml``).

    Returns
    -------
    Problem
        The start design, free values (key paths, bounds, starts), objective, constraints.

    Raises
    ------
    ConfigError
        With a one-line message naming the key path and what is allowed.
    """
    data = read_yaml(path, "problem") if data is None else data
    return read_problem(data, name=Path(path).stem, source=str(path))
