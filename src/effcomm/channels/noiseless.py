"""A perfect channel: the identity, the limit behind the paper's lower bound LB."""

from __future__ import annotations

import math

import torch
from torch import Tensor

from effcomm.channels.base import Channel

__all__ = ["Noiseless"]


class Noiseless(Channel):
    """``y = x``. The perfect link of the "optimal actions without noise" curve."""

    def forward(self, x: Tensor, generator: torch.Generator | None = None) -> Tensor:
        """``x: [batch, ..., M]`` -> ``y = x``."""
        return x

    @property
    def snr_db(self) -> float:
        return math.inf

    def scaled_llr(self, y: Tensor) -> Tensor:
        """``y`` itself (the limit of the scaled LLR of a vanishing noise)."""
        return y

    def extra_repr(self) -> str:
        return ""
