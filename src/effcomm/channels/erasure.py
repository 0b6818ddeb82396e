"""Erasure channel: a message (or a symbol) is lost with probability ``p``."""

from __future__ import annotations

import math

import torch
from torch import Tensor

from effcomm.channels.base import Channel
from effcomm.checks import check_probability

__all__ = ["Erasure"]


class Erasure(Channel):
    """Each message is erased, delivered as all zeros, independently with probability ``p``.

    A *message* is one vector of ``M`` channel uses, the last dimension of ``x``; with
    ``per_symbol=True`` every channel use is erased on its own instead. An optional ``inner``
    channel acts first (e.g. ``Erasure(0.1, inner=AWGN(10))``, a noisy link that also drops
    packets), so the erasure is the last thing that happens to a message.

    Representation of a lost message: zeros. Zero is not a channel input of either signal type
    of the framework (BPSK symbols are +-1, power-normalised real messages have ``||x||^2 = M``),
    so a receiver can tell an erasure from a message; :meth:`erased` returns the flag. After a
    noisy ``inner`` channel an exact zero output has probability zero, so the flag stays exact.

    Args:
        p: erasure probability in [0, 1].
        per_symbol: erase channel uses independently instead of whole messages.
        inner: channel applied before the erasures (``None``: noiseless).
        seed: seed of the channel's own generator (see :class:`Channel`).

    Input/output: ``x: [batch, ..., M]`` -> ``y`` of the same shape and dtype.

    Example:
        >>> ch = Erasure(0.5, seed=0)
        >>> y = ch(torch.ones(1000, 7))
        >>> y.shape, bool(((y == 0) | (y == 1)).all())
        (torch.Size([1000, 7]), True)
    """

    def __init__(
        self,
        p: float,
        per_symbol: bool = False,
        inner: Channel | None = None,
        seed: int | None = None,
    ) -> None:
        super().__init__(seed)
        self.p = check_probability("p", p)
        if not isinstance(per_symbol, bool):
            raise ValueError(f"per_symbol must be True or False, got {per_symbol!r}")
        if inner is not None and not isinstance(inner, Channel):
            raise ValueError(f"inner must be an effcomm Channel or None, got {inner!r}")
        self.per_symbol = per_symbol
        self.inner = inner
        self.memoryless = inner is None or inner.memoryless

    def forward(self, x: Tensor, generator: torch.Generator | None = None) -> Tensor:
        """Transmit ``x: [batch, ..., M]``; erased messages (or symbols) come out as zeros."""
        gen = self._gen(x, generator)
        y = x if self.inner is None else self.inner(x, generator=gen)
        if self.p == 0.0:
            return y
        shape = x.shape if self.per_symbol else (*x.shape[:-1], 1)  # [..., M] or [..., 1]
        lost = torch.rand(shape, generator=gen, device=x.device) < self.p
        return y.masked_fill(lost, 0.0)

    @staticmethod
    def erased(y: Tensor) -> Tensor:
        """The erasure flag of each received message: ``y: [..., M]`` -> ``[...]`` bool."""
        return (y == 0).all(dim=-1)

    def reset(self, mask: Tensor | None = None, generator: torch.Generator | None = None) -> None:
        if self.inner is not None:
            self.inner.reset(mask, generator)

    @property
    def snr_db(self) -> float:
        """The SNR of the symbols that get through: the ``inner`` channel's (``inf`` if none)."""
        return math.inf if self.inner is None else self.inner.snr_db

    def log_likelihood(self, y: Tensor, codewords: Tensor) -> Tensor:
        """Message erasures over an ``inner`` channel with a likelihood: ``[B, M], [K, M] ->
        [B, K]``; an erased block is equally likely under every codeword (all zeros)."""
        if self.per_symbol or self.inner is None:
            raise NotImplementedError("log_likelihood needs per_symbol=False and an inner channel")
        ll = self.inner.log_likelihood(y, codewords)
        return ll.masked_fill(self.erased(y).unsqueeze(-1), 0.0)

    def extra_repr(self) -> str:
        return f"p={self.p}, per_symbol={self.per_symbol}"
