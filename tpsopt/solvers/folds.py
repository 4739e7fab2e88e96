"""Why a tension-controlled loading stops: folds of its equilibrium path, found and confirmed.

The path is followed by arclength in (state, tension, excursion) with neither control fixed
(pseudo-arclength continuation: Keller, "Numerical solution of bifurcation and nonlinear
eigenvalue problems", 1977), from the last state the loading reached.

A fold: the walk reaches a greatest tension and turns back (a snap-through; stroke control,
``tpsopt.solvers.stroke``, follows the path on where the excursion still grows).

A corner fold: each phalanx touches an object as a capsule (``tpsopt.model.contact``), whose flat
palmar face meets each rounded end with a jump in curvature (0 to 1/r); the equilibria with the
contact on the face and those with it on the end are two smooth branches meeting at a corner.
Where the end's branch leaves the corner toward less tension (and less excursion), no equilibrium
lies just beyond it under tension control (nor under stroke control when the excursion turns back
too), and the finger snaps: it slides over the object round that end (a fingertip off its pad).
Neither Newton nor the walk can step past such a corner, however small the step; it is confirmed
by solving an equilibrium on the end's branch at a little less tension.
"""

from __future__ import annotations

import numpy as np

from tpsopt.model.contact import contact_index
from tpsopt.names import JOINTS, PHALANGES
from tpsopt.solvers.actuation import driven_tendon
from tpsopt.solvers.functions import branch_function
from tpsopt.solvers.newton import newton

END_FRACTION = 1e-3  # how near an end of its capsule's axis (a fraction of it) a contact is examined
BEYOND = 1e-6  # how far past the corner (along the path, in w's units) the other branch is sampled
CHECK_N = 1e-3  # how much less tension (N, relative to at least 1 N) the end's branch is solved at
WALK_STEPS = 60  # arclength steps from the last state before the walk gives up looking for a fold
FIRST_STEP, LONGEST_STEP, SHORTEST_STEP = 1e-4, 0.05, 1e-10  # of the walk, in w's units
PEAK_STEP = 1e-3  # the longest step across which a turn is accepted (the peak's accuracy)


def _along(jacobian, direction) -> np.ndarray:
    """The path's unit tangent (the Jacobian's null vector) turned to have ``direction`` . v >= 0."""
    v = np.linalg.svd(jacobian)[2][-1]
    return v if direction @ v >= 0 else -v


def _where(phalanx: int, end: int) -> str:
    if end == 0:
        return f"rounded corner at the {JOINTS[phalanx]}"
    return "rounded fingertip pad" if phalanx == len(PHALANGES) - 1 else f"rounded corner at the {JOINTS[phalanx + 1]}"


def why_stuck(run, x, tension_N: float, locked, tolerance: float,
              compliance_mm_per_N: float | None = None) -> str | None:
    """Why a loading cannot go on from the state ``x`` (at ``tension_N``, joints ``locked``), if a
    fold, found and confirmed, is the reason: a sentence with its tension (and for a corner fold
    the phalanx and end); else None. Under tension control by default; under stroke control with
    the cable's ``compliance_mm_per_N`` (the stroke is the excursion plus it times the tension).

    ``run`` is a loading's run (``tpsopt.solvers.loading``: layout, parameters, ``solve``);
    ``tolerance`` its residual tolerance (scaled rows)."""
    fn = branch_function(run.layout, driven_tendon(run.layout, run.share))
    args = (run.p, run.share, np.asarray(locked, dtype=float))
    w = np.r_[x, tension_N, 0.0]
    w[-1] = float(np.asarray(fn(w, *args)[0])[-1, 0])  # the excursion's origin: its row holds at x
    controlled = np.zeros(w.size)  # the gradient in w of what the loading controls
    if compliance_mm_per_N is None:
        controlled[-2] = 1.0
    else:
        controlled[-2:] = compliance_mm_per_N, 1.0
    outcome, w = _walk(fn, args, w, tolerance, controlled)
    if outcome == "fold" and compliance_mm_per_N is None:
        return (f"the path folds at {w[-2]:.4g} N: past it the equilibria need less tension (a snap-through, "
                "which tension control cannot follow; stroke control, loading.control: stroke, follows the "
                "path through such folds)")
    if outcome == "fold":
        return (f"the path folds in stroke at {w[-2]:.4g} N: past it the equilibria need less stroke, so the "
                "finger snaps even under stroke control")
    return _corner(run, fn, args, w, tolerance) if outcome == "stuck" else None


