"""tpsopt's own small numerical routines, each against the library routine it stands in for (so
that a loading imports neither ``scipy.optimize`` nor ``scipy.interpolate``): Brent's method
against ``scipy.optimize.brentq`` trial for trial, the not-a-knot spline against
``scipy.interpolate.CubicSpline`` (1e-12 relative), the compiled path quadrature against the
numpy one it stands in for (bit for bit), and a ``simulate`` process that loads no scipy.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq

from tests.conftest import PROBLEMS, ROOT
from tests.random_designs import random_designs
from tpsopt import load_design, simulate
from tpsopt.settings import Settings, run_with
from tpsopt.solvers.actuation import PathQuadrature, _LaidEnd, not_a_knot_slopes, path_integral
from tpsopt.solvers.functions import is_compiled, quadrature_function
from tpsopt.solvers.newton import brent

FUNCTIONS = {
    "cubic": lambda x: x**3 - 2 * x - 5,
    "kink": lambda x: abs(x - 0.3) - 0.1 if x > 0.3 else -0.4 + x,
    "flat": lambda x: math.tanh(20 * (x - 0.77)),
    "steep": lambda x: math.exp(8 * x) - 30,
    "step": lambda x: 1.0 if x > 0.123456 else -1.0,
}


def _trials(root_finder, f, a, b, **tolerances):
    seen = []

    def traced(x):
        seen.append(x)
        return f(x)

    return root_finder(traced, a, b, **tolerances), seen


@pytest.mark.parametrize("name", FUNCTIONS)
@pytest.mark.parametrize("xtol", [1e-12, 1e-6, 1e-2])
def test_brent_takes_scipys_trials(name, xtol):
    """The same points tried in the same order, and the same zero, bit for bit."""
    f = FUNCTIONS[name]
    ours, ours_seen = _trials(brent, f, 0.0, 3.0, xtol=xtol, rtol=1e-15)
    theirs, theirs_seen = _trials(brentq, f, 0.0, 3.0, xtol=xtol, rtol=1e-15)
    assert ours == theirs and ours_seen == theirs_seen


def test_brent_refuses_a_bracket_without_a_sign_change_and_stops_at_its_trial_cap():
    with pytest.raises(ValueError):
        brent(lambda x: x * x + 1, -1.0, 1.0, xtol=1e-12, rtol=1e-15)
    with pytest.raises(RuntimeError):
        brent(FUNCTIONS["cubic"], 0.0, 3.0, xtol=1e-14, rtol=1e-15, maxiter=2)
    assert brent(lambda x: x, 0.0, 1.0, xtol=1e-12, rtol=1e-15) == 0.0  # a zero at an end


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 40), st.integers(0, 2**32 - 1))
def test_the_not_a_knot_spline_is_scipys(n, seed):
    """Slopes at the knots, and so every interval's cubic, to 1e-12 of CubicSpline's (its default
    ends, not-a-knot), on random knots and values."""
    rng = np.random.default_rng(seed)
    x = np.cumsum(rng.uniform(0.05, 1.0, n))
    y = rng.normal(size=n)
    theirs = CubicSpline(x, y).derivative()(x)
    assert np.allclose(not_a_knot_slopes(x, y), theirs, rtol=1e-12, atol=1e-12 * np.abs(theirs).max())


def test_the_gauss_rule_is_numpys_legendre_rule_on_the_unit_interval():
    """The table of nodes and weights (``tpsopt.solvers.splines``) is numpy's 4-point
    Gauss-Legendre rule mapped from [-1, 1] to [0, 1], the same doubles; it integrates x^7 exactly."""
    from tpsopt.solvers.splines import GAUSS_NODES, GAUSS_WEIGHTS

    nodes, weights = np.polynomial.legendre.leggauss(4)
    np.testing.assert_array_equal(GAUSS_NODES, (nodes + 1) / 2)
    np.testing.assert_array_equal(GAUSS_WEIGHTS, weights / 2)
    assert abs(GAUSS_WEIGHTS @ GAUSS_NODES**7 - 1 / 8) < 1e-15


def test_the_path_integral_is_the_one_on_scipys_splines():
    """The work-like integral of f dg over two smooth pieces split at a lock, against the same
    4-point Gauss rule on CubicSplines (1e-12), and exact for cubic data."""
    lam = np.linspace(0.0, 2.0, 41) ** 1.3
    events = ["start"] + ["step"] * 19 + ["lock PIP"] + ["step"] * 20
    f, g = np.sin(lam) + lam, np.cos(2 * lam) * lam
    ours = path_integral(lam, f, g, events)
    nodes, weights = np.polynomial.legendre.leggauss(4)
    nodes, weights = (nodes + 1) / 2, weights / 2
    reference = np.zeros_like(lam)
    for run in (np.arange(0, 21), np.arange(20, 41)):
        sf, sg = CubicSpline(lam[run], f[run]), CubicSpline(lam[run], g[run]).derivative()
        h = np.diff(lam[run])
        points = lam[run][:-1, None] + h[:, None] * nodes[None, :]
        reference[run[1:]] = reference[run[0]] + np.cumsum((sf(points) * sg(points) * weights).sum(axis=1) * h)
    assert np.allclose(ours, reference, rtol=1e-12, atol=1e-12)
    cubic = path_integral(lam, lam**2, lam, ["start"] + ["step"] * 40)  # integral of s^2 ds
    assert np.allclose(cubic, lam**3 / 3, rtol=1e-12, atol=1e-14)


def _pairs(loading):
    """A loading's control and events, and the (f, g) pairs its work integrals take: each tendon's
    tension against its path length, and a made-up smooth pair on the same states."""
    t = loading.tensions_N
    pairs = [(loading.column(n), loading.column(n.replace("tension_", "path_length_").replace("_N", "_mm")))
             for n in loading.output_names if n.startswith("tension_F")]
    return t, loading.events, [*pairs, (np.sin(t) + t**2, np.cos(3 * t) * t)]


def _loadings():
    rows = [load_design(PROBLEMS / "paper" / "table2" / f"row{r:02d}.yaml") for r in (3, 10, 20, 25)]
    return [simulate(d) for d in [*rows, *random_designs(6, seed=12)]]


def _laid_integral(fn, laid, f, g):
    """The quadrature function's integral at every state, as ``PathQuadrature.integral`` fills it."""
    total = np.zeros(len(f))
    total[laid.order] = np.asarray(fn(laid.x, laid.first, laid.last, np.r_[f[laid.order], np.zeros(laid.capacity -
                                   laid.m)], np.r_[g[laid.order], np.zeros(laid.capacity - laid.m)])).ravel()[:laid.m]
    return total


