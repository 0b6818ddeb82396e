"""JOINT OPT: a model-based reference for the joint design of guide and scout over a BSC.

The team is a guide policy ``policy: [C, C]`` (the word ``w`` in ``0 .. 2^M - 1`` it sends in
each (treasure, scout) state, cells indexed ``x * L + y`` as in :mod:`grid_optimal`) and a scout
decoder ``decoder: [2^M]`` (the move 0..15 it takes on each received word ``y``; any map, as
asymmetric as it likes, not a channel decoder followed by a mapping). Words are integers whose
little-endian bits are the BPSK channel inputs (:func:`effcomm.codes.int_to_bits`); over a
BSC(p_e) ``P(y | w) = p_e^d (1 - p_e)^(M - d)`` with ``d`` the Hamming distance of ``y`` and ``w``.
The dynamics, the cost (one per step until the scout is on the treasure) and the reported
quantity (the expected number of steps from scout and treasure uniform and distinct) are those of
:func:`effcomm.baselines.grid_optimal.lower_bound`: an undiscounted stochastic shortest path.

The search is alternating best responses (a coordinate descent on the expected steps, monotone):

- **guide**, for a fixed decoder: exact. The scout executes move ``m`` w.p.
  ``conf[w, m] = sum_y P(y | w) [decoder[y] = m]``, and the guide's problem is the MDP whose
  actions are the words: policy iteration with exact policy evaluation from the current guide
  (from value iteration's, :func:`grid_optimal.word_optimal_policy`, when there is no proper
  one) until no word changes, so the result is the exact optimum, not one within a tolerance.
- **scout**, for a fixed guide: local. With the exact values ``V`` of the pair and the
  undiscounted occupancy ``d(s)`` (the expected number of visits to non-goal state ``s`` from the
  start distribution, whose sum is the objective), the first-order cost of answering word ``y``
  with move ``m`` is ``score[y, m] = sum_s d(s) P(y | policy(s)) Q(s, m)``, ``Q(s, m) = 1 +
  E[V(s') | s, m]`` (the performance-difference lemma with the old occupancy). The decoder moves
  to ``argmin_m score[y, m]``: all such changes at once, else one word at a time in the order of
  the predicted gain, and a change is kept only if the exact evaluation of the new pair has fewer
  expected steps. It stops when no predicted improvement survives the exact check.

- **joint move**, when the scout's improvement stalls: a decoder change valued after the guide's
  exact response (policy iteration from the current guide): the 120 relabellings that swap the
  words of two moves, then the ``top_k`` single-word changes with the best first-order score;
  the first that lowers the expected steps is kept.

They alternate until neither the scout nor a joint move changes anything (the guide is then a
best response to the decoder). :func:`joint_optimum` runs this from OPT (HC) (the
noiseless-optimal moves sent as Hamming codewords under the HC mapping, a scout that
syndrome-decodes and maps by HC; its first guide response is WORD (HC)), from any extra start
decoders and from seeded random balanced decoders, and returns the best. It is a local optimum
of the joint problem, so an upper bound on the joint optimum's expected steps (and, being exact,
a target a learned joint team can be held to), not a proof of optimality.

Exact evaluation solves, per treasure cell, the ``C x C`` linear system ``(I - P) V = 1`` of the
pair's Markov chain (``C = L^2``); a pair from which some state never reaches the treasure is
improper and has infinite expected steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from effcomm.baselines.grid_optimal import (
    _MOVES,
    _NOISE,
    channel_aware_optimal_policy,
    hamming_confusion,
    next_cell_table,
    word_optimal_policy,
)
from effcomm.checks import check_int, check_probability, check_seed

__all__ = [
    "JointOptimum",
    "JointSolution",
    "bsc_word_channel",
    "evaluate_joint",
    "hamming_decoder",
    "joint_descent",
    "joint_optimum",
    "opt_hc_words",
    "random_decoder",
]

#: the largest grid side: evaluation holds ``[L^2, L^2, L^2]`` float64 transition blocks and
#: solves ``L^2`` dense systems of size ``L^2`` (about L^8 flops) per evaluation.
L_MAX = 12
#: channel uses: 2^M words; at least 4 so that a balanced decoder reaches all 16 moves.
M_MIN, M_MAX = 4, 10
#: a change must lower the mean expected steps by more than this to be kept.
_IMPROVE_TOL = 1e-10


@dataclass(frozen=True)
class JointSolution:
    """A (guide, scout) pair and its exact expected steps.

    Attributes:
        L, delta, p_e, M: the problem.
        policy: ``[C, C]`` int, the word the guide sends in each (treasure, scout) state;
            ``policy[g, g]`` is 0 and unused.
        decoder: ``[2^M]`` int, the scout's move (0..15) for each received word.
        steps: ``[C, C]`` float, the exact expected steps to the treasure (0 on the diagonal).
        mean_steps: the mean of ``steps`` over scout and treasure uniform and distinct.
        start: the name of the start the search came from.
        rounds: guide responses computed (each followed by one scout improvement).
        changes: decoder words changed by the scout's improvements, all rounds together.
        history: ``mean_steps`` after the start and after each guide and scout step.
    """

    L: int
    delta: float
    p_e: float
    M: int
    policy: np.ndarray
    decoder: np.ndarray
    steps: np.ndarray
    mean_steps: float
    start: str
    rounds: int = 0
    changes: int = 0
    history: tuple[float, ...] = ()


@dataclass(frozen=True)
class JointOptimum:
    """The result of :func:`joint_optimum`.

    Attributes:
        best: the solution with the fewest expected steps over all starts.
        starts: ``start name -> final mean steps``, in the order run.
        initial: ``start name -> mean steps of the start pair`` (``inf`` where a random decoder
            has no guide yet; OPT (HC)'s exact value for ``"OPT (HC)"``).
        first_response: ``start name -> mean steps after the first guide response`` (WORD (HC)
            for ``"OPT (HC)"``).
        runs: every start's :class:`JointSolution`, in the order run.
    """

    best: JointSolution
    starts: dict[str, float] = field(default_factory=dict)
    initial: dict[str, float] = field(default_factory=dict)
    first_response: dict[str, float] = field(default_factory=dict)
    runs: tuple[JointSolution, ...] = ()


def _check_problem(p_e: float, delta: float, L: int, M: int) -> tuple[float, float, int, int]:
    p_e = check_probability("p_e", p_e, 0.0, 0.5)
    delta = check_probability("delta", delta, 0.0, 1.0)
    if delta == 1.0:
        raise ValueError("delta must be in [0, 1) so that the scout's moves matter, got 1.0")
    L = check_int("L", L, 2, L_MAX)
    M = check_int("M", M, M_MIN, M_MAX)
    return p_e, delta, L, M


def bsc_word_channel(p_e: float, M: int = 7) -> np.ndarray:
    """``[2^M, 2^M]``: ``P(y | w)`` over a BSC(p_e) for sent word ``w`` (rows) and received word
    ``y`` (columns), ``p_e^d (1 - p_e)^(M - d)`` with ``d`` their Hamming distance."""
    p_e = check_probability("p_e", p_e, 0.0, 0.5)
    M = check_int("M", M, 1, M_MAX)
    words = np.arange(2**M)
    bits = (words[:, None] >> np.arange(M)) & 1  # [W, M]
    flips = (bits[:, None, :] != bits[None, :, :]).sum(-1)  # [W sent, W received]
    return p_e**flips * (1.0 - p_e) ** (M - flips)


def hamming_decoder(move_to_message: np.ndarray | None = None) -> np.ndarray:
    """``[128]``: the move of a scout that syndrome-decodes Hamming(7,4) and maps the message to a
    move by ``move_to_message`` (``[16]``, default the HC mapping), for each received 7-bit word."""
    import torch

    from effcomm.codes import Hamming74, hc_mapping, int_to_bits

    m2m = hc_mapping().move_to_message.numpy() if move_to_message is None else move_to_message
    m2m = np.asarray(m2m, dtype=np.int64)
    if sorted(m2m.tolist()) != list(range(16)):
        raise ValueError(f"move_to_message must be a permutation of 0..15, got {m2m.tolist()}")
    message = Hamming74().decode_hard(int_to_bits(torch.arange(128), 7)).numpy()  # [128]
    return np.argsort(m2m)[message]


def opt_hc_words(p_e: float, delta: float = 0.0, L: int = 8) -> np.ndarray:
    """``[C, C]``: OPT (HC)'s guide as words: the noiseless-optimal move with ties broken for the
    channel (:func:`grid_optimal.channel_aware_optimal_policy`), sent as the Hamming(7,4)
    codeword of its HC message, as a 7-bit word index."""

    from effcomm.codes import Hamming74, bits_to_int, hc_mapping

    m2m = hc_mapping().move_to_message.numpy()
    moves = channel_aware_optimal_policy(L, delta, hamming_confusion(p_e, m2m)).policy
    codeword = bits_to_int(Hamming74().codebook).numpy()  # [16] message -> word
    return codeword[m2m[moves]]


def random_decoder(seed: int, M: int = 7) -> np.ndarray:
    """``[2^M]``: a seeded random balanced decoder: a uniform permutation of the words onto the 16
    moves, each move taking ``2^M / 16`` words (NumPy's ``default_rng(seed)``)."""
    seed = check_seed("seed", seed)
    M = check_int("M", M, M_MIN, M_MAX)
    return np.random.default_rng(seed).permutation(np.repeat(np.arange(16), 2**M // 16))


class _Model:
    """The tables of one problem: the move-and-noise kernel, the channel, the start weights."""

    def __init__(self, p_e: float, delta: float, L: int, M: int) -> None:
        self.p_e, self.delta, self.L, self.M = p_e, delta, L, M
        C = self.C = L * L
        self.W = 2**M
        move_next = next_cell_table(L, _MOVES)  # [C, 16]
        noise_next = next_cell_table(L, _NOISE)  # [C, 8]
        T = np.zeros((C, 16, C))  # [cell, move, next cell]
        cells, moves = np.meshgrid(np.arange(C), np.arange(16), indexing="ij")
        np.add.at(T, (cells, moves, move_next), 1.0 - delta)
        if delta > 0.0:
            for k in range(noise_next.shape[1]):
                np.add.at(T, (cells, moves, noise_next[move_next, k]), delta / 8.0)
        self.T = T
        self.channel = bsc_word_channel(p_e, M)  # [W, W]
        self.goal = np.eye(C, dtype=bool)
        self.start = np.where(self.goal, 0.0, 1.0 / (C * (C - 1)))  # [C, C]
        self.cost = np.where(self.goal, 0.0, 1.0)  # [C, C]: one per step off the goal
        self._proper_cache: dict[tuple, bool] = {}

    def confusion(self, decoder: np.ndarray) -> np.ndarray:
        """``[W, 16]``: P(the scout executes move m | the guide sends word w)."""
        return self.channel @ np.eye(16)[decoder]

    def chain(self, policy: np.ndarray, decoder: np.ndarray) -> np.ndarray:
        """``[C, C, C]``: the pair's transition matrix, block ``[g]`` over (scout, next scout)."""
        probs = self.confusion(decoder)[policy]  # [g, s, 16]
        return np.matmul(probs.transpose(1, 0, 2), self.T).transpose(1, 0, 2)  # [g, s, t]

    def values(self, policy: np.ndarray, decoder: np.ndarray) -> np.ndarray | None:
        """``[C, C]``: the pair's exact expected steps, or ``None`` if it is improper."""
        P = self.chain(policy, decoder)
        if not self._proper(P, decoder):
            return None
        return np.linalg.solve(self._system(P), self.cost[..., None])[..., 0]  # [g, s]

    def occupancy(self, policy: np.ndarray, decoder: np.ndarray) -> np.ndarray:
        """``[C, C]``: expected visits to each state from the start distribution (a proper
        pair): ``d^T (I - P) = start^T`` per treasure."""
        A = self._system(self.chain(policy, decoder))
        return np.linalg.solve(A.transpose(0, 2, 1), self.start[..., None])[..., 0]

    def _system(self, P: np.ndarray) -> np.ndarray:
        """``I - P`` with the goal absorbing: ``[C, C, C]``, modified from ``P`` in place."""
        idx = np.arange(self.C)
        P[idx, :, idx] = 0.0  # entering the goal ends the episode
        P[idx, idx, :] = 0.0  # the goal row: V(g, g) = 0
        P *= -1.0
        P += np.eye(self.C)[None]
        return P

    def _proper(self, P: np.ndarray, decoder: np.ndarray) -> bool:
        """Every state reaches the goal in the support graph of ``P``. For ``p_e > 0`` every
        word is received with positive probability, so this depends on the decoder's set of
        moves only, and is cached by it."""
        key = tuple(np.unique(decoder)) if self.p_e > 0.0 else None
        if key is not None and key in self._proper_cache:
            return self._proper_cache[key]
        support, reach = P > 0.0, self.goal.copy()
        for _ in range(self.C):
            new = reach | (support & reach[:, None, :]).any(-1)
            if (new == reach).all():
                break
            reach = new
        ok = bool(reach.all())
        if key is not None:
            self._proper_cache[key] = ok
        return ok

    def mean(self, V: np.ndarray) -> float:
        return float((self.start * V).sum())

    def move_values(self, V: np.ndarray) -> np.ndarray:
        """``[C, C, 16]``: ``E[V(g, s') | s, m]`` for each (treasure, scout, move)."""
        return np.tensordot(V, self.T, axes=([1], [2]))  # [g, s, m]

    def guide_response(self, decoder: np.ndarray, policy: np.ndarray | None):
        """The guide's exact best response to ``decoder`` and its values ``[C, C]``: policy
        iteration with exact evaluation from ``policy`` (ties keep the current word), from
        value iteration's policy when there is none or it is improper with ``decoder``."""
        conf = self.confusion(decoder)  # [W, 16]
        V = None if policy is None else self.values(policy, decoder)
        if V is None:
            policy = word_optimal_policy(self.L, self.delta, conf).policy
            V = self.values(policy, decoder)
            if V is None:  # cannot happen: value iteration's policy is proper
                raise RuntimeError("the guide's best response is improper")
        for _ in range(1000):
            q = 1.0 + self.move_values(V) @ conf.T  # [C, C, W]
            cur = np.take_along_axis(q, policy[..., None], -1)[..., 0]
            better = (q.min(-1) < cur - 1e-12) & ~self.goal
            if not better.any():
                return np.where(self.goal, 0, policy), V
            policy = np.where(better, q.argmin(-1), policy)
            V = self.values(policy, decoder)  # an improvement of a proper policy is proper
        raise RuntimeError("policy iteration of the guide did not converge in 1000 steps")

    def scores(self, policy: np.ndarray, decoder: np.ndarray, V: np.ndarray) -> np.ndarray:
        """``[W, 16]``: the first-order cost ``score[y, m]`` of answering word ``y`` with move
        ``m`` (module docstring)."""
        Q = 1.0 + self.move_values(V)  # [C, C, 16]
        weight = self.occupancy(policy, decoder)[..., None] * self.channel[policy]  # [C, C, W]
        return weight.reshape(-1, self.W).T @ Q.reshape(-1, 16)  # [W, 16]

    def scout_improvement(self, policy: np.ndarray, decoder: np.ndarray, V: np.ndarray):
        """Coordinate descent on the decoder for a fixed guide (module docstring); returns the
        new decoder, its values and the number of words changed."""
        decoder, changes, J = decoder.copy(), 0, self.mean(V)
        words = np.arange(self.W)
        while True:
            score = self.scores(policy, decoder, V)
            best = score.argmin(-1)
            gain = score[words, decoder] - score[words, best]  # [W], > 0: predicted better
            order = [int(y) for y in np.argsort(-gain, kind="stable") if gain[y] > 1e-15]
            trials = []
            if len(order) > 1:
                trial = decoder.copy()
                trial[order] = best[order]
                trials.append((trial, len(order)))
            for y in order:
                trial = decoder.copy()
                trial[y] = best[y]
                trials.append((trial, 1))
            for trial, n in trials:
                out = self.values(policy, trial)
                if out is not None and self.mean(out) < J - _IMPROVE_TOL:
                    decoder, V, changes, J = trial, out, changes + n, self.mean(out)
                    break
            else:
                return decoder, V, changes

    def joint_move(self, policy: np.ndarray, decoder: np.ndarray, V: np.ndarray, top_k: int):
        """One step of descent on ``min_guide J(guide, decoder)``: the first decoder change that
        lowers the expected steps once the guide has responded exactly (policy iteration from
        ``policy``). Candidates: the 120 relabellings that swap the words of two moves, then the
        ``top_k`` single-word changes with the best first-order score. Returns
        ``(policy, decoder, V, words changed)``, 0 words if none helps."""
        J = self.mean(V)
        candidates = []
        for a in range(16):
            for b in range(a + 1, 16):
                trial = decoder.copy()
                trial[decoder == a], trial[decoder == b] = b, a
                if not np.array_equal(trial, decoder):
                    candidates.append(trial)
        if top_k > 0:
            score = self.scores(policy, decoder, V)
            words = np.arange(self.W)
            loss = score - score[words, decoder][:, None]  # [W, 16], 0 at the current move
            loss[words, decoder] = np.inf
            for flat in np.argsort(loss, axis=None, kind="stable")[:top_k]:
                y, m = divmod(int(flat), 16)
                trial = decoder.copy()
                trial[y] = m
                candidates.append(trial)
        for trial in candidates:
            if self.values(policy, trial) is None:
                continue
            new_policy, new_V = self.guide_response(trial, policy)
            if self.mean(new_V) < J - _IMPROVE_TOL:
                return new_policy, trial, new_V, int((trial != decoder).sum())
        return policy, decoder, V, 0


def _check_decoder(decoder: np.ndarray) -> tuple[np.ndarray, int]:
    """``(decoder as int64 [2^M], M)``, or ``ValueError``."""
    decoder = np.array(decoder, dtype=np.int64)
    W = decoder.shape[0] if decoder.ndim == 1 else 0
    M = W.bit_length() - 1 if W > 0 else 0
    if decoder.ndim != 1 or 2**M != W or not M_MIN <= M <= M_MAX:
        raise ValueError(
            f"decoder must be [2^M] moves with M in [{M_MIN}, {M_MAX}], got shape {decoder.shape}"
        )
    if decoder.min() < 0 or decoder.max() > 15:
        raise ValueError(
            f"decoder must hold moves in [0, 15], got {decoder.min()}..{decoder.max()}"
        )
    return decoder, M


def _check_policy(policy: np.ndarray, L: int, W: int) -> np.ndarray:
    policy = np.array(policy, dtype=np.int64)
    if policy.shape != (L * L, L * L) or policy.min() < 0 or policy.max() >= W:
        raise ValueError(
            f"policy must be [{L * L}, {L * L}] words in [0, {W - 1}], got shape {policy.shape}"
        )
    return policy


def evaluate_joint(
    policy: np.ndarray, decoder: np.ndarray, p_e: float, delta: float = 0.0, L: int = 8
) -> np.ndarray:
    """``[C, C]``: the exact expected steps of the pair (``policy [C, C]`` words, ``decoder
    [2^M]`` moves, ``M`` read from ``decoder``'s length) over a BSC(p_e); ``inf`` everywhere off
    the diagonal if some state never reaches the treasure."""
    decoder, M = _check_decoder(decoder)
    p_e, delta, L, M = _check_problem(p_e, delta, L, M)
    policy = _check_policy(policy, L, 2**M)
    model = _Model(p_e, delta, L, M)
    V = model.values(policy, decoder)
    return np.where(model.goal, 0.0, np.inf) if V is None else V


def joint_descent(
    decoder: np.ndarray,
    p_e: float,
    delta: float = 0.0,
    L: int = 8,
    policy: np.ndarray | None = None,
    start: str = "",
    max_rounds: int = 200,
    joint_moves: bool = True,
    top_k: int = 32,
    scout_steps: bool = True,
) -> JointSolution:
    """Descend from ``decoder`` (``[2^M]`` moves) and, if given, the guide ``policy`` (``[C, C]``
    words; otherwise the first step is the guide's best response to ``decoder``).

    Each round: the guide's exact best response, then the scout's improvement for that guide
    (module docstring). When the scout changes nothing and ``joint_moves`` is on, one joint move
    (:meth:`_Model.joint_move`: a relabelling of two moves or one of the ``top_k`` most promising
    single-word changes, kept if it helps after the guide's exact response) is tried; the search
    ends when that finds nothing too, or after ``max_rounds`` rounds. ``scout_steps=False`` leaves
    out the scout's improvement for a fixed guide; with ``top_k = 0`` too the search is over
    relabellings alone (from :func:`hamming_decoder`: over the move-to-message mapping, the best
    guide for each, as WORD (SEARCHED) in ``studies/joint_room.py``). Every step lowers the exact
    expected steps or leaves them, so the result is never worse than the start (or than the
    guide's best response to the start decoder).
    """
    decoder, M = _check_decoder(decoder)
    p_e, delta, L, M = _check_problem(p_e, delta, L, M)
    max_rounds = check_int("max_rounds", max_rounds, 1)
    top_k = check_int("top_k", top_k, 0)
    model = _Model(p_e, delta, L, M)
    history: list[float] = []
    if policy is not None:
        policy = _check_policy(policy, L, model.W)
        V = model.values(policy, decoder)
        history.append(math.inf if V is None else model.mean(V))
    rounds = changes = 0
    while rounds < max_rounds:
        policy, V = model.guide_response(decoder, policy)
        rounds += 1
        history.append(model.mean(V))
        n = 0
        if scout_steps:
            decoder, V, n = model.scout_improvement(policy, decoder, V)
        if n == 0 and joint_moves:
            policy, decoder, V, n = model.joint_move(policy, decoder, V, top_k)
        if n == 0:
            break
        history.append(model.mean(V))
        changes += n
    V.setflags(write=False)
    return JointSolution(
        L, delta, p_e, M, policy, decoder, V, model.mean(V), start, rounds, changes, tuple(history)
    )


def joint_optimum(
    p_e: float,
    delta: float = 0.0,
    L: int = 8,
    M: int = 7,
    n_random: int = 2,
    seed: int = 0,
    extra_starts: dict[str, np.ndarray] | None = None,
    max_rounds: int = 200,
    joint_moves: bool = True,
    top_k: int = 32,
    hc_start: bool = True,
) -> JointOptimum:
    """JOINT OPT: the best :func:`joint_descent` over the starts.

    Starts, in this order: ``"OPT (HC)"`` (for ``M = 7``: OPT (HC)'s guide, :func:`opt_hc_words`,
    with the HC Hamming-decoding scout, :func:`hamming_decoder`), then ``extra_starts`` (name ->
    decoder ``[2^M]``, the guide being its best response), then ``n_random`` random balanced
    decoders with seeds ``seed .. seed + n_random - 1`` (``"random <seed>"``). Ties between starts
    go to the first run. ``max_rounds``, ``joint_moves`` and ``top_k`` are passed on;
    ``hc_start=False`` leaves out the OPT (HC) start.
    """
    p_e, delta, L, M = _check_problem(p_e, delta, L, M)
    n_random = check_int("n_random", n_random, 0)
    seed = check_seed("seed", seed, max(n_random, 1))
    starts: dict[str, tuple[np.ndarray, np.ndarray | None]] = {}
    if M == 7 and hc_start:
        starts["OPT (HC)"] = (hamming_decoder(), opt_hc_words(p_e, delta, L))
    for name, decoder in (extra_starts or {}).items():
        decoder, M_start = _check_decoder(decoder)
        if M_start != M:
            raise ValueError(f"extra_starts[{name!r}] must be [2^{M}] moves, got [{2**M_start}]")
        starts[name] = (decoder, None)
    for k in range(seed, seed + n_random):
        starts[f"random {k}"] = (random_decoder(k, M), None)
    if not starts:
        raise ValueError(
            "n_random must be >= 1 when there is no OPT (HC) start (M != 7 or hc_start=False) "
            "and no extra_starts"
        )
    runs = [
        joint_descent(decoder, p_e, delta, L, policy, name, max_rounds, joint_moves, top_k)
        for name, (decoder, policy) in starts.items()
    ]
    best = min(runs, key=lambda r: r.mean_steps)
    return JointOptimum(
        best,
        {r.start: r.mean_steps for r in runs},
        {r.start: r.history[0] if starts[r.start][1] is not None else math.inf for r in runs},
        {r.start: r.history[1] if starts[r.start][1] is not None else r.history[0] for r in runs},
        tuple(runs),
    )
