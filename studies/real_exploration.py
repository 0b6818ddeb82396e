"""REAL guide variants. Where the exploration noise goes: on the actor output (the paper's
Algorithm "robot_awgn", ``DDPGConfig(noise_on="actor")``) or on the normalised message
(``noise_on="message"``, ``ou_sigma=0.3``); and the BPSK words as candidates
(``candidates=16``), alone, with the message entering the critic's second layer
(``action_layer=1``), and with the critic bootstrapped from the best word (``max_target``) at
64, 128 and 256 hidden units (``critic_hidden``; ``wide+max`` widens the actor too); and the
BINARY guide for reference. One ensemble of the ``default`` recipe per variant (a member per
``--snrs`` entry, AWGN 23 and 3 dB by default), the same seeds, then 10K greedy evaluation
episodes each.

    OMP_NUM_THREADS=1 .venv/bin/python studies/real_exploration.py --env-steps 3000000   # ~30 min
    OMP_NUM_THREADS=1 .venv/bin/python studies/real_exploration.py \
        --variants candidates+layer2 --env-steps 12000000   # the default budget
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import torch

from effcomm.channels import ChannelSpec
from effcomm.evaluation import episode_lengths
from effcomm.train import guided_robot as gr

#: variant -> DDPGConfig fields; "binary" is the reference, the BINARY guide's recipe.
VARIANTS = {
    "binary": None,
    "actor": {},
    "message": {"noise_on": "message", "ou_sigma": 0.3},
    "candidates": {"candidates": 16},
    "candidates+layer2": {"candidates": 16, "action_layer": 1},
    "mid+max": {"candidates": 16, "max_target": True, "critic_hidden": (128, 128)},
    "wide+max": {"candidates": 16, "max_target": True, "hidden": (256, 256)},
    "wide-critic+max": gr.REAL_RECIPES["max-target"],  # the "REAL (MAX TARGET)" column
    "narrow2+max": {"candidates": 16, "max_target": True, "critic_hidden": (256, 64)},
    "candidates+max": {"candidates": 16, "max_target": True},
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env-steps", type=int, default=3_000_000, help="per member")
    parser.add_argument("--variants", default=",".join(VARIANTS),
                        help=f"comma-separated, of {', '.join(VARIANTS)}")  # fmt: skip
    parser.add_argument("--snrs", default="23,3", help="comma-separated AWGN SNRs in dB, "
                        "one ensemble member each")  # fmt: skip
    parser.add_argument("--seed", type=int, default=0, help="the training seed (>= 0)")
    args = parser.parse_args()
    if args.seed < 0:
        parser.error(f"--seed must be >= 0, got {args.seed}")
    try:
        snrs = [float(x) for x in args.snrs.split(",")]
    except ValueError:
        parser.error(f"--snrs must be comma-separated numbers in dB, got {args.snrs!r}")
    names = args.variants.split(",")
    unknown = sorted(set(names) - set(VARIANTS))
    if unknown:
        parser.error(f"--variants: unknown {', '.join(unknown)}; choose from {', '.join(VARIANTS)}")
    torch.set_num_threads(1)
    channels = tuple(ChannelSpec("awgn", snr_db=x) for x in snrs)
    print(f"{'variant':17s} {'env steps':>10s} {'train s':>8s} {'channel':12s} {'steps':>14s} "
          f"{'t_max':>5s}")  # fmt: skip
    for name in names:
        ddpg = VARIANTS[name]
        cfg = gr.default_joint_config("default", channels=channels,
                                      guide="binary" if ddpg is None else "real",
                                      env_steps=args.env_steps, seed=args.seed,
                                      scout_recipe="hamming")  # fmt: skip
        if ddpg is not None:
            cfg = replace(cfg, guide_ddpg=replace(cfg.guide_ddpg, **ddpg))
        start = time.perf_counter()
        team = gr.train_joint(cfg)
        seconds = time.perf_counter() - start
        for k, spec in enumerate(channels):
            s = episode_lengths(team[k].make_env(10_000, seed=123), team[k].act)
            print(
                f"{name:17s} {args.env_steps:10d} {seconds:8.0f} {spec.label():12s} "
                f"{s.mean.value:7.3f} ± {s.mean.ci95:.3f} {s.truncated:5d}",
                flush=True,
            )


if __name__ == "__main__":
    main()
