"""Channels: statistical checks with stated sample sizes and tolerances, shapes, validation."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import torch

from effcomm.channels import (
    AWGN,
    BSC,
    BurstNoise,
    Channel,
    Erasure,
    MultipleAccessAWGN,
    Noiseless,
    bpsk,
    hard_decision,
    power_normalize,
)

# Tolerances are K_SE standard errors of the estimate: a correct implementation fails with
# probability < 1e-4 per check (|z| > 4).
K_SE = 4.0


@pytest.mark.parametrize("p_e", [0.0, 0.05, 0.2, 0.5])
def test_bsc_flip_rate(p_e):
    n = 1_000_000
    x = torch.ones(n // 10, 10)
    y = BSC(p_e, seed=1)(x)
    assert set(torch.unique(y).tolist()) <= {-1.0, 1.0}
    rate = (y < 0).double().mean().item()
    se = math.sqrt(p_e * (1 - p_e) / n)
    assert abs(rate - p_e) <= K_SE * se + 1e-12  # n = 1e6 symbols


def test_bsc_flips_sign_of_any_symbol():
    x = bpsk(torch.randint(0, 2, (1000, 7), generator=torch.Generator().manual_seed(0)))
    y = BSC(0.3, seed=0)(x)
    flipped = y != x
    assert torch.equal(y[flipped], -x[flipped])
    assert torch.equal(hard_decision(y) != hard_decision(x), flipped)


@pytest.mark.parametrize("snr_db", [-3.0, 0.0, 10.0])
def test_awgn_noise_variance(snr_db):
    n = 1_000_000
    ch = AWGN(snr_db, seed=2)
    x = torch.zeros(n // 8, 8, dtype=torch.float64)
    noise = ch(x)
    nv = 10 ** (-snr_db / 10)
    assert ch.noise_var == pytest.approx(nv)
    # The sample variance of n Gaussians has standard error sqrt(2/n) sigma^2.
    assert abs(noise.var().item() - nv) <= K_SE * math.sqrt(2 / n) * nv
    assert abs(noise.mean().item()) <= K_SE * math.sqrt(nv / n)


def test_awgn_infinite_snr_is_noiseless():
    x = torch.randn(5, 7)
    assert torch.equal(AWGN(math.inf)(x), x)
    assert torch.equal(Noiseless()(x), x)


def _run_states(ch: BurstNoise, batch: int, calls: int, M: int) -> torch.Tensor:
    """States of ``calls`` consecutive messages on ``batch`` links: ``[batch, calls * M]``."""
    gen = torch.Generator().manual_seed(3)
    out = []
    for _ in range(calls):
        _, s = ch(torch.zeros(batch, M), generator=gen, return_states=True)
        out.append(s)
    return torch.cat(out, dim=1)


@pytest.mark.parametrize(("p_lh", "p_hh"), [(0.1, 0.1), (0.05, 0.8), (0.3, 0.2)])
def test_burst_stationary_probability(p_lh, p_hh):
    ch = BurstNoise(10.0, 0.1, p_lh=p_lh, p_hh=p_hh)
    pi = p_lh / (p_lh + 1 - p_hh)
    assert ch.stationary_high == pytest.approx(pi)
    batch = 50_000
    states = _run_states(ch, batch, calls=3, M=7)
    # Links are independent, so one column is `batch` i.i.d. Bernoulli(pi) draws.
    for col in (0, 6, 20):
        frac = states[:, col].double().mean().item()
        assert abs(frac - pi) <= K_SE * math.sqrt(pi * (1 - pi) / batch)


@pytest.mark.parametrize(("p_lh", "p_hh"), [(0.05, 0.8), (0.2, 0.5), (0.3, 0.1)])
def test_burst_transition_probabilities_and_burst_length(p_lh, p_hh):
    """Transitions are counted across message boundaries too: the state persists across calls."""
    ch = BurstNoise(10.0, 0.1, p_lh=p_lh, p_hh=p_hh)
    batch, calls, M = 2_000, 100, 7
    s = _run_states(ch, batch, calls, M)  # [batch, 700]
    prev, nxt = s[:, :-1], s[:, 1:]
    n_h = prev.sum().item()
    n_l = (~prev).sum().item()
    hat_hh = (prev & nxt).sum().item() / n_h
    hat_lh = (~prev & nxt).sum().item() / n_l
    # The transition-count MLE has asymptotic standard error sqrt(p (1 - p) / n_from).
    assert abs(hat_hh - p_hh) <= K_SE * math.sqrt(p_hh * (1 - p_hh) / n_h)
    assert abs(hat_lh - p_lh) <= K_SE * math.sqrt(p_lh * (1 - p_lh) / n_l)
    boundary = s[:, M - 1 :: M][:, :-1] & s[:, M::M]  # high -> high across calls
    assert boundary.sum() > 0 if p_hh > 0 else True

    # Complete bursts that start early enough that censoring at the window's end is negligible
    # (P(length > 150) < 1e-14 for p_hh <= 0.8): their mean is 1 / (1 - p_hh).
    lengths = []
    sn = s.numpy()
    T = sn.shape[1]
    for row in sn:
        t = 1
        while t < T - 150:
            if row[t] and not row[t - 1]:
                e = t
                while e < T and row[e]:
                    e += 1
                lengths.append(e - t)
                t = e
            t += 1
    lengths_t = torch.tensor(lengths, dtype=torch.float64)
    mean_len = 1 / (1 - p_hh)
    assert ch.mean_burst_length == pytest.approx(mean_len)
    sd = math.sqrt(p_hh) / (1 - p_hh)  # geometric distribution
    assert abs(lengths_t.mean().item() - mean_len) <= K_SE * sd / math.sqrt(len(lengths))


def test_burst_noise_variance_per_state():
    ch = BurstNoise(6.0, 0.3, sigma_b=2.0, seed=4)
    y, s = ch(torch.zeros(100_000, 7, dtype=torch.float64), return_states=True)
    nv = 10 ** (-0.6)
    for state, var in ((False, nv), (True, nv + 4.0)):
        v = y[s == state]
        assert abs(v.var().item() - var) <= K_SE * math.sqrt(2 / v.numel()) * var


def test_burst_expected_snr_matches_paper_formula():
    ch = BurstNoise(10.0, 0.2, sigma_b=2.0)
    nv = 0.1
    expected = -10 * ((1 - 0.2) * math.log10(nv) + 0.2 * math.log10(nv + 4))
    assert ch.snr_db == pytest.approx(expected)
    inv = BurstNoise.from_expected_snr(expected, 0.2)
    assert inv.low_snr_db == pytest.approx(10.0, abs=1e-6)


def test_burst_reset_mask_only_redraws_masked_links():
    ch = BurstNoise(0.0, 0.5, p_lh=0.5, p_hh=1.0, seed=0)  # high is absorbing
    ch(torch.zeros(4000, 7))
    before = ch._state.clone()
    assert before.any()
    mask = torch.zeros(4000, dtype=torch.bool)
    mask[:2000] = True
    ch.reset(mask, generator=torch.Generator().manual_seed(1))
    after = ch._state
    assert torch.equal(after[2000:], before[2000:])
    # Stationary of an absorbing high state is 1: redrawn links are all high.
    assert ch.stationary_high == 1.0 and after[:2000].all()


def test_burst_batch_shape_change_starts_new_episodes():
    ch = BurstNoise(5.0, 0.1, seed=0)
    assert ch(torch.zeros(3, 7)).shape == (3, 7)
    assert ch(torch.zeros(5, 2, 7)).shape == (5, 2, 7)


@pytest.mark.parametrize(
    "make",
    [
        lambda s: BSC(0.1, seed=s),
        lambda s: AWGN(3.0, seed=s),
        lambda s: BurstNoise(3.0, 0.2, seed=s),
    ],
)
def test_seeded_determinism_and_multi_agent_shape(make):
    x = bpsk(torch.randint(0, 2, (64, 3, 7), generator=torch.Generator().manual_seed(0)))
    a, b, c = make(11)(x), make(11)(x), make(12)(x)
    assert a.shape == x.shape == (64, 3, 7)
    assert torch.equal(a, b)
    assert not torch.equal(a, c)
    g1, g2 = torch.Generator().manual_seed(5), torch.Generator().manual_seed(5)
    assert torch.equal(make(None)(x, generator=g1), make(None)(x, generator=g2))


def test_power_normalize():
    x = torch.randn(100, 3, 7, generator=torch.Generator().manual_seed(0))
    y = power_normalize(x)
    torch.testing.assert_close(y.pow(2).sum(-1), torch.full((100, 3), 7.0))
    torch.testing.assert_close(y / y.norm(dim=-1, keepdim=True), x / x.norm(dim=-1, keepdim=True))
    assert torch.equal(power_normalize(torch.zeros(2, 7)), torch.zeros(2, 7))


@pytest.mark.parametrize(
    ("factory", "param"),
    [
        (lambda: BSC(1.5), "p_e"),
        (lambda: BSC(-0.1), "p_e"),
        (lambda: BSC(0.6), "p_e"),
        (lambda: AWGN(float("nan")), "snr_db"),
        (lambda: AWGN("ten"), "snr_db"),
        (lambda: BurstNoise(3.0, 1.2), "p_b"),
        (lambda: BurstNoise(3.0, 0.1, sigma_b=-1.0), "sigma_b"),
        (lambda: BurstNoise(float("nan"), 0.1), "snr_db"),
        (lambda: BurstNoise(3.0, 0.1, p_lh=2.0), "p_lh"),
        (lambda: BurstNoise(3.0, 0.1, p_hh=-0.5), "p_hh"),
    ],
)
def test_parameter_validation(factory, param):
    with pytest.raises(ValueError, match=param):
        factory()


def test_awgn_log_likelihood_is_min_distance():
    ch = AWGN(2.0)
    y = torch.randn(50, 7, dtype=torch.float64)
    cw = torch.randn(16, 7, dtype=torch.float64)
    ll = ch.log_likelihood(y, cw)
    dist = ((y[:, None] - cw[None]) ** 2).sum(-1)
    assert torch.equal(ll.argmax(-1), dist.argmin(-1))
    torch.testing.assert_close(ll - ll[:, :1], -(dist - dist[:, :1]) / (2 * ch.noise_var))


def test_burst_log_likelihood_matches_enumeration_of_state_paths():
    M = 4
    ch = BurstNoise(3.0, 0.1, sigma_b=2.0, p_lh=0.2, p_hh=0.6)
    y = torch.randn(5, M, dtype=torch.float64)
    cw = torch.randn(3, M, dtype=torch.float64)
    ll = ch.log_likelihood(y, cw)
    var = [ch.noise_var, ch.noise_var + 4.0]
    pi = ch.stationary_high
    trans = [[1 - ch.p_lh, ch.p_lh], [1 - ch.p_hh, ch.p_hh]]
    for b, k in itertools.product(range(5), range(3)):
        total = 0.0
        for path in itertools.product((0, 1), repeat=M):
            p = pi if path[0] else 1 - pi
            for i in range(1, M):
                p *= trans[path[i - 1]][path[i]]
            for i, s in enumerate(path):
                d = (y[b, i] - cw[k, i]).item()
                p *= math.exp(-d * d / (2 * var[s])) / math.sqrt(2 * math.pi * var[s])
            total += p
        assert ll[b, k].item() == pytest.approx(math.log(total), rel=1e-9)


def test_llr_over_awgn_is_2y_over_the_noise_variance_and_scaled_is_y():
    ch = AWGN(3.0)
    y = torch.linspace(-3, 3, 13).reshape(1, 13)
    assert torch.allclose(ch.llr(y), 2 * y / ch.noise_var, rtol=1e-5)
    assert torch.allclose(Channel.scaled_llr(ch, y), y, atol=1e-5)  # the generic formula
    for exact in (ch, AWGN(math.inf), BSC(0.1), BSC(0.0), Noiseless()):
        assert torch.equal(exact.scaled_llr(y), y)


def test_burst_llr_is_the_two_state_mixture_and_bounded_near_the_words():
    """Per use, p(y | x) = (1 - p_b) N(y; x, s_n^2) + p_b N(y; x, s_n^2 + s_b^2)."""
    ch = BurstNoise.from_expected_snr(20.0, 0.1)
    y = torch.linspace(-5, 5, 41, dtype=torch.float64).reshape(41, 1)
    v = (ch.noise_var, ch.noise_var + ch.sigma_b**2)

    def density(x: float) -> torch.Tensor:
        return sum(
            w * torch.exp(-((y - x) ** 2) / (2 * s)) / math.sqrt(2 * math.pi * s)
            for w, s in zip((0.9, 0.1), v, strict=True)
        )

    assert torch.allclose(ch.llr(y), (density(1.0) / density(-1.0)).log(), rtol=1e-6)
    scaled = ch.scaled_llr(y)
    assert torch.allclose(ch.scaled_llr(torch.tensor([1.0, -1.0])), torch.tensor([1.0, -1.0]))
    assert torch.equal(scaled, -ch.scaled_llr(-y))
    # an output in [3, 5] is far likelier a burst than a clean +1: it counts for under half
    assert scaled[y >= 3].abs().max() < 0.5


# -- argument checks (issue 24) -----------------------------------------------------------------
@pytest.mark.parametrize(
    "x", [[[0.0, 1.0, 1.0]], [[1.0, -1.0, 2.0]], [[1.0, math.nan, 1.0]], [[0.0, -1.0, 1.0]]]
)
def test_bsc_rejects_input_other_than_symbols(x):
    with pytest.raises(ValueError, match=r"^BSC input must be BPSK symbols \+-1"):
        BSC(0.1, seed=0)(torch.tensor(x))


def test_bsc_passes_all_zero_messages_nothing_sent():
    x = torch.tensor([[0.0, 0.0, 0.0], [1.0, -1.0, 1.0]])
    y = BSC(0.5, seed=0)(x)
    assert torch.equal(y[0], x[0]) and bool((y[1].abs() == 1).all())


def test_bpsk_takes_bits_only():
    assert torch.equal(bpsk([0, 1]), torch.tensor([1.0, -1.0]))
    assert torch.equal(bpsk(torch.tensor([True, False])), torch.tensor([-1.0, 1.0]))
    for bad, shown in (([0, 1, 2], "2"), (torch.tensor([0.5]), "0.5"), ([-1], "-1")):
        with pytest.raises(ValueError, match=rf"^bits must be 0 or 1, got an entry {shown}$"):
            bpsk(bad)


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_power_normalize_rejects_non_finite_and_takes_lists(bad):
    x = torch.ones(2, 7)
    x[1, 0] = bad
    with pytest.raises(ValueError, match=r"^x entries must be finite"):
        power_normalize(x)
    assert torch.equal(power_normalize([[3.0, 4.0]]), power_normalize(torch.tensor([[3.0, 4.0]])))
    with pytest.raises(ValueError, match=r"^x must have shape \[\.\.\., M\]"):
        power_normalize(torch.tensor(1.0))


@pytest.mark.parametrize(
    ("factory", "param"),
    [
        (lambda: BSC("0.1"), "p_e"),
        (lambda: BSC(True), "p_e"),
        (lambda: AWGN("5"), "snr_db"),
        (lambda: AWGN(False), "snr_db"),
        (lambda: AWGN(None), "snr_db"),
        (lambda: AWGN(5.0 + 0j), "snr_db"),
        (lambda: BurstNoise("3", 0.1), "snr_db"),
        (lambda: BurstNoise(3.0, "0.1"), "p_b"),
        (lambda: BurstNoise(3.0, 0.1, sigma_b="2"), "sigma_b"),
        (lambda: BurstNoise(3.0, 0.1, sigma_b=True), "sigma_b"),
        (lambda: BurstNoise.from_expected_snr(3.0, 0.1, sigma_b="2"), "sigma_b"),
        (lambda: Erasure("0.1"), "p"),
        (lambda: MultipleAccessAWGN("5"), "snr_db"),
        (lambda: BSC(0.1, seed="0"), "seed"),
        (lambda: AWGN(5.0, seed=-1), "seed"),
        (lambda: AWGN(5.0, seed=1.0), "seed"),
    ],
)
def test_numeric_arguments_reject_strings_bools_and_non_reals(factory, param):
    with pytest.raises(ValueError, match=rf"^{param} must be "):
        factory()


def test_numeric_arguments_take_numpy_scalars_and_0d_tensors():
    assert BSC(np.float32(0.25)).p_e == 0.25
    assert AWGN(np.int64(5)).snr_db == 5.0
    assert AWGN(torch.tensor(5.0)).snr_db == 5.0
    assert BurstNoise(3.0, 0.1, sigma_b=np.float32(2)).sigma_b == 2.0
    assert BurstNoise(3.0, np.float64(0.1)).p_b == 0.1
    assert Erasure(np.float64(0.5)).p == 0.5
    assert MultipleAccessAWGN(np.float32(5.0)).snr_db == 5.0
    assert BSC(0.1, seed=np.int64(3)).seed == 3


def test_hard_decision_rejects_non_finite_outputs():
    """A NaN would become bit 0 (``NaN < 0`` is False): a clear error instead."""
    from effcomm.channels import hard_decision

    assert torch.equal(hard_decision(torch.tensor([-0.5, 0.0, 2.0])), torch.tensor([1, 0, 0]))
    for bad in (float("nan"), float("inf")):
        with pytest.raises(ValueError, match="y entries must be finite"):
            hard_decision(torch.tensor([0.5, bad]))
