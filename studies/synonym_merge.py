"""Are the learned code's synonyms what holds a BSC team above Hamming(7,4)? Exact values (no
Monte Carlo) of a trained BINARY team, of the same team with its synonyms merged, and of
exact alternation (the guide's best response and the scout's improvement in turn) from each.

A learned guide sends 40-55 of the 128 words for the 16 moves, so most moves have several
words ("synonyms"), and in every archived alternating team two words of different moves are
one bit apart (docs/results.md, bursty noise). *Merged*: every word the guide sends is replaced
by the most-sent word of the same meaning (the move the scout reads it as without noise), so
each move has one word; the scout is kept. If alternation from the merged team ends below
alternation from the learned one, and near OPT (HC), a learning bias towards fewer words per
move is worth trying; if not, the synonyms are not the limit.

    B=archive/bsc_grid_world_default/runs/bsc_grid_world/binary_ctde_fast_scout_alternating
    OMP_NUM_THREADS=1 .venv/bin/python studies/synonym_merge.py $B/default-s{0,1,2}/row{1,2,3}

Printed per team: p_e, words sent, the smallest Hamming distance between two sent words of
different moves (before / after merging), and the exact mean steps of: the learned team, its
alternation, the merged team, its alternation (moves its decoder ends with), and OPT (HC).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from effcomm.baselines.joint_opt import (
    _Model,
    evaluate_joint,
    hamming_decoder,
    joint_descent,
    opt_hc_words,
)
from joint_gap import tables


def merge_synonyms(policy: np.ndarray, decoder: np.ndarray) -> np.ndarray:
    """``policy`` ``[C, C]`` with each word replaced by the most-sent word of its meaning
    ``decoder[word]``."""
    words, counts = np.unique(policy, return_counts=True)
    rep: dict[int, int] = {}
    for w, _n in sorted(zip(words, counts, strict=True), key=lambda t: -t[1]):
        rep.setdefault(int(decoder[w]), int(w))
    table = np.array([rep.get(int(decoder[w]), w) for w in range(len(decoder))])
    return table[policy]


def min_distance(policy: np.ndarray, decoder: np.ndarray) -> int:
    """The smallest Hamming distance between two words of ``policy`` of different meanings."""
    words = np.unique(policy)
    best = 99
    for i, a in enumerate(words):
        for b in words[i + 1 :]:
            if decoder[a] != decoder[b]:
                best = min(best, bin(int(a) ^ int(b)).count("1"))
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path)
    args = ap.parse_args()
    print("| run | p_e | words | min distance (merged) | learned | its alternation | merged | "
          "its alternation (moves) | OPT (HC) |")  # fmt: skip
    print("|---|---:|---:|---|---:|---:|---:|---:|---:|")
    for run in args.runs:
        t0 = time.perf_counter()
        policy, decoder, p_e, _ = tables(run)
        model = _Model(p_e, 0.0, 8, 7)
        merged = merge_synonyms(policy, decoder)
        learned = model.mean(evaluate_joint(policy, decoder, p_e))
        alt = joint_descent(decoder, p_e, policy=policy, joint_moves=False).mean_steps
        merged_v = model.mean(evaluate_joint(merged, decoder, p_e))
        sol = joint_descent(decoder, p_e, policy=merged, joint_moves=False)
        opt = model.mean(evaluate_joint(opt_hc_words(p_e), hamming_decoder(), p_e))
        name = "/".join(run.parts[-2:])
        print(f"| {name} | {p_e:g} | {len(np.unique(policy))} | {min_distance(policy, decoder)} "
              f"({min_distance(merged, decoder)}) | {learned:.3f} | {alt:.3f} | {merged_v:.3f} | "
              f"{sol.mean_steps:.3f} ({len(np.unique(sol.decoder))}) | {opt:.3f} |"
              f" ({time.perf_counter() - t0:.0f} s)", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
