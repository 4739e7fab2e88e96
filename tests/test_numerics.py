"""tpsopt's own small numerical routines, each against the library routine it stands in for (so
that a loading imports neither ``scipy.optimize`` nor ``scipy.interpolate``): Brent's method
against ``scipy.optimize.brentq`` trial for trial, the not-a-knot spline against
``scipy.interpolate.CubicSpline`` (1e-12 relative), and a ``simulate`` process that loads no scipy.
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
from tpsopt.solvers.actuation import not_a_knot_slopes, path_integral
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


def test_a_simulate_process_loads_no_scipy():
    """The command a designer runs most starts without scipy (its import is a third of a second)."""
    code = ("import runpy, sys; sys.argv = ['tpsopt', 'simulate', sys.argv[1]]\n"
            "try:\n    runpy.run_module('tpsopt', run_name='__main__')\nexcept SystemExit as e:\n    code = e.code\n"
            "print('status', code, 'scipy', any(m.split('.')[0] == 'scipy' for m in sys.modules), file=sys.stderr)")
    done = subprocess.run([sys.executable, "-c", code, str(PROBLEMS / "paper" / "table2" / "row04.yaml")],
                          capture_output=True, text=True, cwd=ROOT, timeout=600)
    assert "status 0 scipy False" in done.stderr, done.stderr[-2000:]
