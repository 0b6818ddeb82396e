"""Exploration of discrete actions: the paper's epsilon schedule and epsilon-greedy choice.

Paper, Table "DNN architecture and hyperparameters": ``epsilon = eps_end + (eps_0 - eps_end)
exp(-episode / lambda)`` with ``eps_0 = 0.9``, ``eps_end = 0.05``, ``lambda = 1000``. The schedule
also scales the noise of continuous actions in :mod:`effcomm.comm.learner`; the noise processes
themselves (Gaussian, Ornstein-Uhlenbeck) are in :mod:`effcomm.agents.noise`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import Tensor

__all__ = ["EpsilonSchedule", "epsilon_greedy"]


@dataclass(frozen=True)
class EpsilonSchedule:
    """``epsilon(episode) = eps_end + (eps_0 - eps_end) * exp(-episode / decay_episodes)``.

    ``episode`` counts *finished* training episodes (the paper's counter; with parallel
    environments, the episodes finished over all of them).
    """

    #: epsilon at episode 0 (the paper: 0.9).
    eps_0: float = 0.9
    #: the floor epsilon decays to (the paper: 0.05).
    eps_end: float = 0.05
    #: the decay constant lambda, in episodes (the paper: 1000).
    decay_episodes: float = 1000.0

    def __post_init__(self) -> None:
        for name in ("eps_0", "eps_end"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], got {v!r}")
        if not self.decay_episodes > 0:
            raise ValueError(f"decay_episodes must be > 0, got {self.decay_episodes!r}")

    def __call__(self, episode: float | Tensor) -> float | Tensor:
        """epsilon at ``episode`` (a float, or a tensor of episode counts ``[...]``)."""
        if isinstance(episode, Tensor):
            decay = torch.exp(-episode.to(torch.float64) / self.decay_episodes)
            return (self.eps_end + (self.eps_0 - self.eps_end) * decay).to(torch.float32)
        return self.eps_end + (self.eps_0 - self.eps_end) * math.exp(-episode / self.decay_episodes)


def epsilon_greedy(
    q: Tensor, epsilon: Tensor | float, generator: torch.Generator | None = None
) -> Tensor:
    """Greedy actions of ``q`` replaced by uniform ones w.p. ``epsilon``.

    Args:
        q: ``[K, N, A]`` action values of ``K`` models for ``N`` observations.
        epsilon: a float, or ``[K]`` one epsilon per model.
        generator: source of the coin flips and random actions.

    Returns:
        ``[K, N]`` long actions.
    """
    K, N, A = q.shape
    greedy = q.argmax(dim=-1)
    eps = torch.as_tensor(epsilon, dtype=q.dtype, device=q.device).reshape(-1, 1)  # [K or 1, 1]
    explore = torch.rand(K, N, generator=generator, device=q.device) < eps
    random = torch.randint(0, A, (K, N), generator=generator, device=q.device)
    return torch.where(explore, random, greedy)
