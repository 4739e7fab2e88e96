"""The actuator's side of a loading: each tendon's excursion and stroke, the work the actuator does
and where it goes, at every recorded state.

Excursion (mm): how much a tendon's path from the ground pulley to its insertion has shortened
since the unloaded state. Stroke (mm): the excursion plus the cable's and sheath's stretch, its
tension times the actuator's compliance (``Actuator.compliance_mm_per_N``; 0 for a rigid cable).
``stroke_mm`` is the driven tendon's (the more loaded one, whose tension is the loading's).

Work (N mm): sum over the tendons of the integral of tension over stroke from the unloaded state
(with the extensor on the flexor's spool, less the ratio times the integral of its tension over
the flexor's stroke: the motor's work).
The loading is quasi-static, so the work goes into the springs (``tpsopt.model.energy``) and the
cable's stretch (T^2 c / 2), and with friction some is dissipated at the corners:
``dissipated_Nmm`` = sum over segments of the integral of (T - T_seg) d(-length_seg), the power
lost between what the actuator pulls and what each segment pulls on the bones. The balance
``work = stored + dissipated`` is a check of the statics (the tests hold it to 1e-6), not an
identity: it holds only if the equilibria are those of the springs' energy.

The integrals follow the path piece by piece between the states where a joint locks (kinks), on
cubic splines of the states against the loading's control variable (tension or stroke) integrated
exactly by 4-point Gauss-Legendre: fourth order in the step.
"""

from __future__ import annotations

import itertools

import numpy as np

from tpsopt.solvers.splines import GAUSS_NODES, GAUSS_WEIGHTS, first_rhs, hermite, interior_rhs, last_rhs


def driven_tendon(layout, fds_share: float) -> str:
    """The tendon whose tension is the loading's (``tension_N``): the FDS where it carries more
    than half, else the FDP (or the one tendon)."""
    names = [t.name for t in layout.tendons]
    if len(names) == 1:
        return names[0]
    return "FDS" if fds_share > 0.5 else "FDP"


def pieces(control: np.ndarray, events) -> list[np.ndarray]:
    """Index runs of the recorded states along which the path is smooth: split at the states where
    a joint locks (kinks); states at the same value of the control variable kept once."""
    values = np.asarray(control, dtype=float)
    locks = [k for k, e in enumerate(events) if e != "step" and e.startswith("lock") and k]  # (steps: most)
    # a state is kept where it passes the last kept one (1e-12 relative): where each passes its
    # predecessor or equals it, that is where it passes its predecessor (no chain of tiny rises)
    tol = 1e-12 * np.maximum(1.0, np.abs(values[1:]))
    rises = values[1:] > values[:-1] + tol
    kept = np.flatnonzero(np.r_[True, rises])
    if not (rises | (values[1:] == values[:-1])).all():
        kept = _kept_by_walking(values)
    runs, start = [], 0
    for k in locks:  # a lock ends a run at the last kept state up to it, which starts the next
        end = int(np.searchsorted(kept, k, side="right"))
        runs.append(kept[start:end])
        start = end - 1
    runs.append(kept[start:])
    return [r for r in runs if len(r) >= 2]


def _kept_by_walking(values: np.ndarray) -> np.ndarray:
    """The states :func:`pieces` keeps, one by one against the last kept."""
    kept = [0]
    for k in range(1, len(values)):
        if values[k] > values[kept[-1]] + 1e-12 * max(1.0, abs(values[k])):
            kept.append(k)
    return np.array(kept)


