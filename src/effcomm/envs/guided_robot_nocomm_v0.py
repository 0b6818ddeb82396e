"""# Guided Robot without its channel (``guided_robot_nocomm_v0``)

| | |
|---|---|
| Import | ``from effcomm.envs import guided_robot_nocomm_v0`` |
| API | PettingZoo ``ParallelEnv`` (``parallel_env(...)``) |
| Agents | ``["guide", "scout"]`` |
| Actions | guide: ``Discrete(1)`` (it cannot act on the grid); scout: ``Discrete(16)`` |
| Observations | guide: ``Box(0, 1, (2 L^2,))``; scout: ``Box(0, 1, (L^2,))`` |

The grid world of the guided robot (paper, Section "Guided Robot with Point-to-Point
Communications") as a plain Markov game with *no* communication: the guide sees the scout's and
the treasure's cells (one-hot scout cell, then one-hot treasure cell, cell ``x * L + y``), the
scout sees its own cell (one-hot) and moves. Both get the team reward, +10 when the scout ends a
step on the treasure (both terminate), -1 otherwise, and are truncated after ``t_max`` steps.

It exists to be wrapped: ``effcomm.comm.with_noisy_comm(parallel_env(), channel, M,
topology=[("guide", "scout")])`` gives the guide a message of ``M`` channel uses and the scout
the channel output, one step late: the paper's guided robot in the simultaneous-move form of
``guided_robot_v0.parallel_env`` (whose scout sees only the message; here it also sees its own
cell). The dynamics are those of :class:`~effcomm.envs.guided_robot.GuidedRobotVecEnv` with one
env; ``reset(seed=...)`` seeds it.

**Arguments.** ``parallel_env(L=8, delta=0.0, t_max=200)``.

**Version history.** v0: first version.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import torch
from gymnasium import spaces
from pettingzoo import ParallelEnv

from effcomm.envs.guided_robot import GuidedRobotVecEnv

__all__ = ["parallel_env", "raw_env"]


class raw_env(ParallelEnv):  # noqa: N801 - PettingZoo's name for the env class
    """The guided robot's grid world, two agents, no channel; see the module docstring."""

    metadata: ClassVar[dict[str, Any]] = {
        "name": "guided_robot_nocomm_v0",
        "render_modes": [],
        "is_parallelizable": True,
    }

    def __init__(self, L: int = 8, delta: float = 0.0, t_max: int = 200) -> None:
        self.core = GuidedRobotVecEnv(1, L=L, delta=delta, t_max=t_max)
        self.possible_agents = ["guide", "scout"]
        self.agents: list[str] = []
        L2 = self.core.L * self.core.L
        self._obs_spaces = {
            "guide": spaces.Box(0.0, 1.0, (2 * L2,), np.float32),
            "scout": spaces.Box(0.0, 1.0, (L2,), np.float32),
        }
        self._act_spaces = {
            "guide": spaces.Discrete(1),
            "scout": spaces.Discrete(GuidedRobotVecEnv.num_moves),
        }
        self._move = torch.zeros(1, dtype=torch.long)

    def observation_space(self, agent: str) -> spaces.Box:
        return self._obs_spaces[agent]

    def action_space(self, agent: str) -> spaces.Discrete:
        return self._act_spaces[agent]

    def _observations(self, guide_obs: torch.Tensor) -> dict[str, np.ndarray]:
        """``guide_obs: [1, 2 L^2]`` -> both agents' observations."""
        g = guide_obs[0].numpy()
        L2 = self.core.L * self.core.L
        return {"guide": g, "scout": g[:L2].copy()}

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict]]:
        self.agents = self.possible_agents[:]
        obs = self.core.reset(seed=seed)
        return self._observations(obs), {a: {} for a in self.agents}

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        if "scout" not in actions:
            raise ValueError("the scout must act every step")
        self._move[0] = int(actions["scout"])
        obs, reward, terminated, truncated, info = self.core.step(self._move)
        term, trunc = bool(terminated[0]), bool(truncated[0])
        # The core has already started its next episode; show the terminal state.
        observations = self._observations(info["final_observation"] if term or trunc else obs)
        agents = self.agents
        r = float(reward[0])
        if term or trunc:
            self.agents = []
        return (
            {a: observations[a] for a in agents},
            dict.fromkeys(agents, r),
            dict.fromkeys(agents, term),
            dict.fromkeys(agents, trunc),
            {a: {} for a in agents},
        )

    def state(self) -> np.ndarray:
        return self.core.observe_guide()[0].numpy()


def parallel_env(**kwargs: Any) -> raw_env:
    """The parallel env; see the module docstring for the arguments."""
    return raw_env(**kwargs)
