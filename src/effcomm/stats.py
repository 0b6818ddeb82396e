"""Summary statistics with their uncertainty."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

__all__ = ["Estimate", "binomial_estimate", "mean_estimate"]

_Z95 = 1.959963984540054


class Estimate(NamedTuple):
    """An estimate, the half-width of its 95% interval, and its sample size."""

    value: float
    ci95: float
    n: int


def mean_estimate(samples: np.ndarray) -> Estimate:
    """Sample mean and the normal-approximation 95% half-width ``1.96 s / sqrt(n)``."""
    x = np.asarray(samples, dtype=np.float64).ravel()
    if x.size == 0:
        raise ValueError("samples must not be empty")
    sd = x.std(ddof=1) if x.size > 1 else 0.0
    return Estimate(float(x.mean()), float(_Z95 * sd / math.sqrt(x.size)), int(x.size))


def binomial_estimate(errors: int, trials: int) -> Estimate:
    """Error rate ``errors / trials`` with the normal-approximation 95% half-width."""
    if trials <= 0:
        raise ValueError(f"trials must be >= 1, got {trials}")
    p = errors / trials
    return Estimate(p, _Z95 * math.sqrt(p * (1.0 - p) / trials), int(trials))
