"""``tpsopt.solvers.calls.Direct``: a CasADi function called through its buffers gives what the
plain call gives (exactly: the same evaluation on the same doubles), for every shape the loading
passes, and never mixes two threads' calls."""

from __future__ import annotations

import threading

import casadi as ca
import numpy as np
import pytest

from tpsopt.solvers.calls import Direct


def _function():
    x, p, t = ca.SX.sym("x", 3), ca.SX.sym("p", 2), ca.SX.sym("t")
    sparse = ca.SX(4, 1)
    sparse[2] = x[0] * t  # a result with structural zeros
    return ca.Function("f", [x, p, t], [ca.sin(x) * p[0] + t, ca.dot(x, x) + p[1], sparse])


def _plain(fn, *args):
    return [np.asarray(r, dtype=float) for r in fn(*args)]


@pytest.mark.parametrize("columns", [1, 5])
def test_direct_calls_equal_plain_ones(columns):
    fn, rng = _function(), np.random.default_rng(0)
    x = rng.normal(size=(3, columns)) if columns > 1 else rng.normal(size=3)
    p, t = rng.normal(size=2), rng.normal(size=(1, columns)) if columns > 1 else 0.7
    got, want = Direct(fn, numbers=(1,) if columns == 1 else ())(x, p, t), _plain(fn, x, p, t)
    for g, w in zip(got, want, strict=True):
        np.testing.assert_array_equal(np.asarray(g, dtype=float).reshape(w.shape), w)
    if columns == 1:
        assert isinstance(got[1], float)  # a 1 x 1 result asked for as a number
    assert got[2].shape == (4, columns)  # the rest as the plain call's matrices


def test_a_call_whose_last_argument_has_columns_is_mapped_after_the_first_are_written():
    """The declared shapes are written into the buffers as they come; a later argument with more
    columns (one tension per state) sends the call to the map: reference, the plain call."""
    fn, rng = _function(), np.random.default_rng(1)
    x, p, t = rng.normal(size=3), rng.normal(size=2), rng.normal(size=(1, 4))
    direct = Direct(fn)
    direct(rng.normal(size=3), rng.normal(size=2), 0.3)  # (the buffers hold another call's values)
    for g, w in zip(direct(x, p, t), _plain(fn, x, p, t), strict=True):
        np.testing.assert_array_equal(np.asarray(g, dtype=float).reshape(w.shape), w)


def test_an_unusual_shape_goes_to_the_plain_call():
    fn = _function()
    wrong = np.ones(4)  # four rows where three are declared: CasADi's own error
    with pytest.raises(RuntimeError):
        Direct(fn)(wrong, np.ones(2), 0.0)


def test_two_threads_never_mix_their_calls():
    x = ca.SX.sym("x", 50)
    direct = Direct(ca.Function("g", [x], [ca.sin(x) * 3 + ca.cumsum(x)]))
    wrong = []

    def work(seed):
        rng = np.random.default_rng(seed)
        for _ in range(2000):
            a = rng.normal(size=50)
            if not np.array_equal(direct(a).ravel(), np.asarray(ca.sin(a) * 3 + np.cumsum(a)).ravel()):
                wrong.append(seed)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not wrong
