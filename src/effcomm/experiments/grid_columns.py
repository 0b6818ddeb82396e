"""Trained guided-robot columns: joint learning (BINARY, REAL, REAL (MAX TARGET)), separate
learning (HAMMING (HC), HAMMING (RC)) and the training curves of mdp_convergence.

Every row of a CSV is one member of one ensemble, trained together
(:func:`effcomm.train.guided_robot.train_joint`), then evaluated greedily on fresh episodes; a
column of ``split_rows`` trains a one-member ensemble per row, each its own task. The
noiseless DQN of separate learning is trained once per (delta, fidelity, seed) and kept in
``OUT/runs/noiseless_dqn/``, so HC, RC and every channel point share it.
"""

from __future__ import annotations

import sys
from pathlib import Path

import torch

from effcomm.baselines.separation import HammingSeparation
from effcomm.codes import hc_mapping, rc_mapping
from effcomm.evaluation import episode_lengths
from effcomm.experiments.points import (
    GRID_L,
    GRID_T_MAX,
    TRAIN_STATE,
    Task,
    TaskResult,
    make_channel,
    run_dir,
    task_folder,
)
from effcomm.experiments.registry import JOINT_KINDS
from effcomm.runs import is_finished
from effcomm.seeding import joined_seed
from effcomm.stats import Estimate

__all__ = ["GRID_KINDS", "channel_spec", "grid_column", "noiseless_tables", "train_joint_rows"]

#: mdp_convergence: column -> (guide, channel kind, parameter), the paper's legend.
_CONVERGENCE = {
    "BPSK BSC": ("binary", "bsc", 0.05),
    "REAL AWGN": ("real", "awgn", 10.0),
    "BPSK AWGN": ("binary", "awgn", 10.0),
}


def channel_spec(csv, row: int):
    """The trainer's by-value description of row ``row``'s channel."""
    from effcomm.train.guided_robot import ChannelSpec

    x = csv.points[row]
    if csv.channel == "bsc":
        return ChannelSpec("bsc", p_e=x)
    if csv.channel == "awgn":
        return ChannelSpec("awgn", snr_db=x)
    return ChannelSpec("bn", snr_db=x, p_b=csv.p_b, sigma_b=2.0)


def _evaluate(task: Task, act, env_of_row, rows) -> TaskResult:
    values, infos = [], []
    for row in rows:
        env = env_of_row(row)
        stats = episode_lengths(env, act(row))
        values.append(stats.mean)
        infos.append({"truncated": stats.truncated})
    return TaskResult(values, infos)


#: seconds between training-state checkpoints of a joint-learning column (resume after a kill).
CHECKPOINT_EVERY_S = 120.0


def train_joint_rows(task: Task, resumable: bool = False):
    """Train the joint teams of ``task.rows`` as one ensemble: the ``TrainedJoint`` members.

    With ``resumable``, the training state is checkpointed in the task's folder
    (``train_state.pt``, removed by the caller once the result is saved) and an interrupted
    training resumes from it; ``metrics.csv`` logs the training curve.
    """
    from effcomm.train.guided_robot import default_joint_config, train_joint

    csv, rows = task.csv, task.rows
    guide, recipe = JOINT_KINDS[task.column.kind]
    # a split column's rows are separate tasks: each its own seed, not the same one
    where = (csv.file, task.column.name, *(rows if task.column.split_rows else ()))
    cfg = default_joint_config(
        task.fidelity.name,
        channels=tuple(channel_spec(csv, r) for r in rows),
        deltas=(task.delta,),
        guide=guide,
        M=csv.M,
        seed=joined_seed(task.seed, *where),
        real_recipe=recipe,
    )
    trained = _train(train_joint, cfg, task_folder(task) if resumable else None)
    return [trained[i] for i in range(len(rows))]


def _train(trainer, cfg, folder: Path | None):
    """``trainer(cfg)``; with a ``folder``, checkpointed there (``train_state.pt``, resumed
    if its tag matches ``cfg``'s hash) and logged to its ``metrics.csv``."""
    from effcomm.runs import Checkpointer, MetricsLog, config_hash
    from effcomm.train.guided_robot import config_to_dict

    if folder is None:
        return trainer(cfg)
    ckpt = Checkpointer(folder / TRAIN_STATE, every_s=CHECKPOINT_EVERY_S,
                        tag=config_hash(config_to_dict(cfg)), on_note=_note)  # fmt: skip
    metrics = MetricsLog(folder)
    try:
        return trainer(cfg, checkpoint=ckpt, metrics=metrics)
    finally:
        metrics.close()


