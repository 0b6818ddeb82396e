"""Computing registry columns: tasks of (CSV, column, rows), each value with its 95% half-width."""

from __future__ import annotations

import re
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import torch

from effcomm.baselines import hamming_bler, lower_bound, optimal_separation
from effcomm.channels import AWGN, BSC, BurstNoise, Channel
from effcomm.codes import hc_mapping, rc_mapping
from effcomm.evaluation import episode_lengths
from effcomm.experiments.registry import JOINT_KINDS, ColumnSpec, CsvSpec, Fidelity
from effcomm.runs import Checkpointer, MetricsLog, config_hash, save_run
from effcomm.seeding import joined_seed
from effcomm.stats import Estimate, binomial_estimate

__all__ = [
    "BN_SIGMA_B",
    "COLUMN_KINDS",
    "EXACT_KINDS",
    "GRID_L",
    "GRID_T_MAX",
    "ROW_KINDS",
    "TRAIN_STATE",
    "Task",
    "TaskResult",
    "compute_task",
    "make_channel",
    "make_tasks",
    "run_dir",
    "task_folder",
    "x_value",
]

#: Grid size and episode cap of the reproduction (DESIGN.md: inferred, the paper is silent).
GRID_L = 8
GRID_T_MAX = 200
BN_SIGMA_B = 2.0


@dataclass(frozen=True)
class Task:
    """A unit of work: some rows of one column of one CSV, under ``seed``.

    Row-wise kinds (LB, OPT, HAMMING) get one task per row, so that rows run in parallel; kinds
    that train once for a whole column get one task for all its rows.
    """

    csv: CsvSpec
    column: ColumnSpec
    rows: tuple[int, ...]
    seed: int
    fidelity: Fidelity
    device: str = "cpu"
    #: the output folder; trained models go to ``workdir/runs/...``
    workdir: str = "results"

    @property
    def delta(self) -> float:
        return self.csv.delta if self.column.delta is None else self.column.delta

    def rng_seed(self, row: int) -> int:
        """A seed shared by the columns of one row and setting, so that their comparisons use
        common random numbers (same starts, same channel noise) and results do not depend on the
        order or the process in which tasks run."""
        return joined_seed(self.seed, self.csv.file, row, self.delta, bits=32)


@dataclass
class TaskResult:
    """Per row of the task: the estimate and extra facts (e.g. truncated episodes). ``xs`` is set
    by tasks whose x values are produced, not given (training curves)."""

    values: list[Estimate]
    infos: list[dict] = field(default_factory=list)
    xs: list[float] | None = None


def make_channel(csv: CsvSpec, index: int) -> Channel:
    """The channel of row ``index`` of ``csv``."""
    x = csv.points[index]
    if csv.channel == "bsc":
        return BSC(x)
    if csv.channel == "awgn":
        return AWGN(x)
    if csv.channel == "bn":
        if csv.problem == "coding":  # x is the paper's expected SNR
            return BurstNoise.from_expected_snr(x, csv.p_b, BN_SIGMA_B)
        return BurstNoise(x, csv.p_b, BN_SIGMA_B)  # x is the low-noise-state SNR
    raise ValueError(f"unknown channel {csv.channel!r}")


def x_value(csv: CsvSpec, index: int) -> float:
    """The x written in the CSV: p_e, or the SNR as the paper defines it (expected SNR for BN)."""
    if csv.channel == "bn":
        return round(make_channel(csv, index).snr_db, 4)
    return csv.points[index]


def _lb(task: Task, row: int) -> tuple[Estimate, dict]:
    return Estimate(lower_bound(GRID_L, task.delta), 0.0, 0), {}


def _opt(task: Task, row: int) -> tuple[Estimate, dict]:
    from effcomm.envs import GuidedRobotVecEnv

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


def _hamming(task: Task, row: int) -> tuple[Estimate, dict]:
    device = torch.device(task.device)
    gen = torch.Generator(device=device).manual_seed(task.rng_seed(row))
    est = hamming_bler(
        make_channel(task.csv, row),
        soft=task.column.kind == "HAMMING_SOFT",
        max_errors=task.fidelity.bler_max_errors,
        max_blocks=task.fidelity.bler_max_blocks,
        generator=gen,
        device=device,
    )
    return est, {"blocks": est.n}


def _bound(task: Task, row: int) -> tuple[Estimate, dict]:
    from effcomm.baselines.bounds import normal_approx_bler, sp59_bler

    channel = make_channel(task.csv, row)
    snr_db = channel.low_snr_db if isinstance(channel, BurstNoise) else channel.snr_db
    fn = sp59_bler if task.column.kind == "SP59" else normal_approx_bler
    return Estimate(fn(snr_db, n=task.csv.M, num_codewords=16), 0.0, 0), {}


def run_dir(task: Task) -> Path:
    """Where a trained column keeps its model: ``OUT/runs/<csv>/<column>/<fidelity>-s<seed>``."""
    slug = re.sub(r"[^A-Za-z0-9]+", "_", task.column.name).strip("_").lower()
    stem = Path(task.csv.file).stem
    return Path(task.workdir) / "runs" / stem / slug / f"{task.fidelity.name}-s{task.seed}"


def task_folder(task: Task) -> Path:
    """The task's point folder: ``run_dir(task)``, or its ``row<i>`` for a one-row task (a row
    kind, or a column of ``split_rows``), which is also where a split column's member is saved.
    """
    base = run_dir(task)
    if task.column.kind in ROW_KINDS or task.column.split_rows:
        return base / f"row{task.rows[0]}"
    return base


