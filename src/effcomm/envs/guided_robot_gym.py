"""The guided robot without the channel: the paper's original single-agent MDP, as a gymnasium env.

``gymnasium.make("effcomm/GuidedRobot-v0", L=8, delta=0.0, t_max=200)``, registered on
``import effcomm.envs``; without a prior import, gymnasium >= 1.0 also accepts
``gymnasium.make("effcomm.envs:effcomm/GuidedRobot-v0")``. The agent sees the state and moves
the scout itself, so this is the noiseless limit of the two-agent game behind the paper's lower
bound LB.

- Observation: ``Box(0, 1, (2 L^2,), float32)``, one-hot scout cell then one-hot treasure cell
  (cell ``x * L + y``).
- Action: ``Discrete(16)``, the rows of :data:`~effcomm.envs.guided_robot.MOVES`.
- Reward: +10 on reaching the treasure (terminates), -1 per other step; truncated after ``t_max``
  steps.

It runs on :class:`~effcomm.envs.guided_robot.GuidedRobotVecEnv` with one env, so the dynamics
have a single implementation.

Version history: v0, first version.
"""

from __future__ import annotations

from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces

from effcomm.checks import check_int
from effcomm.envs.guided_robot import GuidedRobotVecEnv

__all__ = ["GuidedRobotGymEnv"]


class GuidedRobotGymEnv(gym.Env[np.ndarray, np.int64]):
    """Single-agent guided robot (no channel). See the module docstring.

    Args:
        L: grid side, ``>= 2``.
        delta: transition-noise probability in [0, 1].
        t_max: episode cap, ``>= 1``.
        render_mode: ``None`` or ``"ansi"`` (a text grid: ``S`` scout, ``T`` treasure).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["ansi"], "render_fps": 4}

    def __init__(
        self, L: int = 8, delta: float = 0.0, t_max: int = 200, render_mode: str | None = None
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'ansi', got {render_mode!r}")
        self.render_mode = render_mode
        self.core = GuidedRobotVecEnv(1, L=L, delta=delta, t_max=t_max)
        self.observation_space = spaces.Box(0.0, 1.0, (self.core.obs_dim,), np.float32)
        self.action_space = spaces.Discrete(GuidedRobotVecEnv.num_moves)
        self._move = torch.zeros(1, dtype=torch.long)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        obs = self.core.reset(seed=seed)
        return obs[0].numpy(), {}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        a = check_int("action", action, 0, GuidedRobotVecEnv.num_moves - 1)
        self._move[0] = a
        obs, reward, terminated, truncated, info = self.core.step(self._move)
        term, trunc = bool(terminated[0]), bool(truncated[0])
        # The core has already started the next episode; gymnasium expects the terminal obs.
        out = info["final_observation"] if term or trunc else obs
        return out[0].numpy(), float(reward[0]), term, trunc, {}

    def render(self) -> str | None:
        if self.render_mode != "ansi":
            return None
        L = self.core.L
        grid = [["." for _ in range(L)] for _ in range(L)]
        (tx, ty), (sx, sy) = self.core.treasure_pos[0].tolist(), self.core.scout_pos[0].tolist()
        grid[ty][tx] = "T"
        grid[sy][sx] = "S"
        # y grows upwards, x to the right.
        return "\n".join("".join(row) for row in reversed(grid)) + "\n"

    def close(self) -> None:
        pass
