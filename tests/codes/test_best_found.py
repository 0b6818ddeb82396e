"""The best 16-point code found by studies/best_code_search.py, built in closed form
(:func:`effcomm.codes.best_found_code`): its geometry, that the search ends at it, and its ML
BLER against the search's measurement.

Statistical tolerances are K_SE = 4 standard errors (stated at the assertion); seeds are fixed.
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import torch

from effcomm.channels import AWGN
from effcomm.codes import Hamming74, best_found_code, distance_profile, union_bound_bler

K_SE = 4.0
STUDY = Path(__file__).resolve().parents[2] / "studies" / "best_code_search.py"


def _study():
    spec = importlib.util.spec_from_file_location("best_code_search", STUDY)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_geometry_cross_polytope_and_rectified_simplex():
    code = best_found_code()
    assert code.shape == (16, 7) and code.dtype == torch.float64
    torch.testing.assert_close(code.pow(2).sum(-1), torch.full((16,), 7.0, dtype=torch.float64))
    cos = code @ code.T / 7
    cross, rest = cos[:6, :6], cos[6:, 6:]
    assert cos[:6, 6:].abs().max() < 1e-12  # the cross-polytope is orthogonal to the rest
    assert sorted(cross[0].round(decimals=9).tolist()) == [-1.0, 0.0, 0.0, 0.0, 0.0, 1.0]
    off = rest[~torch.eye(10, dtype=torch.bool)].reshape(10, 9)
    for row in off:  # every one of the ten: six at cosine 1/6, three at -2/3
        assert (
            sorted(round(v, 9) for v in row.tolist())
            == [round(-2 / 3, 9)] * 3 + [round(1 / 6, 9)] * 6
        )
    assert torch.linalg.matrix_rank(code[6:]) == 4
    p = distance_profile(code)
    assert math.isclose(p.min_distance, math.sqrt(35 / 3), rel_tol=1e-12)
    assert (p.min_pairs, p.nearest_neighbours, p.max_nearest_neighbours) == (30, 3.75, 6)


def test_union_bound_is_the_search_s_best_and_below_hamming_s():
    """studies/README.md: best random start 0.012201, Hamming 0.012308 at 4.7 dB."""
    ub = union_bound_bler(best_found_code(), 4.7)
    assert math.isclose(ub, 0.012201, abs_tol=5e-7)
    assert ub < union_bound_bler(Hamming74().symbols.to(torch.float64), 4.7) - 1e-4


def test_the_search_s_first_stage_ends_at_this_code():
    """12 random starts of the study's union-bound search (660 of its 1,000 reached the best
    bound): the best of them has this code's bound and its pairwise distances."""
    study = _study()
    torch.manual_seed(0)
    codes = study.search_union_bound(12, 4.7, 1000, torch.Generator().manual_seed(0))[:12]
    sigma = math.sqrt(10 ** (-0.47))
    ub = study.log_union_bound(codes, sigma).exp()
    best = codes[int(ub.argmin())]
    assert math.isclose(float(ub.min()), union_bound_bler(best_found_code(), 4.7), rel_tol=1e-6)
    assert study.same_distances(best, best_found_code())


def test_ml_bler_at_4_7_db_is_the_search_s_measurement():
    """The study measured 0.01004 +- 0.00006 (10M blocks) at 4.7 dB. On 10^6 blocks of ours
    the difference is within K_SE standard errors of the two estimates combined."""
    n, ch = 1_000_000, AWGN(4.7)
    code = best_found_code(torch.float32)
    gen = torch.Generator().manual_seed(0)
    m = torch.randint(16, (n,), generator=gen)
    y = ch(code[m], generator=gen)
    bler = float((ch.log_likelihood(y, code).argmax(-1) != m).double().mean())
    se = math.sqrt(bler * (1 - bler) / n + (0.00006 / 1.96) ** 2)
    assert abs(bler - 0.01004) <= K_SE * se, bler
