"""The paper's weight initialisation, N(0, 10^-2), read two ways: standard deviation 0.01
(``PAPER_INIT_STD``, the library's default) or variance 0.01 (standard deviation 0.1). Trains
the `paper`-fidelity BINARY team (the paper's algorithm: one episode at a time, one update per
episode, lambda = 1000) for a bounded number of episodes under each reading, guide and scout
alike, and prints the greedy mean steps on 5,000 episodes, with the mean length of the last
1,000 training episodes, and how many of its words the guide uses over the L^4 states and how
many moves the scout answers the 2^M words with (1 and 1: the deadlock of "What the paper's
schedule plays", studies/README.md).

    nice -n 10 .venv/bin/python studies/paper_init.py --episodes 20000
    nice -n 10 .venv/bin/python studies/paper_init.py --episodes 2000 --seconds 1200 --std 0.1
    nice -n 10 .venv/bin/python studies/paper_init.py --episodes 20000 --std 0.01 --decay 20000

``--decay`` changes epsilon's lambda (the `default` budget's 20,000 episodes instead of the
paper's 1,000) and ``--scout-init orthogonal`` the scout's initialisation (the `default`
budget's): studies of what keeps the paper's schedule deadlocked, not the paper's recipe.
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import torch

import effcomm.train.guided_robot as gr
from effcomm.channels import ChannelSpec
from effcomm.envs.guided_robot import message_index_to_symbols
from effcomm.evaluation import episode_lengths
from effcomm.train.guided_robot.trained import policy_tables


def vocabulary(tj: gr.TrainedJoint) -> list[tuple[int, int]]:
    """Per member: (distinct greedy words of the guide over the L^4 states, distinct greedy
    moves of the scout over the 2^M noiseless words)."""
    c = tj.config
    with torch.no_grad():
        policy = policy_tables(tj.guide, c.L)  # [K, L^2, L^2]
        words = message_index_to_symbols(torch.arange(2**c.M), c.M).float()  # [W, M]
        moves = tj.scout(words.expand(policy.shape[0], -1, -1)).argmax(dim=-1)  # [K, W]
    return [(len(policy[k].unique()), len(moves[k].unique())) for k in range(policy.shape[0])]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=20_000, help="training episodes per member")
    ap.add_argument("--p-e", default="0.0", help="comma-separated BSC members")
    ap.add_argument("--std", default="0.01,0.1", help="comma-separated init standard deviations")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--seconds", type=float, default=None, help="also stop after this long")
    ap.add_argument("--decay", type=float, default=None,
                    help="epsilon's lambda in episodes (default: the paper's 1000)")  # fmt: skip
    ap.add_argument("--scout-init", choices=("network", "orthogonal"), default="network",
                    help="scout init: N(0, std^2) (the paper) or orthogonal")  # fmt: skip
    args = ap.parse_args()
    torch.set_num_threads(1)
    points = tuple(float(x) for x in args.p_e.split(","))
    channels = tuple(ChannelSpec("bsc", p_e=p) for p in points)
    for std in (float(x) for x in args.std.split(",")):
        cfg = gr.default_joint_config("paper", channels=channels, seed=args.seed)
        cfg = replace(
            cfg,
            episodes=args.episodes,
            max_seconds=args.seconds,
            guide_dqn=replace(cfg.guide_dqn, init_std=std),
            scout=replace(cfg.scout, init_std=std),
        )
        cfg = replace(cfg, scout_init=args.scout_init)
        if args.decay is not None:
            cfg = replace(cfg, epsilon=replace(cfg.epsilon, decay_episodes=args.decay))
        tj = gr.train_joint(cfg)
        _, curve = tj.history.as_arrays()  # [P, K], a point per 1,000 episodes
        cells, vocab = [], vocabulary(tj)
        for k, p in enumerate(points):
            st = episode_lengths(tj[k].make_env(5000, seed=123), tj[k].act)
            last = f"{curve[-1, k]:.1f}" if len(curve) else "-"
            cells.append(
                f"p_e={p:g}: {st.mean.value:.3f} +- {st.mean.ci95:.3f} ({st.truncated} trunc), "
                f"training {last}, {vocab[k][0]} words / {vocab[k][1]} moves"
            )
        # one update per finished episode (K = 1): the updates count the episodes trained, which
        # is fewer than --episodes where --seconds binds
        print(f"init_std {std:g} scout {args.scout_init} lambda {cfg.epsilon.decay_episodes:g} "
              f"seed {args.seed}: "
              f"{tj.updates} updates (episodes), "
              f"{tj.env_steps} env steps, {tj.wall_seconds:.0f}s | " + " | ".join(cells),
              flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
