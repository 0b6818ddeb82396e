"""Fitting a DQN's Q network to a given greedy policy (a receiver's initial code)."""

from __future__ import annotations

from collections.abc import Callable

import torch
from torch import Tensor

from effcomm.agents.dqn import DQN

__all__ = ["fit_q_to_moves"]


def _targets(moves: Tensor, num_actions: int) -> Tensor:
    """``moves: [K, B]`` -> ``[K, B, A]`` Q targets: 0 for the move, -1 for the others."""
    K, B = moves.shape
    return torch.full((K, B, num_actions), -1.0).scatter_(2, moves.unsqueeze(-1), 0.0)


def fit_q_to_moves(
    dqn: DQN,
    x: Tensor,
    moves: Tensor,
    steps: int,
    extra: Callable[[], tuple[Tensor, Tensor]] | None = None,
    lr: float = 3e-3,
) -> None:
    """Fit ``dqn.q`` (then copy it to the target) so that its greedy action on ``x`` is
    ``moves``: a squared-error fit of Q = 0 for that action, -1 for the others (Adam).

    Args:
        dqn: a ``K``-member DQN.
        x: ``[K, W, D]`` observations.
        moves: ``[K, W]`` long, the action each observation should take.
        steps: Adam steps.
        extra: called once per step for more samples ``([K, B, D], [K, B])`` (e.g. channel
            outputs labelled with their maximum-likelihood decoding), fitted with ``x``.
    """
    target = _targets(moves, dqn.num_actions)
    opt = torch.optim.Adam(dqn.q.parameters(), lr=lr)
    for _ in range(steps):
        xs, ts = x, target
        if extra is not None:
            x_extra, moves_extra = extra()
            xs = torch.cat([x, x_extra], 1)
            ts = torch.cat([target, _targets(moves_extra, dqn.num_actions)], 1)
        loss = (dqn.q(xs) - ts).pow(2).mean(dim=(1, 2)).sum()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
    dqn.q_target.load_state_dict(dqn.q.state_dict())
