"""Scrambled Sobol points, from scipy's direction numbers, without importing ``scipy.stats``.

``scipy.stats.qmc.Sobol`` is the reference (``tests/test_screen.py`` checks the unscrambled points
against it bit for bit), but importing ``scipy.stats`` costs 0.6-1.0 s, more than half of an
orthosis solve. The points are Bratley and Fox's gray-code construction on the Joe and Kuo
direction numbers scipy ships (``_sobol_direction_numbers.npz``), scrambled as scipy scrambles
them: a random linear matrix scramble of the direction numbers and a random digital shift, which
keep the points a (t, s)-sequence in base 2.
"""

from __future__ import annotations

import importlib.util
from functools import lru_cache
from pathlib import Path

import numpy as np

BITS = 30
MAX_DIMENSION = 21201


@lru_cache(maxsize=1)
def _table():
    """scipy's primitive polynomials and initial direction numbers (Joe and Kuo, 21,201 dimensions)."""
    spec = importlib.util.find_spec("scipy")
    folder = Path(spec.submodule_search_locations[0]) / "stats"
    with np.load(folder / "_sobol_direction_numbers.npz") as data:
        return data["poly"].astype(np.int64), data["vinit"].astype(np.int64)


def direction_numbers(dimension: int) -> np.ndarray:
    """(dimension, BITS) direction numbers v[j, k], integers of BITS bits."""
    if not 1 <= dimension <= MAX_DIMENSION:
        raise ValueError(f"Sobol dimension must be 1 to {MAX_DIMENSION}; got {dimension}")
    poly, vinit = _table()
    v = np.zeros((dimension, BITS), dtype=np.int64)
    v[0] = 1 << np.arange(BITS - 1, -1, -1)
    for j in range(1, dimension):
        p = int(poly[j])
        s = p.bit_length() - 1
        for k in range(min(s, BITS)):
            v[j, k] = int(vinit[j, k]) << (BITS - 1 - k)
        for k in range(s, BITS):
            value = v[j, k - s] ^ (v[j, k - s] >> s)
            for lag in range(1, s):
                if (p >> (s - lag)) & 1:
                    value ^= v[j, k - lag]
            v[j, k] = value
    return v


def _scrambled(v: np.ndarray, rng) -> tuple[np.ndarray, np.ndarray]:
    """Direction numbers after a random lower-triangular (unit diagonal) linear scramble, and a
    random digital shift per dimension."""
    dimension = v.shape[0]
    msb_first = 1 << np.arange(BITS - 1, -1, -1)
    out = np.zeros_like(v)
    for j in range(dimension):
        lower = np.tril(rng.integers(0, 2, size=(BITS, BITS)), -1) + np.eye(BITS, dtype=np.int64)
        bits = (v[j][:, None] & msb_first[None, :]) > 0  # (k, bit i) with bit 0 the most significant
        mixed = (bits.astype(np.int64) @ lower.T) % 2
        out[j] = mixed @ msb_first
    shift = rng.integers(0, 1 << BITS, size=dimension, dtype=np.int64)
    return out, shift


def sobol(dimension: int, count: int, seed: int | None = 0, scramble: bool = True, indices=None) -> np.ndarray:
    """The first ``count`` points of a (scrambled) Sobol sequence in [0, 1)^dimension, or the
    points at ``indices`` (each point is computed from its own index: a sweep's chunk asks for
    its own points only).

    Parameters
    ----------
    dimension, count : int
    seed : int, optional
        Seeds the scramble (numpy's default generator).
    scramble : bool
        Unscrambled points equal ``scipy.stats.qmc.Sobol(dimension, scramble=False)``'s.
    indices : sequence of int, optional
        Which points of the sequence (``count`` is then ignored).

    Returns
    -------
    numpy.ndarray
        (count or len(indices), dimension); the first 2^m points of each dimension fill its 2^m
        equal bins once each.
    """
    v = direction_numbers(dimension)
    shift = np.zeros(dimension, dtype=np.int64)
    if scramble:
        v, shift = _scrambled(v, np.random.default_rng(seed))
    n = np.arange(count, dtype=np.int64) if indices is None else np.asarray(indices, dtype=np.int64)
    gray = n ^ (n >> 1)
    points = np.zeros((len(n), dimension), dtype=np.int64)
    for k in range(BITS):
        on = ((gray >> k) & 1).astype(bool)
        points[on] ^= v[:, k]
    return (points ^ shift) / float(1 << BITS)
