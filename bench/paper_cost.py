"""A measured lower bound on the wall time of ``--fidelity paper``, per figure (one CPU thread).

``paper`` trains every model with the paper's algorithm: 500K episodes one at a time and one
gradient update per episode. That takes hours to days per figure on 2 cores, so it is not run
here; this script measures the costs it is made of, in short slices, and bounds it from below.

- Guided robot (a joint ensemble of K members, or the noiseless DQN): two slices of ``--seconds``
  of the ``paper`` config, with 1 and 16 updates per episode, give by least squares the cost of
  one vector step ``c_s`` (K envs, the agents acting) and of one batched update ``c_u``. 500K
  episodes take at least ``500K * (LB * c_s + c_u)``: no team's mean episode is shorter than LB,
  the optimal noiseless mean (2.375 steps at L = 8, delta = 0). Real episodes are longer (200 at
  the start, and over noisy channels), so the true time is larger.
- Channel coding (one model: 500K one-step episodes, one per update): a slice of ``--episodes``
  episodes gives the cost per episode directly.

Evaluation (10K greedy episodes per point, BLER Monte Carlo) is left out, also on the safe side.
A figure's bound is the sum over its tasks (`effcomm reproduce`'s own task list at ``paper``) on
one worker; with ``--jobs N`` it is at least ``max(sum / N, largest task)``.

    OMP_NUM_THREADS=1 .venv/bin/python bench/paper_cost.py              # about 10 minutes
    OMP_NUM_THREADS=1 .venv/bin/python bench/paper_cost.py --seconds 5 --episodes 200  # smoke
"""

from __future__ import annotations

import argparse
import functools
import time

import numpy as np
import torch

from effcomm.baselines import lower_bound
from effcomm.channels import ChannelSpec
from effcomm.experiments.columns import make_tasks
from effcomm.experiments.registry import REGISTRY
from effcomm.fidelity import FIDELITIES
from effcomm.train.channel_coding import train_channel_code
from effcomm.train.guided_robot import (
    default_joint_config,
    default_noiseless_config,
    train_joint,
    train_noiseless_dqn,
)

EPISODES = 500_000  # the paper's budget per model
_CODING = {"DDPG": "ddpg", "REINFORCE": "reinforce", "A2C": "a2c", "AE": "ae"}
#: what was measured, for the printout: key -> (c_s, c_u) or (seconds per episode,)
MEASURED: dict[str, tuple[float, ...]] = {}
_CONVERGENCE = {"BPSK BSC": ("binary", "bsc"), "BPSK AWGN": ("binary", "awgn"),
                "REAL AWGN": ("real", "awgn")}  # fmt: skip


def _solve(runs: list[tuple[float, int, int]]) -> tuple[float, float]:
    """Least squares ``seconds = steps * c_s + updates * c_u`` over the slices: ``(c_s, c_u)``."""
    a = np.array([[s, u] for _, s, u in runs], dtype=float)
    t = np.array([r[0] for r in runs])
    (c_s, c_u), *_ = np.linalg.lstsq(a, t, rcond=None)
    return max(float(c_s), 0.0), max(float(c_u), 0.0)


