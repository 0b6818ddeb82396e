"""Additive white Gaussian noise channel with real inputs."""

from __future__ import annotations

import math

import torch
from torch import Tensor

from effcomm.channels.base import Channel, noise_var_from_snr_db
from effcomm.checks import check_snr_db

__all__ = ["AWGN"]


class AWGN(Channel):
    """AWGN channel: ``y = x + n``, ``n ~ N(0, noise_var I)``, ``noise_var = 10**(-snr_db/10)``.

    The SNR is the paper's ``SNR = -10 log10(sigma_n^2)``: signal power 1 per channel use, which
    BPSK and :func:`~effcomm.channels.power_normalize` both give.

    Args:
        snr_db: SNR in dB, any real number or ``inf`` (noiseless).
        seed: seed of the channel's own generator (see :class:`Channel`).

    Input/output: ``x: [batch, ..., M]`` real -> ``y`` of the same shape.
    """

    def __init__(self, snr_db: float, seed: int | None = None) -> None:
        super().__init__(seed)
        self._snr_db = check_snr_db(snr_db)
        self.noise_var = noise_var_from_snr_db(self._snr_db)

    def forward(self, x: Tensor, generator: torch.Generator | None = None) -> Tensor:
        if self.noise_var == 0.0:
            return x
        n = torch.randn(x.shape, generator=self._gen(x, generator), device=x.device, dtype=x.dtype)
        return x + math.sqrt(self.noise_var) * n

    @property
    def snr_db(self) -> float:
        return self._snr_db

    def log_likelihood(self, y: Tensor, codewords: Tensor) -> Tensor:
        """``-||y - c||^2 / (2 noise_var)`` up to a constant: ``[B, M], [K, M] -> [B, K]``."""
        c = codewords.to(y.dtype)
        # ||y - c||^2 = ||y||^2 - 2<y, c> + ||c||^2; the first term is constant per y.
        score = 2.0 * (y @ c.T) - c.pow(2).sum(-1)
        return score / (2.0 * max(self.noise_var, 1e-300))

    def scaled_llr(self, y: Tensor) -> Tensor:
        """The LLR ``2y / noise_var`` scaled so that ``+-1`` map to ``+-1``: ``y`` itself, exactly
        (at any SNR, infinite included)."""
        return y

    def extra_repr(self) -> str:
        return f"snr_db={self._snr_db}"
