"""Learned channel-coding columns (DDPG, REINFORCE, A2C, AE (KNOWN CHANNEL)): one model per
column, trained over the figure's SNR grid (0..5 dB cycled step by step), then its BLER measured
at every row's SNR; the convergence CSV trains at 5 dB and records the BLER over training. The
opt-in (PER SNR) columns train a model per row, at that row's SNR only (one task per row); the
point-trained columns of the crossing figure train one model at its SNR
(:data:`~effcomm.experiments.registry.CROSSING_TRAIN_SNR_DB`), one of them on more episodes."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import torch

from effcomm.agents.coding import CodingConfig
from effcomm.baselines.bler import simulate_bler
from effcomm.channels import AWGN, Channel, ChannelSpec
from effcomm.experiments.registry import (
    CROSSING_EPISODES_FACTOR,
    CROSSING_TRAIN_SNR_DB,
    CsvSpec,
)
from effcomm.experiments.tasks import (
    CHECKPOINT_EVERY_S,
    TRAIN_STATE,
    Task,
    TaskResult,
    bler_budget,
    burst_setting,
    make_channel,
    note,
    task_folder,
)
from effcomm.runs import Checkpointer, MetricsLog, config_hash, save_run
from effcomm.seeding import joined_seed
from effcomm.stats import binomial_estimate
from effcomm.train import channel_coding as cc

__all__ = [
    "AT_CROSSING_KINDS",
    "CODING_KINDS",
    "CONVERGENCE_SNR_DB",
    "EPISODES_FACTOR",
    "PER_SNR_KINDS",
    "coding_config",
    "learned_code",
    "trainer_key",
]

#: column kind -> the trainer's method.
CODING_KINDS = {"DDPG": "ddpg", "REINFORCE": "reinforce", "A2C": "a2c", "AE": "ae",
                "REINFORCE_ALT": "reinforce", "A2C_ALT": "a2c",
                "REINFORCE_SNR": "reinforce", "A2C_SNR": "a2c", "AE_SNR": "ae",
                "A2C_AT": "a2c", "A2C_AT_LONG": "a2c", "A2C_SNR_LONG": "a2c"}  # fmt: skip
#: the opt-in kinds on Aoudia & Hoydis' alternating schedule (the others: the paper's).
_ALTERNATING = frozenset({"REINFORCE_ALT", "A2C_ALT"})
#: the opt-in kinds that train a model per row, at the row's SNR (a task per row).
PER_SNR_KINDS = frozenset({"REINFORCE_SNR", "A2C_SNR", "AE_SNR", "A2C_SNR_LONG"})
#: the kinds trained at :data:`CROSSING_TRAIN_SNR_DB` only -> their episodes over the budget's.
AT_CROSSING_KINDS = {"A2C_AT": 1, "A2C_AT_LONG": CROSSING_EPISODES_FACTOR}
#: the kinds whose episodes are a multiple of the budget's -> that multiple (their cache key
#: records the episodes).
EPISODES_FACTOR = {**AT_CROSSING_KINDS, "A2C_SNR_LONG": CROSSING_EPISODES_FACTOR}
#: SNR of the convergence figure (paper: BLER at 5 dB over training).
CONVERGENCE_SNR_DB = 5.0


def _channel_factory(csv: CsvSpec) -> Callable[[float], Channel]:
    """``snr_db -> Channel`` of the CSV's channel: AWGN, or its burst model at that expected
    SNR."""
    if csv.channel == "bn":
        return lambda s: ChannelSpec.bn_from_expected_snr(
            s, csv.p_b, p_hh=csv.p_hh, time_scale=csv.time_scale
        ).build()
    return AWGN


def coding_config(task: Task) -> CodingConfig:
    """The hyperparameters the column trains with (its fidelity's recipe)."""
    schedule = "alternating" if task.column.kind in _ALTERNATING else "paper"
    return cc.default_config(CODING_KINDS[task.column.kind], task.fidelity, schedule)


def trainer_key(task: Task) -> dict[str, Any]:
    """What the cache key says of the trainer: its name and revision."""
    return {"trainer": "channel_coding", "revision": cc.REVISION}


def learned_code(task: Task) -> TaskResult:
    """Train the column's model (checkpointed in its run folder), then evaluate it."""
    method = CODING_KINDS[task.column.kind]
    csv, device = task.csv, torch.device(task.device)
    factory = _channel_factory(csv)
    budget = task.fidelity.coding
    seed = joined_seed(task.seed, csv.file, task.column.seed_name or task.column.name, bits=32)
    convergence = not csv.points
    per_snr = task.column.kind in PER_SNR_KINDS
    factor = EPISODES_FACTOR.get(task.column.kind)
    if convergence:
        train_snr: float | tuple[float, ...] = CONVERGENCE_SNR_DB
    elif per_snr:
        (row,) = task.rows
        train_snr = float(csv.points[row])
    elif task.column.kind in AT_CROSSING_KINDS:
        train_snr = CROSSING_TRAIN_SNR_DB
    else:
        train_snr = cc.DEFAULT_TRAIN_SNR_DB
    # History points on multiples of two steps' episodes, so that every method (the
    # alternating REINFORCE and A2C play two batches per step) records at the same episode
    # counts: one shared x column.
    step = 2 * budget.batch_size
    eval_every = max(step, round(budget.eval_every / step) * step)
    folder = task_folder(task)
    # The checkpoint of another training config (budget, seed, device) is not resumed from.
    setting = {"method": method, "csv": csv.file, "channel": csv.channel, "p_b": csv.p_b,
               **burst_setting(csv)}  # fmt: skip
    if per_snr or factor is not None:
        setting["train_snr_db"] = train_snr
    episodes = budget.episodes * (factor or 1)
    if factor is not None:
        setting["episodes"] = episodes
    budget_of = {"seed": seed, "budget": list(budget.__dict__.values()), "device": task.device}
    tag = config_hash({**setting, **budget_of, "fidelity": task.fidelity.name})
    checkpoint = Checkpointer(folder / TRAIN_STATE, every_s=CHECKPOINT_EVERY_S, tag=tag,
                              on_note=note)  # fmt: skip
    metrics = MetricsLog(folder)
    code = cc.train_channel_code(
        method,
        train_snr,
        channel_factory=factory,
        fidelity=task.fidelity,
        episodes=episodes,
        config=coding_config(task),
        seed=seed,
        device=device,
        eval_snr_db=CONVERGENCE_SNR_DB if convergence else None,
        eval_every=eval_every,
        checkpoint=checkpoint,
        metrics=metrics,
    )
    metrics.close()
    if convergence:
        blocks = budget.eval_blocks
        values = [binomial_estimate(round(b * blocks), blocks) for _, b in code.history]
        xs = [float(e) for e, _ in code.history]
        result = TaskResult(values, [{} for _ in values], xs)
    else:
        values = []
        for row in task.rows:
            gen = torch.Generator(device=device).manual_seed(task.rng_seed(row))
            values.append(
                simulate_bler(
                    code.modulate,
                    code.decode,
                    make_channel(csv, row),
                    16,
                    *bler_budget(task),
                    generator=gen,
                    device=device,
                )
            )
        result = TaskResult(values, [{"blocks": v.n} for v in values])
    config = {
        "problem": "channel_coding",
        "csv": csv.file,
        "column": task.column.name,
        "method": method,
        "fidelity": task.fidelity.name,
        "seed": task.seed,
        "train_snr_db": list(code.train_snr_db),
        "p_b": csv.p_b,
        "channel": csv.channel,
        **burst_setting(csv),
    }
    summary = {"episodes": code.episodes, "train_wall_time_s": code.wall_time_s, **code.summary()}
    save_run(folder, config, code.state_dict(), {"bler": [v.value for v in values], **summary})
    checkpoint.clear()
    return result
