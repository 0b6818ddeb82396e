"""The Euclidean distance profile of a code for a real channel, and its AWGN union bound.

A code here is a codebook ``[K, M]``: the channel input of each of ``K`` messages over ``M``
real channel uses (the repo's codes have ``||x||^2 = M``, power 1 per use). Over AWGN with
maximum-likelihood decoding its BLER is governed by its pairwise distances, mostly by the
smallest one and how many pairs share it:

    BLER <= (1/K) sum_i sum_{j != i} Q(d_ij / (2 sigma))          (the union bound)

BPSK Hamming(7,4) (``±1`` per bit) has ``d^2 = 4 d_H``: 56 pairs at ``sqrt(12)`` (7 nearest
neighbours per codeword), 56 at 4, 8 at ``sqrt(28)``.

Example::

    >>> from effcomm.codes import Hamming74
    >>> p = distance_profile(Hamming74().symbols)
    >>> round(p.min_distance ** 2, 6), p.min_pairs, p.nearest_neighbours
    (12.0, 56, 7.0)
"""

from __future__ import annotations

import math
from typing import NamedTuple

import torch
from torch import Tensor

from effcomm.channels.base import noise_var_from_snr_db

__all__ = ["DistanceProfile", "distance_histogram", "distance_profile", "union_bound_bler"]


class DistanceProfile(NamedTuple):
    """Pairwise Euclidean distances of a ``[K, M]`` codebook.

    Fields:
        min_distance: ``d_min`` over the ``K (K - 1) / 2`` distinct pairs.
        mean_distance: mean over those pairs.
        min_pairs: pairs with ``d <= (1 + rtol) d_min`` (``A_dmin`` of the union bound).
        nearest_neighbours: ``2 min_pairs / K``: the mean number of codewords within
            ``(1 + rtol) d_min`` of a codeword.
        max_nearest_neighbours: the most such neighbours of any one codeword.
        nearest_distance: ``[K]``: each codeword's distance to its nearest other codeword.
        distances: ``[K (K - 1) / 2]``: every pairwise distance, sorted ascending (float64).
        rtol: the relative tolerance that counts a distance as ``d_min``.
    """

    min_distance: float
    mean_distance: float
    min_pairs: int
    nearest_neighbours: float
    max_nearest_neighbours: int
    nearest_distance: Tensor
    distances: Tensor
    rtol: float


def _check_codebook(codebook: Tensor) -> Tensor:
    if not isinstance(codebook, Tensor) or codebook.dim() != 2 or codebook.shape[0] < 2:
        shape = tuple(codebook.shape) if isinstance(codebook, Tensor) else type(codebook)
        raise ValueError(f"codebook must be a tensor [K >= 2, M], got {shape}")
    c = codebook.detach().to(torch.float64)
    if not torch.isfinite(c).all():
        raise ValueError("codebook must be finite")
    return c


def _pairwise(c: Tensor) -> Tensor:
    """``[K, M]`` -> ``[K, K]`` Euclidean distances (exact: no matmul cancellation)."""
    return (c[:, None, :] - c[None, :, :]).square().sum(-1).sqrt()


def distance_profile(codebook: Tensor, rtol: float = 0.02) -> DistanceProfile:
    """The distance profile of ``codebook`` ``[K, M]`` (any device and float dtype).

    Args:
        codebook: ``[K, M]``, ``K >= 2`` codewords, finite.
        rtol: relative tolerance in [0, 1): a pair within ``(1 + rtol) d_min`` counts as a
            nearest pair (a learned code has no exact ties; 2% of ``d_min`` changes its pairwise
            error probability ``Q(d / 2 sigma)`` by about 20% at 4.7 dB).

    Raises:
        ValueError: a codebook of the wrong shape or with non-finite values, or ``rtol`` out of
            range.
    """
    if not (isinstance(rtol, int | float) and 0.0 <= rtol < 1.0):
        raise ValueError(f"rtol must be in [0, 1), got {rtol!r}")
    c = _check_codebook(codebook).cpu()
    k = c.shape[0]
    d = _pairwise(c)  # [K, K]
    iu = torch.triu_indices(k, k, offset=1)
    pairs = d[iu[0], iu[1]]  # [K (K - 1) / 2]
    d_min = float(pairs.min())
    near = d <= (1.0 + rtol) * d_min
    near.fill_diagonal_(False)
    per_word = near.sum(1)  # [K]
    nearest = (d + torch.diag(torch.full((k,), math.inf, dtype=d.dtype))).min(1).values
    return DistanceProfile(
        min_distance=d_min,
        mean_distance=float(pairs.mean()),
        min_pairs=int(per_word.sum()) // 2,
        nearest_neighbours=float(per_word.double().mean()),
        max_nearest_neighbours=int(per_word.max()),
        nearest_distance=nearest,
        distances=pairs.sort().values,
        rtol=float(rtol),
    )


def distance_histogram(distances: Tensor, width: float = 0.25) -> dict[float, int]:
    """``{bin's left edge: count}`` of ``distances`` ``[P]`` in bins ``[k w, (k + 1) w)``, the
    non-empty bins only, in ascending order.

    Raises:
        ValueError: ``width`` not > 0.
    """
    if not (isinstance(width, int | float) and width > 0 and math.isfinite(width)):
        raise ValueError(f"width must be a finite number > 0, got {width!r}")
    # a tiny slack so that a distance on an edge (sqrt(16) = 4 with width 0.25) is not put in
    # the bin below by rounding
    idx = torch.floor(distances.double() / width + 1e-9).long()
    keys, counts = torch.unique(idx, return_counts=True)
    return {round(float(k) * width, 10): int(n) for k, n in zip(keys, counts, strict=True)}


def union_bound_bler(codebook: Tensor, snr_db: float) -> float:
    """The union bound on the ML block error rate of ``codebook`` ``[K, M]`` over AWGN.

    ``(1/K) sum_{i != j} Q(d_ij / (2 sigma))`` with the paper's ``sigma^2 = 10^(-snr_db/10)``,
    uniform messages. An upper bound on the ML BLER (tight at high SNR; it may exceed 1).

    Raises:
        ValueError: a bad codebook or a non-finite ``snr_db``.
    """
    c = _check_codebook(codebook).cpu()
    sigma = math.sqrt(noise_var_from_snr_db(snr_db))
    k = c.shape[0]
    d = _pairwise(c)
    q = 0.5 * torch.special.erfc(d / (2.0 * sigma) / math.sqrt(2.0))  # [K, K]
    q.fill_diagonal_(0.0)
    return float(q.sum() / k)
