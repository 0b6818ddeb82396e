"""How much room a joint design has over OPT when the scout decodes Hamming(7,4), and with a free
decoder: exact values over a BSC (value iteration, L = 8, no Monte Carlo).

Per p_e it prints the expected steps of
    OPT (HC), OPT (RC)   the noiseless-optimal moves sent as Hamming codewords, ties broken for
                         the channel (the figures' columns)
    WORD (HC), WORD (RC) the best guide for a scout that syndrome-decodes and maps messages to
                         moves by HC / RC: any of the 128 words in every state
    WORD (SEARCHED)      the same after a local search over the move-to-message mapping
                         (pairwise swaps from HC until none helps, or --search-seconds; with
                         --relabel-search, joint_opt's exact relabelling search instead: no
                         time cap, faster)
    JOINT OPT            guide and scout designed together, the scout's decoder any map from
                         the 128 received words to the 16 moves: the best of
                         effcomm.baselines.joint_opt's descent from OPT (HC), from the
                         WORD (SEARCHED) mapping and from --n-random random balanced decoders;
                         the start it came from in brackets

Then one line per p_e with every start's final value and the seconds it took.

    .venv/bin/python studies/joint_room.py [--delta 0,0.05]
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
from effcomm.baselines.joint_opt import hamming_decoder, joint_descent, joint_optimum, opt_hc_words
from effcomm.codes import hc_mapping, rc_mapping

L = 8


def mean_steps(steps: np.ndarray) -> float:
    """Mean over the start distribution (scout and treasure uniform and distinct)."""
    C = steps.shape[0]
    return float(steps.sum() / (C * (C - 1)))


def word_value(p: float, m2m: np.ndarray, delta: float = 0.0) -> float:
    return mean_steps(word_optimal_policy(L, delta, hamming_word_confusion(p, m2m)).steps)


def searched(
    p: float, m2m: np.ndarray, seconds: float, delta: float = 0.0
) -> tuple[float, int, np.ndarray]:
    """Best value of pairwise-swap local search from ``m2m``, the swaps taken, the mapping."""
    best, m2m, swaps, start = word_value(p, m2m, delta), m2m.copy(), 0, time.perf_counter()
    improved = True
    while improved and time.perf_counter() - start < seconds:
        improved = False
        for i, j in itertools.combinations(range(16), 2):
            trial = m2m.copy()
            trial[[i, j]] = trial[[j, i]]
            v = word_value(p, trial, delta)
            if v < best - 1e-9:
                best, m2m, swaps, improved = v, trial, swaps + 1, True
    return best, swaps, m2m


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--p-e", default="0.05,0.1,0.15,0.2,0.3", help="comma-separated p_e")
    ap.add_argument("--delta", default="0", help="comma-separated transition-noise delta")
    ap.add_argument(
        "--search-seconds", type=float, default=120.0,
        help="wall-time cap of the WORD (SEARCHED) swap search; 0 skips it (and its JOINT start)",
    )  # fmt: skip
    ap.add_argument("--n-random", type=int, default=2, help="random decoders JOINT OPT starts from")
    ap.add_argument("--max-rounds", type=int, default=200, help="JOINT OPT rounds per start")
    ap.add_argument(
        "--no-hc-start", action="store_true", help="JOINT OPT without the OPT (HC) start"
    )
    ap.add_argument(
        "--relabel-search", action="store_true",
        help="WORD (SEARCHED) by joint_descent's exact relabelling search (no time cap, faster)",
    )  # fmt: skip
    args = ap.parse_args()
    hc = hc_mapping().move_to_message.numpy()
    rc = rc_mapping(0).move_to_message.numpy()
    lines = []
    print(
        "| delta | p_e | OPT (HC) | OPT (RC) | WORD (HC) | WORD (RC) | WORD (SEARCHED) "
        "| JOINT OPT (start) | WORD (SEARCHED) vs OPT (HC) | JOINT OPT vs OPT (HC) |"
    )
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for delta in (float(x) for x in args.delta.split(",")):
        for p in (float(x) for x in args.p_e.split(",")):
            opt = [
                mean_steps(channel_aware_optimal_policy(L, delta, hamming_confusion(p, m)).steps)
                for m in (hc, rc)
            ]
            word = [word_value(p, m, delta) for m in (hc, rc)]
            if args.relabel_search:
                sol = joint_descent(
                    hamming_decoder(), p, delta, L, opt_hc_words(p, delta, L), "relabel",
                    top_k=0, scout_steps=False,
                )  # fmt: skip
                best, swaps = sol.mean_steps, sol.rounds - 1
                cell, extra = f"{best:.3f} ({swaps} swaps)", {"WORD (SEARCHED)": sol.decoder}
                gain = f"{100 * (best / opt[0] - 1):+.1f}%"
            elif args.search_seconds > 0:
                best, swaps, m2m = searched(p, hc, args.search_seconds, delta)
                cell, extra = (
                    f"{best:.3f} ({swaps} swaps)",
                    {"WORD (SEARCHED)": hamming_decoder(m2m)},
                )
                gain = f"{100 * (best / opt[0] - 1):+.1f}%"
            else:
                cell, extra, gain = "not run", {}, ""
            t0 = time.perf_counter()
            joint = joint_optimum(
                p, delta, L, n_random=args.n_random, extra_starts=extra,
                max_rounds=args.max_rounds, hc_start=not args.no_hc_start,
            )  # fmt: skip
            seconds = time.perf_counter() - t0
            j = joint.best.mean_steps
            print(
                f"| {delta:g} | {p:g} | {opt[0]:.3f} | {opt[1]:.3f} | {word[0]:.3f} "
                f"| {word[1]:.3f} | {cell} | {j:.3f} ({joint.best.start}) "
                f"| {gain} | {100 * (j / opt[0] - 1):+.1f}% |",
                flush=True,
            )
            finals = ", ".join(
                f"{r.start} {r.mean_steps:.4f} ({r.rounds} rounds, {r.changes} words)"
                for r in joint.runs
            )
            lines.append(f"delta {delta:g}, p_e {p:g}: {finals}; {seconds:.0f} s")
    print()
    print("\n".join(lines))


if __name__ == "__main__":
    main()
