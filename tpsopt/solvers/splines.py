"""The pieces of a path integral on cubic splines that both its numpy path
(``tpsopt.solvers.actuation``) and its compiled function (``tpsopt.solvers.functions``) use, so
that the two are one computation: the right-hand sides of the not-a-knot system in the slopes,
the 4-point Gauss-Legendre rule and the Hermite cubic of an interval. Numbers, numpy arrays or
CasADi symbols alike (arithmetic only, in one order: the same doubles on every path)."""

from __future__ import annotations

import numpy as np

# The 4-point Gauss-Legendre nodes and weights on [0, 1]: exact for the product of two cubic
# splines' pieces (degree 3 times degree 2). Written out as a table gives them, the doubles of
# ``numpy.polynomial.legendre.leggauss(4)`` mapped from [-1, 1] (tests/test_numerics.py), since
# importing ``numpy.polynomial`` costs a command 5 ms.
GAUSS_NODES = np.array([0.06943184420297371, 0.33000947820757187, 0.6699905217924281, 0.9305681557970262])
GAUSS_WEIGHTS = np.array([0.17392742256872679, 0.3260725774312732, 0.3260725774312732, 0.17392742256872679])


def first_rhs(h_first, h_second, d, s_first, s_second):
    """The first row's right-hand side of the not-a-knot system in the slopes (de Boor, *A
    Practical Guide to Splines*, ch. IV): the first two intervals' widths and secants, ``d`` the
    first three knots' span (its matrix row: 0, ``h_second``, ``d``)."""
    return ((h_first + 2 * d) * h_second * s_first + h_first ** 2 * s_second) / d


def interior_rhs(h_before, h_after, s_before, s_after):
    """An interior row's right-hand side, from the widths and secants of the intervals before and
    after its knot (its matrix row: ``h_after``, 2 (``h_before`` + ``h_after``), ``h_before``)."""
    return 3 * (h_after * s_before + h_before * s_after)


def last_rhs(h_before, h_last, e, s_before, s_last):
    """The last row's right-hand side: the last two intervals' widths and secants, ``e`` the
    last three knots' span (its matrix row: ``e``, ``h_before``, 0)."""
    return (h_last ** 2 * s_before + (2 * e + h_last) * h_before * s_last) / e


def hermite(left, secant, s_left, s_right, h, t, derivative):
    """The Hermite cubic of each interval (its left value, secant, end slopes, width; columns:
    the points ``t`` from its left knot), or its derivative; on numbers or CasADi symbols
    (``tpsopt.solvers.functions.quadrature_function``)."""
    curl = (s_left + s_right - 2 * secant) / h
    cubic, square = curl / h, (secant - s_left) / h - curl
    if derivative:
        return (3 * cubic * t + 2 * square) * t + s_left
    return ((cubic * t + square) * t + s_left) * t + left
