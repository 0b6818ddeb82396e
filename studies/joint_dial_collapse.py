"""Why studies/joint_dial.py fails: the guide's words over the 4,096 states while DIAL trains
one noiseless team (p_e = 0, 256 envs, one update per vector step, constant lr 1e-3, epsilon
decaying over 2,000 episodes), then a greedy evaluation on 2,000 episodes.

    OMP_NUM_THREADS=1 PYTHONPATH=src:. .venv/bin/python studies/joint_dial_collapse.py \
        --spread 0 --sigma 2
"""

from __future__ import annotations

import argparse

import torch
from studies import joint_dial as jd

from effcomm.channels import ChannelSpec
from effcomm.envs.guided_robot import GuidedRobotVecEnv
from effcomm.evaluation import episode_lengths


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spread", type=float, default=0.0)
    ap.add_argument("--sigma", type=float, default=2.0)
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--guide-init", default="orthogonal", choices=("orthogonal", "default"))
    cli = ap.parse_args()
    torch.set_num_threads(1)
    a = argparse.Namespace(L=8, M=7, delta=0.0, num_envs=256, gamma=0.99, batch=256,
                           replay=100_000, sigma=cli.sigma, lr=1e-3,
                           spread=cli.spread,
                           guide_ortho=cli.guide_init == "orthogonal")  # fmt: skip
    team = jd.Dial([ChannelSpec("bsc", p_e=0.0)], a, torch.Generator().manual_seed(0))

    @torch.no_grad()
    def words() -> str:
        z = team.guide(team.table[None])[0]  # [4096, M]
        w = (z >= 0).long() @ (2 ** torch.arange(a.M))
        return f"{len(torch.unique(w))} distinct words, mean |z| {float(z.abs().mean()):.2f}"

    print("init:", words())
    episodes = torch.zeros(1)
    for s in range(cli.steps):
        eps = 0.05 + 0.85 * torch.exp(-episodes / 2000)
        episodes += (team.step(eps) > 0).sum(1).float()
        if team.size >= 1024:
            team.update()
        if s % 500 == 0:
            print(f"step {s}: {words()}, {int(episodes)} episodes", flush=True)
    env = GuidedRobotVecEnv(2000, 8, 0.0, 200, 7, ChannelSpec("bsc", p_e=0.0).build(),
                            "binary", seed=123)  # fmt: skip
    st = episode_lengths(env, team.act(0))
    print(
        f"spread {cli.spread} sigma {cli.sigma}: {words()}; greedy {st.mean.value:.3f} "
        f"+- {st.mean.ci95:.3f} ({st.truncated} of 2000 at t_max)"
    )


if __name__ == "__main__":
    main()
