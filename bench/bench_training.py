"""Training throughput and time to quality of the guided-robot trainers (one CPU thread).

1. Throughput on the noiseless MDP: the vectorised trainer (`train_noiseless_dqn`, `default`
   settings: 256 parallel episodes, one update of 256 per vector step) against a plain
   single-environment DQN loop in the same run (``gymnasium.make("effcomm/GuidedRobot-v0")``,
   one env step and one update of 128 per step, as Algorithm 1 / typical DQN libraries).
2. Time to quality: wall time until the noiseless DQN's greedy table is within 5% of LB, and
   until BINARY at p_e = 0.1 is within 5% of its value at the end of the budget.

    .venv/bin/python bench/bench_training.py            # all, about 6 minutes
    .venv/bin/python bench/bench_training.py --only throughput
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np
import torch

import effcomm.envs  # noqa: F401  (registers effcomm/GuidedRobot-v0)
from effcomm.agents.dqn import DQN, DQNConfig
from effcomm.agents.exploration import EpsilonSchedule
from effcomm.agents.replay import ReplayBuffer
from effcomm.baselines import lower_bound
from effcomm.channels import ChannelSpec
from effcomm.envs.guided_robot import GuidedRobotVecEnv
from effcomm.evaluation import episode_lengths
from effcomm.train.guided_robot import (
    default_joint_config,
    default_noiseless_config,
    train_joint,
    train_noiseless_dqn,
)


def plain_loop(seconds: float, seed: int = 0) -> tuple[int, int]:
    """Single-env DQN, one env step and one update per step: ``(env_steps, updates)``."""
    env = gym.make("effcomm/GuidedRobot-v0")
    gen = torch.Generator().manual_seed(seed)
    cfg = DQNConfig(init_std=None)
    dqn = DQN(128, 16, cfg, 1, gen)
    buf = ReplayBuffer(
        cfg.replay_capacity,
        {"obs": ((128,), torch.float32), "action": ((), torch.long),
         "reward": ((), torch.float32), "next_obs": ((128,), torch.float32),
         "done": ((), torch.bool)},
    )  # fmt: skip
    eps = EpsilonSchedule()
    obs, _ = env.reset(seed=seed)
    episode, steps, updates = 0, 0, 0
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        o = torch.as_tensor(obs).view(1, 1, -1)
        a = int(dqn.act(o, float(eps(episode)) or 1e-9, gen)[0, 0])
        nxt, r, term, trunc, _ = env.step(a)
        nxt_t = torch.as_tensor(nxt).view(1, 1, -1)
        buf.add(obs=o, action=torch.tensor([[a]]), reward=torch.tensor([[float(r)]]),
                next_obs=nxt_t, done=torch.tensor([[term]]))  # fmt: skip
        steps += 1
        if len(buf) >= cfg.batch_size:
            b = buf.sample(cfg.batch_size, gen)
            dqn.update(b["obs"], b["action"], b["reward"], b["next_obs"], b["done"])
            updates += 1
        obs = nxt
        if term or trunc:
            episode += 1
            obs, _ = env.reset()
    return steps, updates


def throughput(seconds: float) -> None:
    s, u = plain_loop(seconds)
    plain_sps, plain_ups = s / seconds, u / seconds
    tr = train_noiseless_dqn(
        default_noiseless_config("default", episodes=10**9, max_seconds=seconds)
    )
    vec_sps, vec_ups = tr.env_steps / tr.wall_seconds, tr.updates / tr.wall_seconds
    print(f"plain single-env loop : {plain_sps:9.0f} env steps/s {plain_ups:7.0f} updates/s "
          f"(batch 128)")  # fmt: skip
    print(f"vectorised (N=256)    : {vec_sps:9.0f} env steps/s {vec_ups:7.0f} updates/s "
          f"(batch 256)  -> {vec_sps / plain_sps:.0f}x env steps/s")  # fmt: skip
    # an ensemble of 14 (one bsc_grid_world sweep) in one trainer
    cfg = default_joint_config(
        "default",
        tuple(ChannelSpec("bsc", p_e=p) for p in np.arange(7) * 0.05) * 2,
        deltas=(0.0,) * 7 + (0.05,) * 7,
        episodes=10**9,
        max_seconds=seconds,
    )
    tj = train_joint(cfg)
    sps, ups = 14 * tj.env_steps / tj.wall_seconds, 14 * tj.updates / tj.wall_seconds
    print(
        f"joint ensemble K=14   : {sps:9.0f} env steps/s {ups:7.0f} updates/s "
        "(guide+scout pairs, all members)"
    )


def time_to_quality(budget_s: float) -> None:
    lb = lower_bound(8, 0.0)
    env = GuidedRobotVecEnv(10_000, 8, 0.0, seed=123)
    hit: list[float] = []

    def check(ep, seconds, snap):
        if hit:
            return
        tab = snap().table(0)
        m = episode_lengths(env, lambda e: tab[e.treasure_cell, e.scout_cell]).mean.value
        print(f"  noiseless {ep:>8} episodes {seconds:6.1f}s: {m:.4f} (LB {lb})")
        if m <= 1.05 * lb:
            hit.append(seconds)

    cfg = default_noiseless_config("default", episodes=10**9, env_steps=None,
                                   max_seconds=budget_s,
                                   history_every=20_000)  # fmt: skip
    train_noiseless_dqn(cfg, progress=check)
    print(f"noiseless DQN within 5% of LB after {hit[0] if hit else float('nan'):.1f}s")

    curve: list[tuple[float, float]] = []

    def rec(ep, seconds, snap):
        m = snap()[0]
        v = episode_lengths(m.make_env(5_000, seed=7), m.act).mean.value
        curve.append((seconds, v))
        print(f"  BINARY p_e=0.1 {ep:>8} episodes {seconds:6.1f}s: {v:.4f}")

    cfg = default_joint_config("default", (ChannelSpec("bsc", p_e=0.1),), episodes=10**9,
                               env_steps=None, max_seconds=budget_s,
                               history_every=100_000)  # fmt: skip
    tj = train_joint(cfg, progress=rec)
    final = episode_lengths(tj[0].make_env(5_000, seed=7), tj[0].act).mean.value
    within = [s for s, v in curve if v <= 1.05 * final]
    print(f"BINARY p_e=0.1: final {final:.4f} after {tj.wall_seconds:.0f}s; within 5% of it "
          f"after {within[0] if within else float('nan'):.1f}s")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", choices=("throughput", "quality"))
    ap.add_argument("--seconds", type=float, default=30.0, help="throughput run length")
    ap.add_argument("--budget", type=float, default=150.0, help="time-to-quality budget")
    args = ap.parse_args()
    torch.set_num_threads(1)
    if args.only in (None, "throughput"):
        throughput(args.seconds)
    if args.only in (None, "quality"):
        time_to_quality(args.budget)


if __name__ == "__main__":
    main()
