"""``tpsopt fit``: a finger's parameters estimated from measurements, by least squares with IPOPT.

The unknowns are the fitted design values (joint stiffnesses and neutral angles by default; any
value of ``Design.values`` on request: a phalanx length, a pulley's height or position, a friction
coefficient) and one equilibrium state per measured tension (and the unloaded state where strokes
are measured). The constraints are the model's equilibrium (``tpsopt.model.statics``, the
complementarities relaxed as in ``solve``'s program); the objective is the sum of squared residuals
in the field's units (deg, mm, N mm); where a file mixes kinds, each is then weighed by the inverse
of its own scatter (a second fit), so that a degree and a millimetre count by their noise.
Derivatives are CasADi's, exact.

At the estimate, the residuals' sensitivities to the parameters follow from the implicit function
theorem on the equilibrium (the joints at their limits held), J = dr/dp; the covariance is the
Gauss-Newton one, s^2 (J^T J)^-1 with s^2 = RSS / (n - p), and the 95 % intervals use Student's t.
A parameter the data cannot move (a zero column of J) is refused before the fit; a badly
conditioned J or strongly correlated pairs are warned of. The estimate is verified by loading the
fitted design from zero at the measured tensions (the loading's residuals are reported); where
IPOPT's states lie on another equilibrium than the loading's (a joint resting at its limit where
the loading never takes it), a Levenberg-Marquardt on the loading itself, with the same implicit-
function Jacobian, carries the estimate to the loading's branch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from tpsopt.control import checkpoint, solver_output_to_stderr
from tpsopt.design.errors import LIMITS, RANGES, ConfigError, value_kind
from tpsopt.model.geometry import finger_geometry
from tpsopt.model.statics import RAD_PER_DEG, evaluate, residual
from tpsopt.model.tendon import path_length, tendon_path
from tpsopt.names import JOINTS
from tpsopt.optimize.program import DEFAULT_IPOPT, equilibrium_constraints
from tpsopt.solvers.actuation import driven_tendon
from tpsopt.solvers.model_inputs import layout_of, parameter_vector

DEFAULT_KEYS = (*(f"stiffness_{j}_Nmm_per_deg" for j in JOINTS), *(f"neutral_{j}_deg" for j in JOINTS))
EPSILONS = (1e-6, 1e-9)
CONVERGED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
CORRELATED = 0.95  # |correlation| above which a pair is named as hard to tell apart
ILL_CONDITIONED = 1e6  # condition number of the column-scaled J above which the fit warns
LOCKED_DEG = 1e-6  # a fitted state this close to its limit has the joint at the limit
VERIFY_DEG = 1e-4  # the loading's angles and the program's agree within this at the estimate
SCATTER_FLOOR = 1e-3  # deg, mm or N mm: finer than any instrument (noise-free data keep equal weights)


# The kinds of design value (``tpsopt.design.errors.value_kind``) fit can estimate.
FITTABLE = ("stiffness_Nmm_per_deg", "neutral_deg", "length_mm", "height_mm", "width_mm", "position_mm", "friction")


def _range_kind(name: str) -> str | None:
    """The ``RANGES`` kind of a value fit can estimate, or None."""
    kind = value_kind(name)
    return kind if kind in FITTABLE else None


def fit_range(name: str, design) -> tuple[float, float]:
    """The physical range of a fitted value (``tpsopt.design.errors.RANGES``); a neutral angle
    stays below its joint's limit."""
    kind = _range_kind(name)
    if kind is None:
        raise ConfigError(f"--fit {name}", "is not a value fit can estimate; allowed: stiffness_J_Nmm_per_deg, "
                          "neutral_J_deg, length_P_mm, PULLEY.height_mm/width_mm/at_mm, friction coefficients")
    if kind == "neutral_deg":
        joint = name.split("_")[1]
        return RANGES[kind][0], design.finger.limits_deg[JOINTS.index(joint)] - 0.5
    return RANGES[kind]


