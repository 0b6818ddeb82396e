"""Multiple-access channel with interference: each receiver hears the sum of its senders."""

from __future__ import annotations

import math

import torch
from torch import Tensor

from effcomm.channels.base import Channel, noise_var_from_snr_db
from effcomm.checks import check_snr_db

__all__ = ["MultipleAccessAWGN", "check_adjacency"]


def check_adjacency(adjacency: Tensor | list, name: str = "adjacency") -> Tensor:
    """Validate a gain matrix ``[n_rx, n_tx]`` of finite reals; return it as a float tensor."""
    try:
        a = torch.as_tensor(adjacency, dtype=torch.get_default_dtype())
    except (TypeError, ValueError, RuntimeError):
        raise ValueError(
            f"{name} must be a [n_rx, n_tx] matrix of gains, got {adjacency!r}"
        ) from None
    if a.ndim != 2 or a.shape[0] < 1 or a.shape[1] < 1:
        raise ValueError(f"{name} must be a [n_rx, n_tx] matrix, got shape {tuple(a.shape)}")
    if not bool(torch.isfinite(a).all()):
        raise ValueError(f"{name} entries must be finite")
    return a


class MultipleAccessAWGN(Channel):
    """Multi-user AWGN channel: receiver ``r`` gets ``y_r = sum_s A[r, s] x_s + n_r``.

    The paper's ``P_c(M_hat | M)`` with interference: the whole transmitted matrix
    ``M = [m_1; ...; m_N]`` maps to the received matrix, every receiver hearing the
    superposition of the signals of its neighbours (``A[r, s] != 0``), each over the same ``M``
    channel uses, plus its own independent noise ``n_r ~ N(0, noise_var I)``. With unit power per
    transmitter and channel use, ``snr_db`` is each user's SNR without interference, as in the
    paper's ``SNR = -10 log10(noise_var)``.

    Args:
        snr_db: per-user SNR in dB, any real number or ``inf`` (no noise).
        adjacency: gains ``A: [n_rx, n_tx]``; ``None``: every agent hears every other agent with
            gain 1 (``A = 1 - I``, so ``n_rx = n_tx = N``). A call may override it.
        seed: seed of the channel's own generator (see :class:`Channel`).

    Input/output: ``x: [batch, n_tx, M]`` real -> ``y: [batch, n_rx, M]``.

    Example:
        >>> ch = MultipleAccessAWGN(float("inf"), adjacency=[[1.0, 1.0]])
        >>> ch(torch.tensor([[[1.0, -1.0], [1.0, 1.0]]]))
        tensor([[[2., 0.]]])
    """

    #: The channel maps the transmitted matrix [batch, n_tx, M] to [batch, n_rx, M].
    multi_user: bool = True

    def __init__(
        self,
        snr_db: float,
        adjacency: Tensor | list | None = None,
        seed: int | None = None,
    ) -> None:
        super().__init__(seed)
        self._snr_db = check_snr_db(snr_db)
        self.noise_var = noise_var_from_snr_db(self._snr_db)
        self.adjacency = None if adjacency is None else check_adjacency(adjacency)

    def forward(
        self,
        x: Tensor,
        generator: torch.Generator | None = None,
        adjacency: Tensor | None = None,
    ) -> Tensor:
        """``x: [batch, n_tx, M]`` -> ``y: [batch, n_rx, M]`` (``adjacency`` overrides ``A``)."""
        if x.ndim != 3:
            raise ValueError(f"x must have shape [batch, n_tx, M], got {tuple(x.shape)}")
        a = adjacency if adjacency is not None else self.adjacency
        if a is None:
            n = x.shape[1]
            a = 1.0 - torch.eye(n, dtype=x.dtype, device=x.device)  # [N, N]
        else:
            a = check_adjacency(a).to(x.device, x.dtype)
        if a.shape[1] != x.shape[1]:
            raise ValueError(
                f"adjacency has {a.shape[1]} transmitters (columns) but x: [batch, n_tx, M] has "
                f"n_tx = {x.shape[1]}"
            )
        y = torch.einsum("rs,bsm->brm", a, x)  # [batch, n_rx, M]
        if self.noise_var == 0.0:
            return y
        n = torch.randn(y.shape, generator=self._gen(x, generator), device=x.device, dtype=x.dtype)
        return y + math.sqrt(self.noise_var) * n

    @property
    def snr_db(self) -> float:
        return self._snr_db

    def extra_repr(self) -> str:
        a = None if self.adjacency is None else self.adjacency.tolist()
        return f"snr_db={self._snr_db}, adjacency={a}"
