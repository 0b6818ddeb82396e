"""The best 16-point code in R^7 that ``studies/best_code_search.py`` found, in closed form.

The search (studies/README.md, "The best 16-point code in R^7") minimised the AWGN union bound
at 4.7 dB from 1,000 random codes of 16 codewords with ``||x||^2 = 7``; 660 of them ended at one
code, which its ML Monte Carlo puts at BLER 1e-2 at 4.704 dB against 4.735 dB for soft-ML
Hamming(7,4). The script printed its geometry, and this module builds that code from it:

- six codewords ``±sqrt(7) u_1, ±sqrt(7) u_2, ±sqrt(7) u_3`` (a 3-dimensional cross-polytope),
  orthogonal to the other ten;
- ten codewords in the remaining 4 dimensions, the midpoints of the 10 edges of a regular
  4-simplex (the rectified 4-simplex), scaled to ``||x||^2 = 7``: cosines 1/6 to six of the
  others and -2/3 to three.

Its distances: 30 pairs at ``d_min = sqrt(35/3) = 3.416`` (within the ten), 3.75 nearest
neighbours per codeword (Hamming: 56 pairs at ``sqrt(12) = 3.464``, 7 per codeword).
``tests/codes/test_best_found.py`` checks that the search's first stage ends at this code.

Example::

    >>> from effcomm.codes import best_found_code, distance_profile
    >>> p = distance_profile(best_found_code())
    >>> round(p.min_distance ** 2, 6), p.min_pairs, p.nearest_neighbours
    (11.666667, 30, 3.75)
"""

from __future__ import annotations

import itertools
import math

import torch
from torch import Tensor

__all__ = ["best_found_code"]

#: channel uses and codewords of the code.
_N, _K = 7, 16


def _helmert_basis(n: int) -> Tensor:
    """``[n, n - 1]`` orthonormal columns orthogonal to the all-ones vector (float64): column
    ``k - 1`` is ``(1, ..., 1, -k, 0, ..., 0) / sqrt(k (k + 1))`` with ``k`` ones."""
    basis = torch.zeros(n, n - 1, dtype=torch.float64)
    for k in range(1, n):
        basis[:k, k - 1] = 1.0
        basis[k, k - 1] = -float(k)
        basis[:, k - 1] /= math.sqrt(k * (k + 1))
    return basis


def best_found_code(dtype: torch.dtype = torch.float64, device=None) -> Tensor:
    """The code as a ``[16, 7]`` codebook, ``||x||^2 = 7`` per codeword (power 1 per use).

    Rows 0-5 are the cross-polytope ``±sqrt(7) e_0, ±sqrt(7) e_1, ±sqrt(7) e_2``; rows 6-15 the
    rectified 4-simplex in coordinates 3-6. Which message gets which row does not matter for
    ML decoding of uniform messages.
    """
    code = torch.zeros(_K, _N, dtype=torch.float64)
    for i in range(3):
        code[2 * i, i] = 1.0
        code[2 * i + 1, i] = -1.0
    # Edge midpoints of the simplex e_0..e_4 in R^5, centred: e_i + e_j - (2/5) 1, in the
    # 4-dimensional subspace orthogonal to 1 (coordinates in the Helmert basis).
    mids = torch.stack([torch.eye(5, dtype=torch.float64)[[i, j]].sum(0) - 0.4
                        for i, j in itertools.combinations(range(5), 2)])  # fmt: skip
    coords = mids @ _helmert_basis(5)  # [10, 4]
    code[6:, 3:] = coords / coords.norm(dim=-1, keepdim=True)
    return (math.sqrt(_N) * code).to(dtype=dtype, device=device)