@dataclass
class FitResult:
    """An estimate: the fitted ``design``, each value's ``estimate``, ``std`` and 95 % ``interval``,
    the residuals' RMS per kind (the program's and the verifying loading's), IPOPT's status and
    iterations, the Jacobian's condition number, correlated pairs and warnings."""

    design: object
    start: dict
    estimate: dict
    std: dict
    interval: dict
    rms: dict
    loaded_rms: dict
    status: str
    iterations: int
    condition: float
    correlated: list
    warnings: list = field(default_factory=list)
    fitted: dict = field(default_factory=dict)  # per kind: (measured, fitted) arrays, for the plot

    @property
    def converged(self) -> bool:
        return self.status.split(",")[0] in CONVERGED

    def to_json(self) -> dict:
        return {"design": self.design.name, "status": self.status, "iterations": self.iterations,
                "estimate": self.estimate, "start": self.start, "std": self.std,
                "interval_95": {k: list(v) for k, v in self.interval.items()}, "rms": self.rms,
                "loaded_rms": self.loaded_rms, "condition": self.condition, "correlated": self.correlated,
                "warnings": self.warnings}


class _Model:
    """The fit's CasADi expressions: parameters from the scaled unknowns q, states per tension."""

    def __init__(self, design, data, keys):
        self.design, self.data, self.keys = design, data, list(keys)
        self.layout = layout_of(design)
        names = self.layout.parameter_names()
        values = design.values()
        missing = [k for k in self.keys if k not in names]
        if missing:
            raise ConfigError(f"--fit {missing[0]}", "is not a parameter of this design's model; allowed: "
                              + ", ".join(n for n in names if _range_kind(n)))
        self.start = {k: float(values[k]) for k in self.keys}
        self.ranges = [fit_range(k, design) for k in self.keys]
        self.scale = [max(abs(self.start[k]), 0.1 * (hi - lo), 1e-3) for k, (lo, hi) in zip(self.keys, self.ranges,
                                                                                            strict=True)]
        self.q = ca.SX.sym("q", len(self.keys))
        p0 = parameter_vector(design, self.layout)
        self.params = {n: ca.SX(p0[i]) for i, n in enumerate(names)}
        for i, k in enumerate(self.keys):
            self.params[k] = self.start[k] + self.scale[i] * self.q[i]
        self.tensions = sorted(set(data.tension_N.tolist())) if data.tension_N is not None else []
        self.with_unloaded = data.stroke_mm is not None
        self.nx = self.layout.state_size
        states = len(self.tensions) + (1 if self.with_unloaded else 0)
        self.X = ca.SX.sym("X", self.nx * states)
        self.states = ca.vertsplit(self.X, self.nx) if states else []
        self.share = design.loading.fds_share

    def state_of(self, tension):
        return self.states[self.tensions.index(tension)]

    def residuals(self, measured):
        """Model minus ``measured`` (a symbol per measured number, in the order of ``_measured``), in
        the field's units; and the kind of each."""
        r, kinds, d, m_iter = [], [], self.data, iter(ca.vertsplit(measured))
        for joint in d.angles_deg:
            j = JOINTS.index(joint)
            for t in d.tension_N:
                r.append(self.state_of(t)[j] / RAD_PER_DEG - next(m_iter))
                kinds.append("angle_deg")
        if d.stroke_mm is not None:
            tendon = next(t for t in self.layout.tendons if t.name == driven_tendon(self.layout, self.share))
            unloaded = self._length(tendon, self.states[-1])
            compliance = self.design.compliance_mm_per_N
            for t in d.tension_N:
                stroke = unloaded - self._length(tendon, self.state_of(t)) + compliance * t
                r.append(stroke - next(m_iter))
                kinds.append("stroke_mm")
        for joint, (angles, _) in d.passive.items():
            j = JOINTS.index(joint)
            k = self.params[f"stiffness_{joint}_Nmm_per_deg"]
            for a in angles:
                r.append(k * (a - self.params[f"neutral_{joint}_deg"]) - next(m_iter))
                kinds.append(f"moment_{JOINTS[j]}_Nmm")
        return ca.vertcat(*r), kinds

    def _length(self, tendon, x):
        return path_length(tendon_path(tendon, finger_geometry(self.layout, self.params, ca.vertsplit(x))))

    def state_tensions(self) -> list[float]:
        return [*self.tensions, *([0.0] if self.with_unloaded else [])]

    def equilibrium_rows(self, eps):
        rows_g, lbg, ubg = [], [], []
        for x, t in zip(self.states, self.state_tensions(), strict=True):
            state = ca.vertsplit(x)
            st = evaluate(self.layout, self.params, state, t, self.share)
            rows, _ = equilibrium_constraints(self.layout, self.params, state, st, eps)
            rows_g += rows.g
            lbg += rows.lbg
            ubg += rows.ubg
        return ca.vertcat(*rows_g), lbg, ubg

    def semismooth(self, locked):
        """The loading's residual at every state, the joints in ``locked`` held at their limits."""
        out = []
        for x, t, lock in zip(self.states, self.state_tensions(), locked, strict=True):
            out += residual(self.layout, self.params, ca.vertsplit(x), t, self.share, lock)
        return ca.vertcat(*out)


