"""What the explorer shows for one set of control values: the design they make, its loading from
zero, the finger's drawing, the requirements' margins and the numbers. No web code here: the
page (``tpsopt.explore.page``) only draws an :class:`Evaluation`.

The numbers are the library's own: ``simulate`` for the loading, the requirement catalogue's
measures (``tpsopt.design.requirements``) for a problem's bounds, ``check`` for spec requirements,
so that a saved design simulates to exactly what the explorer showed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

from tpsopt.design import requirements as catalogue
from tpsopt.design.domain import Design, with_scenario
from tpsopt.design.errors import ConfigError
from tpsopt.design.problem import Problem, objective_of, scenarios_of
from tpsopt.design.schema import design_from_dict
from tpsopt.design.spec import Spec
from tpsopt.explore.controls import Choice, Control, design_choices, design_controls, problem_controls
from tpsopt.names import JOINTS
from tpsopt.optimize.space import DesignSpace
from tpsopt.optimize.verification import spec_check, verified_metrics
from tpsopt.output.shapes import shapes_at_tensions
from tpsopt.solvers.loading import LoadingResult
from tpsopt.solvers.loading import simulate as load
from tpsopt.solvers.simulation import simulate
from tpsopt.specs.check import check


class EvaluationError(Exception):
    """Control values that make no design, or a design without an equilibrium: the one-line reason,
    and the control it concerns (``key``, '' if none)."""

    def __init__(self, message: str, key: str = ""):
        self.key = key
        super().__init__(message)


@dataclass(frozen=True)
class Margin:
    """A requirement at the current design: its value and limit in ``unit``, ``upper`` for an
    upper bound; ``margin`` how far inside the limit (negative: past it)."""

    name: str
    value: float
    limit: float
    unit: str
    upper: bool

    @property
    def margin(self) -> float:
        return catalogue.margin(self.value, self.limit, self.upper)

    @property
    def passed(self) -> bool:
        return catalogue.meets(self.value, self.limit, self.upper)


@dataclass(frozen=True)
class Source:
    """What the explorer was given: a design (with a spec, optionally) or a problem, the file's
    ``path`` and, for a problem, the file's parsed ``data`` (read once: a solve from the page and a
    saved problem are the file as it was when the explorer started)."""

    design: Design
    problem: Problem | None = None
    spec: Spec | None = None
    path: str = ""
    data: dict | None = field(default=None, compare=False)

    @property
    def name(self) -> str:
        return self.problem.name if self.problem else self.design.name

    @classmethod
    def from_file(cls, path, spec: Spec | None = None) -> Source:
        """A design or problem file (a problem has an ``objective``), read and validated once; a
        design may come with a spec to be judged against. ConfigError names what is wrong."""
        from tpsopt.design.problem import read_problem
        from tpsopt.design.schema import load_design, read_yaml

        data = read_yaml(path, "design or problem")
        if "objective" not in data:
            return cls(load_design(path), spec=spec, path=str(path))
        if spec is not None:
            raise ConfigError("--spec", "a problem file's constraints are its requirements (or its "
                              "constraints.spec); give a spec with a design file")
        problem = read_problem(data, name=Path(path).stem, source=str(path))
        return cls(problem.design, problem, path=str(path), data=data)

    @cached_property
    def _controls(self) -> dict[str, Control | Choice]:
        given = problem_controls(self.problem) if self.problem is not None else [*design_controls(self.design),
                                                                                  *design_choices(self.design)]
        return {c.key: c for c in given}

    def controls(self) -> list[Control | Choice]:
        """The controls (numbers, then choices), at the design's values."""
        return list(self._controls.values())

    def build(self, values: dict) -> Design:
        """The design the control values make (by key), validated like a file; ConfigError names
        the value that breaks it."""
        values = {key: self._controls[key].check(value) for key, value in values.items()}
        if self.problem is not None:
            return DesignSpace(self.problem).design(values)
        kinds = {k: v for k, v in values.items() if isinstance(self._controls[k], Choice)}
        base = self.design
        if any(self._controls[k].value != v for k, v in kinds.items()):
            base = _with_kinds(base, kinds)
        return base.with_values({k: v for k, v in values.items() if k not in kinds})


def _with_kinds(design: Design, kinds: dict) -> Design:
    """The design with its pulleys' kinds (``{"A2.kind": "flexible"}``), read back as a file is;
    a ConfigError names the pulley's key path (a flexible pulley with friction, ...)."""
    data = design.to_dict()
    for pulley in data["pulleys"]:
        pulley["kind"] = kinds.get(f"{pulley['name']}.kind", pulley["kind"])
    return design_from_dict(data, design.name)


