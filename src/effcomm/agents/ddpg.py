"""DDPG for the real-valued guide (paper eqs. ddpg_critic_loss, ddpg_policy_loss), ``K`` models
side by side.

The actor ``mu_psi: o -> R^M`` is followed by the power normalisation of eq. power_norm, so the
guide's action *is* the transmitted message (``||m||^2 = M``); the env's own normalisation is then
the identity. The critic ``Q_theta(o, m)`` sees the normalised message, and the policy gradient
flows through the normalisation. Exploration adds Ornstein-Uhlenbeck noise to the actor output
*before* normalising, as Algorithm "robot_awgn" does.

Options that go beyond the paper (all off by default; studies/README.md has their measurements):
``candidates`` lets the BPSK words, the BINARY guide's alphabet, take part in exploration and in
the actor step; ``max_target`` bootstraps the critic from the best of those words, not only from
the actor's message; ``critic_hidden`` sizes the critic apart from the actor; and
``action_layer = 1`` feeds the message to the critic's second layer (Lillicrap et al.'s DDPG)
instead of its input.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import torch
from torch import Tensor, nn

from effcomm.agents.nets import PAPER_HIDDEN, PAPER_INIT_STD, EnsembleMLP, soft_update
from effcomm.agents.optim import EnsembleAdam
from effcomm.channels.base import bpsk, power_normalize
from effcomm.checks import check_learning_config

__all__ = ["DDPG", "DDPGConfig"]


@dataclass(frozen=True)
class DDPGConfig:
    """DDPG hyperparameters; defaults are the paper's networks and rates, and Lillicrap et al.'s
    OU parameters (the paper does not give them)."""

    #: hidden widths of actor and critic.
    hidden: tuple[int, ...] = PAPER_HIDDEN
    #: hidden widths of the critic alone (None: ``hidden``). The critic must rank the messages
    #: of every state: ``studies/real_critic.py`` measures how often its best word is right.
    critic_hidden: tuple[int, ...] | None = None
    #: weights ~ N(0, init_std^2); None = PyTorch's default initialisation.
    init_std: float | None = PAPER_INIT_STD
    #: Adam learning rate of the actor.
    actor_lr: float = 1e-3
    #: Adam learning rate of the critic.
    critic_lr: float = 1e-3
    #: discount factor.
    gamma: float = 0.99
    #: soft target rate for actor and critic.
    tau: float = 0.005
    #: transitions per minibatch.
    batch_size: int = 128
    #: replay buffer size per model.
    replay_capacity: int = 100_000
    #: OU mean-reversion rate.
    ou_theta: float = 0.15
    #: OU noise scale (in units of the actor output, before normalisation).
    ou_sigma: float = 0.2
    #: where the exploration noise goes. ``"actor"``: on the actor output, before normalising
    #: (Algorithm "robot_awgn"), so its effect shrinks as the output grows (a trained guide's
    #: output norms differ widely between states, studies/README.md). ``"message"``: on the
    #: normalised message, which is then normalised again, so the noise is ``ou_sigma`` per
    #: channel use whatever the scale.
    noise_on: str = "actor"
    #: 0: the paper's DDPG. ``n > 0``: with the run's epsilon the guide sends a uniformly random
    #: BPSK word instead of its noisy actor output, and each actor step also pulls the message
    #: ``mu(o)`` towards the best of ``n`` random words under the critic, where that word's value
    #: beats ``mu(o)``'s. A fixed decoder makes ``Q(o, m)`` nearly piecewise constant in ``m`` at
    #: high SNR: the policy gradient alone hardly moves a message into a better decoding region.
    candidates: int = 0
    #: the critic layer that the message enters: 0, its input with the observation (the paper's
    #: ``Q(o, a)``); 1, its second layer, after a layer of the observation alone (Lillicrap et
    #: al.'s DDPG), so that the first layer's features are the state's and not the message's.
    action_layer: int = 0
    #: False: the paper's target ``r + gamma Q^-(o', mu^-(o'))``, the value of the current actor.
    #: True (needs ``candidates``): ``r + gamma max(Q^-(o', mu^-(o')), Q^-(o', w))`` with ``w`` the
    #: online critic's best of ``candidates`` random BPSK words at ``o'`` (a sampled max, as in
    #: QT-Opt, chosen by the online critic and valued by the target one, as in double DQN), so
    #: that the critic learns the values of the best words whatever the actor does.
    max_target: bool = False

    @property
    def critic_widths(self) -> tuple[int, ...]:
        """The critic's hidden widths: ``critic_hidden``, or ``hidden`` where it is None."""
        return self.hidden if self.critic_hidden is None else self.critic_hidden

    def __post_init__(self) -> None:
        for name in ("actor_lr", "critic_lr"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)!r}")
        check_learning_config(self)
        if self.ou_theta < 0 or self.ou_sigma < 0:
            raise ValueError("ou_theta and ou_sigma must be >= 0")
        if isinstance(self.candidates, bool) or not (
            isinstance(self.candidates, int) and 0 <= self.candidates <= 4096
        ):
            raise ValueError(f"candidates must be an int in [0, 4096], got {self.candidates!r}")
        if self.action_layer not in (0, 1):
            raise ValueError(f"action_layer must be 0 or 1, got {self.action_layer!r}")
        if self.max_target not in (False, True):
            raise ValueError(f"max_target must be True or False, got {self.max_target!r}")
        if self.max_target and not self.candidates:
            raise ValueError("max_target=True needs candidates > 0 (its words)")
        widths = self.critic_hidden
        if widths is not None and (
            not isinstance(widths, tuple)
            or any(isinstance(h, bool) or not isinstance(h, int) or h < 1 for h in widths)
        ):
            raise ValueError(f"critic_hidden must be None or a tuple of ints >= 1, got {widths!r}")
        if self.action_layer == 1 and not self.critic_widths:
            raise ValueError("action_layer=1 needs a critic with a hidden layer (hidden)")
        if self.noise_on not in ("actor", "message"):
            raise ValueError(f"noise_on must be 'actor' or 'message', got {self.noise_on!r}")


