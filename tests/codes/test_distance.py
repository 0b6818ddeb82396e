"""The distance profile of a code and its AWGN union bound (codes/distance.py)."""

from __future__ import annotations

import math

import pytest
import torch

from effcomm.codes import Hamming74, distance_histogram, distance_profile, union_bound_bler


def test_hamming_profile_is_the_weight_enumerator():
    # BPSK d^2 = 4 d_H; Hamming(7,4) has A_3 = A_4 = 7, A_7 = 1 from every codeword.
    p = distance_profile(Hamming74().symbols)
    assert p.min_distance == pytest.approx(math.sqrt(12), abs=1e-12)
    assert p.min_pairs == 56 and p.nearest_neighbours == 7.0 and p.max_nearest_neighbours == 7
    assert p.distances.shape == (120,)
    assert torch.all(p.distances[1:] >= p.distances[:-1])
    assert torch.allclose(p.nearest_distance, torch.full((16,), math.sqrt(12), dtype=torch.float64))
    assert p.mean_distance == pytest.approx((56 * math.sqrt(12) + 56 * 4 + 8 * math.sqrt(28)) / 120)
    assert distance_histogram(p.distances) == {3.25: 56, 4.0: 56, 5.25: 8}


def test_nearest_pairs_use_the_tolerance():
    # 4 points on a line at 0, 1, 2.01, 4: d_min 1; 2.01 - 1 = 1.01 is within 2% but not 0.5%.
    book = torch.tensor([[0.0], [1.0], [2.01], [4.0]])
    loose, strict = distance_profile(book, rtol=0.02), distance_profile(book, rtol=0.005)
    assert loose.min_distance == pytest.approx(1.0)
    assert (loose.min_pairs, strict.min_pairs) == (2, 1)
    assert loose.nearest_neighbours == pytest.approx(2 * 2 / 4)
    assert loose.max_nearest_neighbours == 2  # the point at 1
    assert loose.nearest_distance.tolist() == pytest.approx([1.0, 1.0, 1.01, 1.99])


def test_union_bound_hand_computed():
    # Two antipodal points +-1 (d = 2): the bound is exact, Q(1 / sigma); at 0 dB sigma = 1.
    book = torch.tensor([[1.0], [-1.0]])
    q1 = 0.5 * math.erfc(1 / math.sqrt(2))
    assert union_bound_bler(book, 0.0) == pytest.approx(q1, rel=1e-12)
    assert union_bound_bler(book, math.inf) == 0.0
    # Hamming(7,4): (7 Q(sqrt 12 / 2s) + 7 Q(2 / s) + Q(sqrt 28 / 2s)) per codeword.
    s = math.sqrt(10 ** (-4.7 / 10))
    q = lambda x: 0.5 * math.erfc(x / math.sqrt(2))  # noqa: E731
    expected = 7 * q(math.sqrt(12) / (2 * s)) + 7 * q(2 / s) + q(math.sqrt(28) / (2 * s))
    assert union_bound_bler(Hamming74().symbols, 4.7) == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: distance_profile(torch.zeros(1, 7)), r"codebook must be a tensor \[K >= 2, M\]"),
        (lambda: distance_profile(torch.zeros(16)), "codebook"),
        (lambda: distance_profile(torch.full((2, 2), math.nan)), "finite"),
        (lambda: distance_profile(Hamming74().symbols, rtol=1.0), r"rtol must be in \[0, 1\)"),
        (lambda: distance_profile(Hamming74().symbols, rtol=-0.1), "rtol"),
        (lambda: distance_histogram(torch.ones(3), width=0), "width"),
        (lambda: union_bound_bler(Hamming74().symbols, math.nan), "snr_db"),
    ],
)
def test_bad_arguments_raise(call, match):
    with pytest.raises(ValueError, match=match):
        call()
