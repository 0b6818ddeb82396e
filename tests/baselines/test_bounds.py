"""SP59 and the normal approximation (baselines/bounds.py), and the gains between BLER curves."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import torch

from effcomm.baselines import hamming_bler
from effcomm.baselines.bounds import (
    bler_ratio_gain_ci95,
    bler_ratio_gain_db,
    cone_half_angle,
    normal_approx_bler,
    snr_gain_db,
    sp59_bler,
)
from effcomm.channels import AWGN

SNRS = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
K_SE = 4.0


def test_cone_half_angle_solid_angle_by_monte_carlo():
    # Fraction of uniform directions in R^7 within theta of a pole = 1/16; 4e5 samples.
    theta = cone_half_angle(7, 16)
    g = torch.Generator().manual_seed(0)
    u = torch.randn(400_000, 7, generator=g, dtype=torch.float64)
    frac = float((u[:, 0] / u.norm(dim=1) > math.cos(theta)).double().mean())
    se = math.sqrt(frac * (1 - frac) / u.shape[0])
    assert abs(frac - 1 / 16) < K_SE * se


@pytest.mark.parametrize("snr_db", [0.0, 3.0, 5.0])
def test_sp59_matches_brute_force_cone_probability(snr_db):
    # P(angle(x + z, x) > theta) by direct sampling, 1e6 samples, within 4 standard errors.
    n, theta = 7, cone_half_angle(7, 16)
    sigma = math.sqrt(10 ** (-snr_db / 10))
    g = torch.Generator().manual_seed(1)
    x = torch.zeros(7, dtype=torch.float64)
    x[0] = math.sqrt(n)
    y = x + sigma * torch.randn(1_000_000, n, generator=g, dtype=torch.float64)
    p = float((y[:, 0] / y.norm(dim=1) < math.cos(theta)).double().mean())
    se = math.sqrt(p * (1 - p) / y.shape[0])
    assert abs(sp59_bler(snr_db) - p) < K_SE * se


def test_sp59_monotone_and_in_range():
    values = [sp59_bler(s) for s in np.arange(-5, 10.5, 0.5)]
    assert all(0 < v < 1 for v in values)
    assert all(b < a for a, b in itertools.pairwise(values))
    assert sp59_bler(-60.0) == pytest.approx(15 / 16, abs=1e-3)  # pure guessing in the limit


def test_sp59_below_soft_hamming():
    # Soft-decision ML Hamming(7,4) by Monte Carlo (2e5 blocks a point): SP59 lies below its
    # lower 95% limit at every SNR of the figures.
    for s in SNRS:
        est = hamming_bler(AWGN(s), soft=True, max_errors=10**9, max_blocks=200_000)
        assert sp59_bler(s) < est.value - est.ci95, (s, sp59_bler(s), est)


def test_normal_approx_about_two_db_more_pessimistic_than_soft_hamming():
    soft = [
        hamming_bler(AWGN(s), soft=True, max_errors=10**9, max_blocks=200_000).value for s in SNRS
    ]
    na = [normal_approx_bler(s) for s in np.arange(0, 10.25, 0.25)]
    gain = snr_gain_db(SNRS, soft, np.arange(0, 10.25, 0.25), na)
    # Measured: about 2.4 dB; the design notes say "about 2 dB" (docs/design.md).
    assert 1.5 < gain < 3.0, gain
    assert all(normal_approx_bler(s) > v for s, v in zip(SNRS, soft, strict=True))


def test_normal_approx_monotone():
    v = [normal_approx_bler(s) for s in range(-5, 15)]
    assert all(b < a for a, b in itertools.pairwise(v))


def test_snr_gain_of_shifted_curve():
    snr = np.arange(0.0, 8.0, 0.5)
    bler = 0.5 * np.exp(-0.6 * snr**1.3)
    shift = 1.7
    assert snr_gain_db(snr - shift, bler, snr, bler) == pytest.approx(shift, abs=1e-9)
    assert snr_gain_db(snr, bler, snr - shift, bler) == pytest.approx(-shift, abs=1e-9)
    # Different SNR grids, sampled from the same smooth curve: interpolation error only.
    fine = np.arange(0.0, 10.0, 0.1)
    g = snr_gain_db(fine - shift, 0.5 * np.exp(-0.6 * fine**1.3), snr, bler)
    assert g == pytest.approx(shift, abs=0.05)


def test_snr_gain_drops_zero_bler_points():
    snr = np.arange(6.0)
    bler = np.array([0.2, 0.1, 0.05, 0.02, 0.005, 0.0])
    assert snr_gain_db(snr - 1.0, bler, snr, bler) == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: sp59_bler(3.0, n=1), "n"),
        (lambda: sp59_bler(3.0, num_codewords=1), "num_codewords"),
        (lambda: sp59_bler(float("nan")), "snr_db"),
        (lambda: normal_approx_bler(math.inf), "snr_db"),
        (lambda: snr_gain_db([0, 1], [0.1, 0.05], [5, 6], [0.001, 0.0005]), "overlap"),
        (lambda: snr_gain_db([0, 1], [0.05, 0.1], [0, 1], [0.1, 0.05]), "bler_a"),
        (lambda: bler_ratio_gain_db([0.1, 1.5], [0.1, 0.1]), r"bler_a must be in \[0, 1\]"),
        (lambda: bler_ratio_gain_db([0.1, 0.1], [-0.1, 0.1]), r"bler_b must be in \[0, 1\]"),
        (lambda: bler_ratio_gain_db([0.1, 0.1], [math.inf, 0.1]), "bler_b"),
        (lambda: bler_ratio_gain_db([0.1, 0.1], [0.1]), "same grid"),
        (lambda: bler_ratio_gain_ci95([0.1], [-0.01], [0.2], [0.01]), "ci95_a"),
    ],
)
def test_bad_parameters_raise(call, name):
    with pytest.raises(ValueError, match=name):
        call()


# ---------------------------------------------------------------- the BLER-ratio reading
def test_bler_ratio_gain_hand_computed():
    # 10 log10(0.1 / 0.01) = 10, 10 log10(0.1 / 0.001) = 20: mean 15 dB.
    assert bler_ratio_gain_db([0.01, 0.001], [0.1, 0.1]) == pytest.approx(15.0, abs=1e-12)
    assert bler_ratio_gain_db([0.1, 0.1], [0.01, 0.001]) == pytest.approx(-15.0, abs=1e-12)
    # a factor 2 at every point: 10 log10 2 = 3.0103 dB
    assert bler_ratio_gain_db([0.05, 0.005, 5e-4], [0.1, 0.01, 1e-3]) == pytest.approx(
        10 * math.log10(2), abs=1e-12
    )
    assert bler_ratio_gain_db([0.2], [0.2]) == 0.0


def test_bler_ratio_gain_leaves_out_nan_and_zero_points():
    # The rule: a point counts only where both BLERs are finite and > 0.
    assert bler_ratio_gain_db([math.nan, 0.01], [0.2, 0.1]) == pytest.approx(10.0)
    assert bler_ratio_gain_db([0.01, 0.01], [0.1, math.nan]) == pytest.approx(10.0)
    assert bler_ratio_gain_db([0.0, 0.01], [0.1, 0.1]) == pytest.approx(10.0)  # no error seen
    assert bler_ratio_gain_db([0.01, 0.01], [0.0, 0.1]) == pytest.approx(10.0)
    assert math.isnan(bler_ratio_gain_db([0.0, math.nan], [0.1, 0.1]))  # no point left
    assert math.isnan(bler_ratio_gain_db([], []))
    assert math.isnan(bler_ratio_gain_ci95([0.0], [0.0], [0.1], [0.01]))
    assert math.isnan(bler_ratio_gain_ci95([0.1], [math.nan], [0.2], [0.01]))


def test_bler_ratio_gain_ci95_hand_computed():
    # One point, a = 0.1 +- 0.01, b = 0.2 +- 0.02: (10 / ln 10) * sqrt(0.1^2 + 0.1^2).
    h = 10 / math.log(10) * math.hypot(0.1, 0.1)
    assert bler_ratio_gain_ci95([0.1], [0.01], [0.2], [0.02]) == pytest.approx(h, rel=1e-12)
    # Two equal points: the mean's half-width shrinks by sqrt(2); a NaN point is left out.
    two = bler_ratio_gain_ci95([0.1, 0.1], [0.01, 0.01], [0.2, 0.2], [0.02, 0.02])
    assert two == pytest.approx(h / math.sqrt(2), rel=1e-12)
    assert bler_ratio_gain_ci95([0.1, math.nan], [0.01, 0.5], [0.2, 0.2], [0.02, 0.02]) == (
        pytest.approx(h, rel=1e-12)
    )


def test_bler_ratio_gain_ci95_matches_the_spread_of_simulated_estimates():
    # 4,000 replications of a 3-point curve pair, each BLER a binomial estimate over 20,000
    # blocks (at least 1,000 expected errors a point, where the delta method is accurate to
    # about 0.1%). The replications' standard deviation has a relative standard error of
    # 1 / sqrt(2 * 4000) = 1.1%; the predicted one (the half-width / 1.96) must agree within 4.5%
    # (4 standard errors) and the mean gain be unbiased within 4 standard errors of the mean.
    rng = np.random.default_rng(0)
    pa, pb, n, reps = np.array([0.2, 0.1, 0.05]), np.array([0.3, 0.2, 0.15]), 20_000, 4_000
    a = rng.binomial(n, pa, size=(reps, 3)) / n
    b = rng.binomial(n, pb, size=(reps, 3)) / n
    g = np.array([bler_ratio_gain_db(x, y) for x, y in zip(a, b, strict=True)])
    ci = lambda p: 1.959963984540054 * np.sqrt(p * (1 - p) / n)  # noqa: E731
    predicted_sd = bler_ratio_gain_ci95(pa, ci(pa), pb, ci(pb)) / 1.959963984540054
    assert g.std(ddof=1) == pytest.approx(predicted_sd, rel=0.045)
    true = bler_ratio_gain_db(pa, pb)
    assert abs(g.mean() - true) < 4 * predicted_sd / math.sqrt(reps)
