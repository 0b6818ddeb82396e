"""Evaluation of guided-robot schemes: steps to the treasure over fresh episodes."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor

from effcomm.stats import Estimate, mean_estimate

__all__ = ["EpisodeStats", "episode_lengths"]


@dataclass(frozen=True)
class EpisodeStats:
    """Steps to the treasure over evaluation episodes.

    Attributes:
        lengths: ``[n_episodes]`` steps of each episode (``t_max`` where it was truncated).
        truncated: how many episodes hit ``t_max`` without reaching the treasure.
    """

    lengths: np.ndarray
    truncated: int

    @property
    def mean(self) -> Estimate:
        """Mean steps with its 95% half-width."""
        return mean_estimate(self.lengths)


def episode_lengths(env, act: Callable[[object], Tensor]) -> EpisodeStats:
    """Run the first episode of each of the ``env.num_envs`` parallel environments to its end.

    Args:
        env: a :class:`~effcomm.envs.GuidedRobotVecEnv`, freshly seeded; it is reset here.
        act: ``act(env) -> moves [N]``, the whole guide -> channel -> scout chain of one step
            (it calls ``env.transmit`` itself). Environments whose first episode has ended keep
            stepping (auto-reset) but are no longer counted.

    Returns:
        :class:`EpisodeStats` over ``env.num_envs`` episodes.
    """
    env.reset()
    n = env.num_envs
    lengths = torch.zeros(n, dtype=torch.long, device=env.device)
    truncated = torch.zeros(n, dtype=torch.bool, device=env.device)
    finished = torch.zeros(n, dtype=torch.bool, device=env.device)
    for _ in range(env.t_max):
        _, _, term, trunc, info = env.step(act(env))
        done = (term | trunc) & ~finished
        lengths = torch.where(done, info["episode_length"], lengths)
        truncated |= trunc & done
        finished |= done
        if bool(finished.all()):
            break
    return EpisodeStats(lengths.cpu().numpy(), int(truncated.sum()))
