"""Deep Q-learning (paper eqs. dqn_loss and target_update), for ``K`` models trained side by side.

Every network here is an :class:`~effcomm.agents.nets.EnsembleMLP`: ``K`` independent MLPs whose
weights are stacked on a leading model dimension, so a forward pass of all of them is one batched
matmul per layer (``torch.baddbmm``). ``K = 1`` is one ordinary DQN; ``K > 1`` trains, e.g., every
point of a channel sweep at once. The losses are summed over models, so each model's gradient (and
its Adam state, which is elementwise) is exactly what it would get trained alone. An update can
leave members out (``active``): their weights, targets and Adam state
(:class:`~effcomm.agents.optim.EnsembleAdam`) stay exactly as they are.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import torch
from torch import Tensor, nn

from effcomm.agents.exploration import epsilon_greedy
from effcomm.agents.nets import PAPER_HIDDEN, PAPER_INIT_STD, EnsembleMLP, soft_update
from effcomm.agents.optim import EnsembleAdam
from effcomm.checks import check_learning_config

__all__ = ["DQN", "DQNConfig"]


@dataclass(frozen=True)
class DQNConfig:
    """DQN hyperparameters; defaults are the paper's (Table "DNN architecture and
    hyperparameters")."""

    #: hidden layer widths of the Q network.
    hidden: tuple[int, ...] = PAPER_HIDDEN
    #: weights ~ N(0, init_std^2); None = PyTorch's default initialisation.
    init_std: float | None = PAPER_INIT_STD
    #: Adam learning rate.
    lr: float = 1e-3
    #: discount factor gamma.
    gamma: float = 0.99
    #: soft target update rate tau (eq. target_update), applied after every gradient step.
    tau: float = 0.005
    #: transitions per minibatch.
    batch_size: int = 128
    #: replay buffer size per model.
    replay_capacity: int = 100_000
    #: double DQN targets (van Hasselt et al.): the online net picks a', the target net values
    #: it. Off in the paper.
    double_q: bool = False

    def __post_init__(self) -> None:
        if not self.lr > 0:
            raise ValueError(f"lr must be > 0, got {self.lr!r}")
        check_learning_config(self)
        if self.init_std is not None and not self.init_std > 0:
            raise ValueError(f"init_std must be > 0 or None, got {self.init_std!r}")
        if any(int(h) < 1 for h in self.hidden):
            raise ValueError(f"hidden widths must be >= 1, got {self.hidden!r}")


class DQN(nn.Module):
    """``K`` deep Q-networks with target networks and one Adam optimiser (per-member steps).

    Args:
        obs_dim: observation features.
        num_actions: ``|A|``.
        config: hyperparameters.
        num_models: ``K``.
        generator: initial weights.
    """

    def __init__(
        self,
        obs_dim: int,
        num_actions: int,
        config: DQNConfig | None = None,
        num_models: int = 1,
        generator: torch.Generator | None = None,
    ) -> None:
        super().__init__()
        self.config = config or DQNConfig()
        self.num_actions = num_actions
        self.q = EnsembleMLP(
            num_models, obs_dim, num_actions, self.config.hidden, self.config.init_std, generator
        )
        self.q_target = copy.deepcopy(self.q).requires_grad_(False)
        self.optimizer = EnsembleAdam(self.q.parameters(), num_models, lr=self.config.lr)

    @property
    def num_models(self) -> int:
        return self.q.num_models

    @torch.no_grad()
    def act(
        self, obs: Tensor, epsilon: Tensor | float = 0.0, generator: torch.Generator | None = None
    ) -> Tensor:
        """Epsilon-greedy actions ``[K, N]`` for observations ``obs: [K, N, obs_dim]``."""
        q = self.q(obs)
        if isinstance(epsilon, float) and epsilon == 0.0:
            return q.argmax(dim=-1)
        return epsilon_greedy(q, epsilon, generator)

    @torch.no_grad()
    def td_target(self, reward: Tensor, next_obs: Tensor, done: Tensor) -> Tensor:
        """``r + gamma max_a Q^-(o', a)`` (zero bootstrap where ``done``): all ``[K, B]``."""
        q_next = self.q_target(next_obs)  # [K, B, A]
        if self.config.double_q:
            a_next = self.q(next_obs).argmax(dim=-1, keepdim=True)
            v_next = q_next.gather(-1, a_next).squeeze(-1)
        else:
            v_next = q_next.amax(dim=-1)
        return reward + self.config.gamma * v_next * (~done.bool())

    def loss(
        self,
        obs: Tensor,
        action: Tensor,
        reward: Tensor,
        next_obs: Tensor | None,
        done: Tensor,
        target: Tensor | None = None,
    ) -> Tensor:
        """Paper eq. dqn_loss, ``1/2 (y - Q(o, a))^2`` averaged over the batch: ``[K]``.

        Args:
            obs: ``[K, B, obs_dim]``.
            next_obs: ``[K, B, obs_dim]`` (unused when ``target`` is given).
            action: ``[K, B]`` long.
            reward: ``[K, B]``.
            done: ``[K, B]`` bool, no bootstrap (the episode terminated).
            target: ``[K, B]`` a given regression target ``y`` instead of the TD target (e.g. a
                centralised critic's ``r + gamma V(s')``); ``reward``, ``next_obs`` and ``done``
                are then unused.
        """
        if target is None:
            target = self.td_target(reward, next_obs, done)
        q = self.q.forward_at(obs, action.long())  # [K, B]
        return 0.5 * (target - q).pow(2).mean(dim=1)

    def update(
        self,
        obs: Tensor,
        action: Tensor,
        reward: Tensor,
        next_obs: Tensor | None,
        done: Tensor,
        active: Tensor | None = None,
        target: Tensor | None = None,
    ) -> Tensor:
        """One gradient step on :meth:`loss` (summed over models), then the soft target update.

        Args:
            active: optional ``[K]`` bool; models where it is False are frozen: their online and
                target weights and their Adam state are left exactly unchanged.
            target: optional ``[K, B]`` regression target (see :meth:`loss`).

        Returns:
            ``[K]`` detached losses before the step.
        """
        if active is not None and bool(active.all()):
            active = None
        loss = self.loss(obs, action, reward, next_obs, done, target)
        total = loss.sum() if active is None else (loss * active).sum()
        self.optimizer.zero_grad(set_to_none=True)
        total.backward()
        self.optimizer.step(active=active)
        soft_update(self.q_target, self.q, self.config.tau, active)
        return loss.detach()
