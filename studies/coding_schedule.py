"""REINFORCE / A2C with the alternating schedule (Aoudia & Hoydis, today's `quick`/`default`)
against the paper's (one perturbed batch per step for both updates, ``schedule="paper"``), at
5 dB, batch 1,000, the `default` recipe otherwise; BLER of the trained pair on 200K blocks.

    OMP_NUM_THREADS=1 .venv/bin/python studies/coding_schedule.py --seeds 0,1
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import torch

from effcomm.baselines import simulate_bler
from effcomm.channels import AWGN
from effcomm.train import default_config, train_channel_code


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0,1")
    args = ap.parse_args()
    torch.set_num_threads(1)
    runs = [("alternating", 800_000), ("paper", 400_000), ("paper", 800_000)]
    for method in ("a2c", "reinforce"):
        for schedule, episodes in runs:
            for seed in (int(s) for s in args.seeds.split(",")):
                t0 = time.perf_counter()
                cfg = replace(default_config(method), schedule=schedule)
                code = train_channel_code(
                    method, 5.0, seed=seed, eval_snr_db=None, batch_size=1_000,
                    episodes=episodes, config=cfg,
                )  # fmt: skip
                gen = torch.Generator().manual_seed(123)
                e = simulate_bler(code.modulate, code.decode, AWGN(5.0), 16, 10**9, 200_000,
                                  generator=gen)  # fmt: skip
                print(f"{method} {schedule} {episodes:,} episodes seed {seed}: BLER "
                      f"{e.value:.4f} +- {e.ci95:.4f} ({time.perf_counter() - t0:.1f} s)",
                      flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
