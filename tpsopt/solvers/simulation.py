"""A design's simulation as a user sees it, the same for ``tpsopt.simulate`` and ``python -m
tpsopt simulate --json``: the loading from zero (``tpsopt.solvers.loading.simulate``), the
actuator tensions for 90 and 180 deg and full flexion, the held pinch of an object with friction
(``tpsopt.solvers.pinch``) and the release or tension history the design asks for
(``tpsopt.solvers.release``), all in one summary."""

from __future__ import annotations

import dataclasses

from tpsopt.solvers.loading import LoadingResult, rof_levels
from tpsopt.solvers.loading import simulate as load


def simulate(design, tension_N: float | None = None, at=None, release: bool | None = None,
             stroke_mm=None, *, stroke_path: str = "stroke_mm") -> LoadingResult:
    """Load a design from zero and report it as ``simulate --json`` does.

    Parameters
    ----------
    design : Design
    tension_N : float, optional
        Final tension of the more loaded tendon, N; default the design's ``loading.tension_N``.
    at : sequence of float, optional
        Tensions (N) at which to report the ROF exactly, besides the final tension.
    release : bool, optional
        Release the tendon to 0 N afterwards (with friction); default: the design's
        ``loading.release`` or ``loading.tensions_N`` history, if it has one.
    stroke_mm : float or sequence of float, optional
        Load by the actuator's stroke instead, to the largest of these strokes (mm), reported
        exactly at each (``tpsopt.solvers.stroke``); the default for a design whose
        ``loading.control`` is ``stroke``. Not with ``tension_N``, ``at`` or ``release``.

    Returns
    -------
    LoadingResult
        Its ``summary`` has ``tension_for_rof_N`` and ``stroke_for_rof_mm`` (the actuator's stroke
        there, ``tpsopt.solvers.actuation``), and ``pinch`` and ``release`` where they
        apply; ``held`` and ``after`` hold the pinch's and the release's own results.
    """
    if stroke_mm is not None or getattr(getattr(design, "loading", None), "control", "") == "stroke":
        return _by_stroke(design, tension_N, at, release, stroke_mm, stroke_path)
    result = load(design, tension_N=tension_N, at=at)
    if not len(result.tensions_N):
        return result
    result.summary["tension_for_rof_N"], result.summary["stroke_for_rof_mm"] = rof_levels(result)
    held = after = None
    if design.grasped is not None and design.grasped.friction > 0 and not result.failure:
        from tpsopt.solvers.pinch import pinch

        held = pinch(result)
        result.summary["pinch"] = held.summary
    if (release or (release is None and design.loading.then_tensions_N)) and not result.failure:
        from tpsopt.solvers.release import follow

        after = follow(result, (0.0,) if release else None)
        result.summary["release"] = after.summary
    return dataclasses.replace(result, held=held, after=after)


def _by_stroke(design, tension_N, at, release, stroke_mm, path="stroke_mm") -> LoadingResult:
    from tpsopt.design.errors import ConfigError
    from tpsopt.solvers.stroke import simulate_stroke

    for key, value in (("tension_N", tension_N), ("at", at), ("release", release)):
        if value is not None:
            raise ConfigError(key, "a stroke-controlled loading sets no tension (the tension follows from the stroke)")
    return simulate_stroke(design, stroke_mm, path)
