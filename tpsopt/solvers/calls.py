"""Calling a CasADi function from numpy without CasADi's Python conversions.

A plain call (``fn(x, p, ...)``) turns every argument into a ``DM`` and every result back, about
70 microseconds a call on this project's machine even for a function that runs in one; a loading
makes a dozen such calls and a solve thousands. :class:`Direct` evaluates through the function's
own buffers (``Function.buffer``: its arguments and results are numpy arrays it reads and writes
in place), 10-35 microseconds with the copies on this machine (a third less where every argument
has its declared shape: written straight into the buffers), and gives the same numbers: the same
machine code or virtual machine runs, on the same doubles.

It accepts what the loading passes a function: each argument of its declared shape (a number for
a scalar, a flat array for a column), or with a whole multiple of its columns, one evaluation per
block of columns (CasADi's own rule for such a call: arguments of the declared shape are shared
by every evaluation; ``Function.map`` with those as its shared inputs, built once per count and
set of them). Anything else goes to the plain
call, which explains itself. The buffers are a function's own, so one call at a time uses them
(a lock: the explorer checks a design on one thread while it evaluates another on a second).
"""

from __future__ import annotations

import threading

import casadi as ca
import numpy as np


class Direct:
    """``fn`` called through its buffers: numpy arrays in, two-dimensional numpy arrays out, as
    the plain call would give them (``fn`` is kept as ``.fn``); the results at the indices
    ``numbers`` (each 1 x 1, such as a residual's norm) as floats."""

    def __init__(self, fn: ca.Function, numbers: tuple[int, ...] = ()):
        self.fn = fn
        self._maps: dict = {1: _Buffers(fn, numbers)}  # 1, then (count, shared inputs) -> a map's
        self._shapes = [(fn.size1_in(i), fn.size2_in(i)) for i in range(fn.n_in())]

    def __call__(self, *args):
        if len(args) != len(self._shapes):
            return self.fn(*args)
        one = self._maps[1]
        with one.lock:  # each argument of its declared shape (the loading's calls): written in at once
            if one.fill(args, self._shapes):
                return one.collect()
        arrays, count = [], 1
        for value, (rows, cols) in zip(args, self._shapes, strict=True):
            a = np.asarray(value, dtype=float)
            if a.ndim < 2:  # a number, or a flat array: a column (as CasADi reads them)
                a = a.reshape(-1, 1)
            if a.shape[0] != rows or cols == 0 or a.shape[1] % cols:
                return self.fn(*args)
            blocks = a.shape[1] // cols
            if blocks != 1 and count not in (1, blocks):
                return self.fn(*args)
            count = max(count, blocks)
            arrays.append(a)
        if count == 1:
            return self._maps[1].evaluate(arrays)
        # the arguments of the declared shape are the map's shared inputs (not copied per evaluation)
        shared = tuple(i for i, (a, (_, cols)) in enumerate(zip(arrays, self._shapes, strict=True))
                       if a.shape[1] != cols * count)
        key = (count, shared)
        if key not in self._maps:
            if len(self._maps) > 32:  # the counts a run uses are few; never grow without end
                self._maps = {1: self._maps[1]}
            self._maps[key] = _Buffers(self.fn.map(f"{self.fn.name()}_map", "serial", count, list(shared), []), ())
        return self._maps[key].evaluate(arrays)


class _Buffers:
    """One function's argument and result buffers, bound once; dense views of sparse patterns."""

    def __init__(self, fn: ca.Function, numbers: tuple[int, ...]):
        self.numbers = numbers
        self.buffer, self.run = fn.buffer()
        self.args = [np.zeros(fn.nnz_in(i)) for i in range(fn.n_in())]
        self.results = [np.zeros(fn.nnz_out(i)) for i in range(fn.n_out())]
        self.arg_index = [_nonzeros(fn.sparsity_in(i)) for i in range(fn.n_in())]
        self.result_index = [_nonzeros(fn.sparsity_out(i)) for i in range(fn.n_out())]
        self.result_shapes = [(fn.size1_out(i), fn.size2_out(i)) for i in range(fn.n_out())]
        for i, a in enumerate(self.args):
            self.buffer.set_arg(i, memoryview(a))
        for i, r in enumerate(self.results):
            self.buffer.set_res(i, memoryview(r))
        self.lock = threading.Lock()

    def evaluate(self, arrays):
        with self.lock:
            return self._evaluate(arrays)

    def fill(self, values, shapes) -> bool:
        """Write each value into its buffer where every one has its declared shape (a number or a
        flat array for a column); False, some written, where one has not."""
        for target, value, (rows, cols), index in zip(self.args, values, shapes, self.arg_index, strict=True):
            a = np.asarray(value, dtype=float)
            if cols == 0 or a.shape != (rows, cols) and (a.ndim > 1 or cols != 1 or a.size != rows):
                return False
            flat = a.ravel(order="F")
            target[:] = flat if index is None else flat[index]
        return True

    def _evaluate(self, arrays):
        for target, a, index in zip(self.args, arrays, self.arg_index, strict=True):
            flat = a.ravel(order="F")
            target[:] = flat if index is None else flat[index]
        return self.collect()

    def collect(self):
        """Run on what the buffers hold; the results as :class:`Direct` gives them."""
        self.run()
        out = []
        for k, (values, index, shape) in enumerate(zip(self.results, self.result_index, self.result_shapes,
                                                       strict=True)):
            if k in self.numbers:
                out.append(float(values[0]) if values.size else 0.0)
                continue
            full = values.copy() if index is None else _scatter(values, index, shape)
            out.append(full.reshape(shape, order="F"))
        return out[0] if len(out) == 1 else tuple(out)


def _nonzeros(sparsity: ca.Sparsity):
    """Column-major positions of a pattern's entries, or None where it is dense."""
    return None if sparsity.is_dense() else np.array(sparsity.find(), dtype=int)


def _scatter(values, index, shape):
    full = np.zeros(shape[0] * shape[1])
    full[index] = values
    return full
