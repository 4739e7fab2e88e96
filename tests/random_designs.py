"""A seeded generator of random valid designs, drawn as ``tests/strategies.py`` draws them for
hypothesis (one or two pulleys on each of the proximal and middle phalanges, annular or
flexible, heights 0.3-3.5 mm, widths 0.5-2 mm; the FDP alone or both tendons), but from a numpy
generator so that a test over hundreds of designs is reproducible and quick to draw."""

from __future__ import annotations

import numpy as np

from tpsopt.design.domain import TABLE1
from tpsopt.design.errors import ConfigError
from tpsopt.design.schema import read_design
from tpsopt.names import PHALANGES

LENGTHS = TABLE1["lengths_mm"]
HALF_FLEXURE = TABLE1["flexure_length_mm"] / 2


def _pulleys_on(rng, phalanx, prefix, kinds):
    low, high = HALF_FLEXURE, LENGTHS[phalanx] - HALF_FLEXURE
    fractions = [rng.uniform(0.1, 0.9)] if rng.random() < 0.5 else [rng.uniform(0.05, 0.42), rng.uniform(0.58, 0.95)]
    return [{"name": f"{prefix}{k}", "phalanx": PHALANGES[phalanx], "at": round(low + u * (high - low), 3),
             "kind": ("flexible" if rng.random() < 0.5 else "annular") if len(kinds) == 2 else kinds[0],
             "height_mm": float(rng.uniform(0.3, 3.5)),
             "width_mm": float(rng.uniform(0.5, 2.0))} for k, u in enumerate(fractions)]


def random_design(rng: np.random.Generator, kinds=("annular", "flexible")) -> dict:
    pulleys = _pulleys_on(rng, 0, "P", kinds) + _pulleys_on(rng, 1, "M", kinds)
    at = rng.uniform(HALF_FLEXURE + 0.5, LENGTHS[2] - HALF_FLEXURE)
    tendons = {"FDP": {"insertion": {"phalanx": "distal", "at": round(float(at), 3)}}}
    loading = {"tension_N": float(rng.uniform(3.0, 10.0)), "steps": 200}
    if rng.random() < 0.5:
        first = min((p for p in pulleys if p["phalanx"] == "middle"), key=lambda p: p["at"])
        first["kind"] = "annular"  # see tests/strategies.py: the README's shared-pulley limitation
        fds_at = min(first["at"] + first["width_mm"] / 2 + 2.0, LENGTHS[1] - HALF_FLEXURE)
        tendons["FDS"] = {"insertion": {"phalanx": "middle", "at": round(fds_at, 3)}}
        loading["fds_share"] = float(rng.uniform(0.2, 0.8))
    finger = {"stiffness_Nmm_per_deg": [float(k) for k in rng.uniform(0.4, 1.5, 3)]}
    return {"name": "random", "finger": finger, "pulleys": pulleys, "tendons": tendons, "loading": loading}


def random_designs(count: int, seed: int = 0, kinds=("annular", "flexible")):
    """``count`` valid designs (Design objects), reproducibly from ``seed``; invalid draws redrawn."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        try:
            out.append(read_design(random_design(rng, kinds)))
        except ConfigError:
            continue
    return out
