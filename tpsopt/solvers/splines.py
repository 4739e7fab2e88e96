"""The pieces of a path integral on cubic splines that both its numpy path
(``tpsopt.solvers.actuation``) and its compiled function (``tpsopt.solvers.functions``) use, so
that the two are one computation: the 4-point Gauss-Legendre rule and the Hermite cubic of an
interval. Numbers or CasADi symbols alike (arithmetic only)."""

from __future__ import annotations

import numpy as np

# Gauss-Legendre nodes and weights on [0, 1]: exact for the product of two cubic splines' pieces
# (degree 3 times degree 2).
GAUSS_NODES, GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(4)
GAUSS_NODES, GAUSS_WEIGHTS = (GAUSS_NODES + 1) / 2, GAUSS_WEIGHTS / 2


def hermite(left, secant, s_left, s_right, h, t, derivative):
    """The Hermite cubic of each interval (its left value, secant, end slopes, width; columns:
    the points ``t`` from its left knot), or its derivative; on numbers or CasADi symbols
    (``tpsopt.solvers.functions.quadrature_function``)."""
    curl = (s_left + s_right - 2 * secant) / h
    cubic, square = curl / h, (secant - s_left) / h - curl
    if derivative:
        return (3 * cubic * t + 2 * square) * t + s_left
    return ((cubic * t + square) * t + s_left) * t + left
