"""What every channel-coding learner shares: the hyperparameters common to all methods, the
transmitter/receiver pair and the receiver's cross-entropy update (paper, Algorithm
"channel_coding", lines "Compute average receiver loss" and "Update theta_2").

A :class:`CodingLearner` plays its own episodes (``step(env, ...)``), unlike the minibatch
``update`` of :mod:`effcomm.agents.dqn` / :mod:`effcomm.agents.ddpg` and the ``act`` / ``store`` /
``update`` of :class:`effcomm.comm.learner.Learner`: its play is part of its update (the AE's
gradient goes through the channel). :mod:`effcomm.agents` compares the three.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import torch
from torch import Tensor

from effcomm.agents.coding.networks import Receiver, Transmitter
from effcomm.agents.nets import PAPER_HIDDEN, PAPER_INIT_STD
from effcomm.agents.replay import ReplayBuffer
from effcomm.checks import check_positive, check_python_int

__all__ = ["CodingConfig", "CodingLearner"]


@dataclass
class CodingConfig:
    """Hyperparameters shared by all methods (paper defaults where the paper gives them)."""

    #: Adam learning rate of every network (paper: 0.001).
    lr: float = 1e-3
    #: hidden widths of every MLP (paper: 64, 64).
    hidden: tuple[int, ...] = PAPER_HIDDEN
    #: weights ~ N(0, init_std^2), zero biases (paper: 0.01); None = PyTorch's default init.
    init_std: float | None = PAPER_INIT_STD
    #: receiver replay capacity (paper: 100K); 0 trains on the episodes just played.
    receiver_replay: int = 0
    #: receiver minibatch drawn from the replay when ``receiver_replay > 0`` (paper: 128).
    replay_batch: int = 128
    #: final learning rate over ``lr``, reached by cosine decay at the end of the budget
    #: (1.0: constant, the paper).
    lr_final_ratio: float = 1.0

    def validate(self) -> None:
        """Raise ``ValueError`` naming the first bad field."""
        check_positive("lr", self.lr)
        if not self.hidden or any(not isinstance(h, int) or h < 1 for h in self.hidden):
            raise ValueError(f"hidden must be a non-empty tuple of ints >= 1, got {self.hidden!r}")
        if self.init_std is not None:
            check_positive("init_std", self.init_std)
        check_python_int("receiver_replay", self.receiver_replay, 0)
        check_python_int("replay_batch", self.replay_batch, 1)
        if not (isinstance(self.lr_final_ratio, int | float) and 0 < self.lr_final_ratio <= 1):
            raise ValueError(f"lr_final_ratio must be in (0, 1], got {self.lr_final_ratio!r}")

    def as_dict(self) -> dict:
        """Field name -> value (for run logs)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


class CodingLearner:
    """A transmitter/receiver pair and its receiver update; subclasses add the transmitter's.

    Subclasses implement :meth:`step`: play one batch of one-step episodes (or more) in a
    :class:`~effcomm.envs.channel_coding.ChannelCodingVecEnv`, update, and return the number of
    episodes played.

    Args:
        config: the method's hyperparameters.
        num_messages, M: ``2^B`` and channel uses.
        device: where the networks live.
        generator: the learner's own randomness (exploration, policy perturbations, replay
            sampling); the env's generator drives messages and channel noise.
    """

    def __init__(
        self,
        config: CodingConfig,
        num_messages: int,
        M: int,
        device: torch.device | str,
        generator: torch.Generator,
    ) -> None:
        config.validate()
        self.config = config
        self.device = torch.device(device)
        self.generator = generator
        self.transmitter = Transmitter(num_messages, M, config.hidden, config.init_std).to(device)
        self.receiver = Receiver(num_messages, M, config.hidden, config.init_std).to(device)
        self.rx_opt = torch.optim.Adam(self.receiver.parameters(), lr=config.lr)
        self.rx_replay = (
            ReplayBuffer(
                config.receiver_replay,
                {"y": ((M,), torch.get_default_dtype()), "m": ((), torch.long)},
                device=self.device,
            )
            if config.receiver_replay > 0
            else None
        )

    def update_receiver(self, y: Tensor, m: Tensor) -> float:
        """One Adam step on the mean cross-entropy of ``(y: [B, M], m: [B])``, or of a replayed
        minibatch after storing them. Returns the loss."""
        if self.rx_replay is not None:  # one model: [1, B, ...] in and out
            self.rx_replay.add(y=y[None], m=m[None])
            batch = self.rx_replay.sample(self.config.replay_batch, self.generator)
            y, m = batch["y"][0], batch["m"][0]
        loss = self.receiver.loss(y.detach(), m)
        self.rx_opt.zero_grad(set_to_none=True)
        loss.backward()
        self.rx_opt.step()
        return float(loss.detach())

    def optimizers(self) -> list[torch.optim.Optimizer]:
        """Every optimiser of the learner (for the learning-rate schedule)."""
        return [v for v in vars(self).values() if isinstance(v, torch.optim.Optimizer)]

    def set_progress(self, fraction: float) -> None:
        """Cosine learning-rate decay from ``lr`` to ``lr * lr_final_ratio`` at ``fraction = 1``."""
        ratio = self.config.lr_final_ratio
        scale = ratio + (1 - ratio) * 0.5 * (1 + math.cos(math.pi * min(max(fraction, 0), 1)))
        for opt in self.optimizers():
            for group in opt.param_groups:
                group["lr"] = self.config.lr * scale

    def step(self, env, episodes_done: int) -> int:
        """Play and learn from one batch of episodes; returns how many episodes were played."""
        raise NotImplementedError

    def state_dict(self) -> dict:
        """Networks and optimiser states (and any method state), for checkpoints."""
        return {
            "transmitter": self.transmitter.state_dict(),
            "receiver": self.receiver.state_dict(),
        }
