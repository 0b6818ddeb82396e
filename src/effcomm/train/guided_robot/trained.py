"""Trained guided-robot agents: a joint guide/scout ensemble and the noiseless DQN."""

from __future__ import annotations

from dataclasses import dataclass, field

import torch
from torch import Tensor

from effcomm.agents.nets import EnsembleMLP
from effcomm.channels.base import power_normalize
from effcomm.envs.guided_robot import GuidedRobotVecEnv, message_index_to_symbols
from effcomm.train.guided_robot.config import JointConfig, NoiselessConfig
from effcomm.train.guided_robot.loop import History
from effcomm.train.guided_robot.observations import guide_observation_table, pair_ids, scout_view

__all__ = ["TrainedJoint", "TrainedNoiseless", "policy_tables"]


@dataclass
class TrainedJoint:
    """A trained guide/scout ensemble (``K`` members, one per channel of the config).

    ``trained[k]`` is member ``k`` alone; :meth:`act` (one member) is the greedy chain
    guide -> ``env.transmit`` -> scout, usable with :func:`effcomm.evaluation.episode_lengths`.

    Attributes:
        config: the training config.
        guide: ``"binary"``: the guide's Q network ``[K, N, 2L^2] -> [K, N, 2^M]``; ``"real"``:
            its actor ``[K, N, 2L^2] -> [K, N, M]`` (normalised after).
        scout: the scout's Q network ``[K, N, M] -> [K, N, 16]``.
        history: training curve.
        wall_seconds: training time.
        env_steps: vector steps per member times ``num_envs`` (transitions per member).
        updates: gradient steps per agent.
    """

    config: JointConfig
    guide: EnsembleMLP
    scout: EnsembleMLP
    history: History = field(default_factory=History)
    wall_seconds: float = 0.0
    env_steps: int = 0
    updates: int = 0

    def __post_init__(self) -> None:
        self._obs_table = guide_observation_table(self.config.L)
        self._symbols = message_index_to_symbols(torch.arange(2**self.config.M), self.config.M)
        self._views = [spec.build() for spec in self.config.channels]

    def __len__(self) -> int:
        return self.config.num_models

    def __getitem__(self, k: int) -> TrainedJoint:
        if not 0 <= k < len(self):
            raise IndexError(f"member {k} out of range for {len(self)} members")
        return TrainedJoint(
            self.config.member(k),
            self.guide.member(k),
            self.scout.member(k),
            self.history.member(k),
            self.wall_seconds,
            self.env_steps,
            self.updates,
        )

    def _single(self) -> None:
        if len(self) != 1:
            raise ValueError(f"act() needs one member; index the {len(self)}-member ensemble")

    def make_env(self, num_envs: int, seed: int | None = None) -> GuidedRobotVecEnv:
        """A fresh env of this member's setting (channel, delta, L, M, t_max)."""
        self._single()
        c = self.config
        return GuidedRobotVecEnv(
            num_envs,
            L=c.L,
            delta=c.delta(0),
            t_max=c.t_max,
            M=c.M,
            channel=c.channels[0].build(),
            guide_inputs=c.guide,
            seed=seed,
        )

    @torch.no_grad()
    def message(self, env: GuidedRobotVecEnv) -> Tensor:
        """The greedy guide's messages ``[N, M]`` for the env's current state."""
        self._single()
        obs = self._obs_table.index_select(0, pair_ids(env).cpu())[None]  # [1, N, 2L^2]
        out = self.guide(obs)[0]
        if self.config.guide == "binary":
            return self._symbols.index_select(0, out.argmax(dim=-1)).to(env.device)
        return power_normalize(out).to(env.device)

    @torch.no_grad()
    def decode(self, y: Tensor) -> Tensor:
        """The greedy scout's moves ``[N]`` for channel outputs ``y: [N, M]`` (seen through its
        front end, ``config.scout_input``)."""
        self._single()
        obs = scout_view(self._views, y.cpu()[None].float(), self.config.scout_input)
        return self.scout(obs)[0].argmax(dim=-1).to(y.device)

    def act(self, env: GuidedRobotVecEnv) -> Tensor:
        """One greedy step of the chain: ``[N]`` moves (calls ``env.transmit``)."""
        return self.decode(env.transmit(self.message(env)))

    def state(self) -> dict[str, dict[str, Tensor]]:
        """The networks' state dicts (for :func:`effcomm.train.checkpoint.save_run`)."""
        return {"guide": self.guide.state_dict(), "scout": self.scout.state_dict()}


@dataclass
class TrainedNoiseless:
    """The noiseless DQN of separate learning, ``K = len(config.deltas)`` members.

    Attributes:
        config: the training config.
        q: Q network ``[K, N, 2L^2] -> [K, N, 16]``.
        tables: ``[K, L^2, L^2]`` long greedy moves indexed ``[treasure_cell, scout_cell]``
            (the ``policy`` of :class:`~effcomm.baselines.HammingSeparation`).
    """

    config: NoiselessConfig
    q: EnsembleMLP
    tables: Tensor
    history: History = field(default_factory=History)
    wall_seconds: float = 0.0
    env_steps: int = 0
    updates: int = 0

    def table(self, k: int = 0) -> Tensor:
        """``[L^2, L^2]`` policy table of member ``k``."""
        return self.tables[k]


@torch.no_grad()
def policy_tables(q: EnsembleMLP, L: int) -> Tensor:
    obs = guide_observation_table(L)  # [L^4, 2L^2], row = treasure * L^2 + scout
    moves = q(obs.expand(q.num_models, -1, -1)).argmax(dim=-1)  # [K, L^4]
    return moves.reshape(q.num_models, L * L, L * L)