def test_the_quadrature_function_is_numpys_path_integral_bit_for_bit():
    """On loadings of every kind the tests load (lock events splitting the path into runs, exact
    states at repeated tensions), ``quadrature_function`` (CasADi's virtual machine here) gives
    numpy's integrals to the last bit; runs of fewer than 4 knots (joints that lock a step or two
    apart) keep to numpy's path."""
    compared = 0
    for loading in _loadings():
        control, events, pairs = _pairs(loading)
        numpy_path = PathQuadrature(control, events, compiled=False)
        if min(map(len, numpy_path.runs)) < 4:
            continue
        capacity = _LaidEnd.capacity_of(numpy_path.runs)
        laid = _LaidEnd(control, numpy_path.runs, capacity)
        fn = quadrature_function(capacity)
        for f, g in pairs:
            ours = numpy_path.integral(f, g)
            visited = np.unique(laid.order)
            assert np.array_equal(_laid_integral(fn, laid, f, g)[visited], ours[visited])
            compared += 1
    assert compared >= 20
    lam = np.linspace(0.0, 1.0, 12)
    short = PathQuadrature(lam, ["start", *["step"] * 8, "lock PIP", "step", "lock DIP"])
    assert short._laid is None and min(map(len, short.runs)) < 4


@pytest.mark.slow
def test_the_compiled_quadrature_is_numpys_bit_for_bit(tmp_path):
    """The same, compiled to machine code (``TPSOPT_JIT=1``: built before use, as the cache has it
    on any run after a capacity's first): ``PathQuadrature`` takes the compiled path."""
    loadings = _loadings()[:4]
    with run_with(Settings(jit=True, cache=tmp_path)):
        for loading in loadings:
            control, events, pairs = _pairs(loading)
            compiled = PathQuadrature(control, events)
            assert compiled._laid is not None and is_compiled(compiled._laid.quadrature.fn)
            for f, g in pairs:
                assert np.array_equal(compiled.integral(f, g), PathQuadrature(control, events, compiled=False)
                                      .integral(f, g))


def test_a_simulate_process_loads_no_scipy():
    """The command a designer runs most starts without scipy (its import is a third of a second)."""
    code = ("import runpy, sys; sys.argv = ['tpsopt', 'simulate', sys.argv[1]]\n"
            "try:\n    runpy.run_module('tpsopt', run_name='__main__')\nexcept SystemExit as e:\n    code = e.code\n"
            "print('status', code, 'scipy', any(m.split('.')[0] == 'scipy' for m in sys.modules), file=sys.stderr)")
    done = subprocess.run([sys.executable, "-c", code, str(PROBLEMS / "paper" / "table2" / "row04.yaml")],
                          capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert "status 0 scipy False" in done.stderr, done.stderr[-2000:]