_CODING_METHODS = {"DDPG": "ddpg", "REINFORCE": "reinforce", "A2C": "a2c", "AE": "ae"}
#: SNR of the convergence figure (paper: BLER at 5 dB over training).
CONVERGENCE_SNR_DB = 5.0


def _coding_channel_factory(csv: CsvSpec) -> Callable[[float], Channel]:
    if csv.channel == "bn":
        return lambda s: BurstNoise.from_expected_snr(s, csv.p_b, BN_SIGMA_B)
    return AWGN


def _learned_code(task: Task) -> TaskResult:
    """Train one model for the column, then measure its BLER at every row's SNR.

    One model per column, trained over the figure's SNR grid (0..5 dB cycled step by step); the
    convergence CSV trains at 5 dB and records the BLER over training.
    """
    from effcomm.baselines.bler import simulate_bler
    from effcomm.train.channel_coding import (
        DEFAULT_TRAIN_SNR_DB,
        FIDELITY_BUDGETS,
        train_channel_code,
    )

    method = _CODING_METHODS[task.column.kind]
    csv, device = task.csv, torch.device(task.device)
    factory = _coding_channel_factory(csv)
    budget = FIDELITY_BUDGETS[task.fidelity.name]
    seed = joined_seed(task.seed, csv.file, task.column.name, bits=32)
    convergence = not csv.points
    # History points on multiples of two steps' episodes, so that every method (REINFORCE and
    # A2C play two batches per step) records at the same episode counts: one shared x column.
    step = 2 * budget.batch_size
    eval_every = max(step, round(budget.eval_every / step) * step)
    folder = run_dir(task)
    # The checkpoint of another training config (budget, seed, device) is not resumed from.
    setting = {"method": method, "csv": csv.file, "channel": csv.channel, "p_b": csv.p_b}
    budget_of = {"seed": seed, "budget": list(budget.__dict__.values()), "device": task.device}
    tag = config_hash({**setting, **budget_of, "fidelity": task.fidelity.name})
    checkpoint = Checkpointer(
        folder / TRAIN_STATE, every_s=CHECKPOINT_EVERY_S, tag=tag, on_note=_note
    )
    metrics = MetricsLog(folder)
    code = train_channel_code(
        method,
        CONVERGENCE_SNR_DB if convergence else DEFAULT_TRAIN_SNR_DB,
        channel_factory=factory,
        fidelity=task.fidelity.name,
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
                    task.fidelity.bler_max_errors,
                    task.fidelity.bler_max_blocks,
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
    }
    summary = {"episodes": code.episodes, "train_wall_time_s": code.wall_time_s, **code.summary()}
    save_run(folder, config, code.state_dict(), {"bler": [v.value for v in values], **summary})
    checkpoint.clear()
    return result


#: the training-state checkpoint of a trained column (removed once its result is saved).
TRAIN_STATE = "train_state.pt"
#: seconds between training-state checkpoints.
CHECKPOINT_EVERY_S = 60.0


def _note(line: str) -> None:
    print(f"note: {line}", file=sys.stderr)


RowFn = Callable[[Task, int], tuple[Estimate, dict]]
ColumnFn = Callable[[Task], TaskResult]

#: Column kinds computed row by row (each row an independent task).
ROW_KINDS: dict[str, RowFn] = {
    "LB": _lb,
    "OPT": _opt,
    "HAMMING": _hamming,
    "HAMMING_SOFT": _hamming,
    "SP59": _bound,
    "NORMAL_APPROX": _bound,
}
#: Kinds that are computed exactly (no Monte Carlo, so no ``_CI95`` column).
EXACT_KINDS = frozenset({"LB", "SP59", "NORMAL_APPROX"})
#: Column kinds computed for all rows at once (e.g. trained once, evaluated at every x).
COLUMN_KINDS: dict[str, ColumnFn] = {k: _learned_code for k in _CODING_METHODS}


def make_tasks(
    csv: CsvSpec,
    column: ColumnSpec,
    seed: int,
    fidelity: Fidelity,
    device: str,
    workdir: str = "results",
) -> list[Task]:
    """The tasks that compute ``column`` of ``csv``."""
    if not column.available:
        raise RuntimeError(f"column {column.name!r} needs {column.needs}")
    if column.split_rows and column.kind not in JOINT_KINDS:
        raise RuntimeError(f"column {column.name!r}: split_rows needs a joint-learning kind")
    rows = tuple(range(len(csv.points)))
    if column.kind in JOINT_KINDS and csv.x == "SNR":
        rows = rows[:: fidelity.joint_snr_stride]
    if column.kind in ROW_KINDS or column.split_rows:
        return [Task(csv, column, (i,), seed, fidelity, device, workdir) for i in rows]
    if column.kind in COLUMN_KINDS or column.kind in _grid_kinds():
        return [Task(csv, column, rows or (0,), seed, fidelity, device, workdir)]
    raise RuntimeError(f"no computation for column kind {column.kind!r}")


def _grid_kinds() -> tuple[str, ...]:
    from effcomm.experiments.grid_columns import GRID_KINDS

    return GRID_KINDS


def compute_task(task: Task) -> TaskResult:
    """Run one task (in this process or a worker)."""
    kind = task.column.kind
    if kind in _grid_kinds():
        from effcomm.experiments.grid_columns import grid_column

        return grid_column(task)
    if kind in COLUMN_KINDS:
        return COLUMN_KINDS[kind](task)
    pairs = [ROW_KINDS[kind](task, i) for i in task.rows]
    return TaskResult([p[0] for p in pairs], [p[1] for p in pairs])
