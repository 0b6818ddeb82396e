"""Exploration: the epsilon schedule and epsilon-greedy, OU and Gaussian noise."""

import math

import pytest
import torch

from effcomm.agents.exploration import EpsilonSchedule, epsilon_greedy
from effcomm.agents.noise import GaussianNoise, OUNoise


def test_epsilon_schedule_values():
    eps = EpsilonSchedule()
    assert eps(0) == pytest.approx(0.9)
    assert eps(1000) == pytest.approx(0.05 + 0.85 * math.exp(-1))
    assert eps(1e7) == pytest.approx(0.05)
    t = eps(torch.tensor([0, 1000]))
    assert torch.allclose(t, torch.tensor([0.9, 0.05 + 0.85 * math.exp(-1)]))
    with pytest.raises(ValueError, match="eps_end"):
        EpsilonSchedule(eps_end=1.5)
    with pytest.raises(ValueError, match="decay_episodes"):
        EpsilonSchedule(decay_episodes=0)


def test_epsilon_greedy_rate():
    gen = torch.Generator().manual_seed(0)
    q = torch.zeros(2, 20_000, 4)
    q[..., 2] = 1.0
    a = epsilon_greedy(q, torch.tensor([0.0, 0.4]), gen)
    assert bool((a[0] == 2).all())
    # model 1: P(a != 2) = 0.4 * 3/4 = 0.3, within 0.015 on 20K draws (> 4 sigma)
    assert abs((a[1] != 2).float().mean().item() - 0.3) < 0.015


def test_ou_noise_reset_and_stationary_std():
    ou = OUNoise((1, 4000, 2), theta=0.15, sigma=0.2, generator=torch.Generator().manual_seed(0))
    for _ in range(200):
        x = ou.sample()
    # stationary std of the discretised process: sigma / sqrt(1 - (1 - theta)^2) = 0.3843
    assert abs(x.std().item() - 0.2 / math.sqrt(1 - 0.85**2)) < 0.02
    ou.reset(torch.tensor([[True] * 2000 + [False] * 2000]))
    assert bool((ou.state[0, :2000] == 0).all()) and bool((ou.state[0, 2000:] != 0).any())


def test_noises_share_one_contract():
    gen = torch.Generator().manual_seed(0)
    g = GaussianNoise((3, 2), 0.5, generator=gen)
    g.reset()
    x = g.sample(0.5)
    assert x.shape == (3, 2)
    assert torch.equal(x, 0.5 * 0.5 * torch.randn(3, 2, generator=torch.Generator().manual_seed(0)))
    ou = OUNoise((3, 2), generator=torch.Generator().manual_seed(0))
    y = ou.sample(2.0)
    assert torch.equal(y, 2.0 * ou.state) and ou.shape == (3, 2)
    ou.state = torch.zeros(5, 2)  # a restored state brings its shape
    assert ou.shape == (5, 2) and ou.sample().shape == (5, 2)
    with pytest.raises(ValueError, match="sigma"):
        GaussianNoise((1,), -1.0)
