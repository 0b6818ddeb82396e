"""# Guided Robot (``guided_robot_v0``)

| | |
|---|---|
| Import | ``from effcomm.envs import guided_robot_v0`` |
| Actions | guide: ``Discrete(2**M)`` or ``Box(-1, 1, (M,))``; scout: ``Discrete(16)`` |
| Parallel API | yes (``aec_to_parallel``; messages arrive one step late, see below) |
| Agents | ``["guide", "scout"]`` |
| Observations | guide: ``Box(0, 1, (2 L^2,))``; scout: ``Box(-inf, inf, (M,))``, BSC: [-1, 1] |

The guided robot of Tung et al. (JSAC 2021), Section "Guided Robot with Point-to-Point
Communications": a scout on an ``L x L`` grid must reach a treasure. The guide sees both
positions but cannot move; the scout moves but sees only what the guide sends through a noisy
channel of ``M`` uses.

**Order of play (AEC).** Each cycle the guide acts first: its action is the message. The scout
then observes the channel output of that message and moves. The environment advances after the
scout's move, and both agents receive the same team reward: +10 if the scout is on the treasure
(both terminate), otherwise -1. Both are truncated after ``t_max`` moves.

**Guide actions.** ``guide_inputs="binary"``: ``Discrete(2**M)``, a message index mapped to the
BPSK word of its ``M`` bits, most significant bit first, bit 0 -> +1, bit 1 -> -1
(:func:`~effcomm.envs.guided_robot.message_index_to_symbols`); this is the paper's DQN guide with
``2^M`` outputs. ``guide_inputs="real"``: ``Box(-1, 1, (M,), float32)``, power-normalised to
``||x||^2 = M`` before the channel (paper eq. power_norm), the DDPG guide; the all-zero action
sends zeros.

**Observations.** guide: ``float32 [2 L^2]``, one-hot scout cell then one-hot treasure cell,
cell ``x * L + y``. scout: ``float32 [M]``, the channel output of the last message (zeros before
the first). ``state()`` is the guide's observation.

**Parallel form.** ``parallel_env(**cfg)`` is ``pettingzoo.utils.aec_to_parallel(env(**cfg))``:
all actions of a cycle are chosen together, so the scout's action at step ``t`` is chosen from
the channel output of the message sent at step ``t - 1``, and the message of step ``t`` is in the
scout's observation returned by that step. Messages arrive one step late.

**Arguments.** ``env(L=8, delta=0.0, t_max=200, M=7, channel=None, guide_inputs="binary",
render_mode=None)``: ``delta`` is the transition noise probability, ``channel`` an
:class:`effcomm.channels.Channel` (``None``: noiseless), ``render_mode`` ``None`` or ``"ansi"``.
Seeding: ``reset(seed=...)`` seeds the env and its channel draws.

The dynamics are those of :class:`~effcomm.envs.guided_robot.GuidedRobotVecEnv` with one env.
Runs on CPU (observations are NumPy arrays); train with the vectorised core for speed.

**Version history.** v0: first version.
"""

from __future__ import annotations

from typing import Any, ClassVar, Literal

import numpy as np
import torch
from gymnasium import spaces
from pettingzoo.utils import wrappers
from pettingzoo.utils.conversions import aec_to_parallel

from effcomm.channels.base import Channel
from effcomm.envs._speaker_listener import SpeakerListenerEnv
from effcomm.envs.guided_robot import GuidedRobotVecEnv, message_index_to_symbols

__all__ = ["env", "parallel_env", "raw_env"]


class raw_env(SpeakerListenerEnv):  # noqa: N801 - PettingZoo's name for the unwrapped env
    """The unwrapped AEC guided robot; see the module docstring."""

    metadata: ClassVar[dict[str, Any]] = {
        "name": "guided_robot_v0",
        "render_modes": ["ansi"],
        "is_parallelizable": True,
        "render_fps": 4,
    }
    speaker = "guide"
    listener = "scout"

    def __init__(
        self,
        L: int = 8,
        delta: float = 0.0,
        t_max: int = 200,
        M: int = 7,
        channel: Channel | None = None,
        guide_inputs: Literal["binary", "real"] = "binary",
        render_mode: str | None = None,
    ) -> None:
        self.core = GuidedRobotVecEnv(
            1, L=L, delta=delta, t_max=t_max, M=M, channel=channel, guide_inputs=guide_inputs
        )
        M = self.core.M
        guide_obs = spaces.Box(0.0, 1.0, (self.core.obs_dim,), np.float32)
        if guide_inputs == "binary":
            guide_action: spaces.Space = spaces.Discrete(2**M)
        else:
            guide_action = spaces.Box(-1.0, 1.0, (M,), np.float32)
        bound = 1.0 if self.core.channel.binary_output else np.inf
        scout_obs = spaces.Box(-bound, bound, (M,), np.float32)
        super().__init__(
            guide_obs, guide_action, scout_obs, spaces.Discrete(GuidedRobotVecEnv.num_moves),
            render_mode,
        )  # fmt: skip
        self._move = torch.zeros(1, dtype=torch.long)

    def _reset_core(self, seed: int | None) -> np.ndarray:
        return self.core.reset(seed=seed)[0].numpy()

    def _speak(self, action: Any) -> np.ndarray:
        if self.core.guide_inputs == "binary":
            message = message_index_to_symbols(torch.tensor([int(action)]), self.core.M)
        else:
            message = torch.as_tensor(np.asarray(action, dtype=np.float32)).reshape(1, -1)
        return self.core.transmit(message)[0].numpy().astype(np.float32, copy=False)

    def _act(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self._move[0] = int(action)
        obs, reward, terminated, truncated, info = self.core.step(self._move)
        term, trunc = bool(terminated[0]), bool(truncated[0])
        # The core has already started its next episode; PettingZoo shows the terminal state.
        guide_obs = info["final_observation"] if term or trunc else obs
        return guide_obs[0].numpy(), float(reward[0]), term, trunc, {}

    def render(self) -> str | None:
        if self.render_mode != "ansi":
            return None
        L = self.core.L
        grid = [["." for _ in range(L)] for _ in range(L)]
        guide_obs = self._observations[self.speaker]
        s, g = int(guide_obs[: L * L].argmax()), int(guide_obs[L * L :].argmax())
        grid[g // L][g % L] = "T"
        grid[s // L][s % L] = "S"
        # Row x, column y.
        return "\n".join("".join(row) for row in grid) + "\n"


def env(**kwargs: Any) -> wrappers.OrderEnforcingWrapper:
    """The AEC env with PettingZoo's usual wrappers (action bounds asserted, order enforced)."""
    return wrappers.OrderEnforcingWrapper(wrappers.AssertOutOfBoundsWrapper(raw_env(**kwargs)))


def parallel_env(**kwargs: Any):
    """``aec_to_parallel(env(**kwargs))``: messages arrive one step late (module docstring)."""
    return aec_to_parallel(env(**kwargs))
