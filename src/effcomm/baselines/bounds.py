"""Finite-blocklength limits of the BLER plots, and the SNR gain between two BLER curves.

SNR is the paper's: signal power 1 per channel use (``||x||^2 = n``), noise variance
``sigma^2 = 10^(-snr_db/10)`` per channel use.

* :func:`sp59_bler`: Shannon's 1959 sphere-packing bound for equal-energy codes (every codeword
  on the sphere of radius ``sqrt(n)``, as the paper's power normalisation makes them). With
  ``K`` codewords, the best conceivable decoding regions are cones of solid-angle fraction
  ``1/K``; the error probability is at least ``Q(theta)``, the probability that the noise moves
  ``x`` out of the cone of half-angle ``theta`` around it, where ``Omega(theta) / Omega(pi) = 1/K``.
  Computed exactly (numerical quadrature over the noise component along ``x``, with the
  chi-square law of the orthogonal part): a lower bound for every code of that size.
* :func:`normal_approx_bler`: the Polyanskiy-Poor-Verdu normal approximation for the AWGN
  channel, ``log K = n C - sqrt(n V) Q^{-1}(eps) + (1/2) log n``, solved for ``eps``. An
  approximation, neither a limit nor a target at ``n = 7``.
* :func:`snr_gain_db`: average horizontal distance between two BLER curves (dB of SNR saved at
  equal BLER).
* :func:`bler_ratio_gain_db`: average vertical distance between two BLER curves on the same SNR
  grid, ``mean_i 10 log10(bler_b[i] / bler_a[i])`` (dB of BLER ratio at equal SNR), and
  :func:`bler_ratio_gain_ci95`, its Monte-Carlo 95% half-width. The paper reports "average
  gains" without saying which of the two it means (docs/results.md compares both).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import integrate, optimize, special, stats

from effcomm.checks import check_finite, check_python_int

__all__ = [
    "bler_ratio_gain_ci95",
    "bler_ratio_gain_db",
    "cone_half_angle",
    "normal_approx_bler",
    "snr_at_bler",
    "snr_gain_db",
    "sp59_bler",
]


def _check(n: int, num_codewords: int) -> None:
    check_python_int("n", n, 2)
    check_python_int("num_codewords", num_codewords, 2)


def _solid_angle_fraction(theta: float, n: int) -> float:
    """Fraction of the sphere in R^n inside a cone of half-angle ``theta``:
    ``int_0^theta sin^(n-2) / int_0^pi sin^(n-2)``, via the regularised incomplete beta."""
    # With u = sin^2, the integral up to theta <= pi/2 is I_{sin^2 theta}((n-1)/2, 1/2) / 2.
    half = 0.5 * special.betainc((n - 1) / 2, 0.5, math.sin(theta) ** 2)
    return half if theta <= math.pi / 2 else 1.0 - half


def cone_half_angle(n: int = 7, num_codewords: int = 16) -> float:
    """``theta`` in radians with solid-angle fraction ``1 / num_codewords`` in ``R^n``."""
    _check(n, num_codewords)
    target = 1.0 / num_codewords
    return optimize.brentq(
        lambda t: _solid_angle_fraction(t, n) - target, 1e-12, math.pi - 1e-12, xtol=1e-14
    )


def sp59_bler(snr_db: float, n: int = 7, num_codewords: int = 16) -> float:
    """Shannon's SP59 lower bound on the BLER of any ``num_codewords``-word equal-energy code.

    ``P(angle(x + z, x) > theta)`` with ``||x|| = sqrt(n)``, ``z ~ N(0, sigma^2 I_n)``. Write
    ``z = z_1 e_x + z_perp``: with ``s = sqrt(n) + z_1``, the angle exceeds ``theta < pi/2`` when
    ``s <= 0`` or ``||z_perp||^2 > tan^2(theta) s^2``, and ``||z_perp||^2 / sigma^2`` is
    chi-square with ``n - 1`` degrees of freedom. One quadrature over ``z_1``.

    Args:
        snr_db: SNR per channel use (paper definition), finite.
        n: blocklength (channel uses), >= 2.
        num_codewords: code size K, >= 2.

    Returns:
        The bound, a probability in [0, 1].
    """
    _check(n, num_codewords)
    sigma = math.sqrt(10.0 ** (-check_finite("snr_db", snr_db) / 10.0))
    theta = cone_half_angle(n, num_codewords)
    a = math.sqrt(n)
    chi2 = stats.chi2(n - 1)
    t2 = math.tan(theta) ** 2

    if theta <= math.pi / 2:

        def inner(s: float) -> float:  # s = a + z_1 > 0
            return chi2.sf(t2 * s * s / sigma**2) * stats.norm.pdf((s - a) / sigma) / sigma

        upper = a + 40 * sigma
        body, _ = integrate.quad(inner, 0.0, upper, limit=200, epsabs=1e-15, epsrel=1e-10)
        return min(1.0, float(stats.norm.cdf(-a / sigma) + body))

    def inner_obtuse(s: float) -> float:  # s < 0: in the cone's complement iff ||z_perp|| < ...
        return chi2.sf(t2 * s * s / sigma**2) * stats.norm.pdf((s - a) / sigma) / sigma

    body, _ = integrate.quad(inner_obtuse, -a - 40 * sigma, 0.0, limit=200)
    return min(1.0, float(stats.norm.cdf(-a / sigma) - body))


def normal_approx_bler(snr_db: float, n: int = 7, num_codewords: int = 16) -> float:
    """PPV normal approximation of the best BLER of an ``(n, K)`` code on the AWGN channel.

    ``eps = Q((n C - log K + (1/2) log n) / sqrt(n V))`` with ``C = (1/2) ln(1 + P)`` and
    ``V = P (P + 2) / (2 (P + 1)^2)`` (nats), ``P`` the linear SNR.
    """
    _check(n, num_codewords)
    P = 10.0 ** (check_finite("snr_db", snr_db) / 10.0)
    C = 0.5 * math.log1p(P)
    V = P * (P + 2) / (2 * (P + 1) ** 2)
    arg = (n * C - math.log(num_codewords) + 0.5 * math.log(n)) / math.sqrt(n * V)
    return float(stats.norm.sf(arg))


def _snr_at_log_bler(snr: np.ndarray, log_bler: np.ndarray, levels: np.ndarray) -> np.ndarray:
    # SNR as a function of log BLER by linear interpolation; np.interp needs increasing x.
    order = np.argsort(log_bler)
    return np.interp(levels, log_bler[order], snr[order])


def _clean_curve(snr: Sequence[float], bler: Sequence[float], name: str):
    s = np.asarray(snr, dtype=np.float64)
    b = np.asarray(bler, dtype=np.float64)
    if s.shape != b.shape or s.ndim != 1:
        raise ValueError(f"snr_{name} and bler_{name} must be 1-D of the same length")
    keep = np.isfinite(s) & np.isfinite(b) & (b > 0)
    s, b = s[keep], b[keep]
    if s.size < 2:
        raise ValueError(f"curve {name} needs >= 2 points with BLER > 0")
    order = np.argsort(s)
    s, lb = s[order], np.log(b[order])
    if np.any(np.diff(lb) >= 0):
        raise ValueError(f"bler_{name} must decrease strictly with SNR")
    return s, lb


def snr_gain_db(
    snr_a: Sequence[float],
    bler_a: Sequence[float],
    snr_b: Sequence[float],
    bler_b: Sequence[float],
    num_levels: int = 256,
) -> float:
    """How many dB less SNR curve a needs than curve b, averaged over equal-BLER levels.

    Each curve is read as SNR against log BLER (linear interpolation between its points); the
    gain ``snr_b(L) - snr_a(L)`` is averaged over ``num_levels`` levels ``L`` evenly spaced in
    log BLER over the range both curves span. Positive when a is better. Points with BLER 0 are
    dropped; each curve must decrease strictly.

    Raises:
        ValueError: bad curves, or curves whose BLER ranges do not overlap.
    """
    sa, la = _clean_curve(snr_a, bler_a, "a")
    sb, lb = _clean_curve(snr_b, bler_b, "b")
    lo, hi = max(la.min(), lb.min()), min(la.max(), lb.max())
    if not lo < hi:
        raise ValueError("the two curves' BLER ranges do not overlap")
    levels = np.linspace(lo, hi, num_levels)
    return float(np.mean(_snr_at_log_bler(sb, lb, levels) - _snr_at_log_bler(sa, la, levels)))


def snr_at_bler(snr: Sequence[float], bler: Sequence[float], target: float) -> float:
    """The SNR at which a curve reaches BLER ``target`` (linear in log BLER between points);
    NaN when ``target`` lies outside the curve's range."""
    s, lb = _clean_curve(snr, bler, "a")
    lt = math.log(target)
    if not lb.min() <= lt <= lb.max():
        return math.nan
    return float(_snr_at_log_bler(s, lb, np.array([lt]))[0])


