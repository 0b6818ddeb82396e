"""OPT (HC) / OPT (RC): optimal moves sent with Hamming(7,4), evaluated in the vectorised env."""

from __future__ import annotations

import pytest
import torch

from effcomm.baselines import lower_bound, optimal_separation
from effcomm.baselines.separation import HammingSeparation
from effcomm.channels import AWGN, BSC, Noiseless
from effcomm.codes import Hamming74, hc_mapping, rc_mapping
from effcomm.envs import GuidedRobotVecEnv
from effcomm.evaluation import episode_lengths

K_SE = 4.0  # tolerance in standard errors; the CI95 half-width is 1.96 SE


def _evaluate(channel, delta, mapping, n=8_000, seed=0):
    env = GuidedRobotVecEnv(n, L=8, delta=delta, channel=channel, seed=seed)
    return episode_lengths(env, optimal_separation(8, delta, mapping))


@pytest.mark.parametrize("delta", [0.0, 0.05, 0.3])
def test_opt_over_a_perfect_channel_matches_the_exact_lower_bound(delta):
    """The env's dynamics and value iteration's transition kernel agree: the Monte-Carlo mean of
    the optimal policy equals the exact LB."""
    stats = _evaluate(Noiseless(), delta, hc_mapping())
    se = stats.mean.ci95 / 1.96
    assert abs(stats.mean.value - lower_bound(8, delta)) <= K_SE * se
    assert stats.truncated == 0


def test_hamming_corrects_single_errors_so_tiny_noise_costs_little():
    clean = _evaluate(BSC(0.0), 0.0, rc_mapping(0), seed=1)
    assert clean.lengths.mean() == pytest.approx(lower_bound(8, 0.0), abs=K_SE * clean.mean.ci95)


@pytest.mark.parametrize("mapping", [hc_mapping(), rc_mapping(0)])
def test_channel_noise_costs_steps(mapping):
    lb = lower_bound(8, 0.0)
    low, high = _evaluate(BSC(0.05), 0.0, mapping), _evaluate(BSC(0.2), 0.0, mapping)
    assert low.mean.value > lb
    assert high.mean.value - high.mean.ci95 > low.mean.value + low.mean.ci95
    awgn = _evaluate(AWGN(0.0), 0.0, mapping)
    assert awgn.mean.value - awgn.mean.ci95 > lb


def test_hc_beats_rc_at_high_noise():
    """The hand-crafted association pays off once decoding errors are frequent (p_e = 0.25):
    both schemes see the same starts (same seed)."""
    hc = _evaluate(BSC(0.25), 0.0, hc_mapping(), n=20_000, seed=3)
    rc = _evaluate(BSC(0.25), 0.0, rc_mapping(0), n=20_000, seed=3)
    assert hc.mean.value + hc.mean.ci95 < rc.mean.value - rc.mean.ci95


def _exact_mean(sol) -> float:
    C = sol.steps.shape[0]
    return float(sol.steps.sum() / (C * (C - 1)))


@pytest.mark.parametrize("p_e", [0.1, 0.25])
def test_channel_aware_tie_break_is_exact_and_no_worse(p_e):
    """OPT's policy breaks ties between shortest-path moves for the channel: its exact expected
    steps (value iteration through the Hamming confusion matrix) match the env's Monte Carlo,
    and are no worse than the lowest-index tie-break evaluated the same way."""
    import numpy as np

    from effcomm.baselines.grid_optimal import (
        channel_aware_optimal_policy,
        hamming_confusion,
    )

    mapping = hc_mapping()
    conf = hamming_confusion(p_e, mapping.move_to_message.numpy())
    np.testing.assert_allclose(conf.sum(1), 1.0)
    assert conf[0, 0] == pytest.approx((1 - p_e) ** 7 + 7 * p_e * (1 - p_e) ** 6)
    aware = channel_aware_optimal_policy(8, 0.0, conf)
    env = GuidedRobotVecEnv(20_000, L=8, channel=BSC(p_e), seed=5)
    stats = episode_lengths(env, optimal_separation(8, 0.0, mapping, channel=BSC(p_e)))
    assert abs(stats.mean.value - _exact_mean(aware)) <= K_SE * stats.mean.ci95 / 1.96
    # The lowest-index tie-break, by Monte Carlo on the same seed.
    env2 = GuidedRobotVecEnv(20_000, L=8, channel=BSC(p_e), seed=5)
    by_index = episode_lengths(env2, optimal_separation(8, 0.0, mapping)).mean
    assert _exact_mean(aware) <= by_index.value + K_SE * by_index.ci95 / 1.96


