"""The bursty channel's time scale: a state per channel use (the paper's chain), per message, or a
Gilbert-Elliott chain with memory at the paper's stationary P(high).

Statistical tolerances are K_SE = 4 standard errors of the estimate, stated at each assertion: a
correct implementation fails one with probability about 6e-5, and the seeds are fixed, so a
test's outcome does not change from run to run.
"""

from __future__ import annotations

import itertools
import math

import pytest
import torch

from effcomm.baselines import hamming_bler
from effcomm.baselines.separation import hard_bit_error_probability
from effcomm.channels import BurstNoise, ChannelSpec
from effcomm.channels.burst import TIME_SCALES, chain_with_stationary_high
from effcomm.codes import bler_bsc
from effcomm.envs import ChannelCodingVecEnv

K_SE = 4.0


def _states(ch: BurstNoise, batch: int, calls: int, M: int = 7, seed: int = 3) -> torch.Tensor:
    """``[batch, calls, M]`` states of ``calls`` consecutive messages on ``batch`` links."""
    gen = torch.Generator().manual_seed(seed)
    out = [ch(torch.zeros(batch, M), generator=gen, return_states=True)[1] for _ in range(calls)]
    return torch.stack(out, dim=1)


def _within(estimate: float, p: float, n: int) -> bool:
    """``|estimate - p| <= K_SE sqrt(p (1 - p) / n)``: a Bernoulli(p) mean over n draws."""
    return abs(estimate - p) <= K_SE * math.sqrt(p * (1 - p) / n)


def test_per_message_state_is_shared_by_the_uses_of_a_message_and_stationary():
    ch = BurstNoise(5.0, 0.2, time_scale="message")
    s = _states(ch, batch=20_000, calls=5)  # [20000, 5, 7]
    assert torch.equal(s, s[..., :1].expand_as(s))  # one state per message
    first = s[:, 0, 0].double()  # the first message's state: stationary, i.i.d. over links
    assert _within(first.mean().item(), 0.2, first.numel())


@pytest.mark.parametrize(("p_lh", "p_hh"), [(None, None), (0.05, 0.8)])
def test_per_message_chain_steps_once_per_message(p_lh, p_hh):
    """The paper's p_lh = p_hh = p_b makes consecutive messages independent (P(H | H) = p_b);
    a chain with memory carries its P(H | H) = p_hh and P(H | L) = p_lh from message to
    message (each estimate within K_SE of the transition-count MLE's standard error)."""
    ch = BurstNoise(5.0, 0.1, p_lh=p_lh, p_hh=p_hh, time_scale="message")
    s = _states(ch, batch=4_000, calls=60)[..., 0]  # [4000, 60] one state per message
    prev, nxt = s[:, :-1], s[:, 1:]
    n_h, n_l = int(prev.sum()), int((~prev).sum())
    assert _within((prev & nxt).sum().item() / n_h, ch.p_hh, n_h)
    assert _within((~prev & nxt).sum().item() / n_l, ch.p_lh, n_l)


def test_gilbert_elliott_chain_at_the_paper_s_stationary_probability():
    p_b, p_hh = 0.1, 0.75
    p_lh, _ = chain_with_stationary_high(p_b, p_hh)
    assert p_lh == pytest.approx(0.1 * 0.25 / 0.9)
    ch = BurstNoise.from_expected_snr(3.0, p_b, p_hh=p_hh)
    assert ch.stationary_high == pytest.approx(p_b)
    assert ch.snr_db == pytest.approx(3.0, abs=1e-8)  # the paper's formula holds with p_b
    assert ch.mean_burst_length == pytest.approx(4.0)
    s = _states(ch, batch=3_000, calls=40).reshape(3_000, -1)  # [3000, 280] uses in a row
    prev, nxt = s[:, :-1], s[:, 1:]
    n_h, n_l = int(prev.sum()), int((~prev).sum())
    assert _within((prev & nxt).sum().item() / n_h, p_hh, n_h)
    assert _within((~prev & nxt).sum().item() / n_l, p_lh, n_l)
    first = s[:, 0].double()  # stationary from the first use on
    assert _within(first.mean().item(), p_b, first.numel())


@pytest.mark.parametrize("scale", ["use", "ge", "message"])
def test_every_time_scale_has_the_same_per_use_marginal(scale):
    """P(high) of one use is p_b under all three models: only their correlation differs."""
    p_hh = 0.75 if scale == "ge" else None
    ch = BurstNoise.from_expected_snr(
        2.0, 0.2, p_hh=p_hh, time_scale="message" if scale == "message" else "use"
    )
    s = _states(ch, batch=50_000, calls=1)[:, 0]  # [50000, 7]
    for k in (0, 3, 6):  # one column: i.i.d. over links
        assert _within(s[:, k].double().mean().item(), 0.2, s.shape[0])


def _q(var: float) -> float:
    return 0.5 * math.erfc(1.0 / math.sqrt(2.0 * var))


