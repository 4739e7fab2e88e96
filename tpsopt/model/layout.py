"""The static structure of a finger model and the names of its numeric parameters.

A :class:`Layout` fixes what cannot change continuously: how many pulleys sit on which phalanx,
which are flexible, and which pulleys each tendon passes, in path order. Everything numeric
(lengths, positions, heights, stiffnesses, ...) is a named parameter, so one CasADi function
built for a layout serves every design with that layout, and the optimiser can free any of them.
"""

from __future__ import annotations

from dataclasses import dataclass

from tpsopt.names import (
    EXTENSOR_PARAMETERS,
    FINGER_PARAMETERS,
    FRICTION_PULLEY_PARAMETER,
    GROUND_FRICTION,
    INSERTION_PARAMETERS,
    JOINTS,
    LOAD_PARAMETERS,
    OBJECT_PARAMETERS,
    PAD_PARAMETER,
    PULLEY_PARAMETERS,
    SPOOL_PARAMETERS,
    extension_limit_parameter,
    load_parameter,
)


@dataclass(frozen=True)
class PulleyLayout:
    """A pulley's identity: its name, its phalanx (0 proximal, 1 middle, 2 distal), its kind."""

    name: str
    phalanx: int
    flexible: bool


@dataclass(frozen=True)
class TendonLayout:
    """A tendon: ``FDP`` or ``FDS``, the phalanx it inserts on, the pulleys it passes in order."""

    name: str
    insertion_phalanx: int
    pulleys: tuple[int, ...]


@dataclass(frozen=True)
class Layout:
    """Structure of a finger's tendon-pulley system; hashable, so solvers can be cached by it."""

    pulleys: tuple[PulleyLayout, ...]
    tendons: tuple[TendonLayout, ...]
    joint_model: str = "pin"  # "pin" (the paper's 1R joints) or "arc" (constant-curvature flexures)
    friction: bool = False  # friction coefficients at the pulleys and the ground pulley (capstan law)
    extensor: int | None = None  # the phalanx a dorsal extensor inserts on (0-2), if there is one
    loads: tuple[int, ...] = ()  # the phalanx of each external load
    extension_stops: bool = False  # hyperextension stops (``extension_limit_{joint}_deg``) at the joints
    contact: str | None = None  # an object the phalanges touch: "cylinder" or "plane"
    spool: bool = False  # the extensor wound on the flexor's spool (``tpsopt.model.loads``)

    @property
    def flexible(self) -> tuple[int, ...]:
        """Indices of the flexible (cruciate) pulleys, in the order of their state unknowns."""
        return tuple(i for i, p in enumerate(self.pulleys) if p.flexible)

    @property
    def state_size(self) -> int:
        """Unknowns of one state: three joint angles, then (reach / height, tilt) per flexible pulley,
        then with an object the normal force on each phalanx (N)."""
        return 3 + 2 * len(self.flexible) + (3 if self.contact else 0)

    def parameter_names(self) -> tuple[str, ...]:
        """Names of the numeric parameters, in the order of the parameter vector."""
        names = list(FINGER_PARAMETERS)
        for p in self.pulleys:
            names += [f"{p.name}.{k}" for k in PULLEY_PARAMETERS]
        for t in self.tendons:
            names += [f"{t.name}.insertion.{k}" for k in INSERTION_PARAMETERS]
        if self.friction:
            names += [f"{p.name}.{FRICTION_PULLEY_PARAMETER}" for p in self.pulleys] + [GROUND_FRICTION]
        return tuple(names + self._extra_parameter_names())

    def _extra_parameter_names(self) -> list[str]:
        """Past the paper's model: stops, the extensor (and its spool), loads, the object."""
        names = [extension_limit_parameter(j) for j in JOINTS] if self.extension_stops else []
        if self.extensor is not None:
            names += [f"extensor.{k}" for k in EXTENSOR_PARAMETERS] + list(SPOOL_PARAMETERS if self.spool else ())
        for k in range(len(self.loads)):
            names += [load_parameter(k, key) for key in LOAD_PARAMETERS]
        if self.contact:
            names += [f"object.{k}" for k in OBJECT_PARAMETERS] + [PAD_PARAMETER]
        return names

    def tendon(self, name: str) -> TendonLayout | None:
        return next((t for t in self.tendons if t.name == name), None)

    def spans(self, tendon: TendonLayout, joint: int) -> bool:
        """Whether ``tendon`` crosses joint ``joint`` (0 MCP, 1 PIP, 2 DIP)."""
        return tendon.insertion_phalanx >= joint
