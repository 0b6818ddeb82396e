"""REINFORCE (Aoudia & Hoydis 2019) and the paper's actor-critic (A2C) transmitters.

The transmitter's policy is a Gaussian perturbation of its normalised output,
``a = mu(o) + sigma w``, ``w ~ N(0, I_M)``, ``sigma^2`` = :attr:`ReinforceConfig.perturbation_var`
(per channel use, against a signal power of 1); the env power-normalises ``a`` before the channel
(paper, Algorithm "channel_coding": add the noise, then normalise). Its log-density is

    log pi(a | o) = -||a - mu(o)||^2 / (2 sigma^2) - (M/2) log(2 pi sigma^2).

REINFORCE ascends ``grad log pi(a|o) r`` (eq. reinforce_loss); A2C subtracts a per-message baseline
``v(o)``, a moving average of the rewards with weight ``alpha`` (eqs. a2c_loss, value_estimate).
Two schedules (:attr:`ReinforceConfig.schedule`):

- ``"alternating"`` (Aoudia & Hoydis): a receiver phase (the deterministic transmitter's signals,
  cross-entropy update) and a transmitter phase (perturbed signals, policy-gradient update with
  the receiver's log-probability of the true message as the reward), each on its own episodes.
- ``"paper"`` (the paper's Algorithm "channel_coding"): each step plays one batch of episodes
  with the perturbed transmitter, stores them, and from them updates the receiver (cross-entropy,
  on a replayed minibatch when ``receiver_replay > 0``) and then the transmitter (policy
  gradient with the reward the episode earned, on a replayed minibatch when
  ``transmitter_replay > 0``), as the paper's DDPG does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import Tensor

from effcomm.agents.coding.base import CodingConfig, CodingLearner
from effcomm.agents.replay import ReplayBuffer
from effcomm.checks import check_positive, check_python_int

__all__ = [
    "SCHEDULES",
    "A2CConfig",
    "MessageBaseline",
    "ReinforceConfig",
    "ReinforceLearner",
    "gaussian_log_prob",
]


#: the training schedules of :class:`ReinforceConfig` (the module docstring).
SCHEDULES = ("alternating", "paper")


def gaussian_log_prob(a: Tensor, mean: Tensor, var: float) -> Tensor:
    """``log N(a; mean, var I)`` summed over the last dimension: ``[B, M], [B, M] -> [B]``."""
    M = a.shape[-1]
    return -(a - mean).pow(2).sum(-1) / (2.0 * var) - 0.5 * M * math.log(2.0 * math.pi * var)


class MessageBaseline:
    """Per-message value estimate ``v(o)`` updated by the paper's eq. value_estimate.

    ``v(o) <- (1 - alpha) v(o) + alpha * mean{r : (o, a) in batch, o = o'}`` for every message
    present in the batch (the others keep their value); ``v`` starts at zero.

    Args:
        num_messages: ``K``.
        alpha: weight of the new batch mean (paper: 0.01).
    """

    def __init__(self, num_messages: int, alpha: float, device: torch.device | str = "cpu"):
        if not (isinstance(alpha, int | float) and 0 < alpha <= 1):
            raise ValueError(f"alpha must be in (0, 1], got {alpha!r}")
        self.alpha = float(alpha)
        self.values = torch.zeros(num_messages, device=device)  # [K]

    def __call__(self, m: Tensor) -> Tensor:
        """``v(m)``: ``[B]`` long -> ``[B]``."""
        return self.values[m]

    def update(self, m: Tensor, r: Tensor) -> None:
        """Apply eq. value_estimate with the batch ``(m: [B], r: [B])``."""
        K = self.values.numel()
        count = torch.bincount(m, minlength=K).to(r.dtype)  # |B_1(o)|
        total = torch.zeros(K, dtype=r.dtype, device=r.device).index_add_(0, m, r)
        seen = count > 0
        batch_mean = total / count.clamp_min(1)
        self.values = torch.where(
            seen, (1 - self.alpha) * self.values + self.alpha * batch_mean, self.values
        )


@dataclass
class ReinforceConfig(CodingConfig):
    """REINFORCE (no baseline), on the paper's schedule or Aoudia & Hoydis' alternating one."""

    #: sigma^2 of the Gaussian policy per channel use (signal power 1).
    perturbation_var: float = 0.02
    #: receiver updates per round (each on a fresh batch of episodes).
    receiver_steps: int = 1
    #: transmitter updates per round (each on a fresh batch of episodes).
    transmitter_steps: int = 1
    #: subtract the per-message moving-average baseline (A2C).
    baseline: bool = False
    #: weight of the baseline's moving average (paper: 0.01).
    alpha: float = 0.01
    #: "paper" (the paper's: one perturbed batch per step for both updates) or "alternating"
    #: (receiver_steps, then transmitter_steps, batches per step); the module docstring.
    schedule: str = "paper"
    #: the "paper" schedule's transmitter replay capacity (paper: 100K); 0 trains on the
    #: episodes just played.
    transmitter_replay: int = 0

    def validate(self) -> None:
        super().validate()
        check_positive("perturbation_var", self.perturbation_var)
        for name in ("receiver_steps", "transmitter_steps"):
            check_python_int(name, getattr(self, name), 1)
        if self.schedule not in SCHEDULES:
            raise ValueError(f"schedule must be one of {SCHEDULES}, got {self.schedule!r}")
        check_python_int("transmitter_replay", self.transmitter_replay, 0)
        if self.transmitter_replay and self.schedule != "paper":
            raise ValueError("transmitter_replay > 0 needs schedule='paper'")
        if not (isinstance(self.alpha, int | float) and 0 < self.alpha <= 1):
            raise ValueError(f"alpha must be in (0, 1], got {self.alpha!r}")


@dataclass
class A2CConfig(ReinforceConfig):
    """The paper's actor-critic: REINFORCE minus the per-message baseline (alpha = 0.01)."""

    baseline: bool = True


class ReinforceLearner(CodingLearner):
    """REINFORCE / A2C transmitter with a cross-entropy receiver (see the module docstring)."""

    def __init__(self, config: ReinforceConfig, num_messages, M, device, generator) -> None:
        super().__init__(config, num_messages, M, device, generator)
        self.tx_opt = torch.optim.Adam(self.transmitter.parameters(), lr=config.lr)
        self.value = (
            MessageBaseline(num_messages, config.alpha, device) if config.baseline else None
        )
        self.tx_replay = (
            ReplayBuffer(
                config.transmitter_replay,
                {
                    "o": ((num_messages,), torch.get_default_dtype()),
                    "m": ((), torch.long),
                    "a": ((M,), torch.get_default_dtype()),
                    "r": ((), torch.get_default_dtype()),
                },
                device=self.device,
            )
            if config.transmitter_replay > 0
            else None
        )

    def policy_loss(self, a: Tensor, mean: Tensor, r: Tensor, m: Tensor) -> Tensor:
        """``-mean_b[(r_b - v(m_b)) log pi(a_b | m_b)]``; its gradient is minus eq. reinforce_loss
        (or a2c_loss with a baseline) averaged over the batch."""
        adv = r if self.value is None else r - self.value(m)
        return -(adv.detach() * gaussian_log_prob(a, mean, self.config.perturbation_var)).mean()

    def _update_transmitter(self, mean: Tensor, m: Tensor, a: Tensor, r: Tensor) -> None:
        """One Adam step of the policy gradient on ``(mean: [B, M]`` (the transmitter's output,
        with its graph), ``m: [B], a: [B, M], r: [B])``, then the baseline's update (after the
        gradient, as in the paper's algorithm)."""
        loss = self.policy_loss(a, mean, r, m)
        self.tx_opt.zero_grad(set_to_none=True)
        loss.backward()
        self.tx_opt.step()
        if self.value is not None:
            self.value.update(m, r)

    def _paper_step(self, env) -> int:
        """The paper's schedule: one perturbed batch, the receiver's update, the transmitter's."""
        obs, m = env.observe_transmitter(), env.message
        with torch.set_grad_enabled(self.tx_replay is None):  # its graph serves the update
            mean = self.transmitter(obs)  # [N, M]
        w = torch.randn(mean.shape, generator=self.generator, device=mean.device)
        a = mean.detach() + math.sqrt(self.config.perturbation_var) * w
        with torch.no_grad():
            y = env.transmit(a)
            _, r, *_ = env.step(self.receiver.log_probs(y))  # r = log Pr(m | y)
        self.update_receiver(y, m)
        if self.tx_replay is not None:  # one model: [1, B, ...] in and out
            self.tx_replay.add(o=obs[None], m=m[None], a=a[None], r=r[None])
            b = self.tx_replay.sample(self.config.replay_batch, self.generator)
            obs, m, a, r = b["o"][0], b["m"][0], b["a"][0], b["r"][0]
            mean = self.transmitter(obs)
        self._update_transmitter(mean, m, a, r)
        return env.num_envs

    def step(self, env, episodes_done: int) -> int:
        cfg = self.config
        if cfg.schedule == "paper":
            return self._paper_step(env)
        played = 0
        for _ in range(cfg.receiver_steps):
            obs, m = env.observe_transmitter(), env.message
            with torch.no_grad():
                y = env.transmit(self.transmitter(obs))
            self.update_receiver(y, m)
            with torch.no_grad():
                env.step(self.receiver.log_probs(y))
            played += env.num_envs
        for _ in range(cfg.transmitter_steps):
            obs, m = env.observe_transmitter(), env.message
            mean = self.transmitter(obs)  # [N, M], ||mean||^2 = M
            w = torch.randn(mean.shape, generator=self.generator, device=mean.device)
            a = mean.detach() + math.sqrt(cfg.perturbation_var) * w
            with torch.no_grad():
                y = env.transmit(a)
                _, r, *_ = env.step(self.receiver.log_probs(y))  # r = log Pr(m | y)
            self._update_transmitter(mean, m, a, r)
            played += env.num_envs
        return played

    def state_dict(self) -> dict:
        sd = super().state_dict()
        if self.value is not None:
            sd["baseline"] = self.value.values.clone()
        return sd
