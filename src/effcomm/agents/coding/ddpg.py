"""DDPG transmitter for the one-step channel-coding game (paper eqs. ch_coding_ddpg_critic_loss,
ch_coding_ddpg_policy_loss).

The episodes are one step long, so the critic regresses the immediate reward,
``(Q(o, a) - r)^2``, with no target networks; the actor ascends ``Q(o, mu(o))``. Exploration
follows the paper's algorithm: ``a = normalise(mu(o) + w)`` with Gaussian or OU noise ``w`` whose
std decays as ``std_end + (std_0 - std_end) exp(-episode / decay)`` (the shape of the paper's
epsilon schedule). The receiver learns from the same episodes by cross-entropy.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from effcomm.agents.coding.base import CodingConfig, CodingLearner
from effcomm.agents.nets import mlp
from effcomm.agents.noise import GaussianNoise, OUNoise
from effcomm.agents.replay import ReplayBuffer
from effcomm.channels import power_normalize
from effcomm.checks import check_positive, check_python_int

__all__ = ["CodingDDPGConfig", "DDPGLearner"]


@dataclass
class CodingDDPGConfig(CodingConfig):
    """DDPG hyperparameters of the channel-coding transmitter (one-step episodes: no discount,
    no target networks); the guided-robot guide's are :class:`effcomm.agents.ddpg.DDPGConfig`."""

    #: "gaussian" or "ou" exploration noise.
    exploration: str = "gaussian"
    #: initial exploration std per channel use (signal power 1).
    exploration_std: float = 0.3
    #: final exploration std.
    exploration_std_end: float = 0.05
    #: e-folding of the std decay, in episodes (the paper's lambda is 1000 for one episode/step).
    exploration_decay: float = 200_000.0
    #: OU mean-reversion rate (``exploration="ou"`` only).
    ou_theta: float = 0.15
    #: critic replay capacity (paper: 100K); 0 regresses on the episodes just played.
    critic_replay: int = 0
    #: critic updates per step.
    critic_steps: int = 1

    def validate(self) -> None:
        super().validate()
        if self.exploration not in ("gaussian", "ou"):
            raise ValueError(f"exploration must be 'gaussian' or 'ou', got {self.exploration!r}")
        check_positive("exploration_std", self.exploration_std, allow_zero=True)
        check_positive("exploration_std_end", self.exploration_std_end, allow_zero=True)
        check_positive("exploration_decay", self.exploration_decay)
        check_positive("ou_theta", self.ou_theta)
        check_python_int("critic_replay", self.critic_replay, 0)
        check_python_int("critic_steps", self.critic_steps, 1)


class DDPGLearner(CodingLearner):
    """Deterministic transmitter ``mu_psi``, critic ``Q_theta1(o, a)``, CE receiver."""

    def __init__(self, config: CodingDDPGConfig, num_messages, M, device, generator) -> None:
        super().__init__(config, num_messages, M, device, generator)
        self.critic = mlp(num_messages + M, 1, config.hidden, config.init_std).to(device)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=config.lr)
        self.actor_opt = torch.optim.Adam(self.transmitter.parameters(), lr=config.lr)
        # Sized by the first batch (see exploration_noise); built now so a checkpoint restores.
        self.noise = self._make_noise((0, M))
        self.replay = (
            ReplayBuffer(
                config.critic_replay,
                {
                    "o": ((num_messages,), torch.get_default_dtype()),
                    "a": ((M,), torch.get_default_dtype()),
                    "r": ((), torch.get_default_dtype()),
                },
                device=device,
            )
            if config.critic_replay > 0
            else None
        )

    def q(self, o: Tensor, a: Tensor) -> Tensor:
        """``Q(o, a)``: ``[B, K], [B, M] -> [B]``."""
        return self.critic(torch.cat([o, a], dim=-1)).squeeze(-1)

    def exploration_scale(self, episode: int) -> float:
        """The decayed std divided by the initial std (1 at episode 0)."""
        cfg = self.config
        if cfg.exploration_std == 0:
            return 0.0
        std = cfg.exploration_std_end + (cfg.exploration_std - cfg.exploration_std_end) * float(
            torch.exp(torch.tensor(-episode / cfg.exploration_decay))
        )
        return std / cfg.exploration_std

    def _make_noise(
        self, shape: tuple[int, ...], device: torch.device | None = None
    ) -> GaussianNoise | OUNoise:
        cfg, device = self.config, device or self.device
        if cfg.exploration == "ou":
            std, theta = cfg.exploration_std, cfg.ou_theta
            return OUNoise(shape, theta, std, device=device, generator=self.generator)
        return GaussianNoise(shape, cfg.exploration_std, device, self.generator)

    def exploration_noise(self, mu: Tensor, episode: int) -> Tensor:
        """The noise ``w: [N, M]`` added to the transmitter outputs ``mu: [N, M]``, its std
        decayed to ``episode``. An OU process runs across steps, one per batch slot (episodes in
        the same slot are consecutive); a batch of another shape restarts it at zero."""
        if self.noise.shape != tuple(mu.shape):
            self.noise = self._make_noise(tuple(mu.shape), mu.device)
        return self.noise.sample(self.exploration_scale(episode))

    def step(self, env, episodes_done: int) -> int:
        cfg = self.config
        obs, m = env.observe_transmitter(), env.message
        with torch.no_grad():
            mu = self.transmitter(obs)
            w = self.exploration_noise(mu, episodes_done)
            a = power_normalize(mu + w)  # [N, M]
            y = env.transmit(a)
            _, r, *_ = env.step(self.receiver.log_probs(y))  # r = log Pr(m | y)
        self.update_receiver(y, m)
        # Critic: regress the one-step reward (eq. ch_coding_ddpg_critic_loss).
        if self.replay is not None:  # one model: [1, B, ...] in and out
            self.replay.add(o=obs[None], a=a[None], r=r[None])
        for _ in range(cfg.critic_steps):
            if self.replay is not None:
                b = self.replay.sample(max(env.num_envs, cfg.replay_batch), self.generator)
                o_b, a_b, r_b = b["o"][0], b["a"][0], b["r"][0]
            else:
                o_b, a_b, r_b = obs, a, r
            critic_loss = (self.q(o_b, a_b) - r_b).pow(2).mean()
            self.critic_opt.zero_grad(set_to_none=True)
            critic_loss.backward()
            self.critic_opt.step()
        # Actor: ascend Q(o, mu(o)) (eq. ch_coding_ddpg_policy_loss).
        actor_loss = -self.q(obs, self.transmitter(obs)).mean()
        self.actor_opt.zero_grad(set_to_none=True)
        actor_loss.backward()
        self.actor_opt.step()
        return env.num_envs

    def state_dict(self) -> dict:
        sd = super().state_dict()
        sd["critic"] = self.critic.state_dict()
        return sd
