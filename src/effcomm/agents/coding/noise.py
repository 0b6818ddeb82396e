"""Exploration noise for the deterministic (DDPG) transmitter: Gaussian or Ornstein-Uhlenbeck."""

from __future__ import annotations

import math

import torch
from torch import Tensor

__all__ = ["GaussianNoise", "OUNoise", "make_noise"]


class GaussianNoise:
    """``w ~ N(0, std^2 I)`` of shape ``[B, M]``, independent across calls."""

    def __init__(self, std: float) -> None:
        if not std >= 0:
            raise ValueError(f"exploration_std must be >= 0, got {std!r}")
        self.std = float(std)

    def __call__(self, shape: torch.Size, generator: torch.Generator, device, scale=1.0) -> Tensor:
        """A noise sample ``[*shape]``, its std multiplied by ``scale`` (the decay schedule)."""
        return self.std * scale * torch.randn(shape, generator=generator, device=device)


class OUNoise:
    """Ornstein-Uhlenbeck noise, ``w <- w - theta w dt + std sqrt(dt) N(0, I)``, per batch slot.

    The process runs across training steps, one state per slot of the batch (episodes in the
    same slot are consecutive); a batch of another shape restarts it at zero.
    """

    def __init__(self, std: float, theta: float = 0.15, dt: float = 1.0) -> None:
        if not std >= 0:
            raise ValueError(f"exploration_std must be >= 0, got {std!r}")
        if not theta > 0:
            raise ValueError(f"ou_theta must be > 0, got {theta!r}")
        self.std, self.theta, self.dt = float(std), float(theta), float(dt)
        self._state: Tensor | None = None

    def __call__(self, shape: torch.Size, generator: torch.Generator, device, scale=1.0) -> Tensor:
        if self._state is None or self._state.shape != shape:
            self._state = torch.zeros(shape, device=device)
        dw = torch.randn(shape, generator=generator, device=device)
        self._state = self._state * (1 - self.theta * self.dt) + self.std * math.sqrt(self.dt) * dw
        return scale * self._state


def make_noise(kind: str, std: float, theta: float = 0.15) -> GaussianNoise | OUNoise:
    """``kind`` ``"gaussian"`` or ``"ou"``."""
    if kind == "gaussian":
        return GaussianNoise(std)
    if kind == "ou":
        return OUNoise(std, theta)
    raise ValueError(f"exploration must be 'gaussian' or 'ou', got {kind!r}")
