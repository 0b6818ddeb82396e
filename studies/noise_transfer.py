"""Does a code designed at a higher noise level serve a lower one better? (exact model, BSC)

At p_e = 0.1 the learned teams lose in the code itself (studies/README.md, "From a learned team
to a better one": exact alternation from the learned fast-scout teams ends 3.6-5.3% above
HAMMING (HC) there, level with it at p_e = 0.2). One reading: at low noise the team reward
barely penalises words that lie close together, so the code the pair settles on has a poor
distance profile, while at higher noise it has to spread its words. This script asks it on the
exact model of :mod:`effcomm.baselines.joint_opt` (8x8 grid, delta = 0, M = 7), without
sampling or networks, for the route the learned recipes take (coordinate best responses, no
joint moves):

    direct     alternating exact best responses (guide, then scout, until neither changes) at
               ``--p-lo`` from a random balanced decoder
    via p_hi   the same alternation at ``--p-hi`` from the same decoder, then at ``--p-lo`` from
               the decoder it ends with (``guide BR``: the guide's best response at ``--p-lo``
               to that decoder alone, before the alternation there)

    OMP_NUM_THREADS=1 .venv/bin/python studies/noise_transfer.py --p-hi 0.15,0.2,0.3 --seeds 0-29

OPT (HC) and the Hamming decoder's alternation at ``--p-lo`` are printed as references.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from effcomm.baselines.joint_opt import hamming_decoder, joint_descent, random_decoder


def alternate(decoder: np.ndarray, p_e: float) -> tuple[float, np.ndarray, float]:
    """``(guide BR's exact mean steps, the final decoder [2^M], the alternation's end)``."""
    sol = joint_descent(decoder, p_e, joint_moves=False)
    return sol.history[0], sol.decoder, sol.mean_steps


def _seeds(text: str) -> list[int]:
    if "-" in text:
        a, b = text.split("-")
        return list(range(int(a), int(b) + 1))
    return [int(s) for s in text.split(",")]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--p-lo", type=float, default=0.1, help="the evaluated crossover probability")
    ap.add_argument("--p-hi", default="0.2,0.3", help="comma-separated design crossover probs")
    ap.add_argument("--seeds", default="0-9", help="random decoders: 0-9 or 0,3,5")
    args = ap.parse_args()
    p_lo, p_his = args.p_lo, [float(p) for p in args.p_hi.split(",")]
    ham = alternate(hamming_decoder(), p_lo)
    print(f"p_lo = {p_lo}: Hamming decoder, guide BR (OPT (HC)) {ham[0]:.4f}, "
          f"alternation {ham[2]:.4f}")  # fmt: skip
    head = " | ".join(f"via {p}: guide BR / end" for p in p_his)
    print(f"| seed | direct: guide BR / end | {head} | seconds |")
    print("|---:|---|" + "---|" * len(p_his) + "---:|")
    ends: dict[str, list[float]] = {"direct": [], **{str(p): [] for p in p_his}}
    for seed in _seeds(args.seeds):
        t0 = time.perf_counter()
        start = random_decoder(seed)
        br, _, end = alternate(start, p_lo)
        ends["direct"].append(end)
        cells = [f"{br:.4f} / {end:.4f}"]
        for p in p_his:
            _, d_hi, _ = alternate(start, p)
            br_t, _, end_t = alternate(d_hi, p_lo)
            ends[str(p)].append(end_t)
            cells.append(f"{br_t:.4f} / {end_t:.4f}")
        print(f"| {seed} | " + " | ".join(cells) + f" | {time.perf_counter() - t0:.0f} |",
              flush=True)  # fmt: skip
    for name, v in ends.items():
        a = np.asarray(v)
        half = 1.96 * a.std(ddof=1) / np.sqrt(len(a)) if len(a) > 1 else float("nan")
        print(f"{name}: mean end {a.mean():.4f} ± {half:.4f} (n = {len(a)}), best {a.min():.4f}")
    if len(p_his) and len(ends["direct"]) > 1:
        for p in p_his:
            d = np.asarray(ends[str(p)]) - np.asarray(ends["direct"])
            half = 1.96 * d.std(ddof=1) / np.sqrt(len(d))
            print(f"via {p} - direct (paired): {d.mean():+.4f} ± {half:.4f}")


if __name__ == "__main__":
    main()
