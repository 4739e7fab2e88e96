"""Fingers from hand measurements, and hand-length populations.

Phalanx lengths are shares of hand length (wrist crease to the tip of the middle finger) from
Buchholz, Armstrong and Goldstein (1992), "Anthropometric data for describing the kinematics of
the human hand", Ergonomics 35(3), 261-273, their table of segment lengths as fractions of hand
length (joint centre to joint centre; the distal segment to the fingertip). Their model makes
each segment proportional to hand length, for adult hands of either sex. The values below are
those widely reproduced from that table; this project could not check them against the paper
itself (see the documentation's design-file guide). The regressions give lengths only: the bone width (the phalanx's
palmar-dorsal thickness in the model), the flexure length and the ground pulley scale from the
paper's Table 1 finger by geometric similarity (the assumption, stated, not a regression).
"""

from __future__ import annotations

# Buchholz et al. (1992): proximal, middle and distal phalanx lengths as fractions of hand length.
BUCHHOLZ_1992 = {
    "index": (0.245, 0.143, 0.097),
    "middle": (0.266, 0.170, 0.108),
    "ring": (0.244, 0.165, 0.107),
    "little": (0.204, 0.117, 0.093),
}
DIGITS = tuple(BUCHHOLZ_1992)


def digit_lengths_mm(hand_length_mm: float, digit: str) -> tuple[float, float, float]:
    """Proximal, middle and distal phalanx lengths (mm) of a digit of a hand this long (mm)."""
    return tuple(share * hand_length_mm for share in BUCHHOLZ_1992[digit])


def similarity_scale(lengths_mm, reference_lengths_mm) -> float:
    """How many times the reference finger this finger is (ratio of the summed phalanx lengths):
    the factor by which its bone width, flexure length and ground pulley follow the reference's."""
    return sum(lengths_mm) / sum(reference_lengths_mm)


def normal_percentiles(mean: float, sd: float, percentiles) -> tuple[float, ...]:
    """The percentiles (0-100, exclusive) of a normal distribution, in its units."""
    from scipy.stats import norm

    return tuple(float(mean + sd * norm.ppf(p / 100.0)) for p in percentiles)


def sampled(kind: str, parameters: dict, samples: int, seed: int) -> tuple[float, ...]:
    """``samples`` values drawn with ``seed`` from a ``normal`` (mean, sd) or ``uniform`` (low,
    high) distribution, sorted."""
    import numpy as np

    rng = np.random.default_rng(seed)
    if kind == "normal":
        values = rng.normal(parameters["mean"], parameters["sd"], samples)
    else:
        values = rng.uniform(parameters["low"], parameters["high"], samples)
    return tuple(sorted(float(v) for v in values))
