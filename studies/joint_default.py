"""The paper's joint columns' own recipe (``default_joint_config``, both agents learning) at a
fidelity's budget on a few BSC points, evaluated greedily on 5,000 episodes: what BINARY of
bsc_grid_world trains, without the sweep (one ensemble of the given points, one torch thread).

    OMP_NUM_THREADS=1 .venv/bin/python studies/joint_default.py --fidelity default --p-e 0.1,0.2
"""

from __future__ import annotations

import argparse
import dataclasses

import torch

import effcomm.train.guided_robot as gr
from effcomm.channels import ChannelSpec
from effcomm.evaluation import episode_lengths


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fidelity", default="default", choices=("quick", "default", "paper"))
    ap.add_argument("--p-e", default="0.1,0.2", help="comma-separated members")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--scout-recipe", default="learning", choices=gr.SCOUT_RECIPES)
    ap.add_argument("--scout-delay", type=int, default=None,
                    help="episodes the scout waits (default: the fidelity's)")  # fmt: skip
    args = ap.parse_args()
    torch.set_num_threads(1)
    points = [float(x) for x in args.p_e.split(",")]
    cfg = gr.default_joint_config(args.fidelity, channels=tuple(ChannelSpec("bsc", p_e=p)
                                  for p in points), seed=args.seed,
                                  scout_recipe=args.scout_recipe)  # fmt: skip
    if args.scout_delay is not None:
        cfg = dataclasses.replace(cfg, scout_delay_episodes=args.scout_delay)
    tj = gr.train_joint(cfg)
    cells = []
    for k, p in enumerate(points):
        st = episode_lengths(tj[k].make_env(5000, seed=123), tj[k].act)
        cells.append(f"p_e={p:g}: {st.mean.value:.3f} +- {st.mean.ci95:.3f} ({st.truncated} trunc)")
    print(f"{args.scout_recipe} {args.fidelity} delay {cfg.scout_delay_episodes} "
          f"seed {args.seed} {tj.wall_seconds:.0f}s "
          f"{tj.updates} updates | " + " | ".join(cells))  # fmt: skip


if __name__ == "__main__":
    main()
