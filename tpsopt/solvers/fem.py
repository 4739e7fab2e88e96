"""A nonlinear finite-element model of the flexure finger, to check the pseudo-rigid-body model.

Planar co-rotational frame (beam) elements, large rotation and small strain (Crisfield's
formulation): each element's rigid rotation is removed, and in its rotating frame a linear
Euler-Bernoulli beam gives N = EA u / L0, M1 = 2EI/L0 (2 t1 + t2), M2 = 2EI/L0 (t1 + 2 t2).
Flexures are meshed with N elements each; phalanges are stiff beams of their own material and
section. The tendon pulls with tension T along its path through the pulley corners and the
insertion, which are rigid offsets of the bone nodes they sit on: its generalized force is
-T dL/du (L the path length), so the load follows the displacements, and the tangent stiffness
K = d(f_int - f_ext)/du includes the follower term -T d^2 L/du^2. Both come from CasADi.

Newton-Raphson with load stepping; a step that does not converge is cut in half (and reported).
Joint limits: the loading stops at the tension where the first joint reaches its limit (found by
bisection); contact between phalanges is not modelled.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pandas as pd

from tpsopt.control import checkpoint
from tpsopt.design.domain import Design
from tpsopt.design.errors import ConfigError
from tpsopt.model import backend as bk
from tpsopt.model.geometry import finger_geometry
from tpsopt.model.tendon import tendon_path
from tpsopt.names import JOINTS, theta_column
from tpsopt.solvers.model_inputs import layout_of, parameters_of

MAX_ELEMENT_MM = 4.0
# N and N mm: round-off in the stiff bones (EA ~ 2e5 N) floors the residual near 1e-9.
NEWTON_TOL = 1e-7
MAX_NEWTON = 30
MAX_CUTS = 10
# A Newton step whose residual exceeds this many times the step's first is halved (a guard).
DIVERGED = 1e6


def element_forces(chord0, xi, xj, rotation_i, rotation_j, ea, ei):
    """Nodal forces (fx_i, fy_i, m_i, fx_j, fy_j, m_j) of one co-rotational beam element (Crisfield).

    Parameters
    ----------
    chord0 : (2,) initial chord from node i to node j, mm.
    xi, xj : current node positions, mm; rotation_i, rotation_j : nodal rotations, rad (CCW).
    ea : axial stiffness E A, N; ei : bending stiffness E I, N mm^2.

    Works on numbers and on CasADi symbols (``tpsopt.model.backend``).
    """
    length0 = float(np.hypot(*chord0))
    dx, dy = xj[0] - xi[0], xj[1] - xi[1]
    length = bk.sqrt(dx**2 + dy**2)
    c, s = dx / length, dy / length
    # rigid rotation of the chord, on the branch of the nodal rotations' mean (no 2 pi jumps)
    mean = (rotation_i + rotation_j) / 2
    raw = bk.atan2(chord0[0] * dy - chord0[1] * dx, chord0[0] * dx + chord0[1] * dy)
    alpha = mean + bk.atan2(bk.sin(raw - mean), bk.cos(raw - mean))
    t1, t2 = rotation_i - alpha, rotation_j - alpha
    n = ea * (length - length0) / length0
    m1 = 2 * ei / length0 * (2 * t1 + t2)
    m2 = 2 * ei / length0 * (t1 + 2 * t2)
    # f = B^T (N, M1, M2), B the variation of (axial stretch, local rotations) with the nodal DOFs
    return (-c * n - s / length * (m1 + m2), -s * n + c / length * (m1 + m2), m1,
            c * n + s / length * (m1 + m2), s * n - c / length * (m1 + m2), m2)


@dataclass
class BeamStructure:
    """A planar beam structure: initial node positions (mm), elements (i, j, EA [N], EI [N mm^2]),
    fixed DOFs.

    DOFs per node: ux, uy (mm), rotation (rad, counter-clockwise).
    """

    nodes: np.ndarray
    elements: list
    fixed: list
    u: ca.SX = field(init=False)

    def __post_init__(self):
        self.u = ca.SX.sym("u", 3 * len(self.nodes))

    @property
    def free(self) -> np.ndarray:
        return np.array([d for d in range(3 * len(self.nodes)) if d not in set(self.fixed)])

    def position(self, node: int, u=None):
        u = self.u if u is None else u
        return (self.nodes[node, 0] + u[3 * node], self.nodes[node, 1] + u[3 * node + 1])

    def internal_force(self):
        """Co-rotational internal force vector f_int(u) (N, N mm), symbolic."""
        u = self.u
        f = ca.SX.zeros(3 * len(self.nodes))
        for i, j, ea, ei in self.elements:
            forces = element_forces(self.nodes[j] - self.nodes[i], self.position(i), self.position(j),
                                    u[3 * i + 2], u[3 * j + 2], ea, ei)
            for d, value in zip((3 * i, 3 * i + 1, 3 * i + 2, 3 * j, 3 * j + 1, 3 * j + 2), forces, strict=True):
                f[d] += value
        return f

    def functions(self, external):
        """Residual g(u, load) = f_int - f_ext and tangent K = dg/du over the free DOFs."""
        load = ca.SX.sym("load")
        g = self.internal_force() - external(load)
        free = self.free
        g_free = g[list(free)]
        k = ca.jacobian(g_free, self.u)[:, list(free)]
        return (ca.Function("residual", [self.u, load], [g_free]), ca.Function("tangent", [self.u, load], [k]))


@dataclass
class NewtonLog:
    steps: list = field(default_factory=list)

    def add(self, load, iterations, residual, cut=False):
        self.steps.append({"load": load, "iterations": iterations, "residual": residual, "cut": cut})


def newton_loading(frame: BeamStructure, residual, tangent, loads, stop=None, log=None, progress=None):
    """Load stepping through ``loads`` with Newton-Raphson, halving a step that fails to converge.

    ``stop(u)`` may return True to end the loading early; ``progress(i, n)`` is called after each
    load of ``loads``. Returns the converged (load, u) states at
    each load of ``loads`` (from 0) and the log of every Newton solve, cut steps included.
    """
    log = log or NewtonLog()
    free = frame.free
    u = np.zeros(3 * len(frame.nodes))
    states, done = [(0.0, u.copy())], 0.0
    for target in loads:
        step, cuts = target - done, 0
        while done < target - 1e-15:
            checkpoint()
            trial_load = min(done + step, target)
            guess = _predict(residual, tangent, (done, u), trial_load, free)
            trial, iterations, r = _newton(residual, tangent, guess, trial_load, free)
            if r > NEWTON_TOL and guess is not u:  # a poor prediction: from the last state instead
                trial, more, r = _newton(residual, tangent, u, trial_load, free)
                iterations += more
            if r > NEWTON_TOL:
                cuts += 1
                log.add(trial_load, iterations, r, cut=True)
                if cuts > MAX_CUTS:
                    raise RuntimeError(f"Newton-Raphson did not converge near load {trial_load:.4g} even after "
                                       f"{MAX_CUTS} step cuts (residual {r:.1e})")
                step /= 2
                continue
            log.add(trial_load, iterations, r)
            u, done = trial, trial_load
        states.append((done, u.copy()))
        if progress:
            progress(len(states) - 1, len(loads))
        if stop is not None and stop(u):
            break
    return states, log


def _predict(residual, tangent, last, load, free):
    """The start of a step: the tangent predictor u + K^-1 f_e dload from the last converged
    state (the tendon's load is linear in the tension, so f_e = g(u, 1) - g(u, 0) exactly)."""
    done, u = last
    if load == done:
        return u
    dg = np.asarray(residual(u, done + 1.0)).ravel() - np.asarray(residual(u, done)).ravel()
    try:
        du = _solve(ca.DM(tangent(u, done)), dg * (load - done))
    except (np.linalg.LinAlgError, RuntimeError):
        return u
    out = u.copy()
    out[free] += du
    return out


def _solve(k: ca.DM, r: np.ndarray) -> np.ndarray:
    """K du = -r with K sparse (the chain of beams is banded but for the tendon's couplings):
    SuperLU, no dense BLAS (whose threads oversubscribe a loaded machine: 37 s against 3.8 s)."""
    from scipy.sparse import csc_matrix
    from scipy.sparse.linalg import spsolve

    sp = k.sparsity()
    matrix = csc_matrix((np.asarray(k.nonzeros()), sp.row(), sp.colind()), shape=(sp.size1(), sp.size2()))
    du = spsolve(matrix, -r)
    if not np.isfinite(du).all():
        raise np.linalg.LinAlgError("singular tangent")
    return du


def _newton(residual, tangent, u0, load, free):
    """Newton-Raphson from u0 at a load. Returns (u, iterations, largest residual).

    The full step is taken while the residual stays finite and below ``DIVERGED`` times where the
    iteration started; beyond that (a diverging step) it is halved up to 6 times. Measured on the
    prototype: the residual of a converging iteration swings by 1e3 (0.37, 400, 0.7, 22, 2e-4,
    2e-3, 1e-9: a rotation stretches the stiff bones axially), so an Armijo line search on the
    residual's norm, or on the energy (du . g), rejects good steps and costs 3-10 times the
    iterations; the line search is a guard against divergence only."""
    u = u0.copy()
    r = np.asarray(residual(u, load)).ravel()
    norm = start = np.abs(r).max()
    for iteration in range(1, MAX_NEWTON + 1):
        if norm <= NEWTON_TOL:
            return u, iteration - 1, norm
        try:
            du = _solve(ca.DM(tangent(u, load)), r)
        except (np.linalg.LinAlgError, RuntimeError):
            return u, iteration, np.inf
        u, r, norm = _guarded_step(residual, u, du, load, free, DIVERGED * max(start, 1.0))
        if not np.isfinite(norm):
            return u, iteration, np.inf
    return u, MAX_NEWTON, norm


def _guarded_step(residual, u, du, load, free, ceiling, halvings=6):
    """u + alpha du for the largest alpha in 1, 1/2, ..., 1/64 whose residual is finite and at
    most ``ceiling`` (the last tried if none is)."""
    alpha = 1.0
    for _ in range(halvings + 1):
        trial = u.copy()
        trial[free] += alpha * du
        r = np.asarray(residual(trial, load)).ravel()
        norm = float(np.abs(r).max()) if np.isfinite(r).all() else np.inf
        if norm <= ceiling:
            break
        alpha /= 2
    return trial, r, norm


# The flexure finger.


@dataclass
class FingerMesh:
    frame: BeamStructure
    path_points: dict  # tendon name -> list of (node or None for ground, offset (dx, dy) or fixed point)
    bone_nodes: list   # node index at the middle of each bone (proximal, middle, distal)


def _breaks(start, end, extra):
    points = sorted({start, end, *[x for x in extra if start < x < end]})
    out = [points[0]]
    for a, b in zip(points[:-1], points[1:], strict=True):
        n = max(1, math.ceil((b - a) / MAX_ELEMENT_MM))
        out += list(np.linspace(a, b, n + 1)[1:])
    return out


def finger_mesh(design: Design, elements_per_flexure: int = 20) -> FingerMesh:
    """Mesh a design's flexure finger: straight along +x, the metacarpal end of the MCP flexure clamped."""
    f = design.finger
    if f.flexures is None:
        raise ConfigError("finger.flexures", "the FEM needs flexure-defined joints (finger.flexures)")
    if any(p.flexible for p in design.pulleys):
        raise ConfigError("pulleys", "the FEM models stiff (annular) pulleys only")
    layout = layout_of(design)
    geometry = finger_geometry(layout, parameters_of(design), np.zeros(layout.state_size))
    half = f.flexure_length_mm / 2
    origins = [0.0, f.lengths_mm[0], f.lengths_mm[0] + f.lengths_mm[1]]
    attach_x = {}
    for i, p in enumerate(design.pulleys):
        attach_x[("pulley", i)] = origins[p.phalanx_index] + p.at_mm
    for name, ins in design.tendons:
        attach_x[("insertion", name)] = origins[ins.phalanx_index] + ins.at_mm
    xs, kinds = [-half], []
    bone_a = f.bone_depth_mm * f.bone_width_mm
    bone_i = f.bone_depth_mm * f.bone_width_mm**3 / 12
    bone_centres = []
    for j in range(3):
        flex = f.flexures[j]
        ea, ei = flex.youngs_modulus_MPa * flex.width_mm * flex.thickness_mm, \
            flex.youngs_modulus_MPa * flex.second_moment_mm4
        new = list(np.linspace(origins[j] - half, origins[j] + half, elements_per_flexure + 1)[1:])
        xs += new
        kinds += [(ea, ei)] * len(new)
        start, end = origins[j] + half, origins[j] + f.lengths_mm[j] - half
        centre = (start + end) / 2
        bone_centres.append(centre)
        bx = _breaks(start, end, [v for v in attach_x.values()] + [centre])[1:]
        xs += bx
        kinds += [(f.bone_youngs_modulus_MPa * bone_a, f.bone_youngs_modulus_MPa * bone_i)] * len(bx)
    nodes = np.column_stack([xs, np.zeros(len(xs))])
    elements = [(k, k + 1, ea, ei) for k, (ea, ei) in enumerate(kinds)]
    frame = BeamStructure(nodes, elements, [0, 1, 2])

    def node_at(x):
        k = int(np.argmin(np.abs(nodes[:, 0] - x)))
        assert abs(nodes[k, 0] - x) < 1e-9
        return k

    paths = {}
    for t in layout.tendons:
        points = []
        for pt in tendon_path(t, geometry):
            if pt.corner == "G":
                points.append((None, np.array(pt.position)))
                continue
            key = ("pulley", pt.pulley) if pt.pulley is not None else ("insertion", t.name)
            node = node_at(attach_x[key])
            points.append((node, np.array(pt.position) - nodes[node]))
        paths[t.name] = points
    return FingerMesh(frame, paths, [node_at(c) for c in bone_centres])


def tendon_length(mesh: FingerMesh, name: str, u):
    """Path length (mm) of a tendon in the displaced mesh, symbolic or numeric in u."""
    total, previous = 0.0, None
    for node, offset in mesh.path_points[name]:
        if node is None:
            point = (offset[0], offset[1])
        else:
            x, y = mesh.frame.position(node, u)
            th = u[3 * node + 2]
            point = (x + bk.cos(th) * offset[0] - bk.sin(th) * offset[1],
                     y + bk.sin(th) * offset[0] + bk.cos(th) * offset[1])
        if previous is not None:
            total = total + bk.norm(bk.sub(point, previous))
        previous = point
    return total


def joint_angles_deg(mesh: FingerMesh, u) -> np.ndarray:
    """MCP, PIP, DIP flexion (deg, clockwise positive) from the bones' mid-node rotations."""
    rotations = [-u[3 * k + 2] for k in mesh.bone_nodes]
    return np.degrees([rotations[0], rotations[1] - rotations[0], rotations[2] - rotations[1]])


@dataclass
class FemResult:
    curve: pd.DataFrame
    log: NewtonLog
    stopped: str


def fem_loading(design: Design, tension_N: float, steps: int = 40, elements_per_flexure: int = 20,
                progress=None) -> FemResult:
    """Load the flexure finger to ``tension_N`` (more loaded tendon) in ``steps``; stop at the first joint limit."""
    mesh = finger_mesh(design, elements_per_flexure)
    frame = mesh.frame
    weights = {"FDP": 1 - design.loading.fds_share, "FDS": design.loading.fds_share}
    top = max(weights[name] for name, _ in design.tendons)

    def external(load):
        total = 0
        for name, _ in design.tendons:
            total = total + load * weights[name] / top * tendon_length(mesh, name, frame.u)
        return -ca.gradient(total, frame.u)

    residual, tangent = frame.functions(external)
    limits = np.array(design.finger.limits_deg)
    loads = list(np.linspace(0, tension_N, steps + 1)[1:])
    states, log = newton_loading(frame, residual, tangent, loads, progress=progress,
                                 stop=lambda u: bool((joint_angles_deg(mesh, u) > limits).any()))
    stopped = f"reached {tension_N:g} N"
    _, last_u = states[-1]
    if (joint_angles_deg(mesh, last_u) > limits).any():
        (low, u_low), (high, _) = states[-2], states[-1]
        states = states[:-1]
        for _ in range(40):  # bisection on the tension at which the first joint reaches its limit
            mid = (low + high) / 2
            u_mid, _, r = _newton(residual, tangent, u_low, mid, frame.free)
            if r <= NEWTON_TOL and not (joint_angles_deg(mesh, u_mid) > limits).any():
                low, u_low = mid, u_mid
            else:
                high = mid
        states.append((low, u_low))
        joint = JOINTS[int(np.argmax(joint_angles_deg(mesh, u_low) - limits))]
        stopped = f"stopped at {low:.4g} N, where the {joint} reaches its limit (contact is not modelled)"
    rows = []
    for load, u in states:
        angles = joint_angles_deg(mesh, u)
        rows.append({"tension_N": load, **{theta_column(j): a for j, a in zip(JOINTS, angles, strict=True)},
                     "rof_deg": float(angles.sum())})
    return FemResult(pd.DataFrame(rows), log, stopped)


def compare(design: Design, tension_N: float, steps: int = 40, elements_per_flexure: int = 20, progress=None,
            fem: FemResult | None = None):
    """FEM and PRBM (``tpsopt.simulate``) at the FEM's tensions: joint angles, ROF and differences.
    ``fem``: a loading of the same flexures already computed (the PRBM's joint model does not
    change the FEM)."""
    from tpsopt.solvers.loading import simulate

    fem = fem or fem_loading(design, tension_N, steps, elements_per_flexure, progress)
    tensions = [t for t in fem.curve["tension_N"] if t > 0]
    prbm = simulate(design, tension_N=max(tensions), at=tensions)
    exact = prbm.curve[prbm.curve["event"] == "at"].drop_duplicates("tension_N").set_index("tension_N")
    rows = []
    for _, r in fem.curve.iterrows():
        t = r["tension_N"]
        p = exact.loc[t] if t > 0 else None
        row = {"tension_N": t}
        for q in [theta_column(j) for j in JOINTS] + ["rof_deg"]:
            row[f"fem_{q}"] = r[q]
            row[f"prbm_{q}"] = float(p[q]) if p is not None else 0.0
            row[f"difference_{q}"] = row[f"prbm_{q}"] - row[f"fem_{q}"]
        rows.append(row)
    return pd.DataFrame(rows), fem