def _walk(fn, args, w, tolerance, controlled):
    """Follow the path from w by arclength toward more of the controlled variable (gradient
    ``controlled``): ("fold", the peak) where it turns back, ("stuck", the last point) where no
    step however short goes on, or ("on", w) after ``WALK_STEPS`` steps."""
    v, h = _along(np.asarray(fn(w, *args)[1]), controlled), FIRST_STEP
    for _ in range(WALK_STEPS):
        trial = _correct(fn, args, w + h * v, v, tolerance)
        if trial is None:
            h /= 4
            if h < SHORTEST_STEP:
                return "stuck", w
            continue
        v_next = _along(np.asarray(fn(trial, *args)[1]), v)  # on in the same sense
        if controlled @ v_next < 0:
            if h > PEAK_STEP:  # the turn lies in this step: take it again, shorter
                h /= 8
                continue
            return "fold", max((w, trial), key=lambda p: controlled @ p)
        w, v, h = trial, v_next, min(2 * h, LONGEST_STEP)
    return "on", w


def _correct(fn, args, guess, v, tolerance, iterations=12):
    """Newton (``tpsopt.solvers.newton.newton``) on the path's rows and the arclength row
    ``v . (w - guess) = 0``: the point, or None."""
    def bordered(w):
        r, jac = fn(w, *args)[:2]
        return np.r_[np.asarray(r).ravel(), v @ (w - guess)], np.vstack([np.asarray(jac), v])

    w, norm = newton(bordered, guess.copy(), tolerance, iterations)
    return w if norm <= tolerance else None


def _corner(run, fn, args, w, tolerance) -> str | None:
    """The corner fold at a rounded end of a phalanx's capsule next to the point w where the walk
    stuck: the two branches (the contact on the flat face, on the end), each followed away from
    the corner, both lose tension; confirmed by an equilibrium on each at a little less tension."""
    layout, x = run.layout, w[:-2]
    if layout.contact != "cylinder":
        return None
    _, jac, ends, d_ends = (np.asarray(a) for a in fn(w, *args))
    for i, t in enumerate(ends.ravel()):
        end = int(round(t))
        if x[contact_index(layout, i)] <= 0 or end not in (0, 1) or abs(t - end) > END_FRACTION:
            continue
        orient = 1.0 if end else -1.0  # how far past the end the contact is: orient * (t - end)
        found = _branches(fn, args, w, jac, orient, orient * (t - end), (i, orient * d_ends[i]))
        if found is None:
            continue
        corner, away = found
        if max(away[1][-2], away[-1][-2]) >= 0:
            continue  # the path goes on past the corner: not a fold
        if not all(_holds(run, fn, args, corner, away[k], (i, end, k * orient), tolerance) for k in (1.0, -1.0)):
            continue
        stroke = " and less tendon excursion (so no stroke-controlled step passes it either)" \
            if max(away[1][-1], away[-1][-1]) < 0 else ""
        return (f"a corner fold at {corner[-2]:.4g} N: the {PHALANGES[i]} phalanx's contact with the object "
                f"reaches its {_where(i, end)}, where its flat palmar face ends, and the equilibria on "
                f"either side need less tension{stroke}; the finger snaps there (it slides over the object "
                "round that end)")
    return None


def _branches(fn, args, w, jac, orient, beyond, contact):
    """The corner next to w, where ``beyond`` (how far past the end the contact is) is 0, and the
    two branches' tangents leaving it, each into its own side ({+1: on the end, -1: on the face});
    or None if the path at w does not run toward the corner. ``contact``: (phalanx, the gradient
    of ``beyond`` at w)."""
    phalanx, past = contact
    side = 1.0 if beyond > 0 else -1.0
    toward = _along(jac, -side * past)
    rate = float(-side * past @ toward)
    if rate <= 0:
        return None
    corner = w + toward * (abs(beyond) / rate)
    _, jac_o, _, d_ends_o = (np.asarray(a) for a in fn(corner + BEYOND * toward, *args))
    return corner, {side: -toward, -side: _along(jac_o, -side * orient * d_ends_o[phalanx])}


def _holds(run, fn, args, corner, away, contact, tolerance) -> bool:
    """Whether a loading's equilibrium lies on the branch leaving ``corner`` along ``away`` at a
    little less tension, with the contact on that branch's side of the end. ``contact``: (phalanx,
    end fraction, the sign of ``t - end`` on that side)."""
    phalanx, end, sign = contact
    guess = corner + away * (CHECK_N * max(1.0, corner[-2]) / -away[-2])
    x, r = run.solve(guess[:-2], guess[-2], args[2])
    t = float(np.asarray(fn(np.r_[x, guess[-2:]], *args)[2])[phalanx, 0])
    return r <= tolerance and sign * (t - end) > 0
