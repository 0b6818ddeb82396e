"""Is the REAL guide's actor or its critic the bottleneck? Train one ``default`` REAL guide
(AWGN, one member) and count, over the 4,032 states, how often the actor's greedy message and
the critic's best BPSK word are decoded by the fixed scout to an optimal move (delta = 0).

    OMP_NUM_THREADS=1 .venv/bin/python studies/real_critic.py --variant candidates+layer2   # ~5 min

``--variant binary`` counts the BINARY guide's greedy word instead (its message and its
critic's best word are the same).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from typing import ClassVar

import torch

from effcomm.agents import ddpg as ddpg_module
from effcomm.agents import dqn as dqn_module
from effcomm.baselines.grid_optimal import _MOVES, next_cell_table, value_iteration
from effcomm.channels import ChannelSpec
from effcomm.channels.base import power_normalize
from effcomm.envs.guided_robot import message_index_to_symbols
from effcomm.evaluation import episode_lengths
from effcomm.train import guided_robot as gr
from effcomm.train.guided_robot import joint
from real_exploration import VARIANTS


def _capturing(base: type) -> type:
    """A subclass of ``base`` whose instances are appended to its ``made`` list."""

    class Captured(base):
        made: ClassVar[list] = []

        def __init__(self, *args, **kwargs) -> None:
            super().__init__(*args, **kwargs)
            Captured.made.append(self)

    return Captured


# train_joint returns the actor, not the critic, nor the BINARY guide's DQN: keep the instances
_Captured = _capturing(ddpg_module.DDPG)
_CapturedDQN = _capturing(dqn_module.DQN)  # the BINARY guide's and the scout's


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variant", default="actor", choices=list(VARIANTS),
                        help="a REAL variant; binary: the BINARY guide")  # fmt: skip
    parser.add_argument("--snr-db", type=float, default=23.0)
    parser.add_argument("--env-steps", type=int, default=3_000_000)
    args = parser.parse_args()
    torch.set_num_threads(1)
    joint.DDPG = _Captured  # the trainer builds its agents from these module-level names
    joint.DQN = _CapturedDQN
    binary = VARIANTS[args.variant] is None
    channels = (ChannelSpec("awgn", snr_db=args.snr_db),)
    cfg = gr.default_joint_config("default", channels=channels,
                                  guide="binary" if binary else "real",
                                  env_steps=args.env_steps, scout_recipe="hamming")  # fmt: skip
    if not binary:
        cfg = replace(cfg, guide_ddpg=replace(cfg.guide_ddpg, **VARIANTS[args.variant]))
    start = time.perf_counter()
    team = gr.train_joint(cfg)[0]
    seconds = time.perf_counter() - start
    s = episode_lengths(team.make_env(10_000, seed=123), team.act)

    L, C = cfg.L, cfg.L * cfg.L
    steps = torch.tensor(value_iteration(L, 0.0).steps)  # [C, C] treasure, scout
    nxt = torch.tensor(next_cell_table(L, _MOVES))  # [C, 16]
    q = torch.arange(C * C)
    q = q[q // C != q % C]  # pair ids, scout != treasure
    t, sc = q // C, q % C
    optimal = steps[t[:, None], nxt[sc]] <= steps[t, sc][:, None] - 1 + 1e-9  # [P, 16]
    obs = gr.guide_observation_table(L)[q][None]  # [1, P, 2L^2]
    words = message_index_to_symbols(torch.arange(2**cfg.M), cfg.M).float()  # [W, M]
    with torch.no_grad():
        if binary:  # the guide's greedy word is its message; its Q head is its critic
            guide_q = next(d for d in _CapturedDQN.made if d.q.out_dim == len(words))
            actor_moves = critic_moves = team.decode(words)[guide_q.q(obs)[0].argmax(-1)]
        else:
            guide = _Captured.made[-1]
            actor_moves = team.decode(power_normalize(guide.actor(obs))[0])  # [P]
            w = words.expand(1, len(q), -1, -1)  # [1, P, W, M]
            critic_moves = team.decode(words)[guide.values_of_words(obs, w)[0].argmax(-1)]
    frac_a = optimal.gather(1, actor_moves[:, None]).float().mean().item()
    frac_c = optimal.gather(1, critic_moves[:, None]).float().mean().item()
    print(
        f"variant {args.variant}, AWGN {args.snr_db:g} dB, {args.env_steps} env steps, "
        f"{seconds:.0f} s: {s.mean.value:.3f} ± {s.mean.ci95:.3f} steps, {s.truncated} t_max"
    )
    print(f"states whose actor message decodes to an optimal move: {frac_a:.3f}")
    print(f"states whose critic-best word decodes to an optimal move: {frac_c:.3f}")


if __name__ == "__main__":
    main()
