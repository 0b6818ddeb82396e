"""Trained guided-robot columns: joint learning (BINARY, REAL and their opt-in HAMMING SCOUT
recipes, REAL (MAX TARGET, HAMMING SCOUT)), separate
learning (HAMMING (HC), HAMMING (RC)) and the training curves of mdp_convergence.

Every row of a CSV is one member of one ensemble, trained together
(:func:`effcomm.train.guided_robot.train_joint`), then evaluated greedily on fresh episodes; a
column of ``split_rows`` trains a one-member ensemble per row, each its own task. The
noiseless DQN of separate learning is trained once per (delta, fidelity, seed) and kept in
``OUT/runs/noiseless_dqn/``, so HC, RC and every channel point share it.

:func:`joint_config` and :func:`noiseless_config` are the configs these columns train, used by
the training and by the trainer revisions' guard (tests/train/test_revisions.py).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from effcomm.baselines.separation import HammingSeparation
from effcomm.channels import ChannelSpec
from effcomm.codes import hc_mapping, rc_mapping
from effcomm.envs import GuidedRobotVecEnv
from effcomm.evaluation import episode_lengths
from effcomm.experiments.registry import JOINT_KINDS, SEPARATION_KINDS
from effcomm.experiments.tasks import (
    CHECKPOINT_EVERY_S,
    GRID_L,
    GRID_T_MAX,
    TRAIN_STATE,
    Task,
    TaskResult,
    channel_spec,
    make_channel,
    note,
    run_dir,
    task_folder,
)
from effcomm.runs import Checkpointer, MetricsLog, config_hash, is_finished
from effcomm.seeding import joined_seed
from effcomm.stats import Estimate
from effcomm.train import guided_robot as gr

__all__ = [
    "CONVERGENCE_TEAMS",
    "GRID_KINDS",
    "grid_column",
    "joint_config",
    "noiseless_config",
    "noiseless_folder",
    "noiseless_tables",
    "train_joint_rows",
    "trainer_key",
]

#: mdp_convergence: column -> (guide, channel), the paper's legend.
CONVERGENCE_TEAMS = {
    "BPSK BSC": ("binary", ChannelSpec("bsc", p_e=0.05)),
    "REAL AWGN": ("real", ChannelSpec("awgn", snr_db=10.0)),
    "BPSK AWGN": ("binary", ChannelSpec("awgn", snr_db=10.0)),
}
GRID_KINDS = (*JOINT_KINDS, *sorted(SEPARATION_KINDS), *CONVERGENCE_TEAMS)


def _seed(task: Task, *parts: object) -> int:
    return joined_seed(task.seed, *parts, bits=31)


def joint_config(task: Task) -> gr.JointConfig:
    """The joint-learning config of a task of a :data:`JOINT_KINDS` column (its rows as
    ensemble members) or of an mdp_convergence team."""
    if task.column.name in CONVERGENCE_TEAMS:
        guide, spec = CONVERGENCE_TEAMS[task.column.name]
        return gr.default_joint_config(
            task.fidelity, channels=(spec,), deltas=(0.0,), guide=guide, M=7,
            seed=_seed(task, task.csv.file, task.column.name),
        )  # fmt: skip
    csv, rows = task.csv, task.rows
    kind = JOINT_KINDS[task.column.kind]
    # a split column's rows are separate tasks: each its own seed, not the same one
    name = task.column.seed_name or task.column.name
    where = (csv.file, name, *(rows if task.column.split_rows else ()))
    return gr.default_joint_config(
        task.fidelity,
        channels=tuple(channel_spec(csv, r) for r in rows),
        deltas=(task.delta,),
        guide=kind.guide,
        M=csv.M,
        seed=_seed(task, *where),
        real_recipe=kind.real_recipe,
        scout_recipe=kind.scout_recipe,
        noise_curriculum=kind.noise_curriculum,
        scout_updates=kind.scout_updates,
        alternation_rounds=kind.alternation_rounds,
    )


def noiseless_config(task: Task) -> gr.NoiselessConfig:
    """The config of the noiseless DQN that a HAMMING (HC/RC) task uses."""
    return gr.default_noiseless_config(
        task.fidelity, deltas=(task.delta,), seed=_seed(task, "noiseless", task.delta)
    )


def trainer_key(task: Task) -> dict[str, Any]:
    """What the cache key says of the trainer: its name and revision."""
    if task.column.kind in SEPARATION_KINDS:
        return {"trainer": "guided_robot.noiseless", "revision": gr.NOISELESS_REVISION}
    return {"trainer": "guided_robot.joint", "revision": gr.JOINT_REVISION}


def _evaluate(act, env_of_row, rows) -> TaskResult:
    values, infos = [], []
    for row in rows:
        stats = episode_lengths(env_of_row(row), act(row))
        values.append(stats.mean)
        infos.append({"truncated": stats.truncated})
    return TaskResult(values, infos)


def _train(trainer, cfg, folder: Path | None):
    """``trainer(cfg)``; with a ``folder``, checkpointed there (``train_state.pt``, resumed
    if its tag matches ``cfg``'s hash) and logged to its ``metrics.csv``."""
    if folder is None:
        return trainer(cfg)
    ckpt = Checkpointer(folder / TRAIN_STATE, every_s=CHECKPOINT_EVERY_S,
                        tag=config_hash(gr.config_to_dict(cfg)), on_note=note)  # fmt: skip
    metrics = MetricsLog(folder)
    try:
        return trainer(cfg, checkpoint=ckpt, metrics=metrics)
    finally:
        metrics.close()


def train_joint_rows(task: Task, resumable: bool = False) -> list[gr.TrainedJoint]:
    """Train the joint teams of ``task.rows`` as one ensemble: the ``TrainedJoint`` members.

    With ``resumable``, the training state is checkpointed in the task's folder
    (``train_state.pt``, removed by the caller once the result is saved) and an interrupted
    training resumes from it; ``metrics.csv`` logs the training curve.
    """
    trained = _train(gr.train_joint, joint_config(task), task_folder(task) if resumable else None)
    return [trained[i] for i in range(len(task.rows))]


def _joint(task: Task) -> TaskResult:
    csv, rows = task.csv, task.rows
    members = train_joint_rows(task, resumable=True)
    episodes = task.fidelity.eval_episodes

    def env_of_row(row: int):
        return members[rows.index(row)].make_env(episodes, seed=task.rng_seed(row))

    result = _evaluate(lambda row: members[rows.index(row)].act, env_of_row, rows)
    for row, est, info in zip(rows, result.values, result.infos, strict=True):
        member = members[rows.index(row)]
        gr.save_joint(
            run_dir(task) / f"row{row}",  # = task_folder(task) for a split column
            member,
            {"mean_steps": est.value, "ci95": est.ci95, "episodes": est.n, **info,
             "x": csv.points[row], "wall_seconds": member.wall_seconds},
        )  # fmt: skip
    (task_folder(task) / TRAIN_STATE).unlink(missing_ok=True)  # the result is saved
    return result


def noiseless_folder(task: Task) -> Path:
    """Where the noiseless DQN of a HAMMING (HC/RC) task is kept, shared by HC, RC and every
    channel point: ``OUT/runs/noiseless_dqn/<fidelity>-s<seed>-delta<delta>``."""
    name = f"{task.fidelity.name}-s{task.seed}-delta{task.delta:g}"
    return Path(task.workdir) / "runs" / "noiseless_dqn" / name


def noiseless_tables(task: Task) -> torch.Tensor:
    """``[L^2, L^2]`` greedy moves of the noiseless DQN for ``task.delta`` (trained or loaded)."""
    folder = noiseless_folder(task)
    if is_finished(folder):
        return gr.load_trained(folder).agent.policy
    trained = _train(gr.train_noiseless_dqn, noiseless_config(task), folder)
    table = trained.tables[0]
    gr.save_separation(folder, table, "HC", ChannelSpec("noiseless"), task.delta,
                       {"wall_seconds": trained.wall_seconds}, L=GRID_L,
                       t_max=GRID_T_MAX)  # fmt: skip
    (folder / TRAIN_STATE).unlink(missing_ok=True)  # the run is saved
    return table


def _separate(task: Task) -> TaskResult:
    mapping = hc_mapping() if task.column.mapping == "HC" else rc_mapping(task.seed)
    scheme = HammingSeparation(noiseless_tables(task), mapping,
                               soft=task.column.kind == "HAMMING_SOFT_DQN")  # fmt: skip

    def env_of_row(row: int):
        return GuidedRobotVecEnv(
            task.fidelity.eval_episodes, L=GRID_L, delta=task.delta, t_max=GRID_T_MAX,
            M=task.csv.M, channel=make_channel(task.csv, row), seed=task.rng_seed(row),
        )  # fmt: skip

    return _evaluate(lambda row: scheme, env_of_row, task.rows)


def _convergence(task: Task) -> TaskResult:
    trained = _train(gr.train_joint, joint_config(task), run_dir(task))
    (run_dir(task) / TRAIN_STATE).unlink(missing_ok=True)  # the curve goes into the result
    xs = [float(e) for e in trained.history.episodes]
    values = [Estimate(float(s[0]), float("nan"), 0) for s in trained.history.steps]
    return TaskResult(values, [{} for _ in values], xs)


def grid_column(task: Task) -> TaskResult:
    """Compute a trained grid-world column (all its rows)."""
    if task.column.name in CONVERGENCE_TEAMS:
        return _convergence(task)
    if task.column.kind in JOINT_KINDS:
        return _joint(task)
    return _separate(task)
