"""Initial codes of a learning receiver: the move each BPSK word should decode to.

A DQN scout can start from a code instead of from a random network (``JointConfig.
scout_init_code``): "balanced" (every move equally often), or a Hamming decoder followed by a
move mapping. This module says *which* move each word decodes to; the fit of a Q network to it
is :func:`effcomm.agents.fit.fit_q_to_moves`.
"""

from __future__ import annotations

import torch
from torch import Tensor

from effcomm.channels.base import Channel
from effcomm.codes.hamming import Hamming74, extended_hamming_codebook, nearest_codeword
from effcomm.codes.mappings import hc_mapping

__all__ = [
    "HAMMING_CODES",
    "INITIAL_CODES",
    "decode_words",
    "initial_code",
    "message_moves",
    "ml_samples",
]

#: initial codes that decode a Hamming code. "hamming": syndrome decoding of Hamming(7,4) (of
#: the first 7 channel uses when M > 7) then a random permutation of the 16 moves; "-hc": the HC
#: mapping instead; "extended-": nearest-codeword decoding of Hamming(7,4) extended by M - 7
#: parity bits (:func:`~effcomm.codes.extended_hamming_codebook`); "-ml": also fitted, on
#: outputs of each member's channel, to maximum-likelihood decoding of that code.
HAMMING_CODES = (
    "hamming",
    "hamming-hc",
    "extended-hamming",
    "extended-hamming-hc",
    "extended-hamming-ml",
    "extended-hamming-hc-ml",
)
#: every accepted ``scout_init_code`` (None, or its older spelling False: a random network, the
#: paper).
INITIAL_CODES = (None, False, True, "balanced", *HAMMING_CODES)


def decode_words(kind: str, words: Tensor) -> Tensor:
    """``[W]`` the message (0..15) that a Hamming kind's decoder gives each BPSK word
    ``words: [W, M]``."""
    if kind.startswith("extended"):
        return nearest_codeword((words < 0).long(), extended_hamming_codebook(words.shape[1]))
    return Hamming74().decode_hard_symbols(words[:, :7])


def message_moves(kind: str, K: int, A: int, gen: torch.Generator) -> Tensor:
    """``[K, 16]`` each member's move for each message: the HC mapping, or a random one."""
    if "-hc" in kind:
        return hc_mapping().message_to_move.expand(K, -1).clone()
    return torch.stack([torch.randperm(A, generator=gen) for _ in range(K)])


def initial_code(kind: bool | str, words: Tensor, K: int, A: int, gen: torch.Generator) -> Tensor:
    """``[K, W]`` the move each of the ``W`` words should decode to, per member (a kind that is
    not in :data:`HAMMING_CODES`: a balanced random code, each move ``W / A`` times)."""
    W = words.shape[0]
    if kind in HAMMING_CODES:
        return message_moves(kind, K, A, gen)[:, decode_words(kind, words)]
    perm = torch.stack([torch.randperm(W, generator=gen) for _ in range(K)])  # [K, W]
    return perm % A


def ml_samples(
    channels: list[Channel], symbols: Tensor, batch: int, gen: torch.Generator
) -> tuple[Tensor, Tensor]:
    """Codewords through each member's channel, and what the channel's ML decoder makes of them.

    Args:
        channels: ``K`` channels (with ``log_likelihood``).
        symbols: ``[16, M]`` the code's BPSK codewords.

    Returns:
        ``y: [K, batch, M]`` channel outputs and ``[K, batch]`` their ML-decoded messages.
    """
    ys, decoded = [], []
    for ch in channels:
        message = torch.randint(0, symbols.shape[0], (batch,), generator=gen)
        ch.reset(generator=gen)
        y = ch(symbols[message], generator=gen)
        ys.append(y)
        decoded.append(ch.log_likelihood(y, symbols).argmax(-1))
    return torch.stack(ys), torch.stack(decoded)
