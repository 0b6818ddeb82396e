"""Multiple-access and erasure channels: statistics with stated sample sizes and tolerances."""

from __future__ import annotations

import math

import pytest
import torch

from effcomm.channels import AWGN, BSC, Erasure, MultipleAccessAWGN, bpsk

# Tolerances are K_SE standard errors of the estimate: a correct implementation fails with
# probability < 1e-4 per check (|z| > 4).
K_SE = 4.0


@pytest.mark.parametrize("p", [0.0, 0.1, 0.5, 1.0])
def test_erasure_rate_per_message(p):
    n = 200_000  # messages
    x = bpsk(torch.randint(0, 2, (n, 7), generator=torch.Generator().manual_seed(0)))
    y = Erasure(p, seed=1)(x)
    lost = Erasure.erased(y)
    # A message is either delivered intact or all zeros.
    assert torch.equal(y[~lost], x[~lost])
    assert bool((y[lost] == 0).all())
    rate = lost.double().mean().item()
    assert abs(rate - p) <= K_SE * math.sqrt(p * (1 - p) / n) + 1e-12


def test_erasure_per_symbol_is_independent_across_uses():
    n, M, p = 100_000, 2, 0.3
    y = Erasure(p, per_symbol=True, seed=2)(torch.ones(n, M))
    lost = (y == 0).double()  # [n, 2]
    for k in range(M):
        assert abs(lost[:, k].mean().item() - p) <= K_SE * math.sqrt(p * (1 - p) / n)
    # Both lost: p^2 if independent (a whole-message erasure would give p).
    both = (lost[:, 0] * lost[:, 1]).mean().item()
    assert abs(both - p * p) <= K_SE * math.sqrt(p * p * (1 - p * p) / n)


def test_erasure_after_inner_awgn():
    n, p, snr_db = 100_000, 0.2, 0.0
    x = torch.ones(n, 4, dtype=torch.float64)
    y = Erasure(p, inner=AWGN(snr_db), seed=3)(x)
    lost = Erasure.erased(y)
    assert abs(lost.double().mean().item() - p) <= K_SE * math.sqrt(p * (1 - p) / n)
    noise = (y[~lost] - 1.0).flatten()
    nv, k = 10 ** (-snr_db / 10), noise.numel()
    assert abs(noise.var().item() - nv) <= K_SE * math.sqrt(2 / k) * nv


def test_erasure_log_likelihood_ignores_erased_blocks():
    ch = Erasure(0.5, inner=AWGN(3.0), seed=4)
    codewords = bpsk(torch.tensor([[0, 0, 0], [1, 1, 1]]))
    y = ch(codewords.repeat(50, 1))
    ll = ch.log_likelihood(y, codewords)  # [100, 2]
    erased = Erasure.erased(y)
    assert erased.any() and (~erased).any()
    assert bool((ll[erased] == 0).all())
    assert torch.allclose(ll[~erased], AWGN(3.0).log_likelihood(y[~erased], codewords))


def test_erasure_seeded_generator_reproduces():
    x = torch.ones(1000, 5)
    g1, g2 = torch.Generator().manual_seed(7), torch.Generator().manual_seed(7)
    ch = Erasure(0.4, inner=BSC(0.1))
    assert torch.equal(ch(x, generator=g1), ch(x, generator=g2))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"p": -0.1}, "p must be in"),
        ({"p": 1.5}, "p must be in"),
        ({"p": "x"}, "p must be a number"),
        ({"p": 0.1, "per_symbol": 1}, "per_symbol"),
        ({"p": 0.1, "inner": "awgn"}, "inner"),
    ],
)
def test_erasure_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Erasure(**kwargs)


def test_mac_superposition_and_noise_variance():
    n, M, snr_db = 100_000, 4, 3.0
    gen = torch.Generator().manual_seed(5)
    x = bpsk(torch.randint(0, 2, (n, 3, M), generator=gen)).double()  # [n, 3 users, M]
    a = torch.tensor([[0.0, 1.0, 1.0], [1.0, 0.0, 1.0], [0.5, 2.0, 0.0]])  # [3 rx, 3 tx]
    ch = MultipleAccessAWGN(snr_db, adjacency=a, seed=6)
    y = ch(x)
    assert y.shape == (n, 3, M)
    noise = y - torch.einsum("rs,bsm->brm", a.double(), x)
    nv, k = 10 ** (-snr_db / 10), n * M
    for r in range(3):
        var = noise[:, r].var().item()
        assert abs(var - nv) <= K_SE * math.sqrt(2 / k) * nv  # 4e5 samples per receiver
        assert abs(noise[:, r].mean().item()) <= K_SE * math.sqrt(nv / k)
    # Independent noise across receivers: sample correlation has standard error 1/sqrt(k).
    c = torch.corrcoef(torch.stack([noise[:, 0].flatten(), noise[:, 1].flatten()]))[0, 1]
    assert abs(c.item()) <= K_SE / math.sqrt(k)


def test_mac_default_adjacency_is_everyone_else():
    x = torch.tensor([[[1.0, -1.0], [1.0, 1.0], [-1.0, -1.0]]])  # [1, 3, 2]
    y = MultipleAccessAWGN(math.inf)(x)
    expected = torch.tensor([[[0.0, 0.0], [0.0, -2.0], [2.0, 0.0]]])
    assert torch.equal(y, expected)


def test_mac_interference_collides_bpsk_without_coding():
    # Two users, one channel use, gain 1: b1 = +1, b2 = -1 and b1 = -1, b2 = +1 both give 0.
    ch = MultipleAccessAWGN(math.inf, adjacency=[[1.0, 1.0]])
    y1 = ch(torch.tensor([[[1.0], [-1.0]]]))
    y2 = ch(torch.tensor([[[-1.0], [1.0]]]))
    assert torch.equal(y1, y2)


@pytest.mark.parametrize(
    "args, match",
    [
        ((float("nan"),), "snr_db"),
        ((-math.inf,), "snr_db"),
        ((0.0, [1.0, 1.0]), "adjacency"),
        ((0.0, [[1.0, float("inf")]]), "finite"),
        ((0.0, "ab"), "adjacency"),
    ],
)
def test_mac_validation(args, match):
    with pytest.raises(ValueError, match=match):
        MultipleAccessAWGN(*args)


def test_mac_shape_errors():
    ch = MultipleAccessAWGN(0.0, adjacency=[[1.0, 1.0]])
    with pytest.raises(ValueError, match="n_tx"):
        ch(torch.ones(2, 3, 4))
    with pytest.raises(ValueError, match=r"\[batch, n_tx, M\]"):
        ch(torch.ones(2, 4))