def _note(line: str) -> None:
    print(f"note: {line}", file=sys.stderr)


def _joint(task: Task) -> TaskResult:
    from effcomm.train.checkpoint import save_joint

    csv, rows = task.csv, task.rows
    members = train_joint_rows(task, resumable=True)
    episodes = task.fidelity.eval_episodes

    def env_of_row(row: int):
        return members[rows.index(row)].make_env(episodes, seed=task.rng_seed(row))

    result = _evaluate(task, lambda row: members[rows.index(row)].act, env_of_row, rows)
    for row, est, info in zip(rows, result.values, result.infos, strict=True):
        member = members[rows.index(row)]
        save_joint(
            run_dir(task) / f"row{row}",  # = task_folder(task) for a split column
            member,
            {"mean_steps": est.value, "ci95": est.ci95, "episodes": est.n, **info,
             "x": csv.points[row], "wall_seconds": member.wall_seconds},
        )  # fmt: skip
    (task_folder(task) / TRAIN_STATE).unlink(missing_ok=True)  # the result is saved
    return result


def noiseless_tables(task: Task) -> torch.Tensor:
    """``[L^2, L^2]`` greedy moves of the noiseless DQN for ``task.delta`` (trained or loaded)."""
    from effcomm.train.checkpoint import load_run, save_separation
    from effcomm.train.guided_robot import (
        ChannelSpec,
        default_noiseless_config,
        train_noiseless_dqn,
    )

    folder = Path(task.workdir) / "runs" / "noiseless_dqn"
    folder = folder / f"{task.fidelity.name}-s{task.seed}-delta{task.delta:g}"
    if is_finished(folder):
        return load_run(folder).agent.policy
    cfg = default_noiseless_config(
        task.fidelity.name,
        deltas=(task.delta,),
        seed=joined_seed(task.seed, "noiseless", task.delta),
    )
    trained = _train(train_noiseless_dqn, cfg, folder)
    table = trained.tables[0]
    save_separation(folder, table, "HC", ChannelSpec("noiseless"), task.delta,
                    {"wall_seconds": trained.wall_seconds}, L=GRID_L, t_max=GRID_T_MAX)  # fmt: skip
    (folder / TRAIN_STATE).unlink(missing_ok=True)  # the run is saved
    return table


def _separate(task: Task) -> TaskResult:
    from effcomm.envs import GuidedRobotVecEnv

    mapping = hc_mapping() if task.column.mapping == "HC" else rc_mapping(task.seed)
    scheme = HammingSeparation(noiseless_tables(task), mapping)

    def env_of_row(row: int):
        return GuidedRobotVecEnv(
            task.fidelity.eval_episodes, L=GRID_L, delta=task.delta, t_max=GRID_T_MAX,
            M=task.csv.M, channel=make_channel(task.csv, row), seed=task.rng_seed(row),
        )  # fmt: skip

    return _evaluate(task, lambda row: scheme, env_of_row, task.rows)


def _convergence(task: Task) -> TaskResult:
    from effcomm.train.guided_robot import ChannelSpec, default_joint_config, train_joint

    guide, kind, x = _CONVERGENCE[task.column.name]
    spec = ChannelSpec(kind, p_e=x) if kind == "bsc" else ChannelSpec(kind, snr_db=x)
    cfg = default_joint_config(
        task.fidelity.name, channels=(spec,), deltas=(0.0,), guide=guide, M=7,
        seed=joined_seed(task.seed, task.csv.file, task.column.name),
    )  # fmt: skip
    trained = _train(train_joint, cfg, run_dir(task))
    (run_dir(task) / TRAIN_STATE).unlink(missing_ok=True)  # the curve goes into the result
    xs = [float(e) for e in trained.history.episodes]
    values = [Estimate(float(s[0]), float("nan"), 0) for s in trained.history.steps]
    return TaskResult(values, [{} for _ in values], xs)


def grid_column(task: Task) -> TaskResult:
    """Compute a trained grid-world column (all its rows)."""
    if task.column.name in _CONVERGENCE:
        return _convergence(task)
    if task.column.kind in JOINT_KINDS:
        return _joint(task)
    return _separate(task)


GRID_KINDS = (*JOINT_KINDS, "HAMMING_DQN", *_CONVERGENCE)