_DB_PER_NEPER = 10.0 / math.log(10.0)


def _bler_array(name: str, bler: Sequence[float]) -> np.ndarray:
    b = np.asarray(bler, dtype=np.float64)
    if b.ndim != 1:
        raise ValueError(f"{name} must be 1-D (one BLER per SNR point), got shape {b.shape}")
    bad = ~np.isnan(b) & ~((b >= 0) & (b <= 1))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"{name} must be in [0, 1] (NaN for a missing point), got {b[i]!r} at index {i}"
        )
    return b


def _ratio_points(bler_a: Sequence[float], bler_b: Sequence[float]):
    a, b = _bler_array("bler_a", bler_a), _bler_array("bler_b", bler_b)
    if a.shape != b.shape:
        raise ValueError(
            f"bler_a and bler_b must have one value per SNR point of the same grid, got "
            f"{a.size} and {b.size} values"
        )
    keep = np.isfinite(a) & np.isfinite(b) & (a > 0) & (b > 0)
    return a, b, keep


def bler_ratio_gain_db(bler_a: Sequence[float], bler_b: Sequence[float]) -> float:
    """By how many dB curve a's BLER lies below curve b's, averaged over a common SNR grid.

    ``mean_i 10 log10(bler_b[i] / bler_a[i])`` over the points ``i`` where both BLERs are finite
    and > 0; positive when a is better. The rule for the other points: a NaN (a point not run)
    and a 0 (no block error seen, so the ratio is unbounded) leave the point out, which can
    only understate the gain of a curve whose zeros are its best points; NaN when no point is
    left.

    Args:
        bler_a, bler_b: ``[n_snr]`` BLERs in [0, 1] (or NaN) at the same SNRs, in the same order.

    Raises:
        ValueError: a value outside [0, 1], or grids of different lengths.

    Example: ``bler_ratio_gain_db([0.01, 0.001], [0.1, 0.1])`` is ``(10 + 20) / 2 = 15.0``.
    """
    a, b, keep = _ratio_points(bler_a, bler_b)
    if not keep.any():
        return math.nan
    return float(np.mean(_DB_PER_NEPER * (np.log(b[keep]) - np.log(a[keep]))))


