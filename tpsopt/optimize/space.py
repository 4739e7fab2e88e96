"""The design space of a problem: one translation between its free values, the program's scaled
variables, the model's parameter names and :class:`~tpsopt.design.schema.Design` objects.

Free values are named by their YAML key paths (``pulleys[0].at``) and live in their key's units;
the program sees each scaled to [0, 1] over its bounds; the model sees a parameter
(``A2.at_mm``, or ``tension_N`` / ``fds_share``) equal to ``base + gain * value`` (a free offset of a
D placement is ``length - offset``). Built once per problem.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tpsopt.design.domain import Design
from tpsopt.design.problem import Problem
from tpsopt.design.schema import placement_mm


@dataclass(frozen=True)
class Variable:
    """A free design value: its key ``path``, the model value it sets (``target``, a parameter
    name or ``tension_N`` / ``fds_share``) as ``base + gain * value``, and its bounds."""

    path: str
    target: str
    base: float
    gain: float
    low: float
    high: float
    start: float | str
    phalanx: int | None = None
    offset: object = None


class DesignSpace:
    """The free values of a problem and how they map onto designs and the model's parameters."""

    def __init__(self, problem: Problem):
        self.problem = problem
        self.variables = tuple(_variable(fv) for fv in problem.free)

    def targets(self, values: dict) -> dict[str, float]:
        """Model values (parameter names, ``tension_N``, ``fds_share``) of free values by path; a
        position given as P, C or D is placed as the file would place it."""
        out = {}
        for v in self.variables:
            value = values.get(v.path, v.start)
            if isinstance(value, str):
                value = placement_mm(value, v.offset, self.problem.design.finger, v.phalanx, v.path)
                out[v.target] = value
            else:
                out[v.target] = v.base + v.gain * float(value)
        return out

    def design(self, values: dict) -> Design:
        """The problem's design with free values set (by path), validated like a design file."""
        return self.problem.design.with_values(self.targets(values))

    def values_of(self, design: Design) -> dict[str, float]:
        """The free values of a concrete design, in the free values' own units."""
        model = design.values()
        return {v.path: (model[v.target] - v.base) / v.gain for v in self.variables}

    def scaled(self, values: dict) -> np.ndarray:
        """Program variables u in [0, 1] of free values by path (numbers)."""
        return np.array([(values[v.path] - v.low) / (v.high - v.low) for v in self.variables])

    def unscaled(self, u) -> dict[str, float]:
        """Free values by path of program variables u (clipped to the bounds)."""
        # plain floats: np.clip per value cost a screen's sample more than building its design
        scaled = np.asarray(u, dtype=float).ravel().tolist()
        return {v.path: v.low + (v.high - v.low) * min(max(s, 0.0), 1.0)
                for s, v in zip(scaled, self.variables, strict=True)}

    def model_inputs(self, u, parameters: dict, tension, share):
        """Parameters (by name), tension and share with the free ones set from u; works on CasADi
        symbols and numbers alike. ``parameters`` is updated in place and returned."""
        for k, v in enumerate(self.variables):
            value = v.base + v.gain * (v.low + (v.high - v.low) * u[k])
            if v.target == "tension_N":
                tension = value
            elif v.target == "fds_share":
                share = value
            else:
                parameters[v.target] = value
        return parameters, tension, share


def _variable(fv) -> Variable:
    return Variable(fv.path, fv.target, fv.base, fv.gain, fv.low, fv.high, fv.start, fv.phalanx, fv.offset)