def fit(design, data, keys=None, solver_options=None) -> FitResult:
    """Estimate design values from measurements (``tpsopt.design.measurements.read_measurements``).

    Parameters
    ----------
    design : Design
        The finger to fit, its values the start.
    data : Measurements
    keys : sequence of str, optional
        The values to estimate (``Design.values`` names); default every joint's stiffness
        (N mm/deg) and neutral angle (deg).

    Raises
    ------
    ConfigError
        Fewer measured numbers than parameters, or a parameter the data cannot move.
    """
    return Fitter(design, data, keys, solver_options).solve(data)


class Fitter:
    """One fit's program, built once for a design, its measured tensions and data kinds, and solved
    for any measured values of that shape (:meth:`solve`): the measurements are its parameters."""

    def __init__(self, design, data, keys=None, solver_options=None):
        from tpsopt.solvers.simulation import simulate

        self.simulate = simulate
        keys = list(keys or DEFAULT_KEYS)
        self.model = model = _Model(design, data, keys)
        if data.count <= len(keys):
            raise ConfigError(data.source.rsplit("/", 1)[-1], f"has {data.count} measured numbers for {len(keys)} "
                              "parameters: a fit needs more measurements than unknowns")
        self.measured = ca.SX.sym("measured", data.count)
        self.weights = ca.SX.sym("weights", data.count)
        self.r, self.kinds = model.residuals(self.measured)
        self.x0 = np.concatenate([np.zeros(len(keys)), *_start_states(design, model, simulate)])
        self.jacobians = _Jacobians(model, self.r, self.measured)
        _identifiable(model, self.jacobians, self.x0, np.asarray(_measured(data)), self.kinds)
        eps = ca.SX.sym("eps")
        g, self.lbg, self.ubg = model.equilibrium_rows(eps)
        self.lbw, self.ubw = _bounds(model)
        w = ca.vertcat(model.q, model.X)
        self.solver = ca.nlpsol("fit", "ipopt", {"x": w, "p": ca.vertcat(eps, self.measured, self.weights),
                                                 "f": 0.5 * ca.sumsqr(self.weights * self.r), "g": g},
                                {"ipopt": {**DEFAULT_IPOPT, **(solver_options or {})}, "print_time": False,
                                 "error_on_fail": False})

    def solve(self, data) -> FitResult:
        """The estimate from measurements of this fitter's shape (same tensions and kinds). With
        several kinds of data, each is weighed by the inverse of its own residual scatter, estimated
        by a first fit in the field's units (so a degree and a millimetre count by their noise)."""
        measured = np.asarray(_measured(data), dtype=float)
        kinds = np.array(self.kinds)
        weights = np.ones(len(measured))
        z, status, iterations = self._solve(self.x0, measured, weights)
        if len(set(self.kinds)) > 1:
            q, x = z[: len(self.model.keys)], z[len(self.model.keys):]
            r = np.asarray(self.jacobians.r(q, x, measured)).ravel()
            dof = (len(r) - len(q)) / len(r)
            for kind in set(self.kinds):
                scatter = np.sqrt(np.mean(r[kinds == kind] ** 2) / dof)
                weights[kinds == kind] = 1.0 / max(scatter, SCATTER_FLOOR)
            weights /= weights.min()  # only their ratios matter; the noisiest kind keeps its units
            z, status, more = self._solve(z, measured, weights)
            iterations += more
        z, status, iterations = self._on_the_loading(z, measured, weights, status, iterations)
        return _result(self, measured, weights, z, status, iterations)

    def _estimate(self, q) -> dict:
        model = self.model
        return {k: float(np.clip(model.start[k] + s * v, *bounds)) for k, s, v, bounds in
                zip(model.keys, model.scale, q, model.ranges, strict=True)}  # IPOPT may end a hair outside

    def _loaded(self, q):
        """[q; states] with the states the loading from zero reaches at the estimate q, or None."""
        design = self.model.design.with_values(self._estimate(q))
        loaded = loaded_at(design, self.model.state_tensions(), self.simulate)
        if loaded is None:
            return None
        return np.concatenate([q, *[loaded[float(t)][0] for t in self.model.state_tensions()]])

    def _weighted(self, z, measured, weights):
        r = np.asarray(self.jacobians.r(z[: len(self.model.keys)], z[len(self.model.keys):], measured)).ravel()
        return weights * r

    def _on_the_loading(self, z, measured, weights, status, iterations):
        """The estimate on the branch the loading from zero follows. IPOPT's states may sit on
        another equilibrium (the complementarities let a joint rest at its limit where the loading
        never takes it); then a Levenberg-Marquardt on the loading itself (its residuals, the
        implicit-function Jacobian) goes on from the better of IPOPT's estimate and the start."""
        if not self.model.states or status not in CONVERGED:
            return z, status, iterations  # an unconverged fit is reported as it is (exit 1), never polished
        loaded = self._loaded(z[: len(self.model.keys)])
        if loaded is not None and np.abs(self._weighted(loaded, measured, weights)
                                         - self._weighted(z, measured, weights)).max() <= VERIFY_DEG:
            return loaded, status, iterations
        starts = [c for c in (loaded, self._loaded(np.zeros(len(self.model.keys)))) if c is not None]
        best = min(starts, key=lambda c: float(np.sum(self._weighted(c, measured, weights) ** 2)))
        z, steps, ok = self._marquardt(best, measured, weights)
        return z, f"{status}, polished on the loading" if ok else "Loading_Polish_Failed", iterations + steps

    def _marquardt(self, z, measured, weights, iterations=100):
        """Levenberg-Marquardt on the loading's residuals from z; (z, steps, converged)."""
        model, damping = self.model, 1e-3
        r = self._weighted(z, measured, weights)
        for step in range(iterations):
            checkpoint()
            jac = weights[:, None] * sensitivities(model, self.jacobians, z, measured) * np.array(model.scale)
            normal = jac.T @ jac
            while damping < 1e12:
                dq = np.linalg.solve(normal + damping * np.diag(np.diag(normal) + 1e-12), -jac.T @ r)
                trial = self._loaded(z[: len(model.keys)] + dq)
                r_trial = self._weighted(trial, measured, weights) if trial is not None else None
                if r_trial is not None and r_trial @ r_trial < r @ r:
                    gain = (r @ r - r_trial @ r_trial) / max(r @ r, 1e-300)
                    z, r, damping = trial, r_trial, max(damping / 10, 1e-12)
                    break
                damping *= 10
            else:
                return z, step, True  # no step lowers the residual: a minimum
            if gain < 1e-14 or np.abs(dq).max() < 1e-12:
                return z, step + 1, True
        return z, iterations, False

    def _solve(self, z, measured, weights):
        status, iterations = "", 0
        for e in EPSILONS:
            checkpoint()
            with solver_output_to_stderr():
                sol = self.solver(x0=z, p=np.concatenate([[e], measured, weights]), lbx=self.lbw, ubx=self.ubw,
                                  lbg=self.lbg, ubg=self.ubg)
            stats = self.solver.stats()
            status, iterations = stats["return_status"], iterations + stats["iter_count"]
            z = np.asarray(sol["x"]).ravel()
        return z, status, iterations


