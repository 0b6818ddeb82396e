"""JOINT OPT (effcomm.baselines.joint_opt): monotone descent, LB on a clean channel, the exact
evaluation against the env's Monte Carlo, argument checks."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from effcomm.baselines import (
    bsc_word_channel,
    evaluate_joint,
    hamming_decoder,
    joint_descent,
    joint_optimum,
    lower_bound,
    opt_hc_words,
    random_decoder,
)
from effcomm.baselines.grid_optimal import (
    channel_aware_optimal_policy,
    hamming_confusion,
    hamming_word_confusion,
    word_optimal_policy,
)
from effcomm.channels import BSC
from effcomm.codes import bits_to_int, hc_mapping, int_to_bits
from effcomm.envs import GuidedRobotVecEnv
from effcomm.evaluation import episode_lengths

K_SE = 4.0  # tolerance in standard errors; the CI95 half-width is 1.96 SE


def _mean(steps: np.ndarray) -> float:
    C = steps.shape[0]
    return float(steps.sum() / (C * (C - 1)))


def _word_hc(p_e: float, delta: float, L: int) -> float:
    m2m = hc_mapping().move_to_message.numpy()
    return _mean(word_optimal_policy(L, delta, hamming_word_confusion(p_e, m2m)).steps)


def test_bsc_word_channel_is_the_product_of_bit_flips():
    P = bsc_word_channel(0.1, 7)
    np.testing.assert_allclose(P.sum(1), 1.0)
    assert P[0, 0] == pytest.approx(0.9**7)
    assert P[0, 0b1010000] == pytest.approx(0.1**2 * 0.9**5)
    np.testing.assert_array_equal(bsc_word_channel(0.0, 4), np.eye(16))


def test_start_pairs_are_the_baselines():
    """The HC start's exact value is OPT (HC)'s; its decoder is syndrome decoding + HC."""
    p_e = 0.2
    m2m = hc_mapping().move_to_message.numpy()
    opt = channel_aware_optimal_policy(8, 0.0, hamming_confusion(p_e, m2m))
    steps = evaluate_joint(opt_hc_words(p_e), hamming_decoder(), p_e)
    np.testing.assert_allclose(steps, opt.steps, atol=1e-7)
    dec = hamming_decoder()
    assert np.bincount(dec, minlength=16).tolist() == [8] * 16
    assert np.bincount(random_decoder(3), minlength=16).tolist() == [8] * 16


@pytest.mark.parametrize("p_e", [0.1, 0.3])
def test_descent_from_opt_hc_is_monotone_and_never_worse_than_word_hc(p_e):
    """L = 8 without the joint moves (seconds): the first guide response is WORD (HC) and no
    later step raises the expected steps."""
    sol = joint_descent(hamming_decoder(), p_e, 0.0, 8, opt_hc_words(p_e), "OPT (HC)",
                        joint_moves=False)  # fmt: skip
    word = _word_hc(p_e, 0.0, 8)
    assert sol.history[1] == pytest.approx(word, abs=1e-8)
    assert np.all(np.diff(sol.history) <= 1e-12)
    assert sol.mean_steps <= word + 1e-9 <= sol.history[0] + 1e-9  # <= WORD (HC) <= OPT (HC)


@pytest.mark.parametrize("delta", [0.0, 0.05])
def test_joint_moves_are_monotone_and_help(delta):
    """L = 4 with the joint moves (relabellings and single words, each after the guide's exact
    response): monotone from both kinds of start, never worse than WORD (HC), and the descent
    from a random decoder improves on the guide's response to it."""
    L, p_e = 4, 0.2
    res = joint_optimum(p_e, delta, L, n_random=2)
    word = _word_hc(p_e, delta, L)
    assert res.starts["OPT (HC)"] <= word + 1e-9
    assert res.first_response["OPT (HC)"] == pytest.approx(word, abs=1e-8)
    assert res.best.mean_steps == min(res.starts.values())
    for sol in res.runs:
        assert np.all(np.diff(sol.history) <= 1e-12), sol.start
        assert sol.mean_steps == res.starts[sol.start]
    for sol in res.runs[1:]:  # the random starts
        assert sol.mean_steps < sol.history[0] - 1e-6
    np.testing.assert_allclose(
        evaluate_joint(res.best.policy, res.best.decoder, p_e, delta, L), res.best.steps, atol=1e-9
    )


