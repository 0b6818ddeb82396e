"""Binary symmetric channel on +-1 symbols."""

from __future__ import annotations

import math

import torch
from torch import Tensor

from effcomm.channels.base import Channel
from effcomm.checks import check_probability, checks_values

__all__ = ["BSC"]


def _check_symbols(x: Tensor) -> None:
    """``ValueError`` unless each message of ``x: [..., M]`` is +-1 symbols or all zeros."""
    if not checks_values(x) or x.numel() == 0:
        return
    if x.ndim == 0:
        raise ValueError("x must have shape [batch, ..., M], got a 0-d tensor")
    a = x.abs()
    lo, hi = torch.aminmax(a)
    if lo.item() == 1 and hi.item() == 1:  # all symbols: one reduction (NaN fails it)
        return
    ok = (a == 1).all(-1) | (a == 0).all(-1)
    if not bool(ok.all()):
        raise ValueError(
            "BSC input must be BPSK symbols +-1 (or an all-zero message, nothing sent), got "
            f"{x[~ok][0].tolist()}; map bits with effcomm.channels.bpsk"
        )


class BSC(Channel):
    """Binary symmetric channel: each symbol's sign flips independently with probability ``p_e``.

    On +-1 symbols (BPSK of bits) flipping the sign is flipping the bit, the paper's
    ``m_hat = m XOR n`` with ``n ~ Bernoulli(p_e)``.

    Args:
        p_e: crossover probability in [0, 0.5].
        seed: seed of the channel's own generator (see :class:`Channel`).

    Input/output: ``x: [batch, ..., M]`` of +-1 -> ``y`` of the same shape and dtype. A message
    (last dimension) of all zeros, the package's "nothing sent" (a silent sender, an erasure),
    passes through as zeros; any other value, e.g. 0/1 bits instead of their BPSK symbols (see
    :func:`~effcomm.channels.bpsk`), raises ``ValueError`` (checked on CPU tensors).

    Example:
        >>> ch = BSC(0.1, seed=0)
        >>> ch(torch.ones(4, 7)).shape
        torch.Size([4, 7])
    """

    binary_output = True

    def __init__(self, p_e: float, seed: int | None = None) -> None:
        super().__init__(seed)
        self.p_e = check_probability("p_e", p_e, 0.0, 0.5)

    def forward(self, x: Tensor, generator: torch.Generator | None = None) -> Tensor:
        _check_symbols(x)
        if self.p_e == 0.0:
            return x
        u = torch.rand(x.shape, generator=self._gen(x, generator), device=x.device)
        return torch.where(u < self.p_e, -x, x)

    @property
    def snr_db(self) -> float:
        """The SNR of the BPSK-AWGN channel whose hard decisions give this ``p_e``: Q(1/sigma)."""
        from scipy.special import erfcinv

        if self.p_e == 0.0:
            return math.inf
        if self.p_e == 0.5:
            return -math.inf
        inv_sigma = math.sqrt(2.0) * float(erfcinv(2.0 * self.p_e))
        return 20.0 * math.log10(inv_sigma)

    def scaled_llr(self, y: Tensor) -> Tensor:
        """The LLR ``y log((1 - p_e) / p_e)`` scaled so that ``+-1`` map to ``+-1``: ``y``
        itself (at ``p_e = 0`` too)."""
        return y

    def extra_repr(self) -> str:
        return f"p_e={self.p_e}"
