"""Where a loading stops, it says why: a fold of the equilibrium path (``tpsopt.solvers.folds``),
found by arclength and confirmed, checked here against the stroke-controlled loading, which follows
the path through folds (its own Newton on the stroke, not the arclength walk), and against the
capsule's geometry.

References: the stroke-controlled loading's fold tension (``summary["folds"]``, 1e-3 relative:
the stated tension has four digits); the end of the distal phalanx's flat face at its length less
half a flexure (0.01 mm).
"""

from __future__ import annotations

import dataclasses
import re

import pytest
import yaml

from tests.conftest import PROBLEMS
from tpsopt import load_design, simulate
from tpsopt.design.errors import ConfigError
from tpsopt.design.schema import read_design

# A 29.6 mm cylinder under the Table 2 row 4 layout (seed 3's 31st random grasp of
# tests/test_contact.py): the fingertip's contact reaches its pad's end at 5.951 N.
CORNER = {"kind": "cylinder", "diameter_mm": 29.64852219776045, "centre_mm": [24.88515771515567, -47.37871720171335]}


def stated_tension(failure: str, where: str) -> float:
    """The tension a stop's reason states (``... {where} 5.951 N ...``)."""
    return float(re.search(re.escape(where) + r" ([0-9.]+) N", failure).group(1))


def stroke_past(design, run):
    """The stroke-controlled loading of ``design`` to 2 mm past the stroke where ``run`` stopped
    (0.3 mm where 2 mm more is past full flexion: a little past the stop is enough)."""
    stroke = float(run.column("stroke_mm")[-1])
    try:
        return simulate(design, stroke_mm=stroke + 2.0)
    except ConfigError:
        return simulate(design, stroke_mm=stroke + 0.3)


def check_corner_fold(design, run) -> None:
    """A loading that stops at a corner fold at the fingertip's pad: the stroke-controlled loading
    stops there too, at one tension, and the contact, carried on to it, is at the face's end."""
    assert "a corner fold at" in run.failure and "rounded fingertip pad" in run.failure
    corner = stated_tension(run.failure, "a corner fold at")
    by_stroke = stroke_past(design, run)
    assert "no stroke-controlled step passes it" in by_stroke.failure
    assert stated_tension(by_stroke.failure, "a corner fold at") == pytest.approx(corner, rel=1e-3)
    at, tensions = run.column("contact_at_distal_mm")[-2:], run.tensions_N[-2:]
    reaches = at[1] + (at[1] - at[0]) / (tensions[1] - tensions[0]) * (corner - tensions[1])
    face_end = design.finger.lengths_mm[2] - design.finger.flexure_length_mm / 2
    assert reaches == pytest.approx(face_end, abs=0.01)


def test_a_snap_through_is_stated_where_the_stroke_controlled_path_turns():
    """The shipped snap-through under tension control stops saying the path folds, at the tension
    where the stroke-controlled loading of the same design reports its fold."""
    design = load_design(PROBLEMS / "actuator" / "snap-through.yaml")
    by_tension = dataclasses.replace(design, loading=dataclasses.replace(
        design.loading, control="tension", tension_N=5.0, stroke_mm=()))
    run = simulate(by_tension)
    (fold,) = simulate(design).summary["folds"]
    assert "snap-through" in run.failure
    assert stated_tension(run.failure, "the path folds at") == pytest.approx(fold["tension_N"], rel=1e-3)


def test_a_corner_fold_at_the_fingertip_pad_is_stated_and_stops_stroke_control_too():
    """Where the fingertip's contact passes from the distal phalanx's flat face onto its rounded
    pad, both branches lose tension and excursion: tension and stroke control stop there, at one
    tension, and each says so; the contact, carried on to that tension, is at the face's end."""
    base = yaml.safe_load((PROBLEMS / "paper" / "table2" / "row04.yaml").read_text())
    design = read_design({**base, "finger": {"extension_limits_deg": [0, 0, 0]}, "object": CORNER,
                          "loading": {"tension_N": 10.0}})
    check_corner_fold(design, simulate(design))
