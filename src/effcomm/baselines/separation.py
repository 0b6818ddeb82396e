"""Separation-based guided-robot schemes: a move policy whose moves cross the channel with
Hamming(7,4).

The guide picks a move from a policy table, maps it to a 4-bit message (HC or RC), encodes it
with Hamming(7,4) and sends the BPSK symbols over ``M = 7`` channel uses. The scout makes hard
decisions, decodes the syndrome and maps the message back to a move. With the optimal policy of
:mod:`effcomm.baselines.grid_optimal` this is the paper's OPT (HC) / OPT (RC). With ``soft=True``
the scout decodes the real channel outputs by maximum likelihood instead, knowing the channel
(our HAMMING (HC, SOFT) column, beyond the paper).
"""

from __future__ import annotations

import math

import numpy as np
import torch
from torch import Tensor

from effcomm.baselines.grid_optimal import (
    channel_aware_optimal_policy,
    hamming_confusion,
    optimal_policy,
)
from effcomm.channels import AWGN, BSC, BurstNoise, Channel, Noiseless
from effcomm.codes import Hamming74, MoveMapping

__all__ = ["HammingSeparation", "hard_bit_error_probability", "optimal_separation"]


class HammingSeparation:
    """A move policy table sent with Hamming(7,4) under a move-to-message mapping.

    Args:
        policy: ``[L*L, L*L]`` moves (0..15) indexed ``[treasure_cell, scout_cell]`` with
            ``cell = x * L + y``.
        mapping: HC or RC association of moves to messages.
        device: where the tables live (the env's device).
        soft: decode by maximum likelihood over the env's channel
            (:meth:`~effcomm.codes.Hamming74.decode_ml`) instead of the syndrome of hard
            decisions.
    """

    def __init__(self, policy: np.ndarray | Tensor, mapping: MoveMapping, device="cpu",
                 soft: bool = False) -> None:  # fmt: skip
        self.device = torch.device(device)
        if isinstance(policy, np.ndarray):
            policy = torch.from_numpy(policy.copy())  # the solver's tables are read-only
        self.policy = policy.to(self.device, torch.long)
        self.L = round(self.policy.shape[0] ** 0.5)
        self.mapping = mapping.to(self.device)
        self.code = Hamming74(self.device)
        self.soft = soft

    def moves(self, env) -> Tensor:
        """The policy's move for each parallel episode: ``[N]``."""
        L = self.L
        goal = env.treasure_pos[:, 0] * L + env.treasure_pos[:, 1]
        scout = env.scout_pos[:, 0] * L + env.scout_pos[:, 1]
        return self.policy[goal, scout]

    def encode(self, moves: Tensor) -> Tensor:
        """Moves ``[N]`` -> BPSK channel inputs ``[N, 7]``."""
        return self.code.modulate(self.mapping.move_to_message[moves])

    def decode(self, y: Tensor, channel: Channel | None = None) -> Tensor:
        """Channel outputs ``[N, 7]`` -> the scout's moves ``[N]``: hard decisions and the
        syndrome, or (``soft``) maximum likelihood over ``channel``, which it then needs."""
        if not self.soft:
            return self.mapping.message_to_move[self.code.decode_hard_symbols(y)]
        if channel is None:
            raise ValueError("a soft-decision HammingSeparation needs the channel to decode")
        return self.mapping.message_to_move[self.code.decode_ml(y, channel)]

    def __call__(self, env) -> Tensor:
        """One step of the chain guide -> channel -> scout: the moves ``[N]`` the scout takes."""
        return self.decode(env.transmit(self.encode(self.moves(env))), env.channel)


def hard_bit_error_probability(channel: Channel) -> float:
    """The probability that one BPSK symbol's hard decision is wrong, when the decisions of a
    message are independent: BSC (``p_e``), AWGN (``Q(1/sigma)``) and the paper's bursty noise
    with ``p_lh = p_hh`` and the state drawn per use (i.i.d. states, so a mixture of the two
    states' ``Q``).

    Raises:
        ValueError: for a channel whose errors are correlated (Gilbert-Elliott with
            ``p_lh != p_hh``, or a state per message) or unknown.
    """

    def q_of_var(var: float) -> float:
        return 0.0 if var == 0 else 0.5 * math.erfc(1.0 / math.sqrt(2.0 * var))

    if isinstance(channel, Noiseless):
        return 0.0
    if isinstance(channel, BSC):
        return channel.p_e
    if isinstance(channel, AWGN):
        return q_of_var(channel.noise_var)
    if (isinstance(channel, BurstNoise) and channel.p_lh == channel.p_hh
            and channel.time_scale == "use"):  # fmt: skip
        pi = channel.stationary_high
        high = q_of_var(channel.noise_var + channel.sigma_b**2)
        return (1 - pi) * q_of_var(channel.noise_var) + pi * high
    raise ValueError(f"no independent hard-decision error model for {channel!r}")


def optimal_separation(
    L: int, delta: float, mapping: MoveMapping, device="cpu", channel: Channel | None = None
) -> HammingSeparation:
    """OPT (HC) / OPT (RC): the optimal moves of the noiseless MDP sent with Hamming(7,4).

    With ``channel``, ties between optimal moves are broken for that channel (the move whose
    coded transmission costs the fewest expected steps,
    :func:`~effcomm.baselines.grid_optimal.channel_aware_optimal_policy`); without it, towards the
    lowest move index.
    """
    if channel is None:
        return HammingSeparation(optimal_policy(L, delta), mapping, device)
    p = hard_bit_error_probability(channel)
    confusion = hamming_confusion(p, mapping.move_to_message.cpu().numpy())
    policy = channel_aware_optimal_policy(L, delta, confusion).policy
    return HammingSeparation(policy, mapping, device)
