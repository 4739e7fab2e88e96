"""The explorer's controls: one per numeric design value (or per free value of a problem), each with
its unit, the range a value may take and the span its slider covers. No web code here.

A design's values are the names :meth:`tpsopt.design.domain.Design.values` gives (``A2.at_mm``,
``stiffness_PIP_Nmm_per_deg``, ``tension_N``); a problem's are its free values' key paths
(``pulleys[0].at``), bounded by the problem's ``free: [low, high]``.
"""

from __future__ import annotations

from dataclasses import dataclass

from tpsopt.design import keypaths
from tpsopt.design.domain import KINDS, Design
from tpsopt.design.errors import RANGES, ConfigError, unit, value_kind
from tpsopt.design.problem import FREE_RANGES, Problem
from tpsopt.names import JOINTS, PHALANGES
from tpsopt.optimize.space import DesignSpace

# Kinds whose physical range is far wider than a design uses (a tension to 1000 N): their slider
# spans the range clipped to SPAN_FACTOR times the value (the number box takes the whole range).
WIDE_KINDS = ("tension_N", "stiffness_Nmm_per_deg", "preload_N", "stiffness_N_per_mm")
SPAN_FACTOR = 3.0


@dataclass(frozen=True)
class Control:
    """One control: ``key`` (a design value's name or a free value's key path, its label too), its
    ``unit``; ``low``/``high`` the values allowed, ``start``/``end`` the slider's span (within
    them), ``step`` the slider's step and ``value`` the current value."""

    key: str
    unit: str
    low: float
    high: float
    start: float
    end: float
    step: float
    value: float

    def check(self, value: float) -> float:
        """``value`` if it is a finite number within ``low``..``high``; else a ConfigError naming the key."""
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise ConfigError(self.key, f"must be a number in {self.unit or 'its units'}; got {value!r}") from None
        if not self.low <= value <= self.high:
            raise ConfigError(self.key, f"must be from {self.low:g} to {self.high:g}{_spaced(self.unit)}; "
                                        f"got {value:g}")
        return value


@dataclass(frozen=True)
class Choice:
    """A control over one of a few named options (a pulley's ``kind``): ``key`` such as ``A2.kind``."""

    key: str
    options: tuple[str, ...]
    value: str

    def check(self, value) -> str:
        if value not in self.options:
            raise ConfigError(self.key, f"must be one of {', '.join(self.options)}; got {value!r}")
        return value


def design_choices(design: Design) -> list[Choice]:
    """A choice of kind (annular or flexible) for each pulley of a design."""
    return [Choice(f"{p.name}.kind", KINDS, p.kind) for p in design.pulleys]


def _spaced(unit: str) -> str:
    return f" {unit}" if unit else ""


def _allowed(name: str, design: Design) -> tuple[float, float]:
    """The values a design value may take: its physical range; a position on its phalanx's bone
    (``Finger.bone_span_mm``); a neutral angle below its joint's limit."""
    kind = value_kind(name)
    low, high = RANGES[kind]
    if kind == "position_mm":
        phalanx = _phalanx_of(name, design)
        return design.finger.bone_span_mm(PHALANGES.index(phalanx))
    if kind == "neutral_deg":
        high = design.finger.limits_deg[JOINTS.index(name.split("_")[1])]
    return low, high


def _phalanx_of(name: str, design: Design) -> str:
    part = name.split(".")[0]
    pulley = next((p for p in design.pulleys if p.name == part), None)
    return pulley.phalanx if pulley else design.insertions[part].phalanx


def _span(kind: str, low: float, high: float, value: float) -> tuple[float, float]:
    """The slider's span: the allowed range, for a ``WIDE_KINDS`` value clipped to SPAN_FACTOR
    times the value."""
    if kind in WIDE_KINDS:
        high = min(high, max(SPAN_FACTOR * value, low + 1.0))
    return low, high


def _step(start: float, end: float) -> float:
    return float(f"{(end - start) / 1000:.1g}")


def design_controls(design: Design) -> list[Control]:
    """A control for each numeric value of a design the explorer can change (positions, heights,
    widths and depths of pulleys and insertions, tension, FDS share with both tendons, stiffnesses,
    neutral angles, friction, extensor), in the order of :meth:`Design.values`."""
    out = []
    for name, value in design.values().items():
        if value_kind(name) is None or (name == "fds_share" and len(design.tendons) < 2):
            continue
        if name.startswith("stiffness_") and design.finger.flexures is not None:
            continue  # set by the flexure strips, not directly
        low, high = _allowed(name, design)
        start, end = _span(value_kind(name), low, high, value)
        out.append(Control(name, unit(name), low, high, start, end, _step(start, end), float(value)))
    return out


def problem_controls(problem: Problem) -> list[Control]:
    """A control for each free value of a problem, within its bounds, at its start (placed as the
    file places it); its unit that of its kind (``FREE_RANGES``)."""
    space = DesignSpace(problem)
    values = space.values_of(space.design({}))
    return [Control(fv.path, unit(FREE_RANGES[keypaths.parse(fv.path)[-1]]), fv.low, fv.high, fv.low, fv.high,
                    _step(fv.low, fv.high), float(values[fv.path])) for fv in problem.free]