class _Jacobians:
    """The functions :func:`sensitivities` evaluates, built once per fitter."""

    def __init__(self, model, r, measured):
        args = [model.q, model.X, measured]
        self.r = ca.Function("r", args, [r])
        self.rq = ca.Function("rq", args, [ca.jacobian(r, model.q)])
        self.rx = ca.Function("rx", args, [ca.jacobian(r, model.X)])
        self.locked = ca.SX.sym("locked", 3 * len(model.states))
        locks = ca.vertsplit(self.locked, 3) if model.states else []
        g = model.semismooth(locks)
        self.g = ca.Function("g", [model.q, model.X, self.locked], [ca.jacobian(g, model.X), ca.jacobian(g, model.q)])


def loaded_at(design, tensions, simulate) -> dict | None:
    """The design loaded from zero, exactly at each tension (N): {tension: (state, outputs by name)};
    in runs of at most ``LIMITS['tensions']`` requested tensions each; None where it does not load."""
    out, wanted = {}, sorted({float(t) for t in tensions})
    for k in range(0, len(wanted), LIMITS["tensions"]):
        chunk = wanted[k: k + LIMITS["tensions"]]
        positive = [t for t in chunk if t > 0]
        run = simulate(design, tension_N=max([*chunk, 1e-3]), at=positive)
        if run.failure:
            return None
        for t in chunk:
            i = 0 if t == 0 else run.index_at(t)
            out[t] = (run.states[:, i], dict(zip(run.output_names, run.outputs[:, i], strict=True)))
    return out


