"""The DQN of separate learning: the scout's moves learned on the noiseless MDP
(``effcomm/GuidedRobot-v0``), ``K = len(deltas)`` members side by side. Its greedy move table,
sent with Hamming(7,4), is the HAMMING (HC/RC) baseline
(:class:`~effcomm.baselines.HammingSeparation`)."""

from __future__ import annotations

import copy
from typing import Any

import torch
from torch import Tensor

from effcomm.agents.dqn import DQN
from effcomm.agents.replay import ReplayBuffer
from effcomm.envs.guided_robot import GuidedRobotVecEnv
from effcomm.runs import Checkpointer, MetricsLog, capture_state, restore_state
from effcomm.seeding import sub_seed
from effcomm.train.guided_robot.config import NoiselessConfig
from effcomm.train.guided_robot.loop import History, run_training
from effcomm.train.guided_robot.observations import (
    guide_observation_table,
    pair_ids,
    pair_ids_of_obs,
)
from effcomm.train.guided_robot.trained import TrainedNoiseless, policy_tables

__all__ = ["train_noiseless_dqn"]


class NoiselessLearners:
    """The ``K`` DQNs of a :class:`NoiselessConfig`, with their envs and replay."""

    def __init__(self, c: NoiselessConfig, gen: torch.Generator) -> None:
        K, N, L = len(c.deltas), c.num_envs, c.L
        self.c, self.gen = c, gen
        self.envs = [
            GuidedRobotVecEnv(N, L, d, c.t_max, seed=sub_seed(c.seed, "env", k))
            for k, d in enumerate(c.deltas)
        ]
        self.obs_table = guide_observation_table(L)
        self.dqn = DQN(2 * L * L, GuidedRobotVecEnv.num_moves, c.dqn, K, gen)
        self.buf = ReplayBuffer(
            c.dqn.replay_capacity,
            {"q": ((), torch.long), "action": ((), torch.long), "reward": ((), torch.float32),
             "next_q": ((), torch.long), "done": ((), torch.bool)},
            K,
        )  # fmt: skip
        for env in self.envs:
            env.reset()

    def optimizers(self) -> list[tuple[torch.optim.Optimizer, float]]:
        return [(self.dqn.optimizer, self.c.dqn.lr)]

    def step(self, eps: Tensor, episodes: Tensor) -> Tensor:
        q = torch.stack([pair_ids(e) for e in self.envs])  # [K, N]
        a = self.dqn.act(self.obs_table[q], eps, self.gen)
        out = [e.step(a[k]) for k, e in enumerate(self.envs)]
        reward = torch.stack([o[1] for o in out])
        term = torch.stack([o[2] for o in out])
        next_q = torch.stack([pair_ids_of_obs(o[4]["final_observation"], self.c.L) for o in out])
        self.buf.add(q=q, action=a, reward=reward, next_q=next_q, done=term)
        return torch.stack([o[4]["episode_length"] for o in out])  # [K, N]

    def anneal(self, budget_used: float) -> None:
        """Nothing changes with the budget used (no channel)."""

    def ready(self) -> bool:
        return len(self.buf) >= max(self.c.learning_starts, 1)

    def update(self, episodes: Tensor, active: Tensor | None = None) -> None:
        b = self.buf.sample(self.c.dqn.batch_size, self.gen)
        t = self.obs_table
        self.dqn.update(t[b["q"]], b["action"], b["reward"], t[b["next_q"]], b["done"], active)

    def state(self) -> dict[str, Any]:
        return {"dqn": self.dqn.state_dict(), "optimizer": self.dqn.optimizer.state_dict(),
                "buf": capture_state(self.buf)}  # fmt: skip

    def load_state(self, st: dict[str, Any]) -> None:
        self.dqn.load_state_dict(st["dqn"])
        self.dqn.optimizer.load_state_dict(st["optimizer"])
        restore_state(self.buf, st["buf"])

    def snapshot(self, history: History, seconds: float, env_steps: int,
                 updates: int) -> TrainedNoiseless:  # fmt: skip
        q_net = copy.deepcopy(self.dqn.q)
        return TrainedNoiseless(self.c, q_net, policy_tables(q_net, self.c.L), history, seconds,
                                env_steps, updates)  # fmt: skip


def train_noiseless_dqn(
    config: NoiselessConfig,
    progress: Any = None,
    checkpoint: Checkpointer | None = None,
    metrics: MetricsLog | None = None,
) -> TrainedNoiseless:
    """Train the DQN of separate learning on the noiseless MDP, ``K = len(deltas)`` side by side
    (``progress``, ``checkpoint``, ``metrics``: as
    :func:`~effcomm.train.guided_robot.loop.run_training`).

    Returns:
        :class:`TrainedNoiseless`; ``.tables[k]`` is the ``[L^2, L^2]`` greedy move table to pass
        to :class:`~effcomm.baselines.HammingSeparation`.
    """
    gen = torch.Generator().manual_seed(sub_seed(config.seed, "agents"))
    return run_training(config, NoiselessLearners(config, gen), gen, progress, checkpoint, metrics)
