"""Bursty noise: AWGN whose variance follows a two-state (Gilbert-Elliott) Markov chain."""

from __future__ import annotations

import math

import torch
from torch import Tensor

from effcomm.channels.base import Channel, noise_var_from_snr_db
from effcomm.checks import check_positive, check_probability, check_snr_db

__all__ = ["TIME_SCALES", "BurstNoise", "chain_with_stationary_high"]

#: when the burst state advances: once per channel ``"use"`` (the paper's reading, and with
#: ``p_lh = p_hh = p_b`` i.i.d. per use) or once per ``"message"`` (all M uses of one message,
#: one call of the channel, share the state).
TIME_SCALES = ("use", "message")


def chain_with_stationary_high(p_b: float, p_hh: float) -> tuple[float, float]:
    """``(p_lh, p_hh)`` of the two-state chain with ``P(high -> high) = p_hh`` whose stationary
    probability of the high state is ``p_b``: ``p_lh = p_b (1 - p_hh) / (1 - p_b)``.

    The chain's memory then sets only how long a burst lasts (``1 / (1 - p_hh)`` uses on
    average), not how often a use is in a burst, so the paper's expected SNR keeps ``p_b``.

    Args:
        p_b: the stationary P(high), in [0, 1).
        p_hh: P(high -> high), in [0, 1), and at least ``(2 p_b - 1) / p_b`` (so that
            ``p_lh <= 1``; any ``p_hh`` in [0, 1) for ``p_b <= 0.5``).

    Raises:
        ValueError: naming the parameter and its range.
    """
    p_b = check_probability("p_b", p_b)
    p_hh = check_probability("p_hh", p_hh)
    if p_b == 1.0:
        raise ValueError("p_b must be in [0, 1) for a chain that leaves the high state, got 1.0")
    low = max(0.0, (2 * p_b - 1) / p_b) if p_b > 0 else 0.0
    if not low <= p_hh < 1.0:
        raise ValueError(
            f"p_hh must be in [{low:g}, 1) for a stationary P(high) of p_b = {p_b:g}, got {p_hh!r}"
        )
    return min(1.0, p_b * (1 - p_hh) / (1 - p_b)), p_hh


def _markov_states(prev: Tensor, u: Tensor, p_lh: float, p_hh: float) -> Tensor:
    """Run the two-state chain over the last dimension without a Python loop over channel uses.

    Each channel use k maps the previous state s to ``u_k < p_lh`` if s is low and ``u_k < p_hh``
    if s is high. That map is a constant (both outcomes equal), the identity or a negation, so
    ``s_k`` is the value of the last constant map at or before k (or ``prev``), XOR the parity of
    the negations since then.

    Args:
        prev: ``[B]`` bool, the state before the first use (True = high noise).
        u: ``[B, M]`` uniforms on [0, 1).
        p_lh: P(low -> high).
        p_hh: P(high -> high).

    Returns:
        ``[B, M]`` bool states, one per channel use.
    """
    B, M = u.shape
    to_h_from_h = u < p_hh  # [B, M]
    if p_lh == p_hh:  # the paper's chain: every map is constant, the states are i.i.d.
        return to_h_from_h
    to_h_from_l = u < p_lh
    is_const = to_h_from_l == to_h_from_h
    is_neg = to_h_from_l & ~to_h_from_h
    # Column 0 stands for `prev`, a constant map placed before the first use.
    const_val = torch.cat([prev[:, None], to_h_from_l], dim=1)  # [B, M+1]
    pos = torch.arange(M + 1, device=u.device).expand(B, M + 1)
    const_pos = torch.where(torch.cat([prev.new_ones(B, 1), is_const], dim=1), pos, 0)
    last_const = const_pos.cummax(dim=1).values  # [B, M+1]
    if p_lh < p_hh:  # u < p_lh implies u < p_hh: no negations
        return const_val.gather(1, last_const)[:, 1:]
    neg_count = torch.cat([prev.new_zeros(B, 1, dtype=torch.long), is_neg.long()], dim=1).cumsum(1)
    parity = (neg_count - neg_count.gather(1, last_const)) & 1
    states = const_val.gather(1, last_const) ^ parity.bool()
    return states[:, 1:]


