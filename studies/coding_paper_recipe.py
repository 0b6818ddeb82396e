"""What stops the `paper`-fidelity channel codes: the initialisation or the transmitter replay?

`effcomm reproduce ch_coding_bler --fidelity paper` trains each learner on the paper's budget
(500K one-episode steps, a 100K receiver replay with minibatches of 128, weights N(0, 0.01^2),
constant learning rate; REINFORCE and A2C also replay their transmitter's (message, action,
reward) from a 100K buffer: `effcomm.train.channel_coding.default_config`). This script trains
that recipe at 5 dB for ``--episodes`` episodes and changes one part at a time:

    paper          the `paper` config as it is
    init 0.1       weights N(0, 0.1^2): the paper's N(0, 10^-2) read as the variance
    torch init     PyTorch's default initialisation (what `quick` / `default` use)
    no tx replay   REINFORCE / A2C: the policy gradient on the episode just played, not on a
                   replayed minibatch of older policies' actions

and prints the BLER history at 5 dB (every ``--every`` episodes, 20K blocks, common random
numbers). Each is the paper's algorithm with one reading changed; none is a column.

    OMP_NUM_THREADS=1 .venv/bin/python studies/coding_paper_recipe.py --episodes 50000
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import torch

from effcomm.agents.coding.reinforce import ReinforceConfig
from effcomm.train import default_config, train_channel_code


def variants(method: str) -> dict[str, object]:
    cfg = default_config(method, "paper")
    out = {
        "paper": cfg,
        "init 0.1": replace(cfg, init_std=0.1),
        "torch init": replace(cfg, init_std=None),
    }
    if isinstance(cfg, ReinforceConfig):
        out["no tx replay"] = replace(cfg, transmitter_replay=0)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--methods", default="reinforce,a2c,ddpg")
    ap.add_argument("--episodes", type=int, default=50_000)
    ap.add_argument("--every", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    torch.set_num_threads(1)
    for method in args.methods.split(","):
        for name, cfg in variants(method).items():
            t0 = time.process_time()
            code = train_channel_code(
                method, 5.0, fidelity="paper", config=cfg, episodes=args.episodes,
                seed=args.seed, eval_snr_db=5.0, eval_every=args.every, eval_blocks=20_000,
            )  # fmt: skip
            hist = " ".join(f"{e // 1000}K:{b:.3f}" for e, b in code.history)
            print(f"{method} | {name} | {hist} | {time.process_time() - t0:.0f} CPU-s",
                  flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
