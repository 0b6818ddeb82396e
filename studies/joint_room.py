"""How much room a joint design has over OPT when the scout decodes Hamming(7,4): exact values
over a BSC (value iteration, L = 8, delta = 0, no Monte Carlo).

Per p_e it prints the expected steps of
    OPT (HC), OPT (RC)   the noiseless-optimal moves sent as Hamming codewords, ties broken for
                         the channel (the figures' columns)
    WORD (HC), WORD (RC) the best guide for a scout that syndrome-decodes and maps messages to
                         moves by HC / RC: any of the 128 words in every state
    WORD (SEARCHED)      the same after a local search over the move-to-message mapping
                         (pairwise swaps from HC until none helps, or --search-seconds)

    .venv/bin/python studies/joint_room.py
"""

from __future__ import annotations

import argparse
import itertools
import time

import numpy as np

from effcomm.baselines.grid_optimal import (
    channel_aware_optimal_policy,
    hamming_confusion,
    hamming_word_confusion,
    word_optimal_policy,
)
from effcomm.codes import hc_mapping, rc_mapping

L = 8


def mean_steps(steps: np.ndarray) -> float:
    """Mean over the start distribution (scout and treasure uniform and distinct)."""
    C = steps.shape[0]
    return float(steps.sum() / (C * (C - 1)))


def word_value(p: float, m2m: np.ndarray) -> float:
    return mean_steps(word_optimal_policy(L, 0.0, hamming_word_confusion(p, m2m)).steps)


def searched(p: float, m2m: np.ndarray, seconds: float) -> tuple[float, int]:
    """Best value of pairwise-swap local search from ``m2m``, and the swaps taken."""
    best, m2m, swaps, start = word_value(p, m2m), m2m.copy(), 0, time.perf_counter()
    improved = True
    while improved and time.perf_counter() - start < seconds:
        improved = False
        for i, j in itertools.combinations(range(16), 2):
            trial = m2m.copy()
            trial[[i, j]] = trial[[j, i]]
            v = word_value(p, trial)
            if v < best - 1e-9:
                best, m2m, swaps, improved = v, trial, swaps + 1, True
    return best, swaps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--p-e", default="0.05,0.1,0.15,0.2,0.3", help="comma-separated p_e")
    ap.add_argument("--search-seconds", type=float, default=120.0)
    args = ap.parse_args()
    hc = hc_mapping().move_to_message.numpy()
    rc = rc_mapping(0).move_to_message.numpy()
    print("| p_e | OPT (HC) | OPT (RC) | WORD (HC) | WORD (RC) | WORD (SEARCHED) | vs OPT (HC) |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for p in (float(x) for x in args.p_e.split(",")):
        opt = [
            mean_steps(channel_aware_optimal_policy(L, 0.0, hamming_confusion(p, m)).steps)
            for m in (hc, rc)
        ]
        word = [word_value(p, m) for m in (hc, rc)]
        best, swaps = searched(p, hc, args.search_seconds)
        print(
            f"| {p:g} | {opt[0]:.3f} | {opt[1]:.3f} | {word[0]:.3f} | {word[1]:.3f} "
            f"| {best:.3f} ({swaps} swaps) | {100 * (best / opt[0] - 1):+.1f}% |",
            flush=True,
        )


if __name__ == "__main__":
    main()