@functools.cache
def joint_costs(guide: str, channel: str, K: int, M: int, seconds: float) -> tuple[float, float]:
    """``(c_s, c_u)`` of a paper-config joint ensemble of ``K`` members."""
    spec = ChannelSpec("bsc", p_e=0.1) if channel == "bsc" else ChannelSpec(channel, snr_db=9.0)
    runs = []
    for ups in (1.0, 16.0):
        cfg = default_joint_config(
            "paper", channels=(spec,) * K, guide=guide, M=M, max_seconds=seconds,
            updates_per_episode=ups,
        )  # fmt: skip
        tj = train_joint(cfg)
        runs.append((tj.wall_seconds, tj.env_steps // cfg.num_envs, tj.updates))
    MEASURED[f"joint {guide} {channel} K={K} M={M}"] = _solve(runs)
    return MEASURED[f"joint {guide} {channel} K={K} M={M}"]


@functools.cache
def noiseless_costs(seconds: float) -> tuple[float, float]:
    runs = []
    for ups in (1.0, 16.0):
        cfg = default_noiseless_config("paper", max_seconds=seconds, updates_per_episode=ups)
        tn = train_noiseless_dqn(cfg)
        runs.append((tn.wall_seconds, tn.env_steps // cfg.num_envs, tn.updates))
    MEASURED["noiseless DQN K=1"] = _solve(runs)
    return MEASURED["noiseless DQN K=1"]


@functools.cache
def coding_cost(method: str, episodes: int) -> float:
    """Seconds per one-step episode of the paper's channel-coding algorithm (CPU time of this
    single-threaded process: what the episode costs on an idle core, even on a shared one)."""
    start = time.process_time()
    train_channel_code(method, 5.0, fidelity="paper", episodes=episodes, eval_snr_db=None)
    MEASURED[f"coding {method}"] = ((time.process_time() - start) / episodes,)
    return MEASURED[f"coding {method}"][0]


def task_bound(task, seconds: float, episodes: int) -> tuple[str, float]:
    """``(description, lower bound in seconds)`` of one task at ``paper``; 0 for untrained."""
    kind, csv = task.column.kind, task.csv
    lb = lower_bound(8, task.delta)
    if kind in ("BINARY", "REAL"):
        K, guide = len(task.rows), kind.lower()
        c_s, c_u = joint_costs(guide, csv.channel if csv.channel == "bsc" else "awgn", K, csv.M,
                               seconds)  # fmt: skip
        return f"{kind} K={K} M={csv.M}", EPISODES * (lb * c_s + c_u)
    if kind in _CONVERGENCE:
        guide, channel = _CONVERGENCE[kind]
        c_s, c_u = joint_costs(guide, channel, 1, 7, seconds)
        return f"{kind} K=1", EPISODES * (lb * c_s + c_u)
    if kind == "HAMMING_DQN":
        c_s, c_u = noiseless_costs(seconds)
        return f"noiseless DQN delta={task.delta:g}", EPISODES * (lb * c_s + c_u)
    if kind in _CODING:
        return kind, EPISODES * coding_cost(_CODING[kind], episodes)
    return "", 0.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="length of each guided-robot slice")
    ap.add_argument("--episodes", type=int, default=2_000, help="channel-coding slice, episodes")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--figures", default=",".join(REGISTRY), help="comma-separated figures")
    args = ap.parse_args()
    if not args.seconds > 0 or args.episodes < 1 or args.jobs < 1:
        ap.error("--seconds must be > 0, --episodes >= 1 and --jobs >= 1")
    torch.set_num_threads(1)
    paper = FIDELITIES["paper"]
    print(f"lower bounds at --fidelity paper, one thread per worker ({EPISODES:,} episodes/model)")
    print(f"{'figure':24s} {'trained models':>14s} {'1 worker (h)':>13s} "
          f"{f'{args.jobs} workers (h)':>14s}")  # fmt: skip
    seen: set = set()
    for name in args.figures.split(","):
        fig = REGISTRY[name]
        tasks = [t for csv in fig.csvs for col in csv.columns if not col.opt_in
                 for t in make_tasks(csv, col, 0, paper, "cpu")]  # fmt: skip
        bounds = []
        for t in tasks:
            what, sec = task_bound(t, args.seconds, args.episodes)
            # HAMMING (HC) and (RC) share one noiseless DQN per delta (and awgn_grid_world and
            # bw_affec share their M = 7 points when run into one folder: counted per figure)
            key = (
                (name, what)
                if t.column.kind == "HAMMING_DQN"
                else (name, t.csv.file, t.column.name)
            )
            if sec > 0 and key not in seen:
                seen.add(key)
                bounds.append(sec)
        total = sum(bounds)
        par = max(total / args.jobs, max(bounds, default=0.0))
        print(f"{name:24s} {len(bounds):14d} {total / 3600:13.1f} {par / 3600:14.1f}", flush=True)
    print("measured costs (ms): vector step c_s and update c_u, or per channel-coding episode")
    for key, cost in MEASURED.items():
        print(f"  {key}: " + " / ".join(f"{1e3 * c:.3f}" for c in cost))


if __name__ == "__main__":
    main()