def _start_states(design, model, simulate) -> list:
    """The loading of the start design at the measured tensions: the fit's first states."""
    if not model.states:
        return []
    loaded = loaded_at(design, model.state_tensions(), simulate)
    if loaded is None:
        raise RuntimeError(f"{design.name}: the start design does not load at every measured tension")
    return [loaded[float(t)][0] for t in model.state_tensions()]


def _bounds(model):
    lo = [(low - model.start[k]) / s for k, (low, _), s in zip(model.keys, model.ranges, model.scale, strict=True)]
    hi = [(high - model.start[k]) / s for k, (_, high), s in zip(model.keys, model.ranges, model.scale, strict=True)]
    n = model.X.shape[0]
    return np.array(lo + [-np.inf] * n), np.array(hi + [np.inf] * n)


def _locks(model, z) -> list:
    """Per state, the joints at their limits (held there by the loading's rule)."""
    limits = np.radians(model.design.finger.limits_deg)
    xs = z[len(model.keys):].reshape(-1, model.nx) if model.states else []
    return [(x[:3] >= limits - math.radians(LOCKED_DEG)).astype(float) for x in xs]


def sensitivities(model, jacobians, z, measured) -> np.ndarray:
    """dr/dp at z, the states moving with the parameters on their equilibria (implicit function
    theorem on the loading's residual, the locked joints held), per unit of each parameter."""
    q, x = z[: len(model.keys)], z[len(model.keys):]
    jac = np.asarray(jacobians.rq(q, x, measured))
    if model.states:
        locks = np.concatenate(_locks(model, z))
        gx, gq = (np.asarray(a) for a in jacobians.g(q, x, locks))
        jac = jac - np.asarray(jacobians.rx(q, x, measured)) @ np.linalg.solve(gx, gq)
    return jac / np.array(model.scale)[None, :]


def _identifiable(model, jacobians, z, measured, kinds) -> None:
    """Refuse a parameter no measurement moves (a zero column of dr/dp at the start)."""
    norms = np.linalg.norm(sensitivities(model, jacobians, z, measured), axis=0)
    for k, n in zip(model.keys, norms, strict=True):
        if not n > 1e-9 * max(1.0, float(norms.max())):
            raise ConfigError(f"--fit {k}", f"the data cannot identify it: no measurement "
                              f"({', '.join(sorted(set(kinds)))}) changes with it; measure what it moves or leave "
                              "it out")


