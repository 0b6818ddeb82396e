"""``Data/ch_coding_crossings.csv``: the SNR at which each column's BLER crosses a target.

A crossing CSV (:attr:`~effcomm.experiments.registry.CsvSpec.crossing_bler`) holds BLERs on
fine SNR steps around the target, each on the fidelity's fixed number of blocks. Per column, the
crossing is where a quadratic in SNR, fitted to log BLER over all the CSV's points (weighted
least squares, weights 1 / var(log BLER)), first reaches the target: over a few tenths of a dB
the curves are nearly log-linear, and a fit over every point is far less noisy than the two
points that bracket the target (on 10^5 blocks their log difference over 0.1 dB is a third
noise: the two-point bootstrap covered the true crossing in 91% of 400 replications when we
tried it; tests/experiments/test_crossing.py checks the fit's 95%).
Its 95% interval is a parametric bootstrap of every point, each drawn from a normal law with
the CSV's ``_CI95`` half-width (binomial for one seed, the t-interval over seeds for several),
refitted per draw. ``GAP_TO_BEST_DB`` is the distance to the reference column
(BEST FOUND CODE (ML)) with the interval of the same bootstrap, both curves drawn independently:
a column is "within X dB of the best found code" when ``GAP_CI95_HI <= X``.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import NamedTuple

import numpy as np

from effcomm.io import atomic_write

__all__ = [
    "CROSSINGS_FILE",
    "CROSSINGS_HEADER",
    "REFERENCE_COLUMN",
    "CrossingRow",
    "crossing_draws",
    "crossing_rows",
    "read_crossings",
    "write_crossings",
]

CROSSINGS_FILE = "ch_coding_crossings.csv"
#: the column every gap is measured to.
REFERENCE_COLUMN = "BEST FOUND CODE (ML)"
#: bootstrap draws per crossing; the generator is seeded, so the file is reproducible.
DRAWS = 4000


class CrossingRow(NamedTuple):
    """One row of ``ch_coding_crossings.csv`` (dB; NaN where the curve does not cross)."""

    FILE: str
    COLUMN: str
    TARGET_BLER: float
    SNR_DB: float
    SNR_CI95_LO: float
    SNR_CI95_HI: float
    GAP_TO_BEST_DB: float
    GAP_CI95_LO: float
    GAP_CI95_HI: float


CROSSINGS_HEADER = list(CrossingRow._fields)


def _fit_crossing(x: np.ndarray, logp: np.ndarray, w: np.ndarray, target: float) -> np.ndarray:
    """First SNR at which the weighted least-squares quadratic (a line under 4 points) of
    ``logp`` on ``x`` reaches ``log(target)``, per column of ``logp`` (``x``, ``w``: ``[n]``;
    ``logp``: ``[n, draws]``); ``+inf`` where the fit stays above it on ``x``'s range,
    ``-inf`` where it is already below at the first point (so that percentiles of draws that
    leave the range stay on the right side)."""
    u = x - x.mean()
    degree = 2 if x.size >= 4 else 1
    design = np.stack([u**k for k in range(degree + 1)], 1)  # [n, degree + 1]
    sw = np.sqrt(w)[:, None]
    coef = np.linalg.lstsq(design * sw, logp * sw, rcond=None)[0]  # [degree + 1, draws]
    grid = np.linspace(u[0], u[-1], 1201)
    f = np.stack([grid**k for k in range(degree + 1)], 1) @ coef - math.log(target)  # [G, d]
    below = f <= 0
    first = below.argmax(0)
    out = np.where(below.any(0), -math.inf, math.inf)
    cols = np.flatnonzero(below.any(0) & (first > 0))
    j = first[cols]
    f0, f1 = f[j - 1, cols], f[j, cols]
    out[cols] = grid[j - 1] + f0 / (f0 - f1) * (grid[j] - grid[j - 1]) + x.mean()
    return out


def crossing_draws(
    xs: list[float], bler: list[float], ci95: list[float] | None, target: float,
    rng: np.random.Generator, draws: int = DRAWS,
) -> tuple[float, np.ndarray]:  # fmt: skip
    """The SNR at BLER ``target`` and ``draws`` bootstrap replicates of it.

    Args:
        xs: ``[n]`` SNRs (dB), increasing.
        bler: ``[n]`` BLERs (NaN: not computed).
        ci95: ``[n]`` 95% half-widths of ``bler`` (None or NaN: exact).
        target: the BLER to cross.

    Returns:
        ``(snr, replicates [draws])``; ``(nan, [nan] * draws)`` unless the computed points lie
        on both sides of ``target``; a replicate whose fit does not reach the target on the
        range is ``+inf`` (``-inf``: below it at the first point).
    """
    if not 0.0 < target < 1.0:
        raise ValueError(f"target must be in (0, 1), got {target}")
    p = np.asarray(bler, dtype=np.float64)
    sd = np.zeros_like(p) if ci95 is None else np.nan_to_num(np.asarray(ci95, float)) / 1.96
    keep = np.flatnonzero(np.isfinite(p) & (p > 0))
    p, sd, x = p[keep], sd[keep], np.asarray(xs, dtype=np.float64)[keep]
    if x.size < 2 or not (p <= target).any() or not (p > target).any():
        return math.nan, np.full(draws, math.nan)
    # weights 1 / var(log p) by the delta method; exact points (no interval) weigh alike
    rel = sd / p
    w = 1.0 / np.maximum(rel, 1e-6) ** 2 if (rel > 0).all() else np.ones_like(p)
    snr = float(_fit_crossing(x, np.log(p)[:, None], w, target)[0])
    snr = snr if math.isfinite(snr) else math.nan
    tiny = 1e-12  # a draw at or below zero would put log BLER at -inf
    d = np.maximum(rng.normal(p[:, None], sd[:, None], (p.size, draws)), tiny)
    return snr, _fit_crossing(x, np.log(d), w, target)


def _interval(v: np.ndarray) -> tuple[float, float]:
    """The 2.5 and 97.5 percentiles of ``v`` (infinite where draws leave the range; NaN if any
    draw is NaN)."""
    if np.isnan(v).any():
        return math.nan, math.nan
    # order statistics, not interpolation between them (inf - inf would be NaN): the outer ones
    lo = np.percentile(v, 2.5, method="lower")
    hi = np.percentile(v, 97.5, method="higher")
    return float(lo), float(hi)


def crossing_rows(
    file: str, xs: list[float], table: dict[str, list[float]], target: float, seed: int = 0,
    draws: int = DRAWS,
) -> list[CrossingRow]:  # fmt: skip
    """A row per column of one crossing CSV's table (``table``: column -> ``[n]`` BLERs, with
    ``<name>_CI95``), the reference's first, each interval from ``draws`` bootstrap draws; the
    same ``seed`` gives the same rows."""
    rng = np.random.default_rng(seed)
    names = [c for c in table if not c.endswith("_CI95")]
    names.sort(key=lambda c: c != REFERENCE_COLUMN)
    crossed = {c: crossing_draws(xs, table[c], table.get(f"{c}_CI95"), target, rng, draws)
               for c in names}  # fmt: skip
    ref = crossed.get(REFERENCE_COLUMN)
    rows = []
    for c in names:
        snr, boot = crossed[c]
        lo, hi = _interval(boot)
        gap = glo = ghi = math.nan
        if ref is not None and c != REFERENCE_COLUMN:
            gap = snr - ref[0]
            glo, ghi = _interval(boot - ref[1])
        rows.append(CrossingRow(file, c, target, snr, lo, hi, gap, glo, ghi))
    return rows


def write_crossings(data_dir: Path, rows: list[CrossingRow]) -> Path:
    """Write ``data_dir/ch_coding_crossings.csv`` (atomically) from ``rows``."""

    def fmt(v: float) -> str:
        return "nan" if math.isnan(v) else f"{v:.4f}"

    def write(tmp: Path) -> None:
        with tmp.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(CROSSINGS_HEADER)
            w.writerows([[r.FILE, r.COLUMN, f"{r.TARGET_BLER:g}", *map(fmt, r[3:])] for r in rows])

    return atomic_write(Path(data_dir) / CROSSINGS_FILE, write)


def read_crossings(path: Path) -> list[CrossingRow]:
    """The rows of a ``ch_coding_crossings.csv``.

    Raises:
        ValueError: a file whose header is not :data:`CROSSINGS_HEADER`, or a row that is not
            a row of it.
    """
    with Path(path).open(newline="") as f:
        rows = list(csv.reader(f))
    if not rows or rows[0] != CROSSINGS_HEADER:
        raise ValueError(f"{path}: header is not {','.join(CROSSINGS_HEADER)}")
    n = len(CROSSINGS_HEADER)
    if any(len(r) != n for r in rows[1:]):
        raise ValueError(f"{path}: a row without {n} fields")
    return [CrossingRow(r[0], r[1], *map(float, r[2:])) for r in rows[1:]]
