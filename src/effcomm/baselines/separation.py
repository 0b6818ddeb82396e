"""Separation-based guided-robot schemes: a move policy whose moves cross the channel with
Hamming(7,4).

The guide picks a move from a policy table, maps it to a 4-bit message (HC or RC), encodes it
with Hamming(7,4) and sends the BPSK symbols over ``M = 7`` channel uses. The scout makes hard
decisions, decodes the syndrome and maps the message back to a move. With the optimal policy of
:mod:`effcomm.baselines.grid_optimal` this is the paper's OPT (HC) / OPT (RC).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor

from effcomm.baselines.grid_optimal import optimal_policy
from effcomm.codes import Hamming74, MoveMapping

__all__ = ["HammingSeparation", "optimal_separation"]


class HammingSeparation:
    """A move policy table sent with Hamming(7,4) under a move-to-message mapping.

    Args:
        policy: ``[L*L, L*L]`` moves (0..15) indexed ``[treasure_cell, scout_cell]`` with
            ``cell = x * L + y``.
        mapping: HC or RC association of moves to messages.
        device: where the tables live (the env's device).
    """

    def __init__(self, policy: np.ndarray | Tensor, mapping: MoveMapping, device="cpu") -> None:
        self.device = torch.device(device)
        if isinstance(policy, np.ndarray):
            policy = torch.from_numpy(policy.copy())  # the solver's tables are read-only
        self.policy = policy.to(self.device, torch.long)
        self.L = round(self.policy.shape[0] ** 0.5)
        self.mapping = mapping.to(self.device)
        self.code = Hamming74(self.device)

    def moves(self, env) -> Tensor:
        """The policy's move for each parallel episode: ``[N]``."""
        L = self.L
        goal = env.treasure_pos[:, 0] * L + env.treasure_pos[:, 1]
        scout = env.scout_pos[:, 0] * L + env.scout_pos[:, 1]
        return self.policy[goal, scout]

    def encode(self, moves: Tensor) -> Tensor:
        """Moves ``[N]`` -> BPSK channel inputs ``[N, 7]``."""
        return self.code.modulate(self.mapping.move_to_message[moves])

    def decode(self, y: Tensor) -> Tensor:
        """Channel outputs ``[N, 7]`` -> the scout's moves ``[N]`` (hard decisions, syndrome)."""
        return self.mapping.message_to_move[self.code.decode_hard_symbols(y)]

    def __call__(self, env) -> Tensor:
        """One step of the chain guide -> channel -> scout: the moves ``[N]`` the scout takes."""
        return self.decode(env.transmit(self.encode(self.moves(env))))


def optimal_separation(
    L: int, delta: float, mapping: MoveMapping, device="cpu"
) -> HammingSeparation:
    """OPT (HC) / OPT (RC): the optimal moves of the noiseless MDP sent with Hamming(7,4)."""
    return HammingSeparation(optimal_policy(L, delta), mapping, device)