class _Knots:
    """The not-a-knot cubic splines on one set of knots (de Boor, *A Practical Guide to Splines*,
    ch. IV; the system ``scipy.interpolate.CubicSpline`` solves, tested to 1e-12, here so that a
    loading does not import ``scipy.interpolate``, a third of a second of a command's start-up):
    a line through two points, a parabola through three; more, a tridiagonal system in the slopes
    whose matrix depends on the knots alone, factored once (Thomas's algorithm: its pivots stay
    positive for these rows) for every curve on them."""

    def __init__(self, x: np.ndarray):
        self.x, self.h = x, np.diff(x)
        h, n = self.h, len(x)
        if n <= 3:
            return
        self.start, self.end = float(x[2] - x[0]), float(x[-1] - x[-3])
        widths = h.tolist()  # (plain floats: a loop over numpy scalars costs ten times as much)
        self.lower = [0.0, *widths[1:], self.end]
        diag = [widths[1], *(2 * (h[:-1] + h[1:])).tolist(), widths[-2]]
        upper = [self.start, *widths[:-1], 0.0]
        self.ratio, self.pivot = [upper[0] / diag[0]], [diag[0]]
        for i in range(1, n):
            self.pivot.append(diag[i] - self.lower[i] * self.ratio[i - 1])
            self.ratio.append(upper[i] / self.pivot[i])

    def slopes(self, y: np.ndarray) -> np.ndarray:
        """The spline's slopes at the knots."""
        return self.slopes_pair(y, y)[0]

    def slopes_pair(self, y: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The slopes of the splines through y and through z, solved together: one pass of
        Thomas's algorithm for both (its loop, not its arithmetic, is the cost)."""
        n = len(self.x)
        if n <= 3:
            return self._few(y), self._few(z)
        ry, rz = self._rhs(y), self._rhs(z)
        lower, ratio, pivot = self.lower, self.ratio, self.pivot
        vy, vz = [ry[0] / pivot[0]], [rz[0] / pivot[0]]
        for i in range(1, n):
            low, p = lower[i], pivot[i]
            vy.append((ry[i] - low * vy[i - 1]) / p)
            vz.append((rz[i] - low * vz[i - 1]) / p)
        for i in range(n - 2, -1, -1):
            r = ratio[i]
            vy[i] -= r * vy[i + 1]
            vz[i] -= r * vz[i + 1]
        return np.array(vy), np.array(vz)

    def _few(self, y: np.ndarray) -> np.ndarray:
        """The slopes through two knots (a line) or three (a parabola)."""
        h, slope = self.h, np.diff(y) / self.h
        if len(self.x) == 2:
            return np.full(2, slope[0])
        a = np.array([[1.0, 1.0, 0.0], [h[1], 2 * (h[0] + h[1]), h[0]], [0.0, 1.0, 1.0]])
        return np.linalg.solve(a, [2 * slope[0], 3 * (h[0] * slope[1] + h[1] * slope[0]), 2 * slope[1]])

    def _rhs(self, y: np.ndarray) -> list:
        h, slope = self.h, np.diff(y) / self.h
        return [first_rhs(h[0], h[1], self.start, slope[0], slope[1]),
                *interior_rhs(h[:-1], h[1:], slope[:-1], slope[1:]).tolist(),
                last_rhs(h[-2], h[-1], self.end, slope[-2], slope[-1])]


def not_a_knot_slopes(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The slopes at the knots x of the not-a-knot cubic spline through (x, y)."""
    return _Knots(np.asarray(x, dtype=float)).slopes(np.asarray(y, dtype=float))


class PathQuadrature:
    """Integrals of f dg along a loading's recorded states from the first, at every state (f, g
    given at each state, in the order of ``control``, the loading's monotone control variable): f
    and g as not-a-knot cubic splines in the control on each smooth piece (:func:`pieces`),
    4-point Gauss-Legendre on each interval (fourth order). The pieces and their splines' systems
    are found once for every pair (f, g). ``compiled``: by the compiled quadrature where the cache
    has it (the same doubles, tested); False: numpy's always."""

    def __init__(self, control: np.ndarray, events, compiled: bool = True):
        self.size = len(control)
        self.runs = pieces(control, events)
        # the compiled quadrature where it serves (one call per pair, the same doubles); else
        # numpy's, set up here
        self._laid = _LaidEnd.of(control, self.runs) if compiled else None
        if self._laid is not None:
            return
        self.knots = [_Knots(control[run]) for run in self.runs]
        # every piece's intervals in one column, so that both splines are evaluated at once
        self.h = np.concatenate([k.h for k in self.knots])[:, None] if self.runs else np.zeros((0, 1))
        self.points = self.h * GAUSS_NODES[None, :]
        self.left = np.concatenate([run[:-1] for run in self.runs]) if self.runs else np.zeros(0, dtype=int)
        self.ends = np.cumsum([len(run) - 1 for run in self.runs])

    def _products(self, f: np.ndarray, g: np.ndarray) -> np.ndarray:
        """f's spline times g's derivative at every interval's Gauss points."""
        pairs = [k.slopes_pair(f[run], g[run]) for run, k in zip(self.runs, self.knots, strict=True)]
        out = 1.0
        for y, which, derivative in ((f, 0, False), (g, 1, True)):
            secant = np.concatenate([np.diff(y[run]) / k.h for run, k in zip(self.runs, self.knots, strict=True)])
            s_left = np.concatenate([p[which][:-1] for p in pairs])[:, None]
            s_right = np.concatenate([p[which][1:] for p in pairs])[:, None]
            out = out * hermite(y[self.left][:, None], secant[:, None], s_left, s_right, self.h, self.points,
                                derivative)
        return out

    def integral(self, f: np.ndarray, g: np.ndarray) -> np.ndarray:
        total = np.zeros(self.size)
        reached = np.zeros(self.size, dtype=bool)
        reached[0] = True
        if self._laid is not None:
            total[self._laid.order] = self._laid.integral(f, g)
            reached[self._laid.order] = True
        elif self.runs:
            parts = (self._products(f, g) * GAUSS_WEIGHTS[None, :]).sum(axis=1) * self.h[:, 0]
            for run, end in zip(self.runs, self.ends, strict=True):
                total[run[1:]] = total[run[0]] + np.cumsum(parts[end - len(run) + 1: end])
                reached[run] = True
        # states at a repeated control value (an exact state at a step's tension) share its value
        for k in np.flatnonzero(~reached):
            total[k] = total[k - 1]
        return total


_QUADRATURES: dict = {}  # (capacity, TPSOPT_JIT) -> the compiled quadrature called directly, or None


def compiled_quadrature(capacity: int):
    """The cache's compiled ``tpsopt.solvers.functions.quadrature_function`` of ``capacity``
    knots, called directly (``tpsopt.solvers.calls.Direct``); None where it is not compiled (its
    build handed to the background, as every loading function's; ``TPSOPT_JIT=0``: never)."""
    from tpsopt.settings import current

    jit = current().jit
    if (capacity, jit) not in _QUADRATURES:
        fn = None
        if jit is not False:
            from tpsopt.solvers.calls import Direct
            from tpsopt.solvers.functions import is_compiled, made, quadrature_function, start_background

            made_fn, _ = made("quadrature", f"quadrature {capacity}",
                              lambda: (quadrature_function(capacity), None), jit)
            start_background()
            fn = Direct(made_fn) if is_compiled(made_fn) else None
        _QUADRATURES[capacity, jit] = fn
    return _QUADRATURES[capacity, jit]


class _LaidEnd:
    """A loading's runs laid end to end for ``tpsopt.solvers.functions.quadrature_function``: the
    recorded states in run order (a run's last state again as the next one's first), padded to a
    multiple of 32 knots by a last run of zeros (at least 4 knots: one function for many sizes)."""

    @classmethod
    def of(cls, control: np.ndarray, runs: list[np.ndarray]) -> _LaidEnd | None:
        """The runs laid end to end where the compiled quadrature serves them: every run of 4
        knots or more (all but a loading whose joints lock a step or two apart) and the cache has
        the function compiled (in the virtual machine it is slower than numpy's path); else None."""
        if not runs or min(map(len, runs)) < 4:
            return None
        capacity = cls.capacity_of(runs)
        quadrature = compiled_quadrature(capacity)
        return None if quadrature is None else cls(control, runs, capacity, quadrature)

    @staticmethod
    def capacity_of(runs) -> int:
        """The knots of the function for these runs: theirs and at least 4 of padding, in 32s (a
        200-step loading's some 205 knots laid end to end: one function)."""
        return 32 * -(-(sum(map(len, runs)) + 4) // 32)

    def __init__(self, control: np.ndarray, runs: list[np.ndarray], capacity: int, quadrature=None):
        self.order = np.concatenate(runs)
        m = len(self.order)
        self.quadrature = quadrature
        self.x = np.empty(capacity)
        self.x[:m] = np.asarray(control, dtype=float)[self.order]
        self.x[m:] = self.x[m - 1] + np.arange(1, capacity - m + 1)
        ends = list(itertools.accumulate(map(len, runs)))
        self.first, self.last = np.zeros(capacity), np.zeros(capacity)
        self.first[[0, *ends]] = 1.0  # (the padding's first knot is the last run's end + 1)
        self.last[[e - 1 for e in ends] + [capacity - 1]] = 1.0
        self.f, self.g = np.zeros(capacity), np.zeros(capacity)  # (the padding stays zero)
        self.m, self.capacity = m, capacity

    def integral(self, f: np.ndarray, g: np.ndarray) -> np.ndarray:
        """The integral of f dg at every knot of the runs (in ``order``)."""
        self.f[: self.m], self.g[: self.m] = f[self.order], g[self.order]
        return self.quadrature(self.x, self.first, self.last, self.f, self.g).ravel()[: self.m]


def path_integral(control: np.ndarray, f: np.ndarray, g: np.ndarray, events) -> np.ndarray:
    """The integral of f dg along the recorded states from the first, at every state
    (:class:`PathQuadrature`, for one pair)."""
    return PathQuadrature(control, events).integral(f, g)


def end_values(layout, compliance_mm_per_N, fds_share, start: dict, final: dict) -> dict:
    """Excursion, stroke and stored energy of one state against the unloaded one (``start`` and
    ``final``: named outputs of the two states, numbers or CasADi symbols), and without friction
    the work (all of it stored: the energy balance); the one formula of the batch and the program."""
    c = compliance_mm_per_N
    out, stored = {}, final["spring_energy_Nmm"] - start["spring_energy_Nmm"]
    for t in layout.tendons:
        tension = final[f"tension_{t.name}_N"]
        out[f"excursion_{t.name}_mm"] = start[f"path_length_{t.name}_mm"] - final[f"path_length_{t.name}_mm"]
        out[f"stroke_{t.name}_mm"] = out[f"excursion_{t.name}_mm"] + c * tension
        stored = stored + 0.5 * c * tension * tension
    out["stroke_mm"] = out[f"stroke_{driven_tendon(layout, fds_share)}_mm"]
    out["stored_energy_Nmm"] = stored
    if not layout.friction:
        out["work_Nmm"] = stored
    return out


def actuation_columns(layout, design, names, y, control, events, states=None, p=None) -> dict[str, np.ndarray]:
    """The actuator's columns of a loading's recorded states (``y``: outputs by ``names``, one
    column per state, the first the unloaded state; ``control``: the control variable at each).

    Returns ``excursion_{T}_mm`` and ``stroke_{T}_mm`` per tendon, ``stroke_mm`` (the driven
    tendon's), ``work_Nmm``, ``stored_energy_Nmm`` and, with friction, ``dissipated_Nmm``."""
    row = {n: y[i] for i, n in enumerate(names)}
    c = design.compliance_mm_per_N
    out, work, quadrature = {}, np.zeros(y.shape[1]), PathQuadrature(control, events)
    stored = row["spring_energy_Nmm"] - row["spring_energy_Nmm"][0]
    for t in layout.tendons:
        tension = row[f"tension_{t.name}_N"]
        excursion = row[f"path_length_{t.name}_mm"][0] - row[f"path_length_{t.name}_mm"]
        out[f"excursion_{t.name}_mm"] = excursion
        out[f"stroke_{t.name}_mm"] = excursion + c * tension
        work = work + quadrature.integral(tension, excursion) + 0.5 * c * (tension**2 - tension[0] ** 2)
        stored = stored + 0.5 * c * (tension**2 - tension[0] ** 2)
    out["stroke_mm"] = out[f"stroke_{driven_tendon(layout, design.loading.fds_share)}_mm"]
    if layout.spool:  # the spool pays the extensor out as it pulls the flexor in: the extensor gives work back
        wound = out[f"stroke_{layout.tendons[0].name}_mm"]
        work = work - design.extensor.spool_ratio * quadrature.integral(row["extensor_tension_N"], wound)
    out["work_Nmm"] = work
    out["stored_energy_Nmm"] = stored
    if layout.friction and states is not None:
        out["dissipated_Nmm"] = _dissipated(layout, states, p, row, quadrature)
    return out


def _dissipated(layout, states, p, row, quadrature) -> np.ndarray:
    """Work lost to friction up to each state, N mm: per segment, the integral of (T - T_seg) d(-length)."""
    from tpsopt.solvers.functions import segments_function

    lengths, factors = (np.asarray(a) for a in segments_function(layout)(states, p))
    lost, k = np.zeros(states.shape[1]), 0
    for t in layout.tendons:
        tension = row[f"tension_{t.name}_N"]
        for _ in range(2 * len(t.pulleys) + 1):
            lost = lost + quadrature.integral(tension * (1 - factors[k]), -lengths[k])
            k += 1
    return lost


def summary_entries(result, layout, final: int, at_rows: dict) -> dict:
    """The summary's actuator entries: excursion, stroke, work and energy at the final state, the
    stroke at each requested tension (``at_rows``: key -> recorded index) and, with an
    ``actuator`` block, its limits against what this loading asks of it."""
    value = lambda name, k=final: float(result.column(name)[k])  # noqa: E731
    out = {
        "excursion_mm": {t.name: value(f"excursion_{t.name}_mm") for t in layout.tendons},
        "stroke_mm": value("stroke_mm"),
        "stroke_by_tendon_mm": {t.name: value(f"stroke_{t.name}_mm") for t in layout.tendons},
        "stroke_at_mm": {key: value("stroke_mm", k) for key, k in at_rows.items()},
        "work_Nmm": value("work_Nmm"),
        "stored_energy_Nmm": value("stored_energy_Nmm"),
    }
    if "dissipated_Nmm" in result.output_names:
        out["dissipated_Nmm"] = value("dissipated_Nmm")
    out["energy_balance_Nmm"] = out["work_Nmm"] - out["stored_energy_Nmm"] - out.get("dissipated_Nmm", 0.0)
    actuator = result.design.actuator
    if actuator is not None and (actuator.force_N is not None or actuator.travel_mm is not None):
        out["actuator"] = actuator_check(actuator, float(np.max(result.tensions_N)), float(np.max(
            result.column("stroke_mm"))))
    return out


def actuator_check(actuator, tension_N: float, stroke_mm: float) -> dict:
    """The actuator's force and stroke against the greatest tension and stroke a loading asks of it."""
    out = {"delivers_N": actuator.force_N, "delivers_mm": actuator.travel_mm,
           "tension_needed_N": tension_N, "stroke_needed_mm": stroke_mm}
    short = []
    if actuator.force_N is not None and tension_N > actuator.force_N * (1 + 1e-9):
        short.append(f"tension {tension_N:.4g} N > {actuator.force_N:.4g} N")
    if actuator.travel_mm is not None and stroke_mm > actuator.travel_mm * (1 + 1e-9):
        short.append(f"stroke {stroke_mm:.4g} mm > {actuator.travel_mm:.4g} mm")
    out["meets"] = not short
    out["short_of"] = short
    return out
