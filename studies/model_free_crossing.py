"""How close does a model-free code get to the best known (7,4) code at BLER 1e-2 over AWGN?

Issue 22 asks for a model-free column within 0.05 dB of the known-channel reference
(``BEST FOUND CODE (ML)``, which crosses BLER 1e-2 at 4.704 dB [4.698, 4.709] in
studies/best_code_search.py) with a 95% interval from at least 10^7 blocks near the crossing.
This script measures it for a code trained by the repo's trainer
(:func:`effcomm.train.channel_coding.train_channel_code`, the method's `default` recipe on the
paper's schedule) at one SNR, as the opt-in ``(PER SNR)`` columns train:

1. train ``--method`` at ``--train-snr`` for ``--episodes`` (default: the `default` budget) per
   ``--seeds``;
2. on ``--blocks`` fresh blocks per SNR of 4.4..5.0 dB (step 0.1), common to every code
   (the same messages and noise): the BLER of each trained code with its own learned receiver
   (the model-free column's decoder), of its codebook with ML decoding (what its transmitter
   alone is worth), of soft-ML Hamming(7,4) and of the best found code;
3. the SNR at BLER 1e-2 of each, log-linear between the bracketing SNRs, with the 95% interval
   of a parametric bootstrap of those two points (:func:`studies.best_code_search.crossing`),
   and its distance to the best found code's crossing. The codebook's distance profile
   (:func:`effcomm.codes.distance_profile`) is printed beside Hamming's.

    OMP_NUM_THREADS=1 PYTHONPATH=src:. .venv/bin/python studies/model_free_crossing.py \
        --method a2c --train-snr 4.7 --seeds 0,1

The result is in studies/README.md ("A model-free code at the best code's crossing").
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable

import numpy as np
import torch
from studies.best_code_search import SNR_GRID, TARGET, crossing
from torch import Tensor

from effcomm.channels.base import noise_var_from_snr_db
from effcomm.codes import Hamming74, best_found_code, distance_profile
from effcomm.stats import binomial_estimate
from effcomm.train import channel_coding as cc

K, N = 16, 7
Decoder = Callable[[Tensor], Tensor]


def ml_decoder(code: Tensor) -> Decoder:
    """ML decoding of an equal-energy code ``[K, N]`` over AWGN: the largest correlation."""
    c = code.to(torch.float32)
    return lambda y: (y @ c.T).argmax(-1)


def common_errors(
    codes: list[tuple[Tensor, Decoder]], snr_db: float, blocks: int, seed: int,
    batch: int = 500_000,
) -> list[int]:  # fmt: skip
    """Block errors of each ``(codebook [K, N], decoder)`` on the same messages and noise."""
    gen = torch.Generator().manual_seed(seed)
    sigma = math.sqrt(noise_var_from_snr_db(snr_db))
    errors = [0] * len(codes)
    done = 0
    while done < blocks:
        b = min(batch, blocks - done)
        m = torch.randint(K, (b,), generator=gen)
        noise = sigma * torch.randn(b, N, generator=gen)
        for i, (book, decode) in enumerate(codes):
            y = book.to(torch.float32)[m] + noise
            errors[i] += int((decode(y) != m).sum())
        done += b
    return errors


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--method", default="a2c", choices=("reinforce", "a2c", "ae", "ddpg"))
    ap.add_argument("--train-snr", type=float, default=4.7, help="training SNR (dB)")
    ap.add_argument("--episodes", type=int, default=None, help="default: the `default` budget")
    ap.add_argument("--seeds", default="0", help="comma-separated training seeds")
    ap.add_argument("--blocks", type=int, default=10_000_000, help="blocks per SNR")
    args = ap.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    if args.blocks < 1 or (args.episodes is not None and args.episodes < 1):
        raise SystemExit("--blocks and --episodes must be positive")
    torch.set_num_threads(1)
    t0 = time.process_time()
    entries: list[tuple[str, Tensor, Decoder]] = [
        ("Hamming(7,4), soft ML", Hamming74().symbols, ml_decoder(Hamming74().symbols)),
        ("best found code, ML", best_found_code(), ml_decoder(best_found_code())),
    ]
    config = cc.default_config(args.method, "default", "paper")
    for seed in seeds:
        code = cc.train_channel_code(args.method, args.train_snr, fidelity="default",
                                     episodes=args.episodes, config=config, seed=seed,
                                     eval_snr_db=None)  # fmt: skip
        book = code.codebook()
        entries.append((f"{args.method} seed {seed}, learned receiver", book, code.decode))
        entries.append((f"{args.method} seed {seed}, its codebook ML", book, ml_decoder(book)))
        p = distance_profile(book)
        print(f"trained {args.method} seed {seed} at {args.train_snr:g} dB, {code.episodes:,} "
              f"episodes ({code.wall_time_s:.0f} s): d_min {p.min_distance:.3f} "
              f"({p.min_pairs} pairs, {p.nearest_neighbours:.2f} nearest per codeword)",
              flush=True)  # fmt: skip
    ham = distance_profile(Hamming74().symbols)
    print(f"Hamming(7,4): d_min {ham.min_distance:.3f} ({ham.min_pairs} pairs, "
          f"{ham.nearest_neighbours:.2f} nearest per codeword)")  # fmt: skip
    codes = [(book, dec) for _, book, dec in entries]
    table = {s: common_errors(codes, s, args.blocks, 1000 + i) for i, s in enumerate(SNR_GRID)}
    print(f"BLER on {args.blocks:,} common blocks per SNR ({time.process_time() - t0:.0f} CPU s "
          "in all)")  # fmt: skip
    for s, errs in table.items():
        cells = [binomial_estimate(e, args.blocks) for e in errs]
        print(f"  {s:<5g}" + "".join(f"{c.value:>10.5f} ± {c.ci95:.5f}" for c in cells))
    rng = np.random.default_rng(0)
    cross = [crossing(SNR_GRID, [table[s][j] for s in SNR_GRID], args.blocks, rng)
             for j in range(len(entries))]  # fmt: skip
    ref = cross[1][0]
    print(f"SNR at BLER {TARGET:g} (95% bootstrap interval) and the distance to the best found "
          "code's crossing:")  # fmt: skip
    for (name, _, _), (x, lo, hi) in zip(entries, cross, strict=True):
        print(f"  {name:<34} {x:.3f} dB [{lo:.3f}, {hi:.3f}]  {x - ref:+.3f} dB")


if __name__ == "__main__":
    main()
