"""Columns computed row by row, with no training: LB, OPT (HC/RC), HAMMING (hard and soft
decisions), BEST FOUND CODE (ML) and the finite-blocklength bounds SP59 and NORMAL APPROX."""

from __future__ import annotations

import torch

from effcomm.baselines import hamming_bler, lower_bound, optimal_separation
from effcomm.baselines.bler import simulate_bler
from effcomm.baselines.bounds import normal_approx_bler, sp59_bler
from effcomm.channels import BurstNoise
from effcomm.codes import best_found_code, hc_mapping, rc_mapping
from effcomm.envs import GuidedRobotVecEnv
from effcomm.evaluation import episode_lengths
from effcomm.experiments.tasks import GRID_L, GRID_T_MAX, Task, bler_budget, make_channel
from effcomm.stats import Estimate

__all__ = ["best_code", "bound", "hamming", "lb", "opt"]


def lb(task: Task, row: int) -> tuple[Estimate, dict]:
    """LB: the exact average shortest path (optimal actions without noise)."""
    return Estimate(lower_bound(GRID_L, task.delta), 0.0, 0), {}


def opt(task: Task, row: int) -> tuple[Estimate, dict]:
    """OPT (HC/RC): shortest-path moves sent with Hamming(7,4) under the column's mapping."""
    device = torch.device(task.device)
    mapping = hc_mapping() if task.column.mapping == "HC" else rc_mapping(task.seed)
    env = GuidedRobotVecEnv(
        task.fidelity.eval_episodes,
        L=GRID_L,
        delta=task.delta,
        t_max=GRID_T_MAX,
        M=task.csv.M,
        channel=make_channel(task.csv, row),
        guide_inputs="binary",
        device=device,
        seed=task.rng_seed(row),
    )
    scheme = optimal_separation(GRID_L, task.delta, mapping, device, channel=env.channel)
    stats = episode_lengths(env, scheme)
    return stats.mean, {"truncated": stats.truncated}


def hamming(task: Task, row: int) -> tuple[Estimate, dict]:
    """HAMMING / HAMMING (SOFT): Monte-Carlo BLER of Hamming(7,4) with BPSK."""
    device = torch.device(task.device)
    gen = torch.Generator(device=device).manual_seed(task.rng_seed(row))
    max_errors, max_blocks = bler_budget(task)
    est = hamming_bler(
        make_channel(task.csv, row),
        soft=task.column.kind == "HAMMING_SOFT",
        max_errors=max_errors,
        max_blocks=max_blocks,
        generator=gen,
        device=device,
    )
    return est, {"blocks": est.n}


def best_code(task: Task, row: int) -> tuple[Estimate, dict]:
    """BEST FOUND CODE (ML): Monte-Carlo BLER of :func:`~effcomm.codes.best_found_code` with
    maximum-likelihood decoding that knows the channel (``argmax log p(y | c)`` over its 16
    codewords; over AWGN the largest correlation, as the codewords have equal energy). The
    row's seed is HAMMING's, so both see the same messages and noise."""
    device = torch.device(task.device)
    gen = torch.Generator(device=device).manual_seed(task.rng_seed(row))
    channel = make_channel(task.csv, row)
    code = best_found_code(torch.float32, device)  # [16, 7]

    def decode(y: torch.Tensor) -> torch.Tensor:  # [B, 7] -> [B]
        return channel.log_likelihood(y, code).argmax(-1)

    est = simulate_bler(
        lambda m: code[m],
        decode,
        channel,
        16,
        *bler_budget(task),
        generator=gen,
        device=device,
    )
    return est, {"blocks": est.n}


def bound(task: Task, row: int) -> tuple[Estimate, dict]:
    """SP59 / NORMAL APPROX at the row's SNR (the low state's for bursty noise)."""
    channel = make_channel(task.csv, row)
    snr_db = channel.low_snr_db if isinstance(channel, BurstNoise) else channel.snr_db
    fn = sp59_bler if task.column.kind == "SP59" else normal_approx_bler
    return Estimate(fn(snr_db, n=task.csv.M, num_codewords=16), 0.0, 0), {}
