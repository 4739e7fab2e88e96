"""Hypothesis strategies: random valid designs and states."""

from __future__ import annotations

from hypothesis import strategies as st

from tpsopt.design.domain import TABLE1
from tpsopt.names import PHALANGES

LENGTHS = TABLE1["lengths_mm"]
HALF_FLEXURE = TABLE1["flexure_length_mm"] / 2


def _pulleys_on(draw, phalanx, prefix, kinds):
    count = draw(st.integers(1, 2))
    low, high = HALF_FLEXURE, LENGTHS[phalanx] - HALF_FLEXURE
    span = high - low
    fractions = [draw(st.floats(0.1, 0.9))] if count == 1 else [draw(st.floats(0.05, 0.42)),
                                                                 draw(st.floats(0.58, 0.95))]
    pulleys = []
    for k, u in enumerate(fractions):
        pulleys.append({
            "name": f"{prefix}{k}",
            "phalanx": PHALANGES[phalanx],
            "at": round(low + u * span, 3),
            "kind": draw(st.sampled_from(kinds)),
            "height_mm": draw(st.floats(0.3, 3.5)),
            "width_mm": draw(st.floats(0.5, 2.0)),
        })
    return pulleys


@st.composite
def designs(draw, kinds=("annular", "flexible"), two_tendons=None):
    """A random valid design: one or two pulleys on each of the proximal and middle phalanges."""
    pulleys = _pulleys_on(draw, 0, "P", kinds) + _pulleys_on(draw, 1, "M", kinds)
    low, high = HALF_FLEXURE + 0.5, LENGTHS[2] - HALF_FLEXURE
    tendons = {"FDP": {"insertion": {"phalanx": "distal", "at": round(draw(st.floats(low, high)), 3)}}}
    both = draw(st.booleans()) if two_tendons is None else two_tendons
    loading = {"tension_N": draw(st.floats(3.0, 10.0)), "steps": 200}
    if both:
        first = min((p for p in pulleys if p["phalanx"] == "middle"), key=lambda p: p["at"])
        # Both tendons run over the same bar corners, so a slack flexible pulley right before the
        # FDS insertion would join two paths that part there (see the README's limitations).
        first["kind"] = "annular"
        # Up to 1.5 mm distal to the first middle pulley (the attachment bar is 1 mm wide).
        at = min(first["at"] + first["width_mm"] / 2 + 2.0, LENGTHS[1] - HALF_FLEXURE)
        tendons["FDS"] = {"insertion": {"phalanx": "middle", "at": round(at, 3)}}
        loading["fds_share"] = draw(st.floats(0.2, 0.8))
    finger = {"stiffness_Nmm_per_deg": [draw(st.floats(0.4, 1.5)) for _ in range(3)]}
    return {"name": "random", "finger": finger, "pulleys": pulleys, "tendons": tendons, "loading": loading}