class DDPG(nn.Module):
    """``K`` DDPG guides: actor ``[K, B, obs_dim] -> [K, B, M]``, critic ``[K, B, obs_dim + M]
    -> [K, B, 1]`` (with ``action_layer = 1``: ``critic_obs`` ``[K, B, obs_dim] -> [K, B, H]``,
    then ``critic`` ``[K, B, H + M] -> [K, B, 1]``), their target copies and two Adam
    optimisers.

    Args:
        obs_dim: observation features.
        M: message length (channel uses).
        config: hyperparameters.
        num_models: ``K``.
        generator: initial weights.
    """

    def __init__(
        self,
        obs_dim: int,
        M: int,
        config: DDPGConfig | None = None,
        num_models: int = 1,
        generator: torch.Generator | None = None,
    ) -> None:
        super().__init__()
        self.config = c = config or DDPGConfig()
        self.M = M
        self.actor = EnsembleMLP(num_models, obs_dim, M, c.hidden, c.init_std, generator)
        h = c.critic_widths
        if c.action_layer == 0:
            self.critic = EnsembleMLP(num_models, obs_dim + M, 1, h, c.init_std, generator)
            critic_params = list(self.critic.parameters())
        else:
            self.critic_obs = EnsembleMLP(num_models, obs_dim, h[0], (), c.init_std, generator)
            self.critic = EnsembleMLP(num_models, h[0] + M, 1, h[1:], c.init_std, generator)
            self.critic_obs_target = copy.deepcopy(self.critic_obs).requires_grad_(False)
            critic_params = [*self.critic_obs.parameters(), *self.critic.parameters()]
        self.actor_target = copy.deepcopy(self.actor).requires_grad_(False)
        self.critic_target = copy.deepcopy(self.critic).requires_grad_(False)
        self.actor_opt = EnsembleAdam(self.actor.parameters(), num_models, lr=c.actor_lr)
        self.critic_opt = EnsembleAdam(critic_params, num_models, lr=c.critic_lr)

    @property
    def num_models(self) -> int:
        return self.actor.num_models

    def message(self, obs: Tensor, noise: Tensor | None = None, target: bool = False) -> Tensor:
        """Power-normalised messages ``[K, N, M]`` of ``obs: [K, N, obs_dim]``, with optional
        exploration ``noise: [K, N, M]`` (see ``DDPGConfig.noise_on``)."""
        raw = (self.actor_target if target else self.actor)(obs)
        if noise is None:
            return power_normalize(raw)
        if self.config.noise_on == "actor":
            return power_normalize(raw + noise)
        return power_normalize(power_normalize(raw) + noise)

    def value(self, obs: Tensor, message: Tensor, target: bool = False) -> Tensor:
        """``Q(o, m)``: ``[K, B, obs_dim]``, ``[K, B, M]`` -> ``[K, B]``."""
        net = self.critic_target if target else self.critic
        if self.config.action_layer == 1:
            obs = torch.relu((self.critic_obs_target if target else self.critic_obs)(obs))
        return net(torch.cat([obs, message], dim=-1)).squeeze(-1)

    def values_of_words(self, obs: Tensor, words: Tensor) -> Tensor:
        """``Q(o, w)`` of ``n`` messages per observation: ``obs: [K, B, obs_dim]``, ``words:
        [K, B, n, M]`` -> ``[K, B, n]``, equal to :meth:`value` of each pair. The observation's
        share of the critic's first layer is computed once per observation, not ``n`` times."""
        feat = obs if self.config.action_layer == 0 else torch.relu(self.critic_obs(obs))
        d = feat.shape[-1]
        w0, b0 = self.critic.weights[0], self.critic.biases[0]  # [K, d + M, H], [K, 1, H]
        shared = torch.baddbmm(b0, feat, w0[:, :d])  # [K, B, H]
        K, B, n, M = words.shape
        z = torch.bmm(words.reshape(K, B * n, M), w0[:, d:]).view(K, B, n, -1)
        z += shared.unsqueeze(2)  # [K, B, n, H]; in place, as below: z is ours
        return self.critic.tail(z, 1, inplace=True).squeeze(-1)

    @torch.no_grad()
    def best_words(
        self, obs: Tensor, generator: torch.Generator | None = None
    ) -> tuple[Tensor, Tensor]:
        """The best of ``config.candidates`` uniformly random BPSK words under the critic, for
        each of ``obs: [K, B, obs_dim]``: the words ``[K, B, M]`` and their values ``[K, B]``."""
        K, B, _ = obs.shape
        n = self.config.candidates
        where = obs.device if generator is None else generator.device  # a CPU generator on GPU
        bits = torch.randint(0, 2, (K, B, n, self.M), generator=generator, device=where)
        words = bpsk(bits.to(obs.device))  # [K, B, n, M]
        best_q, best = self.values_of_words(obs, words).max(-1)
        pick = best[..., None, None].expand(-1, -1, 1, self.M)
        return words.gather(2, pick).squeeze(2), best_q

    @torch.no_grad()
    def td_target(
        self,
        reward: Tensor,
        next_obs: Tensor,
        done: Tensor,
        generator: torch.Generator | None = None,
    ) -> Tensor:
        """``r + gamma Q^-(o', mu^-(o'))`` (zero bootstrap where ``done``; with
        ``config.max_target`` the max of that and the best candidate word's target value): all
        ``[K, B]``."""
        next_m = self.message(next_obs, target=True)
        v = self.value(next_obs, next_m, True)
        if self.config.max_target:
            w, _ = self.best_words(next_obs, generator)
            v = torch.maximum(v, self.value(next_obs, w, True))
        return reward + self.config.gamma * v * (~done.bool())

    def losses(
        self, obs: Tensor, message: Tensor, reward: Tensor, next_obs: Tensor, done: Tensor
    ) -> tuple[Tensor, Tensor]:
        """Critic loss (eq. ddpg_critic_loss) on the stored messages and policy loss (eq.
        ddpg_policy_loss), each averaged over the batch: two ``[K]`` tensors.

        The critic regresses ``Q(o, m)`` for the message ``m`` that was sent (the standard DDPG
        reading of eq. ddpg_critic_loss, whose ``mu_psi(o)`` is the action taken).
        """
        y = self.td_target(reward, next_obs, done)
        critic_loss = (y - self.value(obs, message)).pow(2).mean(dim=1)
        policy_loss = -self.value(obs, self.message(obs)).mean(dim=1)
        return critic_loss, policy_loss

    def update(
        self,
        obs: Tensor,
        message: Tensor,
        reward: Tensor,
        next_obs: Tensor,
        done: Tensor,
        generator: torch.Generator | None = None,
        active: Tensor | None = None,
    ) -> tuple[Tensor, Tensor]:
        """One critic step, one actor step (through the updated critic), soft target updates.

        With ``config.candidates`` the actor's loss adds, for each sample whose best candidate
        word ``w`` (:meth:`best_words`, drawn from ``generator``) beats its message under the
        critic, ``mean_i (mu(o)_i - w_i)^2``. ``active``: optional ``[K]`` bool; models where it
        is False are frozen (actor, critic, their targets and Adam states exactly unchanged; the
        same words are drawn from ``generator`` either way).

        Returns:
            ``[K]`` critic and policy losses, detached.
        """
        if active is not None and bool(active.all()):
            active = None

        def total(loss: Tensor) -> Tensor:
            return loss.sum() if active is None else (loss * active).sum()

        y = self.td_target(reward, next_obs, done, generator)
        critic_loss = (y - self.value(obs, message)).pow(2).mean(dim=1)
        self.critic_opt.zero_grad(set_to_none=True)
        total(critic_loss).backward()
        self.critic_opt.step(active=active)
        # The critic's parameters get gradients from the policy loss too; only the actor steps.
        m = self.message(obs)
        q_m = self.value(obs, m)
        policy_loss = -q_m.mean(dim=1)
        actor_loss = policy_loss
        if self.config.candidates:
            w, q_w = self.best_words(obs, generator)
            better = (q_w > q_m.detach()).float()  # [K, B]
            actor_loss = actor_loss + (better * (m - w).pow(2).mean(-1)).mean(dim=1)
        self.actor_opt.zero_grad(set_to_none=True)
        total(actor_loss).backward()
        self.actor_opt.step(active=active)
        tau = self.config.tau
        soft_update(self.critic_target, self.critic, tau, active)
        if self.config.action_layer == 1:
            soft_update(self.critic_obs_target, self.critic_obs, tau, active)
        soft_update(self.actor_target, self.actor, tau, active)
        return critic_loss.detach(), policy_loss.detach()
