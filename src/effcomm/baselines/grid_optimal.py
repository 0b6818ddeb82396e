"""Exact solutions of the guided-robot MDP with a perfect channel.

Cells are indexed ``cell = x * L + y`` for ``(x, y)`` in ``[L] x [L]``. Tables are indexed
``[treasure_cell, scout_cell]``. The dynamics are the environment's: a move that would leave the
grid leaves the scout in place; with probability ``delta`` the scout then also moves by one of
the 8 unit displacements, uniformly, and stays put if that would leave the grid.

- :func:`shortest_path_steps`: exact minimum number of moves (``delta = 0``), by dynamic
  programming over the 16 moves.
- :func:`value_iteration`: the exact expected number of steps of the optimal policy and the policy,
  for any ``delta`` (a stochastic shortest-path problem, solved to a tolerance).
The tables are numpy and written independently of the env's torch tables on purpose: the test
that the env's Monte-Carlo mean of the optimal policy equals LB checks one against the other.

- :func:`lower_bound`: LB, the optimal expected steps over the start distribution (scout and
  treasure uniform and distinct): 2.375 for ``L = 8``, ``delta = 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from effcomm.checks import check_int, check_probability
from effcomm.envs.moves import MOVE_LIST, NEIGHBOUR_LIST

__all__ = [
    "GridSolution",
    "channel_aware_optimal_policy",
    "hamming_confusion",
    "hamming_word_confusion",
    "lower_bound",
    "next_cell_table",
    "optimal_policy",
    "shortest_path_steps",
    "value_iteration",
    "word_optimal_policy",
]

_MOVES = np.array(MOVE_LIST, dtype=np.int64)  # [16, 2]
_NOISE = np.array(NEIGHBOUR_LIST, dtype=np.int64)  # [8, 2]


def next_cell_table(L: int, displacements: np.ndarray) -> np.ndarray:
    """``[L*L, K]``: the cell reached from each cell by each displacement (stay if off the grid)."""
    L = check_int("L", L, 2)
    xy = np.stack(np.meshgrid(np.arange(L), np.arange(L), indexing="ij"), -1).reshape(-1, 2)
    target = xy[:, None, :] + displacements[None, :, :]  # [C, K, 2]
    inside = ((target >= 0) & (target < L)).all(-1)
    cells = target[..., 0] * L + target[..., 1]
    return np.where(inside, cells, np.arange(L * L)[:, None])


@dataclass(frozen=True)
class GridSolution:
    """Optimal expected steps ``steps: [C, C]`` and greedy moves ``policy: [C, C]`` (int, 0..15),
    both indexed ``[treasure_cell, scout_cell]``; ``policy[g, g]`` is 0 and unused."""

    L: int
    delta: float
    steps: np.ndarray
    policy: np.ndarray


def _expected_next(values: np.ndarray, move_next: np.ndarray, noise_next: np.ndarray, delta: float):
    """``E[V(s')]`` for every (treasure, scout, move): ``values [C, C]`` -> ``[C, C, 16]``."""
    after_move = values[:, move_next]  # [C, C, 16]
    if delta == 0.0:
        return after_move
    after_noise = values[:, noise_next[move_next]].mean(-1)  # [C, C, 16]
    return (1.0 - delta) * after_move + delta * after_noise


def _fixed_point(q_of, W: np.ndarray, goal: np.ndarray, tol: float, max_iter: int, what: str):
    """Iterate ``W <- min_a q_of(W)[..., a]`` (0 at the goal) until it moves less than ``tol``."""
    for _ in range(max_iter):
        new = np.where(goal, 0.0, q_of(W).min(-1))
        diff = np.abs(new - W).max()
        W = new
        if diff < tol:
            return W
    raise RuntimeError(f"{what} did not converge in {max_iter} sweeps")


#: value iteration holds several ``[L^2, L^2, 16]`` float64 arrays (Q values, expected next
#: values): its peak is about 1,290 bytes per (scout, treasure) state (tracemalloc, L = 12 and
#: 16, delta = 0.05), bounded at 1 GiB.
_VI_BYTES_PER_STATE = 1_300
_VI_L_MAX = math.isqrt(math.isqrt(2**30 // _VI_BYTES_PER_STATE))  # floor of the 4th root: 30


@lru_cache(maxsize=32)
def value_iteration(L: int = 8, delta: float = 0.0, tol: float = 1e-10, max_iter: int = 100_000):
    """Solve ``V(g, s) = 1 + min_a E[V(g, s')]``, ``V(g, g) = 0``, for the expected steps.

    Returns a :class:`GridSolution`. Ties between moves go to the lowest move index (paper order).
    For ``delta = 0`` the iteration is exact after at most L sweeps; the result equals
    :func:`shortest_path_steps`.
    """
    L, delta = check_int("L", L, 2), check_probability("delta", delta, 0, 1)
    if L > _VI_L_MAX:
        raise ValueError(
            f"L must be <= {_VI_L_MAX} for value iteration, got {L}: it holds about "
            f"{_VI_BYTES_PER_STATE} bytes per state of the L^4 states "
            f"({L**4 * _VI_BYTES_PER_STATE / 2**30:.3g} GiB here), bounded at 1 GiB"
        )
    if delta == 1.0:
        raise ValueError("delta must be < 1 for the optimal policy to be defined by the moves")
    C = L * L
    move_next = next_cell_table(L, _MOVES)  # [C, 16]
    noise_next = next_cell_table(L, _NOISE)  # [C, 8]
    goal = np.eye(C, dtype=bool)

    def q_of(V: np.ndarray) -> np.ndarray:
        return 1.0 + _expected_next(V, move_next, noise_next, delta)  # [C, C, 16]

    V = _fixed_point(q_of, np.zeros((C, C)), goal, tol, max_iter, "value iteration")
    q = q_of(V)
    # Break numerical near-ties towards the lowest move index.
    best = q.min(-1, keepdims=True)
    policy = np.argmax(q <= best + 1e-9, axis=-1)
    policy = np.where(goal, 0, policy)
    V.setflags(write=False)
    policy.setflags(write=False)
    return GridSolution(L, delta, V, policy)


def shortest_path_steps(L: int = 8) -> np.ndarray:
    """``[C, C]`` minimum number of moves from each scout cell to each treasure cell (integers)."""
    return np.rint(value_iteration(L, 0.0).steps).astype(np.int64)


def optimal_policy(L: int = 8, delta: float = 0.0) -> np.ndarray:
    """``[C, C]`` the optimal move (0..15, paper order) for each (treasure, scout) cell pair."""
    return value_iteration(L, delta).policy


def lower_bound(L: int = 8, delta: float = 0.0) -> float:
    """LB: the optimal expected number of steps with a perfect channel, scout and treasure uniform
    and distinct."""
    steps = value_iteration(L, delta).steps
    C = steps.shape[0]
    return float(steps.sum() / (C * (C - 1)))


def hamming_confusion(p: float, mapping_move_to_message: np.ndarray) -> np.ndarray:
    """``[16, 16]``: P(the scout decodes move b | the guide sends move a) for Hamming(7,4) with
    syndrome decoding when each of the 7 hard-decided bits flips independently with probability
    ``p`` (BSC(p), or BPSK over AWGN with ``p = Q(1/sigma)``).

    Exact: a sum over the 128 error patterns.
    """
    import torch

    from effcomm.codes import Hamming74, int_to_bits

    if not 0.0 <= p <= 0.5:
        raise ValueError(f"p must be in [0, 0.5], got {p!r}")
    code = Hamming74()
    errors = int_to_bits(torch.arange(128), 7)  # [128, 7]
    weight = errors.sum(-1).numpy()
    prob = p**weight * (1.0 - p) ** (7 - weight)  # [128]
    received = code.codebook[:, None, :] ^ errors[None]  # [16 msgs, 128, 7]
    decoded = code.decode_hard(received).numpy()  # [16, 128]
    msg_conf = np.zeros((16, 16))
    for m in range(16):
        np.add.at(msg_conf[m], decoded[m], prob)
    m2m = np.asarray(mapping_move_to_message)
    return msg_conf[np.ix_(m2m, m2m)]  # rows: sent move, columns: decoded move


def channel_aware_optimal_policy(
    L: int, delta: float, confusion: np.ndarray, tol: float = 1e-9, max_iter: int = 100_000
) -> GridSolution:
    """The strongest "optimal actions with Hamming code": among the moves that are optimal for
    the noiseless MDP, the one whose coded transmission costs the fewest expected steps when the
    scout executes move b with probability ``confusion[a, b]``.

    Shortest-path moves are often tied (e.g. (1, 0) then (2, 0), or the reverse); this breaks the
    ties for the channel instead of by index, so the baseline is not weakened by an arbitrary
    choice. Returns the policy and its exact expected steps over the noisy channel.
    """
    L, delta = check_int("L", L, 2), check_probability("delta", delta, 0, 1)
    base = value_iteration(L, delta)
    C = L * L
    move_next = next_cell_table(L, _MOVES)
    noise_next = next_cell_table(L, _NOISE)
    q0 = 1.0 + _expected_next(base.steps, move_next, noise_next, delta)  # [C, C, 16]
    allowed = q0 <= q0.min(-1, keepdims=True) + 1e-9  # the noiseless-optimal moves
    goal = np.eye(C, dtype=bool)
    conf = np.asarray(confusion, dtype=np.float64)

    def q_of(W: np.ndarray) -> np.ndarray:
        executed = _expected_next(W, move_next, noise_next, delta)  # [C, C, 16] per executed move
        q = 1.0 + executed @ conf.T  # q[..., a] = 1 + sum_b conf[a, b] executed[..., b]
        return np.where(allowed, q, np.inf)

    W = _fixed_point(q_of, base.steps.copy(), goal, tol, max_iter, "channel-aware value iteration")
    q = q_of(W)
    policy = np.where(goal, 0, np.argmax(q <= q.min(-1, keepdims=True) + 1e-9, axis=-1))
    return GridSolution(L, delta, W, policy)


def hamming_word_confusion(p: float, mapping_move_to_message: np.ndarray) -> np.ndarray:
    """``[128, 16]``: P(the scout decodes move b | the guide sends 7-bit word w) for a scout that
    syndrome-decodes Hamming(7,4) and maps the message to a move, when each bit flips
    independently with probability ``p``. Words are indexed by their little-endian bits, as
    :func:`effcomm.codes.int_to_bits`; the 16 codewords are among them.
    """
    import torch

    from effcomm.codes import Hamming74, int_to_bits

    if not 0.0 <= p <= 0.5:
        raise ValueError(f"p must be in [0, 0.5], got {p!r}")
    words = int_to_bits(torch.arange(128), 7)  # [128, 7]
    flips = (words[:, None, :] != words[None, :, :]).sum(-1).numpy()  # [sent, received]
    channel = p**flips * (1.0 - p) ** (7 - flips)  # [128, 128]
    message = Hamming74().decode_hard(words).numpy()  # [128] received word -> message
    move_of_message = np.argsort(np.asarray(mapping_move_to_message))  # [16]
    return channel @ np.eye(16)[move_of_message[message]]


def word_optimal_policy(
    L: int, delta: float, confusion: np.ndarray, tol: float = 1e-9, max_iter: int = 100_000
) -> GridSolution:
    """The best a guide can do for a fixed scout: any channel input word in every state.

    ``confusion[w, b]`` is P(the scout executes move b | the guide sends word w), ``[W, 16]``
    (e.g. :func:`hamming_word_confusion`: the 128 words of 7 bits against a Hamming-decoding
    scout). Value iteration of the MDP whose actions are the words. Unlike
    :func:`channel_aware_optimal_policy`, every word is allowed in every state, including the
    non-codewords and the moves that are not shortest-path moves, so this is a lower bound on any
    joint design that keeps that scout. ``policy`` holds word indices.
    """
    L, delta = check_int("L", L, 2), check_probability("delta", delta, 0, 1)
    conf = np.asarray(confusion, dtype=np.float64)
    if conf.ndim != 2 or conf.shape[1] != 16 or not np.allclose(conf.sum(-1), 1.0):
        raise ValueError(f"confusion must be [W, 16] with rows summing to 1, got {conf.shape}")
    C = L * L
    move_next = next_cell_table(L, _MOVES)
    noise_next = next_cell_table(L, _NOISE)
    goal = np.eye(C, dtype=bool)

    def q_of(W: np.ndarray) -> np.ndarray:
        return 1.0 + _expected_next(W, move_next, noise_next, delta) @ conf.T  # [C, C, W]

    # From the noiseless values, a lower bound: the iteration rises to the fixed point.
    W = _fixed_point(q_of, value_iteration(L, delta).steps.copy(), goal, tol, max_iter,
                     "word-level value iteration")  # fmt: skip
    q = q_of(W)
    policy = np.where(goal, 0, q.argmin(-1))
    return GridSolution(L, delta, W, policy)
