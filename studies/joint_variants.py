"""Joint-learning variants of the BINARY team at p_e = 0, 0.1 and 0.2 (3-member ensemble, one
torch thread, a wall-clock budget), each evaluated greedily on 5,000 episodes.

The variants are `+`-joined parts applied to the `quick` config (with lambda = 20K episodes and a
30K-episode scout delay, the pre-change settings, unless a part changes them):

    base      the paper's joint DQNs from a random scout network
    hamming   scout fitted first to a Hamming(7,4) decoder + random move permutation
    hc        the same with the HC mapping of moves to messages
    balanced  scout fitted first to a random balanced code
    frozen    the scout never trains (train_scout=False: the guide alone learns to use the
              scout's code)
    seps      the scout explores with epsilon 0.05 throughout
    slow      scout learning rate 1e-4 (10x below the guide's)
    ctde      the scout regresses on r + gamma V_guide(s') (centralised target)
    decay     learning rates decay (cosine) to 0.1x over training, as the noiseless DQN's
    ups2      2 gradient steps per vector step instead of 1
    real      the DDPG guide (real channel inputs; use with --snr)

    .venv/bin/python studies/joint_variants.py hamming+slow --seconds 300
    .venv/bin/python studies/joint_variants.py hamming+frozen+decay --budget default \
        --p-e 0.1,0.2      # the `default` env-step budget (12M per member) instead of seconds
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import torch

import effcomm.train.guided_robot as gr
from effcomm.agents.exploration import EpsilonSchedule
from effcomm.channels import ChannelSpec
from effcomm.evaluation import episode_lengths
from effcomm.fidelity import FIDELITIES
from effcomm.train.guided_robot.recipes import _FAST_DQN

P_E = (0.0, 0.1, 0.2)


def variant_overrides(variant: str) -> dict:
    over: dict = {
        # the `quick` config freezes its (Hamming) scout at M = 7: every variant but `frozen`
        # trains it (until 2026-12-17 this line was missing, so the variants without `hamming`
        # or `hc` ran a frozen random scout since the fixed scout became the default)
        "train_scout": True,
        "scout_delay_episodes": 30_000,
        "epsilon": EpsilonSchedule(decay_episodes=20_000.0),
        "scout_init_code": False,
        "scout": _FAST_DQN,
        # PyTorch's default init, as every variant here was measured (the `quick` config draws
        # the learning scout orthogonal since 2026-12-17; joint_schedules.py's `si` parts
        # re-draw it)
        "scout_init": "network",
    }
    for part in variant.split("+"):
        if part == "hamming":
            over.update(scout_init_code="hamming", scout_init_steps=1000)
        elif part == "balanced":
            over["scout_init_code"] = True
        elif part == "hc":
            over.update(scout_init_code="hamming-hc", scout_init_steps=1000)
        elif part == "frozen":
            over["train_scout"] = False
        elif part == "seps":
            over["scout_epsilon"] = EpsilonSchedule(eps_0=0.05, eps_end=0.05)
        elif part == "slow":
            over["scout"] = replace(_FAST_DQN, lr=1e-4)
        elif part == "ctde":
            over["scout_target"] = "guide"
        elif part == "decay":
            over["lr_final_ratio"] = 0.1
        elif part == "real":
            over["guide"] = "real"
        elif part == "ups2":
            over["updates_per_step"] = 2.0
        elif part != "base":
            raise SystemExit(f"unknown variant part {part!r}")
    return over


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("variant")
    ap.add_argument("--seconds", type=float, default=300.0)
    ap.add_argument(
        "--budget",
        choices=("seconds", "quick", "default"),
        default="seconds",
        help="stop after --seconds, or after that fidelity's env steps per member",
    )
    ap.add_argument("--p-e", default=",".join(map(str, P_E)), help="comma-separated members")
    ap.add_argument("--snr", default=None, help="comma-separated AWGN SNRs (dB) instead of p_e")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    torch.set_num_threads(1)
    if args.snr is None:
        points = tuple(float(x) for x in args.p_e.split(","))
        channels = tuple(ChannelSpec("bsc", p_e=p) for p in points)
        name = "p_e"
    else:
        points = tuple(float(x) for x in args.snr.split(","))
        channels = tuple(ChannelSpec("awgn", snr_db=x) for x in points)
        name = "snr"
    cfg = gr.default_joint_config(
        "quick", channels=channels, seed=args.seed, **variant_overrides(args.variant)
    )
    if args.budget == "seconds":
        cfg = replace(cfg, max_seconds=args.seconds, episodes=10**9, env_steps=None)
    else:
        steps = FIDELITIES[args.budget].joint.env_steps
        cfg = replace(cfg, episodes=10**9, env_steps=steps, history_every=max(steps // 2_000, 1))
    tj = gr.train_joint(cfg)
    cells = []
    for k, p in enumerate(points):
        st = episode_lengths(tj[k].make_env(5000, seed=123), tj[k].act)
        cells.append(
            f"{name}={p:g}: {st.mean.value:.3f} +- {st.mean.ci95:.3f} ({st.truncated} trunc)"
        )
    spent = f"{tj.wall_seconds:.0f}s" + ("" if args.budget == "seconds" else f" ({args.budget})")
    print(f"{args.variant} seed {args.seed} {spent} {tj.updates} updates | "
          + " | ".join(cells))  # fmt: skip


if __name__ == "__main__":
    main()
