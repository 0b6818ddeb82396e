"""Exploration noise for continuous actions: Gaussian and Ornstein-Uhlenbeck processes.

Both have one contract: built for a ``shape`` (e.g. ``[K, N, M]``: models, envs, message
dimensions, or ``[N, M]``), :meth:`sample` returns the next noise of that shape, its scale
multiplied by ``scale`` (a decay schedule), and :meth:`reset` restarts the processes (a no-op for
the memoryless Gaussian). The guide of the guided-robot game (:mod:`effcomm.agents.ddpg`, paper
Algorithm "robot_awgn") adds OU noise to its actor output; the DDPG transmitter of the
channel-coding game (:mod:`effcomm.agents.coding.ddpg`) adds either.

The epsilon schedule and epsilon-greedy choice of discrete actions are in
:mod:`effcomm.agents.exploration`: they pick actions, these perturb them.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

__all__ = ["GaussianNoise", "OUNoise"]


class GaussianNoise:
    """``w ~ N(0, sigma^2 I)`` of shape ``shape``, independent across calls.

    Args:
        shape: the noise's shape, e.g. ``(N, M)``.
        sigma: the standard deviation.
        device: where the samples live.
        generator: source of the samples.
    """

    def __init__(
        self,
        shape: tuple[int, ...],
        sigma: float,
        device: str | torch.device = "cpu",
        generator: torch.Generator | None = None,
    ) -> None:
        if not sigma >= 0:
            raise ValueError(f"sigma must be >= 0, got {sigma!r}")
        self.shape = tuple(shape)
        self.sigma = float(sigma)
        self.device = torch.device(device)
        self.generator = generator

    def reset(self, mask: Tensor | None = None) -> None:
        """Nothing to restart: the samples are independent."""

    def sample(self, scale: float = 1.0) -> Tensor:
        """A sample ``[*shape]`` of std ``sigma * scale``."""
        noise = torch.randn(self.shape, generator=self.generator, device=self.device)
        return self.sigma * scale * noise


class OUNoise:
    """Ornstein-Uhlenbeck noise, one process per entry of ``shape`` (e.g. model, env, dimension).

    ``w <- w + theta (mu - w) dt + sigma sqrt(dt) n``, ``n ~ N(0, 1)``; processes start at
    ``mu`` and restart there with :meth:`reset` (at the start of each episode). :attr:`shape` is
    that of :attr:`state`, so a restored state brings its shape along.

    Args:
        shape: ``(K, N, M)``, or any shape.
        theta: mean-reversion rate (0.15, Lillicrap et al.).
        sigma: noise scale (0.2, Lillicrap et al.).
        dt: time step.
        mu: long-run mean.
        device: where the state lives.
        generator: source of the Gaussian increments.
    """

    def __init__(
        self,
        shape: tuple[int, ...],
        theta: float = 0.15,
        sigma: float = 0.2,
        dt: float = 1.0,
        mu: float = 0.0,
        device: str | torch.device = "cpu",
        generator: torch.Generator | None = None,
    ) -> None:
        if theta < 0 or sigma < 0 or dt <= 0:
            raise ValueError(
                f"theta and sigma must be >= 0 and dt > 0, got {theta!r}, {sigma!r}, {dt!r}"
            )
        self.theta, self.sigma, self.dt, self.mu = theta, sigma, dt, mu
        self.generator = generator
        self.state = torch.full(tuple(shape), float(mu), device=device)

    @property
    def shape(self) -> tuple[int, ...]:
        """The shape of the processes' state and of each sample."""
        return tuple(self.state.shape)

    def reset(self, mask: Tensor | None = None) -> None:
        """Restart all processes, or those where ``mask`` (``shape`` without its last
        dimension, e.g. ``[K, N]``) is True."""
        if mask is None:
            self.state = torch.full_like(self.state, self.mu)
        else:
            self.state = self.state.masked_fill(mask.unsqueeze(-1), self.mu)

    def sample(self, scale: float = 1.0) -> Tensor:
        """Advance one step and return the noise ``[*shape]``, times ``scale``."""
        n = torch.randn(self.shape, generator=self.generator, device=self.state.device)
        drift = self.theta * (self.mu - self.state) * self.dt
        self.state = self.state + drift + self.sigma * math.sqrt(self.dt) * n
        return self.state if scale == 1.0 else scale * self.state