def test_hard_hamming_bler_follows_the_time_scale():
    """Hard-decision Hamming(7,4), which corrects one error per block: with a state per use
    the bit errors are i.i.d. with the mixture's Q; with a state per message the BLER is the
    mixture of the two states' BLERs. Monte Carlo within K_SE standard errors of each."""
    n = 400_000
    per_use = BurstNoise.from_expected_snr(3.0, 0.1)
    per_msg = BurstNoise.from_expected_snr(3.0, 0.1, time_scale="message")
    lo, hi = per_use.noise_var, per_use.noise_var + per_use.sigma_b**2
    q_mix = 0.9 * _q(lo) + 0.1 * _q(hi)
    want = {
        "use": bler_bsc(q_mix),
        "message": 0.9 * bler_bsc(_q(lo)) + 0.1 * bler_bsc(_q(hi)),
    }
    # the readings differ by 0.0126, 25 standard errors of 400K blocks: worth a figure
    assert want["message"] > want["use"] + 0.01
    for name, ch in (("use", per_use), ("message", per_msg)):
        gen = torch.Generator().manual_seed(1)
        est = hamming_bler(ch, max_errors=n, max_blocks=n, generator=gen)
        assert est.n == n
        assert _within(est.value, want[name], n), (name, est.value, want[name])


def test_message_scale_log_likelihood_is_the_two_state_mixture():
    ch = BurstNoise(3.0, 0.2, sigma_b=2.0, time_scale="message")
    y = torch.randn(4, 5, dtype=torch.float64, generator=torch.Generator().manual_seed(0))
    cw = torch.randn(3, 5, dtype=torch.float64, generator=torch.Generator().manual_seed(1))
    ll = ch.log_likelihood(y, cw)
    for b, k in itertools.product(range(4), range(3)):
        total = 0.0
        for p, var in ((0.8, ch.noise_var), (0.2, ch.noise_var + 4.0)):
            d = (y[b] - cw[k]).tolist()
            total += p * math.prod(
                math.exp(-v * v / (2 * var)) / math.sqrt(2 * math.pi * var) for v in d
            )
        assert ll[b, k].item() == pytest.approx(math.log(total), rel=1e-9)


def test_the_channel_coding_game_draws_a_new_state_per_message_at_the_message_scale():
    """Each one-step episode resets the channel, so at the message scale every message's state
    is a fresh stationary draw: with P(H | H) = 0.98 and P(high) = 0.5, two consecutive
    batches are both in a burst with probability 0.25 (0.49 if the state carried over)."""
    ch = BurstNoise(100.0, 0.5, p_lh=0.02, p_hh=0.98, time_scale="message")  # ~noiseless low
    env = ChannelCodingVecEnv(20_000, 4, 7, ch, seed=0)
    env.reset()
    x = torch.ones(20_000, 7)
    burst = []
    for _ in range(2):
        big = (env.transmit(x) - 1).abs() > 0.05  # [20000, 7]: a use seen in a burst
        burst.append(big.any(-1))
        assert big.sum(-1).double().mean().item() > 0.5 * 7 * burst[-1].double().mean().item()
    both = (burst[0] & burst[1]).double().mean().item()
    assert _within(both, 0.25, 20_000)


@pytest.mark.parametrize(
    ("make", "param", "valid"),
    [
        (lambda: BurstNoise(3.0, 0.1, time_scale="block"), "time_scale", "('use', 'message')"),
        (lambda: chain_with_stationary_high(0.1, 1.0), "p_hh", "[0, 1)"),
        (lambda: chain_with_stationary_high(0.8, 0.5), "p_hh", "[0.75, 1)"),  # p_lh > 1
        (lambda: chain_with_stationary_high(1.0, 0.5), "p_b", "[0, 1)"),
        (lambda: chain_with_stationary_high(-0.1, 0.5), "p_b", "[0.0, 1.0]"),
        (lambda: BurstNoise.from_expected_snr(3.0, 0.1, p_hh=1.5), "p_hh", "[0.0, 1.0]"),
        (lambda: ChannelSpec("bn", snr_db=3.0, time_scale="packet"), "time_scale", "'message'"),
    ],
)
def test_bad_time_scale_parameters_name_themselves_and_their_range(make, param, valid):
    with pytest.raises(ValueError, match=param) as err:
        make()
    assert valid in str(err.value)


def test_chain_with_stationary_high_keeps_p_b():
    for p_b, p_hh in ((0.1, 0.75), (0.2, 0.75), (0.6, 0.4), (0.0, 0.3)):
        p_lh, hh = chain_with_stationary_high(p_b, p_hh)
        assert hh == p_hh and 0 <= p_lh <= 1
        assert BurstNoise(0.0, p_b, p_lh=p_lh, p_hh=hh).stationary_high == pytest.approx(p_b)


def test_hard_error_model_refuses_correlated_bursts():
    assert hard_bit_error_probability(BurstNoise(3.0, 0.1)) > 0
    for ch in (BurstNoise(3.0, 0.1, time_scale="message"),
               BurstNoise.from_expected_snr(3.0, 0.1, p_hh=0.75)):  # fmt: skip
        with pytest.raises(ValueError, match="independent"):
            hard_bit_error_probability(ch)


def test_channel_spec_carries_the_time_scale_and_keeps_the_paper_s_dict():
    paper = ChannelSpec.bn_from_expected_snr(3.0, 0.1)
    assert set(paper.to_dict()) == {"kind", "snr_db", "p_b", "sigma_b"}  # as before the option
    for spec in (
        ChannelSpec.bn_from_expected_snr(3.0, 0.1, time_scale="message"),
        ChannelSpec.bn_from_expected_snr(3.0, 0.1, p_hh=0.75),
    ):
        assert ChannelSpec.from_dict(spec.to_dict()) == spec
        ch = spec.build()
        assert (ch.time_scale, ch.p_hh) == (spec.time_scale, spec.p_hh or 0.1)
        assert ch.snr_db == pytest.approx(3.0, abs=1e-8)
        assert spec.label() != paper.label()
    assert set(TIME_SCALES) == {"use", "message"}
