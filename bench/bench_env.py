"""Environment throughput: env steps/s of the vectorised guided robot, and of the gymnasium env.

One env step is ``env.transmit(message)`` followed by ``env.step(move)`` for all ``N`` envs
(``N`` env steps), with messages and moves pre-generated so that only the environment and its
channel are timed. The gymnasium env ``effcomm/GuidedRobot-v0`` (the same core with ``N = 1``,
no channel, behind gymnasium's default wrappers) is driven step by step with Python-int actions,
as a single-env RL loop would.

Each number is the median over ``--repeats`` timing windows of at least ``--min-time`` seconds
(the best window in brackets). Threads: ``torch.set_num_threads(--threads)``, default 1. The ops
are small, so a second thread gains little, and on the 2-vCPU reference VM two OpenMP threads
with libgomp's default spin-waiting stall: measured 5-30x slower at N = 4096, unless
``OMP_WAIT_POLICY=PASSIVE`` is set.

Usage::

    .venv/bin/python bench/bench_env.py [--threads 1] [--delta 0.0] [--repeats 5] [--min-time 0.3]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
from collections.abc import Callable

import gymnasium
import numpy as np
import torch

from effcomm.channels import AWGN, BSC, BurstNoise, Channel
from effcomm.envs import GUIDED_ROBOT_ID, GuidedRobotVecEnv

# (label, channel factory, guide_inputs): BPSK over the BSC, power-normalised reals otherwise.
CHANNELS: list[tuple[str, Callable[[], Channel], str]] = [
    ("BSC(0.1)", lambda: BSC(0.1), "binary"),
    ("AWGN(10)", lambda: AWGN(10.0), "real"),
    ("BurstNoise(10, 0.1)", lambda: BurstNoise(10.0, 0.1), "real"),
]
SIZES = [1, 64, 4096]
BATCHES = 64  # pre-generated message/move batches, cycled


def timed(fn: Callable[[int], None], repeats: int, min_time: float) -> tuple[float, float]:
    """Seconds per call of ``fn(i)``: (median, best) over ``repeats`` windows of >= min_time s."""
    for i in range(20):  # warm-up
        fn(i)
    n, t = 1, 0.0
    while t < min_time / 4:  # calibrate the window length
        n *= 2
        start = time.perf_counter()
        for i in range(n):
            fn(i)
        t = time.perf_counter() - start
    n = max(1, int(n * min_time / t))
    per_call = []
    for _ in range(repeats):
        start = time.perf_counter()
        for i in range(n):
            fn(i)
        per_call.append((time.perf_counter() - start) / n)
    return statistics.median(per_call), min(per_call)


def bench_vec(
    N: int, make_channel: Callable[[], Channel], guide_inputs: str, delta: float, args
) -> tuple[float, float]:
    """Env steps/s (median, best) of transmit + step at ``N`` parallel envs."""
    env = GuidedRobotVecEnv(
        N, delta=delta, channel=make_channel(), guide_inputs=guide_inputs, seed=0
    )
    env.reset()
    g = torch.Generator().manual_seed(1)
    if guide_inputs == "binary":
        messages = 1.0 - 2.0 * torch.randint(0, 2, (BATCHES, N, env.M), generator=g).float()
    else:
        messages = torch.randn(BATCHES, N, env.M, generator=g)
    moves = torch.randint(0, 16, (BATCHES, N), generator=g)

    def one(i: int) -> None:
        j = i % BATCHES
        env.transmit(messages[j])
        env.step(moves[j])

    med, best = timed(one, args.repeats, args.min_time)
    return N / med, N / best


def bench_gym(delta: float, args) -> tuple[float, float]:
    """Steps/s (median, best) of ``gymnasium.make(effcomm/GuidedRobot-v0)`` stepped one by one."""
    env = gymnasium.make(GUIDED_ROBOT_ID, delta=delta)
    env.reset(seed=0)
    actions = np.random.default_rng(0).integers(0, 16, size=4096).tolist()

    def one(i: int) -> None:
        _, _, terminated, truncated, _ = env.step(actions[i % 4096])
        if terminated or truncated:
            env.reset()

    med, best = timed(one, args.repeats, args.min_time)
    return 1 / med, 1 / best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=1, help="torch.set_num_threads")
    parser.add_argument("--delta", type=float, default=0.0, help="transition noise")
    parser.add_argument("--repeats", type=int, default=5, help="timing windows per number")
    parser.add_argument("--min-time", type=float, default=0.3, help="seconds per window")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    print(
        f"# torch {torch.__version__}, {platform.processor() or platform.machine()}, "
        f"threads={torch.get_num_threads()}, delta={args.delta}, L=8, M=7, t_max=200"
    )
    print("| channel | N | env steps/s (median) | best window |")
    print("|---|---:|---:|---:|")
    big: dict[str, float] = {}
    for label, make_channel, guide_inputs in CHANNELS:
        for N in SIZES:
            med, best = bench_vec(N, make_channel, guide_inputs, args.delta, args)
            big[label] = med  # ends as the largest N
            print(f"| {label} ({guide_inputs}) | {N} | {med:,.0f} | {best:,.0f} |", flush=True)
    med, best = bench_gym(args.delta, args)
    print(f"| gymnasium.make({GUIDED_ROBOT_ID!r}), no channel | 1 | {med:,.0f} | {best:,.0f} |")
    print()
    for label, steps in big.items():
        print(f"ratio N={SIZES[-1]} {label} / gymnasium env: {steps / med:,.0f}x")


if __name__ == "__main__":
    main()