def bler_ratio_gain_ci95(
    bler_a: Sequence[float],
    ci95_a: Sequence[float],
    bler_b: Sequence[float],
    ci95_b: Sequence[float],
) -> float:
    """95% half-width of :func:`bler_ratio_gain_db` from the points' own 95% half-widths.

    By the delta method, ``10 log10(p_hat)`` has standard error ``(10 / ln 10) se(p_hat) / p``;
    the points' estimates are independent, so over the ``n`` points the mean keeps
    ``sqrt(sum_i h_i^2) / n`` with ``h_i = (10 / ln 10) sqrt((ci95_a/a)^2 + (ci95_b/b)^2)``.
    Only Monte-Carlo noise of the BLER estimates: not the spread between training seeds.
    Same points as :func:`bler_ratio_gain_db`; NaN when none is left or a half-width is missing.

    Args:
        bler_a, bler_b: ``[n_snr]`` BLERs, as for :func:`bler_ratio_gain_db`.
        ci95_a, ci95_b: ``[n_snr]`` their 95% half-widths (>= 0).
    """
    a, b, keep = _ratio_points(bler_a, bler_b)
    ca = np.asarray(ci95_a, dtype=np.float64)
    cb = np.asarray(ci95_b, dtype=np.float64)
    if ca.shape != a.shape or cb.shape != b.shape:
        raise ValueError("ci95_a and ci95_b must have one value per SNR point, like bler_a")
    if np.any(ca[keep] < 0) or np.any(cb[keep] < 0):
        raise ValueError("ci95_a and ci95_b must be >= 0")
    if not keep.any() or not (np.isfinite(ca[keep]).all() and np.isfinite(cb[keep]).all()):
        return math.nan
    h = _DB_PER_NEPER * np.hypot(ca[keep] / a[keep], cb[keep] / b[keep])
    return float(math.sqrt(float(np.sum(h**2))) / h.size)