class BurstNoise(Channel):
    """The paper's bursty-noise (BN) channel: ``y = x + n_b`` with two-state Markov noise.

    In the low-noise state ``n_b ~ N(0, sigma_n^2)``; in the high-noise state
    ``n_b ~ N(0, sigma_n^2 + sigma_b^2)``. The state advances once per channel use with
    ``P(low -> high) = p_lh`` and ``P(high -> high) = p_hh`` (both default to ``p_b``, the paper's
    single parameter). With ``time_scale="message"`` the chain advances once per call instead, and
    all M uses of the message share one state (the block reading of the paper's sentence; see
    :data:`TIME_SCALES`). One state is kept per link (entry of ``x.shape[:-1]``) and persists
    across calls, that is across the time steps of an episode, until :meth:`reset`. At a reset
    the state is drawn from the chain's stationary distribution,
    ``P(high) = p_lh / (p_lh + 1 - p_hh)`` (``= p_b`` in the paper's case). A call with a batch
    shape other than the stored one starts new episodes too.

    Args:
        snr_db: SNR of the low-noise state, ``sigma_n^2 = 10**(-snr_db/10)``.
        p_b: the paper's burst probability in [0, 1].
        sigma_b: standard deviation of the extra noise in the high state, >= 0.
        p_lh: P(low -> high) in [0, 1]; defaults to ``p_b``.
        p_hh: P(high -> high) in [0, 1]; defaults to ``p_b``.
        seed: seed of the channel's own generator.
        time_scale: ``"use"`` (default, the chain steps per channel use) or ``"message"`` (it
            steps per call; the M uses of a message share the state).

    Input/output: ``x: [batch, ..., M]`` real -> ``y`` of the same shape.
    :attr:`snr_db` is the paper's expected SNR of the two states,
    ``-10((1 - pi_h) log10(sigma_n^2) + pi_h log10(sigma_n^2 + sigma_b^2))``.
    """

    memoryless = False

    def __init__(
        self,
        snr_db: float,
        p_b: float,
        sigma_b: float = 2.0,
        p_lh: float | None = None,
        p_hh: float | None = None,
        seed: int | None = None,
        time_scale: str = "use",
    ) -> None:
        super().__init__(seed)
        if time_scale not in TIME_SCALES:
            raise ValueError(f"time_scale must be one of {TIME_SCALES}, got {time_scale!r}")
        self.time_scale = time_scale
        self.low_snr_db = check_snr_db(snr_db)
        self.p_b = check_probability("p_b", p_b)
        check_positive("sigma_b", sigma_b, allow_zero=True)
        self.sigma_b = float(sigma_b)
        self.p_lh = check_probability("p_lh", self.p_b if p_lh is None else p_lh)
        self.p_hh = check_probability("p_hh", self.p_b if p_hh is None else p_hh)
        self.noise_var = noise_var_from_snr_db(self.low_snr_db)
        self._state: Tensor | None = None  # [batch, ...] bool, True = high noise

    @property
    def stationary_high(self) -> float:
        """Stationary probability of the high-noise state (0 if the chain never leaves low)."""
        denom = self.p_lh + 1.0 - self.p_hh
        return 0.0 if denom == 0 else self.p_lh / denom

    @property
    def mean_burst_length(self) -> float:
        """Expected number of consecutive steps of the chain in the high state,
        ``1 / (1 - p_hh)``: channel uses, or messages with ``time_scale="message"``."""
        return math.inf if self.p_hh == 1.0 else 1.0 / (1.0 - self.p_hh)

    @property
    def snr_db(self) -> float:
        """The paper's expected SNR (dB) of the two noise states."""
        return self.expected_snr_db(self.low_snr_db, self.stationary_high, self.sigma_b)

    @staticmethod
    def expected_snr_db(low_snr_db: float, pi_high: float, sigma_b: float = 2.0) -> float:
        """``-10((1 - pi_high) log10(sigma_n^2) + pi_high log10(sigma_n^2 + sigma_b^2))``."""
        nv = noise_var_from_snr_db(low_snr_db)
        if nv == 0 and (pi_high == 0 or sigma_b == 0):
            return math.inf
        high = math.log10(nv + sigma_b**2)
        low = math.log10(nv) if nv > 0 else -math.inf
        low_term = 0.0 if pi_high == 1 else (1 - pi_high) * low
        return -10.0 * (low_term + pi_high * high)

    @classmethod
    def from_expected_snr(
        cls,
        snr_db: float,
        p_b: float,
        sigma_b: float = 2.0,
        seed: int | None = None,
        *,
        p_hh: float | None = None,
        time_scale: str = "use",
    ) -> BurstNoise:
        """The BN channel whose expected SNR (the paper's equation, with the stationary P(high)
        ``p_b``) is ``snr_db``.

        Args:
            snr_db: the expected SNR (dB).
            p_b: the stationary probability of the high state.
            sigma_b: as in the constructor.
            seed: as in the constructor.
            time_scale: as in the constructor.
            p_hh: None for the paper's chain (``p_lh = p_hh = p_b``); else the chain with this
                P(high -> high) and stationary P(high) ``p_b``
                (:func:`chain_with_stationary_high`), a Gilbert-Elliott chain with memory.
        """
        from scipy.optimize import brentq

        target = check_snr_db(snr_db)
        p_b = check_probability("p_b", p_b)
        check_positive("sigma_b", sigma_b, allow_zero=True)
        sigma_b = float(sigma_b)
        p_lh = None
        if p_hh is not None:
            p_lh, p_hh = chain_with_stationary_high(p_b, p_hh)

        def build(low_db: float) -> BurstNoise:
            return cls(low_db, p_b, sigma_b, p_lh, p_hh, seed=seed, time_scale=time_scale)

        if p_b == 1.0 or sigma_b == 0:
            if p_b == 1.0:
                raise ValueError(
                    "p_b = 1 fixes the expected SNR at -10 log10(sigma_n^2 + sigma_b^2)"
                )
            return build(target)

        def gap(low_db: float) -> float:
            return cls.expected_snr_db(low_db, p_b, sigma_b) - target

        low_db = brentq(gap, target - 60.0, target / (1 - p_b) + 60.0, xtol=1e-10)
        return build(low_db)

    def log_likelihood(self, y: Tensor, codewords: Tensor) -> Tensor:
        """Exact ``log p(y | c)`` over the hidden noise states, by the forward algorithm.

        A block starts from the stationary distribution (a new episode), so this is the
        likelihood of an ML decoder that knows the channel. The recursion runs over the M channel
        uses of one block; it is a decoder, not the channel's hot path. With
        ``time_scale="message"`` the block has one state: a two-term mixture.

        Args:
            y: ``[B, M]`` outputs. codewords: ``[K, M]`` candidate inputs.

        Returns:
            ``[B, K]`` log-likelihoods.
        """
        var = torch.tensor(
            [self.noise_var, self.noise_var + self.sigma_b**2], dtype=y.dtype, device=y.device
        ).clamp_min(1e-300)
        diff = y[:, None, :] - codewords.to(y.dtype)[None, :, :]  # [B, K, M]
        # log N(diff; 0, var_s) for s in (low, high): [B, K, M, 2]
        emit = -0.5 * (diff[..., None].pow(2) / var + torch.log(2 * math.pi * var))
        eps = 1e-300
        pi_h = self.stationary_high
        log_init = torch.tensor(
            [math.log(max(1 - pi_h, eps)), math.log(max(pi_h, eps))], dtype=y.dtype, device=y.device
        )
        if self.time_scale == "message":  # one state for the whole block
            return torch.logsumexp(log_init + emit.sum(dim=-2), dim=-1)
        trans = torch.tensor(
            [[1 - self.p_lh, self.p_lh], [1 - self.p_hh, self.p_hh]], dtype=y.dtype, device=y.device
        )
        log_trans = trans.clamp_min(eps).log()  # [from, to]
        # The state advances before each use, from a stationary initial state: the first use's
        # state is stationary too.
        alpha = log_init + emit[..., 0, :]  # [B, K, 2]
        for k in range(1, y.shape[-1]):
            alpha = torch.logsumexp(alpha[..., :, None] + log_trans, dim=-2) + emit[..., k, :]
        return torch.logsumexp(alpha, dim=-1)

    def reset(self, mask: Tensor | None = None, generator: torch.Generator | None = None) -> None:
        """Start new episodes on all links, or where ``mask: [batch, ...]`` is True.

        The masked links' states are redrawn from the stationary distribution.
        """
        if mask is None or self._state is None:
            self._state = None
            return
        gen = generator if generator is not None else self.generator_for(self._state.device)
        fresh = self._initial_states(self._state.shape, self._state.device, gen)
        self._state = torch.where(mask.to(self._state.device), fresh, self._state)

    def _initial_states(self, shape: torch.Size, device, gen: torch.Generator) -> Tensor:
        return torch.rand(shape, generator=gen, device=device) < self.stationary_high

    def forward(
        self,
        x: Tensor,
        generator: torch.Generator | None = None,
        return_states: bool = False,
    ) -> Tensor | tuple[Tensor, Tensor]:
        """Transmit ``x: [batch, ..., M]``.

        Returns ``y`` of the same shape, and with ``return_states=True`` also the
        ``[batch, ..., M]``
        bool noise states (True = high) of the channel uses.
        """
        gen = self._gen(x, generator)
        link_shape = x.shape[:-1]
        M = x.shape[-1]
        if self._state is None or self._state.shape != link_shape or self._state.device != x.device:
            self._state = self._initial_states(link_shape, x.device, gen)
        if self.time_scale == "message":  # one step of the chain per message
            u = torch.rand(link_shape, generator=gen, device=x.device)
            state = torch.where(self._state, u < self.p_hh, u < self.p_lh)  # [batch, ...]
            states = state[..., None].expand(*link_shape, M)
        else:
            u = torch.rand((*link_shape, M), generator=gen, device=x.device)
            states = _markov_states(
                self._state.reshape(-1), u.reshape(-1, M), self.p_lh, self.p_hh
            ).reshape(*link_shape, M)  # [batch, ..., M]
        self._state = states[..., -1]
        std = torch.where(
            states,
            math.sqrt(self.noise_var + self.sigma_b**2),
            math.sqrt(self.noise_var),
        ).to(x.dtype)
        y = x + std * torch.randn(x.shape, generator=gen, device=x.device, dtype=x.dtype)
        return (y, states) if return_states else y

    def extra_repr(self) -> str:
        scale = "" if self.time_scale == "use" else f", time_scale={self.time_scale!r}"
        return (
            f"snr_db={self.low_snr_db}, p_b={self.p_b}, sigma_b={self.sigma_b}, "
            f"p_lh={self.p_lh}, p_hh={self.p_hh}{scale}"
        )