@dataclass
class Evaluation:
    """One evaluated design: its ``values`` (by control key), ``design``, nominal loading
    ``result``, the finger's ``shapes`` at the loading tension, the ``margins``, the objective
    (name, value, unit) of a problem and the ``numbers`` (name, value, unit) a user can copy."""

    values: dict
    design: Design
    result: LoadingResult
    shapes: dict
    margins: list[Margin] = field(default_factory=list)
    objective: tuple | None = None
    numbers: list[tuple] = field(default_factory=list)

    @property
    def rof_deg(self) -> float:
        return self.result.rof_at(self.design.loading.tension_N)


def evaluate(source: Source, values: dict) -> Evaluation:
    """Build, load and measure the design of ``values``; :class:`EvaluationError` with the reason
    where the values make no design or the loading finds no equilibrium."""
    try:
        design = source.build(values)
    except ConfigError as exc:
        raise EvaluationError(str(exc), _control_of(exc.path, values)) from None
    result = _loaded(design)
    if result.failure or not len(result.tensions_N):
        raise EvaluationError(f"no equilibrium: {result.failure}")
    tension = design.loading.tension_N
    shapes = shapes_at_tensions(result, [tension])[0]
    margins, objective = _judged(source, design, result)
    return Evaluation(dict(values), design, result, shapes, margins, objective, numbers(result))


def _loaded(design: Design) -> LoadingResult:
    """The design loaded from zero: the states and outputs ``simulate`` reports (a stroke-controlled
    design by its stroke), without its summary's extras (the tensions and strokes for 90 and
    180 deg, a pinch, a release), which the page does not show and which would double its wait."""
    if design.loading.control == "stroke":
        return simulate(design)
    return load(design)


def _control_of(path: str, values: dict) -> str:
    """The control a validation error concerns: the one whose key starts the error's path."""
    return next((key for key in values if path.startswith(key)), "")


def _judged(source: Source, design: Design, result: LoadingResult) -> tuple[list[Margin], tuple | None]:
    """A problem's bounds (worst over its scenarios), its spec requirements and objective; or the
    spec's requirements for a design with a spec; nothing for a bare design."""
    if source.problem is None:
        if source.spec is None:
            return [], None
        return _spec_margins(check(source.spec, design, suggest=False)), None
    problem = source.problem
    runs = [result] + [_loaded(with_scenario(design, m)) for m in scenarios_of(problem)[1:]]
    failed = next((r.failure for r in runs if r.failure), None)
    if failed:
        raise EvaluationError(f"no equilibrium on a scenario of the problem: {failed}")
    per_scenario = [verified_metrics(problem, r) for r in runs]
    metrics = catalogue.worst_of(per_scenario)
    margins = []
    for key, limit in problem.constraints.items():
        entry = catalogue.CATALOGUE.get(key)
        if entry is not None and entry.solve == "bound":
            value = metrics.get(entry.quantity, math.nan)
            margins.append(Margin(key, value, limit, entry.unit, entry.upper))
    checked = spec_check(problem, design)
    margins += _spec_margins(checked) if checked is not None else []
    o = problem.objective
    return margins, (o.name, objective_of(problem, per_scenario), o.unit)


def _spec_margins(checked) -> list[Margin]:
    return [Margin(r.name, r.value, r.limit, r.unit, r.sense == "max") for r in checked.requirements]


def numbers(result: LoadingResult) -> list[tuple]:
    """The loading's headline numbers as (name, value, unit): ROF, joint angles, bowstringing per
    joint, stress per pulley, lock tensions, stroke and work."""
    s = result.summary
    tension = result.design.loading.tension_N
    out = [("tension_N", tension, "N"), ("rof_deg", result.rof_at(tension), "deg")]
    out += [(f"theta_{j}_deg", s["theta_deg"][j], "deg") for j in JOINTS]
    out += [(f"bowstringing_{j}_mm", v, "mm") for j, v in s.get("bowstringing_by_joint_mm", {}).items()]
    out += [(f"stress_{p}_MPa", v, "MPa") for p, v in s.get("stress_by_pulley_MPa", {}).items()]
    out += [(f"lock_tension_{j}_N", v, "N") for j, v in s.get("lock_tension_N", {}).items()]
    out += [(k, s[k], u) for k, u in (("stroke_mm", "mm"), ("work_Nmm", "N mm")) if s.get(k) is not None]
    return [(name, float(value), unit) for name, value, unit in out]
