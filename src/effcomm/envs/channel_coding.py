"""Joint channel coding and modulation as a one-step game, vectorised over N episodes.

Paper, Section "Joint Channel Coding and Modulation" and Algorithm "channel_coding": the
*transmitter* observes one of ``2^B`` messages and sends ``M`` real channel uses (power-normalised,
paper eq. power_norm); the *receiver* observes the channel output and chooses one of the ``2^B``
messages. Every episode ends after that one step; the figure of merit is the block error rate
``BLER = 1 - mean(correct)``.

Batching contract of :class:`ChannelCodingVecEnv`: a leading ``num_envs`` dimension ``N``;
``obs = env.reset()``, ``y = env.transmit(x)``, ``obs, reward, terminated, truncated, info =
env.step(decision)``; every episode terminates at each step and the returned ``obs`` already
belongs to the next episode (same-step autoreset), ``info["message"]`` holds the finished
episodes' messages.
"""

from __future__ import annotations

import torch
from torch import Tensor

from effcomm.channels.awgn import AWGN
from effcomm.channels.base import Channel, power_normalize
from effcomm.checks import check_int

__all__ = ["DEFAULT_SNR_DB", "ChannelCodingVecEnv"]

#: SNR (dB) of the default AWGN channel: the paper's convergence plot of this game is at 5 dB.
DEFAULT_SNR_DB = 5.0


class ChannelCodingVecEnv:
    """``num_envs`` one-step channel-coding games played together.

    Args:
        num_envs: number of parallel episodes ``N >= 1``.
        B: bits per message, ``1 <= B <= 16`` (``2^B`` messages).
        M: real channel uses per message, ``>= 1``.
        channel: the link; ``None`` means ``AWGN(DEFAULT_SNR_DB)`` (5 dB, the SNR of the paper's
            convergence plot). Each episode is new, so channels with memory are reset before each
            transmission. Over a binary-input channel (BSC) send +-1 words: power normalisation
            leaves them unchanged.
        device: where all state lives.
        seed: seed of :attr:`generator`, the only source of randomness of the env and of its
            channel calls (nondeterministic when ``None``).

    Attributes:
        message: ``[N]`` long, the current episodes' messages in ``0 .. 2^B - 1``.

    Example:
        >>> env = ChannelCodingVecEnv(8, seed=0)
        >>> obs = env.reset()
        >>> y = env.transmit(torch.randn(8, 7))
        >>> obs, reward, terminated, truncated, info = env.step(torch.zeros(8, dtype=torch.long))
        >>> obs.shape, bool(terminated.all())
        (torch.Size([8, 16]), True)
    """

    def __init__(
        self,
        num_envs: int,
        B: int = 4,
        M: int = 7,
        channel: Channel | None = None,
        device: str | torch.device = "cpu",
        seed: int | None = None,
    ) -> None:
        self.num_envs = check_int("num_envs", num_envs, 1)
        self.B = check_int("B", B, 1, 16)
        self.M = check_int("M", M, 1)
        self.num_messages = 2**self.B
        channel = AWGN(DEFAULT_SNR_DB) if channel is None else channel
        if not isinstance(channel, Channel):
            raise ValueError(f"channel must be an effcomm Channel or None, got {channel!r}")
        self.channel = channel
        self.device = torch.device(device)
        self.generator = torch.Generator(device=self.device)
        if seed is None:
            self.generator.seed()
        else:
            self.generator.manual_seed(check_int("seed", seed, 0))
        self._eye = torch.eye(self.num_messages, device=self.device)
        self._terminated = torch.ones(self.num_envs, dtype=torch.bool, device=self.device)
        self._truncated = torch.zeros(self.num_envs, dtype=torch.bool, device=self.device)
        self.message = torch.zeros(self.num_envs, dtype=torch.long, device=self.device)
        self._obs: Tensor | None = None

    def _new_messages(self) -> Tensor:
        self.message = torch.randint(
            0, self.num_messages, (self.num_envs,), generator=self.generator, device=self.device
        )
        self._obs = self._eye.index_select(0, self.message)
        return self._obs

    def reset(self, seed: int | None = None) -> Tensor:
        """Draw new uniform messages.

        Args:
            seed: if given, re-seeds :attr:`generator` first.

        Returns:
            ``[N, 2^B]`` float32 one-hot of :attr:`message`, the transmitter's observation.
        """
        if seed is not None:
            self.generator.manual_seed(check_int("seed", seed, 0))
        return self._new_messages()

    def observe_transmitter(self) -> Tensor:
        """``[N, 2^B]`` float32 one-hot of the current messages."""
        if self._obs is None:
            raise RuntimeError("call reset() before observe_transmitter()")
        return self._obs

    def transmit(self, x: Tensor) -> Tensor:
        """Power-normalise the transmitter's signals and send them: the receiver's observation.

        Args:
            x: ``[N, M]`` real channel inputs.

        Returns:
            ``[N, M]`` channel output.
        """
        if x.shape != (self.num_envs, self.M):
            raise ValueError(
                f"x must have shape ({self.num_envs}, {self.M}) = (num_envs, M), "
                f"got {tuple(x.shape)}"
            )
        if not x.dtype.is_floating_point:
            x = x.to(torch.float32)
        self.channel.reset()  # every episode is a new one
        return self.channel(power_normalize(x), generator=self.generator)

    def step(
        self, receiver_output: Tensor
    ) -> tuple[Tensor, Tensor, Tensor, Tensor, dict[str, Tensor]]:
        """Score the receiver and start the next episodes.

        Args:
            receiver_output: either ``[N]`` integer decisions (reward 1.0 if correct, else 0.0),
                or ``[N, 2^B]`` float log-probabilities (reward = log-probability of the true
                message, the term of the true message in the paper's eq. ce_reward).

        Returns:
            ``obs``: ``[N, 2^B]`` the next episodes' transmitter observations;
            ``reward``: ``[N]`` float;
            ``terminated``: ``[N]`` bool, all True; ``truncated``: ``[N]`` bool, all False;
            ``info``: ``"message"`` ``[N]`` long, the finished episodes' messages, and
            ``"correct"`` ``[N]`` bool (the decision, or the arg-max of the log-probabilities,
            equals the message).
        """
        message = self.message
        if receiver_output.shape == (self.num_envs,) and not (
            receiver_output.dtype.is_floating_point or receiver_output.dtype == torch.bool
        ):
            correct = receiver_output.to(self.device) == message
            reward = correct.to(torch.float32)
        elif (
            receiver_output.shape == (self.num_envs, self.num_messages)
            and receiver_output.dtype.is_floating_point
        ):
            log_probs = receiver_output.to(self.device)
            reward = log_probs.gather(1, message[:, None]).squeeze(1)
            correct = log_probs.argmax(dim=1) == message
        else:
            raise ValueError(
                f"receiver_output must be integer decisions of shape ({self.num_envs},) or float "
                f"log-probabilities of shape ({self.num_envs}, {self.num_messages}), got "
                f"{receiver_output.dtype} {tuple(receiver_output.shape)}"
            )
        obs = self._new_messages()
        info = {"message": message, "correct": correct}
        return obs, reward, self._terminated.clone(), self._truncated.clone(), info

    def __repr__(self) -> str:
        return (
            f"ChannelCodingVecEnv(num_envs={self.num_envs}, B={self.B}, M={self.M}, "
            f"channel={self.channel!r}, device={str(self.device)!r})"
        )
