"""Associations between the scout's 16 moves and the 16 four-bit Hamming messages.

HC (hand-crafted), our design in the paper's spirit ("adjacent codewords to similar actions"):
a message is 4 bits ``b3 b2 b1 b0``. ``b0`` is the step length (0: one cell, 1: two cells). The
three bits ``b3 b2 b1`` are the reflected Gray code of the direction's index in angular order
E, NE, N, NW, W, SW, S, SE. So (i) the two lengths of one direction differ in one bit, and
(ii) two directions 45 degrees apart, at the same length, differ in one bit (the Gray code is
cyclic, so SE and E are neighbours too). Of the 64 single-bit errors of a message (16 moves x 4
bits), 48 therefore give a move in the same direction or one 45 degrees off; the other 16 turn
the scout by 135 or 180 degrees. Tested in ``tests/codes/test_codes.py``.

RC (random): a seeded random permutation of the 16 messages.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from effcomm.envs.moves import MOVE_LIST

__all__ = ["DIRECTIONS", "MOVE_LIST", "MoveMapping", "hc_mapping", "rc_mapping"]

#: Unit directions in angular order (counter-clockwise from east).
DIRECTIONS: list[tuple[int, int]] = [
    (1, 0),
    (1, 1),
    (0, 1),
    (-1, 1),
    (-1, 0),
    (-1, -1),
    (0, -1),
    (1, -1),
]


def _gray(i: int) -> int:
    return i ^ (i >> 1)


@dataclass(frozen=True)
class MoveMapping:
    """A bijection between moves (0..15, paper order) and 4-bit messages (0..15).

    Attributes:
        name: "HC" or "RC".
        move_to_message: ``[16]`` long, the message sent for each move.
        message_to_move: ``[16]`` long, its inverse.
    """

    name: str
    move_to_message: Tensor
    message_to_move: Tensor

    def __post_init__(self) -> None:
        ok = torch.equal(
            self.message_to_move[self.move_to_message], torch.arange(16, device=self.device)
        )
        if not ok:
            raise ValueError("move_to_message and message_to_move must be inverse permutations")

    @property
    def device(self) -> torch.device:
        return self.move_to_message.device

    @classmethod
    def from_permutation(cls, name: str, move_to_message: Tensor) -> MoveMapping:
        m2m = move_to_message.long()
        if sorted(m2m.tolist()) != list(range(16)):
            raise ValueError("move_to_message must be a permutation of 0..15")
        inverse = torch.empty_like(m2m)
        inverse[m2m] = torch.arange(16, device=m2m.device)
        return cls(name, m2m, inverse)

    def to(self, device: torch.device | str) -> MoveMapping:
        return MoveMapping(
            self.name, self.move_to_message.to(device), self.message_to_move.to(device)
        )


def hc_mapping() -> MoveMapping:
    """The hand-crafted association: Gray-coded direction bits plus one step-length bit."""
    m2m = torch.empty(16, dtype=torch.long)
    for move, (dx, dy) in enumerate(MOVE_LIST):
        length = max(abs(dx), abs(dy))
        direction = DIRECTIONS.index((dx // length, dy // length))
        m2m[move] = (_gray(direction) << 1) | (length - 1)
    return MoveMapping.from_permutation("HC", m2m)


def rc_mapping(seed: int = 0) -> MoveMapping:
    """A random association: the permutation drawn by ``torch.randperm`` from ``seed``."""
    gen = torch.Generator().manual_seed(seed)
    return MoveMapping.from_permutation("RC", torch.randperm(16, generator=gen))
