"""# Channel Coding (``channel_coding_v0``)

| | |
|---|---|
| Import | ``from effcomm.envs import channel_coding_v0`` |
| Actions | transmitter: ``Box(-1, 1, (M,))``; receiver: ``Discrete(2**B)`` |
| Parallel API | yes (``aec_to_parallel``; degenerate here, see below) |
| Agents | ``["transmitter", "receiver"]`` |
| Observation | transmitter: ``Box(0, 1, (2**B,))``; receiver: ``Box(-inf, inf, (M,))`` |

Joint channel coding and modulation as a one-step game, Tung et al. (JSAC 2021), Section "Joint
Channel Coding and Modulation". The transmitter observes one of ``2^B`` messages (one-hot) and
sends ``M`` real channel uses, power-normalised to ``||x||^2 = M`` (paper eq. power_norm; the
all-zero action sends zeros). The receiver observes the channel output and picks a message.

**Order of play (AEC).** The transmitter acts, then the receiver; after the receiver both get the
team reward, 1.0 if its decision is the message and 0.0 otherwise (BLER = 1 - mean reward), and
both terminate: every episode is one cycle. ``infos`` of the final step hold ``"message"`` and
``"correct"``. ``state()`` is the transmitter's observation.

**Parallel form.** ``parallel_env(**cfg)`` is ``pettingzoo.utils.aec_to_parallel(env(**cfg))``.
In the parallel form messages arrive one step late: the receiver's action is chosen before the
channel output of this episode's message is seen, and the episode lasts one step, so in this
game the receiver decides blind. It exists for API completeness; learn with the AEC form or with
:class:`~effcomm.envs.channel_coding.ChannelCodingVecEnv`.

**Arguments.** ``env(B=4, M=7, channel=None)``: ``channel`` an :class:`effcomm.channels.Channel`,
``None`` meaning ``AWGN(5 dB)``. Seeding: ``reset(seed=...)`` seeds the messages and the channel
draws. Runs on CPU (observations are NumPy arrays).

The dynamics are those of :class:`~effcomm.envs.channel_coding.ChannelCodingVecEnv` with one env.

**Version history.** v0: first version.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
import torch
from gymnasium import spaces
from pettingzoo.utils import wrappers
from pettingzoo.utils.conversions import aec_to_parallel

from effcomm.channels.base import Channel
from effcomm.envs._speaker_listener import SpeakerListenerEnv
from effcomm.envs.channel_coding import ChannelCodingVecEnv

__all__ = ["env", "parallel_env", "raw_env"]


class raw_env(SpeakerListenerEnv):  # noqa: N801 - PettingZoo's name for the unwrapped env
    """The unwrapped AEC channel-coding game; see the module docstring."""

    metadata: ClassVar[dict[str, Any]] = {
        "name": "channel_coding_v0",
        "render_modes": [],
        "is_parallelizable": True,
    }
    speaker = "transmitter"
    listener = "receiver"

    def __init__(
        self, B: int = 4, M: int = 7, channel: Channel | None = None, render_mode: None = None
    ) -> None:
        self.core = ChannelCodingVecEnv(1, B=B, M=M, channel=channel)
        M = self.core.M
        super().__init__(
            spaces.Box(0.0, 1.0, (self.core.num_messages,), np.float32),
            spaces.Box(-1.0, 1.0, (M,), np.float32),
            spaces.Box(-np.inf, np.inf, (M,), np.float32),
            spaces.Discrete(self.core.num_messages),
            render_mode,
        )
        self._decision = torch.zeros(1, dtype=torch.long)

    def _reset_core(self, seed: int | None) -> np.ndarray:
        return self.core.reset(seed=seed)[0].numpy()

    def _speak(self, action: Any) -> np.ndarray:
        x = torch.as_tensor(np.asarray(action, dtype=np.float32)).reshape(1, -1)
        return self.core.transmit(x)[0].numpy().astype(np.float32, copy=False)

    def _act(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        self._decision[0] = int(action)
        # The transmitter's terminal observation is the message it just sent, not the next one.
        speaker_obs = self._observations[self.speaker]
        _, reward, _, _, info = self.core.step(self._decision)
        extra = {"message": int(info["message"][0]), "correct": bool(info["correct"][0])}
        return speaker_obs, float(reward[0]), True, False, extra


def env(**kwargs: Any) -> wrappers.OrderEnforcingWrapper:
    """The AEC env with PettingZoo's usual wrappers (action bounds asserted, order enforced)."""
    return wrappers.OrderEnforcingWrapper(wrappers.AssertOutOfBoundsWrapper(raw_env(**kwargs)))


def parallel_env(**kwargs: Any):
    """``aec_to_parallel(env(**kwargs))``: the receiver decides blind (module docstring)."""
    return aec_to_parallel(env(**kwargs))