def test_clean_channel_gives_the_lower_bound():
    """p_e = 0: every word arrives intact, so any decoder that reaches all 16 moves lets the guide
    name the optimal move: JOINT OPT = LB, 2.375 on the 8x8 grid (lower_bound's value iteration)."""
    res = joint_optimum(0.0, 0.0, 8, n_random=1)
    assert lower_bound(8, 0.0) == 2.375
    assert res.best.mean_steps == pytest.approx(2.375, abs=1e-9)
    assert res.starts["random 0"] == pytest.approx(2.375, abs=1e-9)
    noisy = joint_optimum(0.0, 0.05, 4, n_random=1)
    assert noisy.best.mean_steps == pytest.approx(lower_bound(4, 0.05), abs=1e-8)


def test_an_improper_pair_has_infinite_steps():
    decoder = np.zeros(128, dtype=np.int64)  # every word: move (1, 0)
    steps = evaluate_joint(np.zeros((64, 64), dtype=np.int64), decoder, 0.1)
    assert np.isinf(steps[0, 63]) and steps[5, 5] == 0.0


@pytest.mark.parametrize(("p_e", "delta"), [(0.2, 0.0), (0.15, 0.05)])
def test_exact_evaluation_matches_the_envs_monte_carlo(p_e, delta):
    """A pair with an asymmetric decoder (a random start after two rounds) played in the env over
    BSC(p_e): 20,000 episodes, |MC mean - exact| <= 4 SE (SE = CI95 / 1.96, about 0.03 steps
    here), with no episode reaching t_max (whose truncation the exact value does not have)."""
    sol = joint_descent(random_decoder(5), p_e, delta, 8, max_rounds=2, joint_moves=False)
    exact = evaluate_joint(sol.policy, sol.decoder, p_e, delta)
    assert _mean(exact) == pytest.approx(sol.mean_steps, abs=1e-9)
    words = torch.from_numpy(sol.policy.copy())
    decoder = torch.from_numpy(sol.decoder.copy())

    def act(env):
        w = words[env.treasure_cell, env.scout_cell]  # [N]
        y = env.transmit(1.0 - 2.0 * int_to_bits(w, 7).float())  # [N, 7], +-1 after the BSC
        return decoder[bits_to_int(y < 0)]

    env = GuidedRobotVecEnv(20_000, L=8, delta=delta, channel=BSC(p_e), seed=11)
    stats = episode_lengths(env, act)
    assert stats.truncated == 0
    assert abs(stats.mean.value - sol.mean_steps) <= K_SE * stats.mean.ci95 / 1.96


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"p_e": 0.6}, "p_e must be in"),
        ({"p_e": -0.1}, "p_e must be in"),
        ({"delta": 1.0}, "delta must be in"),
        ({"delta": 1.5}, "delta must be in"),
        ({"L": 1}, "L must be an integer"),
        ({"L": 13}, "L must be an integer"),
        ({"M": 3}, "M must be an integer"),
        ({"n_random": -1}, "n_random must be an integer"),
        ({"seed": -1}, "seed must be an integer"),
    ],
)
def test_joint_optimum_rejects_bad_arguments(kwargs, match):
    args = {"p_e": 0.1, **kwargs}
    with pytest.raises(ValueError, match=match):
        joint_optimum(**args)


def test_decoder_and_policy_checks():
    with pytest.raises(ValueError, match="decoder must be"):
        joint_descent(np.zeros(100, dtype=np.int64), 0.1)
    with pytest.raises(ValueError, match=r"decoder must hold moves in \[0, 15\]"):
        joint_descent(np.full(128, 16), 0.1)
    with pytest.raises(ValueError, match="policy must be"):
        evaluate_joint(np.zeros((8, 8), dtype=np.int64), hamming_decoder(), 0.1)
    with pytest.raises(ValueError, match="policy must be"):
        evaluate_joint(np.full((64, 64), 128), hamming_decoder(), 0.1)
    with pytest.raises(ValueError, match="extra_starts"):
        joint_optimum(0.1, n_random=0, extra_starts={"short": np.zeros(16, dtype=np.int64)})
    with pytest.raises(ValueError, match="n_random must be >= 1"):
        joint_optimum(0.1, n_random=0, hc_start=False)
    with pytest.raises(ValueError, match="move_to_message"):
        hamming_decoder(np.zeros(16, dtype=np.int64))
    with pytest.raises(ValueError, match="max_rounds"):
        joint_descent(hamming_decoder(), 0.1, max_rounds=0)
