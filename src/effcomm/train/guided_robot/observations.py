"""What the guided robot's agents observe, in the form the trainers store and feed them.

The guide's observation is stored as a *pair id* ``treasure_cell * L^2 + scout_cell`` and
expanded to the env's one-hot vector when sampled, so a 100K replay costs 1.6 MB per model
instead of 100 MB. The scout observes the channel output, or (``JointConfig.scout_input =
"llr"``, an opt-in front end) its per-use scaled LLR.
"""

from __future__ import annotations

import torch
from torch import Tensor

from effcomm.channels.base import Channel
from effcomm.envs.guided_robot import GuidedRobotVecEnv

__all__ = ["guide_observation_table", "pair_ids", "pair_ids_of_obs", "scout_view"]


def guide_observation_table(L: int, device: str | torch.device = "cpu") -> Tensor:
    """``[L^4, 2 L^2]``: the env's one-hot guide observation of each pair id
    ``treasure_cell * L^2 + scout_cell`` (``[scout | treasure]``)."""
    L2 = L * L
    q = torch.arange(L2 * L2, device=device)
    table = torch.zeros(L2 * L2, 2 * L2, device=device)
    table[q, q % L2] = 1.0
    table[q, L2 + q // L2] = 1.0
    return table


def pair_ids(env: GuidedRobotVecEnv) -> Tensor:
    """``[N]`` pair ids of the env's current state."""
    return env.treasure_cell * (env.L * env.L) + env.scout_cell


def pair_ids_of_obs(obs: Tensor, L: int) -> Tensor:
    """``[N, 2 L^2]`` one-hot observations -> ``[N]`` pair ids."""
    L2 = L * L
    return obs[:, L2:].argmax(dim=1) * L2 + obs[:, :L2].argmax(dim=1)


def scout_view(channels: list[Channel], y: Tensor, scout_input: str) -> Tensor:
    """What the scouts observe of ``y: [K, N, M]``, member ``k`` through ``channels[k]``
    (``"output"``: ``y`` itself; ``"llr"``: :meth:`Channel.scaled_llr`)."""
    if scout_input == "output":
        return y
    return torch.stack([ch.scaled_llr(y[k]) for k, ch in enumerate(channels)])