def test_hard_bit_error_probability():
    import math

    from effcomm.baselines.separation import hard_bit_error_probability
    from effcomm.channels import BurstNoise

    assert hard_bit_error_probability(BSC(0.2)) == 0.2
    sigma = math.sqrt(10 ** (-0.3))
    q = 0.5 * math.erfc(1 / (sigma * math.sqrt(2)))
    assert hard_bit_error_probability(AWGN(3.0)) == pytest.approx(q)
    bn = BurstNoise(3.0, 0.2)
    qh = 0.5 * math.erfc(1 / (math.sqrt(sigma**2 + 4) * math.sqrt(2)))
    assert hard_bit_error_probability(bn) == pytest.approx(0.8 * q + 0.2 * qh)
    with pytest.raises(ValueError, match="independent"):
        hard_bit_error_probability(BurstNoise(3.0, 0.2, p_lh=0.05, p_hh=0.8))


@pytest.mark.parametrize("p_e", [0.0, 0.2])
def test_word_optimal_guide_is_exact_and_bounds_opt(p_e):
    """The best guide for a Hamming-decoding scout (any of the 128 words in every state): its
    exact expected steps match the env's Monte Carlo of that word policy (4 SE), equal LB on a
    clean channel, and are no worse than OPT (HC)'s exact value."""
    import numpy as np
    import torch

    from effcomm.baselines.grid_optimal import (
        channel_aware_optimal_policy,
        hamming_confusion,
        hamming_word_confusion,
        word_optimal_policy,
    )
    from effcomm.codes import Hamming74, int_to_bits

    mapping = hc_mapping()
    m2m = mapping.move_to_message.numpy()
    conf = hamming_word_confusion(p_e, m2m)
    np.testing.assert_allclose(conf.sum(1), 1.0)
    sol = word_optimal_policy(8, 0.0, conf)
    exact = _exact_mean(sol)
    opt = _exact_mean(channel_aware_optimal_policy(8, 0.0, hamming_confusion(p_e, m2m)))
    assert exact <= opt + 1e-9
    if p_e == 0.0:
        assert exact == pytest.approx(lower_bound(8, 0.0), abs=1e-9)
    words = torch.from_numpy(sol.policy.copy())
    code = Hamming74()

    def act(env):
        w = words[env.treasure_pos[:, 0] * 8 + env.treasure_pos[:, 1],
                  env.scout_pos[:, 0] * 8 + env.scout_pos[:, 1]]  # fmt: skip
        y = env.transmit(1.0 - 2.0 * int_to_bits(w, 7).float())
        return mapping.message_to_move[code.decode_hard_symbols(y)]

    env = GuidedRobotVecEnv(20_000, L=8, channel=BSC(p_e), seed=3)
    stats = episode_lengths(env, act)
    assert abs(stats.mean.value - exact) <= K_SE * max(stats.mean.ci95, 1e-12) / 1.96 + 1e-9


def test_word_optimal_policy_rejects_bad_confusion():
    import numpy as np

    from effcomm.baselines.grid_optimal import word_optimal_policy

    with pytest.raises(ValueError, match="confusion"):
        word_optimal_policy(8, 0.0, np.ones((128, 16)))


def test_soft_decoding_is_ml_over_awgn_and_needs_the_channel():
    """HAMMING (HC, SOFT)'s scout: over AWGN its ML decision is the maximum correlation
    (decode_soft), mapped to a move; without the channel it cannot decode."""
    policy = torch.zeros(64, 64, dtype=torch.long)
    soft = HammingSeparation(policy, hc_mapping(), soft=True)
    y = torch.randn(500, 7, generator=torch.Generator().manual_seed(0))
    expected = hc_mapping().message_to_move[Hamming74().decode_soft(y)]
    assert torch.equal(soft.decode(y, AWGN(0.0)), expected)
    hard = HammingSeparation(policy, hc_mapping())
    assert not torch.equal(hard.decode(y), expected)  # 500 noisy words: hard decisions differ
    with pytest.raises(ValueError, match="needs the channel"):
        soft.decode(y)


def test_soft_decoding_beats_hard_decisions_at_low_snr():
    """At 0 dB soft-decision ML decoding of the same optimal moves takes fewer steps (about
    0.5 fewer: 3.25 against 3.75 steps, 10x the CI95 half-widths at 8,000 episodes; the test
    asks for disjoint 95% intervals)."""
    opt = optimal_separation(8, 0.0, hc_mapping())
    soft = HammingSeparation(opt.policy, hc_mapping(), soft=True)
    env = lambda: GuidedRobotVecEnv(8_000, L=8, delta=0.0, channel=AWGN(0.0), seed=5)  # noqa: E731
    s, h = episode_lengths(env(), soft), episode_lengths(env(), opt)
    assert s.mean.value + s.mean.ci95 < h.mean.value - h.mean.ci95