def _result(fitter, measured, weights, z, status, iterations) -> FitResult:
    model, kinds = fitter.model, np.array(fitter.kinds)
    q = z[: len(model.keys)]
    estimate = fitter._estimate(q)
    residuals = np.asarray(fitter.jacobians.r(q, z[len(model.keys):], measured)).ravel()
    jac = sensitivities(model, fitter.jacobians, z, measured)
    n, p = len(residuals), len(model.keys)
    wr, wj = weights * residuals, weights[:, None] * jac  # Gauss-Newton on the weighted residuals
    cov = float(wr @ wr) / (n - p) * np.linalg.pinv(wj.T @ wj)
    std = np.sqrt(np.maximum(np.diag(cov), 0.0))
    from scipy.stats import t as student

    half = float(student.ppf(0.975, n - p)) * std
    corr = cov / np.outer(std, std) if (std > 0).all() else np.eye(p)
    pairs = [(model.keys[a], model.keys[b], float(corr[a, b])) for a in range(p) for b in range(a + 1, p)
             if abs(corr[a, b]) > CORRELATED]
    condition = float(np.linalg.cond(jac / np.maximum(np.linalg.norm(jac, axis=0), 1e-300)))
    warnings = [f"{a} and {b} are hard to tell apart (correlation {c:+.3f}): measure at more tensions or angles"
                for a, b, c in pairs]
    at_bound = [k for k, (lo, hi) in zip(model.keys, model.ranges, strict=True)
                if min(estimate[k] - lo, hi - estimate[k]) <= 1e-6 * max(1.0, hi - lo)]
    warnings += [f"{k} ends at its bound ({estimate[k]:g}): the data pull it past the physical range "
                 "(its interval does not hold there)" for k in at_bound]
    if condition > ILL_CONDITIONED:
        warnings.append(f"the data barely identify the parameters together (condition number {condition:.2g})")
    groups = sorted(set(fitter.kinds))
    fitted_design = model.design.with_values(estimate)
    loaded = _loaded_residuals(fitted_design, model, measured, fitter.simulate)
    if loaded is None:
        warnings.append("the fitted design does not load from zero at every measured tension")
    elif np.abs(loaded - residuals).max() > VERIFY_DEG:
        warnings.append(f"the loading from zero differs from the fit's states by up to "
                        f"{np.abs(loaded - residuals).max():.2g} (another branch of the equilibrium)")
    return FitResult(fitted_design, model.start, estimate, dict(zip(model.keys, std.tolist(), strict=True)),
                     {k: (estimate[k] - h, estimate[k] + h) for k, h in zip(model.keys, half, strict=True)},
                     _rms(residuals, kinds, groups), _rms(loaded, kinds, groups) if loaded is not None else {},
                     status, iterations, condition, pairs, warnings,
                     {k: (measured[kinds == k], (measured + residuals)[kinds == k]) for k in groups})


def _rms(residuals, kinds, groups) -> dict:
    return {k: float(np.sqrt(np.mean(residuals[kinds == k] ** 2))) for k in groups}


def _measured(data) -> list:
    """The measured numbers in the order of ``_Model.residuals``."""
    out = [v for measured in data.angles_deg.values() for v in measured]
    out += [] if data.stroke_mm is None else list(data.stroke_mm)
    out += [m for _, moments in data.passive.values() for m in moments]
    return out


def _loaded_residuals(design, model, measured, simulate):
    """The fitted design loaded from zero: its residuals at the measured points (in the order of
    ``_measured``), or None where it does not load."""
    d = model.data
    out = []
    if model.tensions:
        loaded = loaded_at(design, model.tensions, simulate)
        if loaded is None:
            return None
        for joint in d.angles_deg:
            out += [loaded[float(t)][1][f"theta_{joint}_deg"] for t in d.tension_N]
        if d.stroke_mm is not None:
            out += [loaded[float(t)][1]["stroke_mm"] for t in d.tension_N]
    values = design.values()
    for joint, (angles, _) in d.passive.items():
        k, neutral = values[f"stiffness_{joint}_Nmm_per_deg"], values[f"neutral_{joint}_deg"]
        out += [k * (a - neutral) for a in angles]
    return np.array(out) - measured
