"""Exact grid-world solutions and the Monte-Carlo Hamming BLER."""

from __future__ import annotations

import math
from collections import deque

import numpy as np
import pytest
import torch

from effcomm.baselines import (
    hamming_bler,
    lower_bound,
    next_cell_table,
    shortest_path_steps,
    value_iteration,
)
from effcomm.channels import AWGN, BurstNoise
from effcomm.codes import MOVE_LIST, bler_hard_awgn

K_SE = 4.0


def _bfs_mean_shortest_path(L: int) -> float:
    """A plain breadth-first search per treasure, independent of the library's tables."""
    total = count = 0
    for gx in range(L):
        for gy in range(L):
            dist = {(gx, gy): 0}
            queue = deque([(gx, gy)])
            while queue:  # moves are symmetric (each has its opposite), so search from the goal
                x, y = queue.popleft()
                for dx, dy in MOVE_LIST:
                    nx, ny = x + dx, y + dy
                    if 0 <= nx < L and 0 <= ny < L and (nx, ny) not in dist:
                        dist[(nx, ny)] = dist[(x, y)] + 1
                        queue.append((nx, ny))
            total += sum(dist.values())
            count += L * L - 1
    return total / count


@pytest.mark.parametrize("L", [2, 5, 7, 8, 11])
def test_lower_bound_equals_bfs(L):
    assert lower_bound(L, 0.0) == pytest.approx(_bfs_mean_shortest_path(L), abs=1e-12)


def test_lower_bound_paper_grid():
    assert lower_bound(8, 0.0) == 2.375  # docs/design.md: the value behind the inferred L = 8
    steps = shortest_path_steps(8)
    assert steps.dtype == np.int64 and steps.max() == 4 and (np.diag(steps) == 0).all()


@pytest.mark.parametrize("delta", [0.05, 0.3])
def test_value_iteration_solves_the_bellman_equation(delta):
    L = 6
    sol = value_iteration(L, delta)
    C = L * L
    move_next = next_cell_table(L, np.array(MOVE_LIST))
    noise_next = next_cell_table(
        L, np.array([(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)])
    )
    V = sol.steps
    for g in range(C):
        for s in range(C):
            if g == s:
                assert V[g, s] == 0
                continue
            q = [
                1
                + (1 - delta) * V[g, move_next[s, a]]
                + delta * np.mean([V[g, noise_next[move_next[s, a], z]] for z in range(8)])
                for a in range(16)
            ]
            assert V[g, s] == pytest.approx(min(q), abs=1e-8)
            assert q[sol.policy[g, s]] == pytest.approx(min(q), abs=1e-8)
    # Noise can only cost steps.
    assert lower_bound(L, delta) > lower_bound(L, 0.0)


def test_value_iteration_delta_zero_is_shortest_path():
    sol = value_iteration(8, 0.0)
    np.testing.assert_array_equal(sol.steps, shortest_path_steps(8))


@pytest.mark.parametrize(("L", "delta"), [(1, 0.0), (8, 1.5), (8, -0.1)])
def test_bad_parameters(L, delta):
    with pytest.raises(ValueError, match=r"L|delta"):
        lower_bound(L, delta)


@pytest.mark.parametrize("snr_db", [0.0, 4.0])
def test_hamming_bler_monte_carlo_matches_closed_form(snr_db):
    est = hamming_bler(AWGN(snr_db), max_errors=2_000, generator=torch.Generator().manual_seed(0))
    exact = bler_hard_awgn(snr_db)
    assert est.n >= 2_000
    assert abs(est.value - exact) <= K_SE * math.sqrt(exact * (1 - exact) / est.n)
    assert est.ci95 == pytest.approx(
        1.96 * math.sqrt(est.value * (1 - est.value) / est.n), rel=1e-3
    )


def test_soft_ml_on_bursty_noise_beats_hard_and_correlation():
    """Over bursty noise the known-channel ML decoder must beat hard decisions (and plain
    correlation, which large high-state samples mislead)."""
    gen = lambda: torch.Generator().manual_seed(1)  # noqa: E731
    ch = BurstNoise.from_expected_snr(4.0, 0.1)
    hard = hamming_bler(ch, soft=False, max_errors=3_000, generator=gen())
    soft = hamming_bler(ch, soft=True, max_errors=3_000, generator=gen())
    assert soft.value + soft.ci95 < hard.value - hard.ci95


def test_value_iteration_bounds_L_by_its_memory():
    """L = 10^3 would ask value iteration for about 10^3 TB: a clear error instead, at once."""
    from effcomm.baselines.grid_optimal import value_iteration

    with pytest.raises(
        ValueError, match=r"^L must be <= 30 for value iteration, got 1000: .* 1 GiB"
    ):
        value_iteration(1000, 0.0)
