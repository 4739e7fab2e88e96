"""Dual numpy/CasADi backend: the only module of the model that knows CasADi's types.

Every model function is written with the operations below, so that it evaluates on floats and
numpy arrays (the simulation's post-processing, plots, tests) and on CasADi SX/MX symbols (the
equilibrium solver and the optimiser, with exact derivatives), as AeroSandbox's ``numpy`` module
does. Points in the plane are plain ``(x, y)`` tuples of scalars, which works for both.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

_CASADI_TYPES = (ca.SX, ca.MX, ca.DM)


def _pick(*values):
    return ca if any(isinstance(v, _CASADI_TYPES) for v in values) else np


def sin(x):
    return _pick(x).sin(x)


def cos(x):
    return _pick(x).cos(x)


def sqrt(x):
    return _pick(x).sqrt(x)


def exp(x):
    return _pick(x).exp(x)


def atan2(y, x):
    return ca.atan2(y, x) if _pick(y, x) is ca else np.arctan2(y, x)


def fabs(x):
    return ca.fabs(x) if _pick(x) is ca else np.abs(x)


def fmin(a, b):
    return ca.fmin(a, b) if _pick(a, b) is ca else np.minimum(a, b)


def fmax(a, b):
    return ca.fmax(a, b) if _pick(a, b) is ca else np.maximum(a, b)


def where(condition, if_true, if_false):
    """Select elementwise: ``casadi.if_else`` on symbols, ``numpy.where`` on numbers."""
    if _pick(condition, if_true, if_false) is ca:
        return ca.if_else(condition, if_true, if_false)
    return np.where(condition, if_true, if_false)


def clip(x, low, high):
    return fmin(fmax(x, low), high)


# Plane geometry on (x, y) tuples.


def add(p, q):
    return (p[0] + q[0], p[1] + q[1])


def sub(p, q):
    return (p[0] - q[0], p[1] - q[1])


def scale(p, s):
    return (p[0] * s, p[1] * s)


def dot(p, q):
    return p[0] * q[0] + p[1] * q[1]


def cross(p, q):
    """z-component of the cross product of two plane vectors."""
    return p[0] * q[1] - p[1] * q[0]


def norm(p):
    return sqrt(dot(p, p))


def unit(p):
    n = norm(p)
    return (p[0] / n, p[1] / n)
