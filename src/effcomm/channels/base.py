"""The channel protocol, input mappings and the helpers every channel shares.

A channel is a :class:`torch.nn.Module` that maps transmitted signals to received signals of the
same shape: ``y = channel(x)`` with ``x: [batch, M]`` for one link or ``[batch, n_agents, M]`` in
general (paper, Section "Problem Formulation": the channel is part of the environment).
"""

from __future__ import annotations

import math

import torch
from torch import Tensor, nn

from effcomm.checks import (
    as_tensor,
    check_all_finite,
    check_int,
    check_snr_db,
    check_values_in,
)

__all__ = [
    "Channel",
    "bpsk",
    "hard_decision",
    "noise_var_from_snr_db",
    "power_normalize",
    "snr_db_from_noise_var",
]


def noise_var_from_snr_db(snr_db: float) -> float:
    """The paper's SNR definition, ``SNR = -10 log10(sigma_n^2)`` dB, solved for ``sigma_n^2``."""
    return 10.0 ** (-check_snr_db(snr_db) / 10.0)


def snr_db_from_noise_var(noise_var: float) -> float:
    """Inverse of :func:`noise_var_from_snr_db`."""
    if not noise_var >= 0:
        raise ValueError(f"noise_var must be >= 0, got {noise_var!r}")
    return math.inf if noise_var == 0 else -10.0 * math.log10(noise_var)


def bpsk(bits: Tensor) -> Tensor:
    """Map bits to BPSK symbols: 0 -> +1, 1 -> -1.

    Args:
        bits: ``[..., n]`` tensor (or list) of 0/1, of any real or bool dtype; another value
            raises ``ValueError`` (checked on CPU tensors).

    Returns:
        ``[..., n]`` float tensor of +-1.
    """
    bits = as_tensor("bits", bits)
    check_values_in("bits", bits, (0, 1), "0 or 1")
    return 1.0 - 2.0 * bits.to(torch.get_default_dtype())


def hard_decision(y: Tensor) -> Tensor:
    """Hard decisions on BPSK outputs, ``y < 0`` -> bit 1: ``[..., n]`` -> ``[..., n]`` long.

    NaN or inf in ``y`` raises ``ValueError`` (checked on CPU tensors): a NaN would otherwise
    become bit 0."""
    check_all_finite("y", y)
    return (y < 0).long()


def power_normalize(x: Tensor, eps: float = 1e-12) -> Tensor:
    """Paper eq. (power_norm): ``x[k] <- sqrt(M) x[k] / sqrt(x^T x)``, so ``||x||^2 = M``.

    Args:
        x: ``[..., M]`` finite real channel inputs (a tensor or a list); each message is the
            last dimension. NaN or inf raises ``ValueError`` (checked on CPU tensors).
        eps: guards the all-zero message, which is mapped to zero.

    Returns:
        ``[..., M]``, each message with squared norm ``M`` (average power 1 per channel use).
    """
    if not isinstance(x, Tensor):
        x = as_tensor("x", x).to(torch.get_default_dtype())
    if x.ndim == 0:
        raise ValueError("x must have shape [..., M], got a 0-d tensor")
    check_all_finite("x", x)
    M = x.shape[-1]
    norm = x.pow(2).sum(dim=-1, keepdim=True).clamp_min(eps).sqrt()
    return math.sqrt(M) * x / norm


class Channel(nn.Module):
    """Base class of all channels: ``y = channel(x)``, ``x`` and ``y`` of shape ``[batch, ..., M]``.

    Randomness comes from an explicit :class:`torch.Generator`: the one passed to
    :meth:`forward`, else the channel's own, created on the input's device and seeded with
    ``seed`` (nondeterministically when ``seed`` is None). The global RNG is never used.

    Channels with memory (:class:`~effcomm.channels.BurstNoise`) keep one state per link, that is
    per entry of ``x.shape[:-1]``; :meth:`reset` starts new episodes. Memoryless channels ignore it.
    """

    #: True when the output alphabet is {-1, +1} (BSC); False for real outputs.
    binary_output: bool = False
    #: True when the channel has no state across calls.
    memoryless: bool = True

    def __init__(self, seed: int | None = None) -> None:
        super().__init__()
        self.seed = None if seed is None else check_int("seed", seed, 0)
        self._generators: dict[torch.device, torch.Generator] = {}

    def generator_for(self, device: torch.device | str) -> torch.Generator:
        """The channel's own generator on ``device`` (created on first use)."""
        device = torch.device(device)
        gen = self._generators.get(device)
        if gen is None:
            gen = torch.Generator(device=device)
            if self.seed is None:
                gen.seed()
            else:
                gen.manual_seed(self.seed)
            self._generators[device] = gen
        return gen

    def _gen(self, x: Tensor, generator: torch.Generator | None) -> torch.Generator:
        return generator if generator is not None else self.generator_for(x.device)

    def forward(self, x: Tensor, generator: torch.Generator | None = None) -> Tensor:
        """Transmit ``x: [batch, ..., M]`` and return the channel output of the same shape."""
        raise NotImplementedError

    def reset(self, mask: Tensor | None = None, generator: torch.Generator | None = None) -> None:
        """Start new episodes: all links (``mask=None``) or those where ``mask: [batch, ...]``."""

    @property
    def snr_db(self) -> float:
        """The channel's SNR in dB as the paper defines it (``inf`` for a noiseless link)."""
        raise NotImplementedError

    def log_likelihood(self, y: Tensor, codewords: Tensor) -> Tensor:
        """``log p(y | x = c)`` of each candidate input block, up to a constant per ``y``.

        Used by maximum-likelihood decoders that know the channel.

        Args:
            y: ``[B, M]`` channel outputs, one block each (a new episode of the channel).
            codewords: ``[K, M]`` candidate channel inputs.

        Returns:
            ``[B, K]`` log-likelihoods.
        """
        raise NotImplementedError(f"{type(self).__name__} has no likelihood model")

    def llr(self, y: Tensor) -> Tensor:
        """Per-use log-likelihood ratio ``log p(y_i | x_i = +1) - log p(y_i | x_i = -1)``.

        Each use is scored alone, from the channel's stationary state: for a channel with memory
        this is the marginal per-use LLR (exact for the paper's bursty noise, whose states are
        i.i.d.). Needs :meth:`log_likelihood`.

        Args:
            y: ``[..., M]`` channel outputs.

        Returns:
            ``[..., M]`` LLRs.
        """
        candidates = torch.tensor([[1.0], [-1.0]], dtype=y.dtype, device=y.device)
        ll = self.log_likelihood(y.reshape(-1, 1), candidates)  # [n, 2]
        return (ll[:, 0] - ll[:, 1]).reshape(y.shape)

    def scaled_llr(self, y: Tensor) -> Tensor:
        """:meth:`llr` divided by the LLR of a noiseless ``+1``, so that ``+-1`` map to ``+-1``.

        Over AWGN this is ``y`` itself. Over bursty noise a large output, likely a burst, counts
        for little (the LLR is bounded near ``|y| = 1`` by the chance of a burst), which is what
        a receiver fitted at the BPSK words needs. ``[..., M] -> [..., M]``.
        """
        return self.llr(y) / self.llr(torch.ones(1, dtype=y.dtype, device=y.device))
