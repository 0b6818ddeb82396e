"""A finished :func:`~effcomm.comm.train.train_independent` run folder, loaded back.

``load_run(path)`` gives the trained learners, the settings, and a factory of the wrapped env
they were trained on, so a run can be evaluated (``effcomm eval RUN``) or trained on further.
"""

from __future__ import annotations

import copy
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pettingzoo import ParallelEnv

from effcomm.channels.base import Channel
from effcomm.comm.learner import IndependentLearner, LearnerConfig
from effcomm.comm.specs import build_channel, load_factory_spec
from effcomm.comm.train import TRAINER, add_team_returns, evaluate_records
from effcomm.comm.wrapper import with_noisy_comm
from effcomm.runs import RunError
from effcomm.runs import load_run as load_run_folder
from effcomm.stats import Estimate, mean_estimate

__all__ = ["LoadedRun", "is_comm_run", "is_ppo_run", "load_run"]

#: the ``trainer`` of :mod:`effcomm.comm.torchrl_ppo` runs (not imported: that module is
#: optional in spirit, torchrl being an extra).
PPO_TRAINER = "effcomm.comm.torchrl_ppo.train_ppo"

_LEARNER_FIELDS = {f for f in LearnerConfig.__dataclass_fields__}


def _trainer(run_dir: str | Path) -> str | None:
    try:
        config = json.loads((Path(run_dir) / "config.json").read_text())
    except (OSError, ValueError):
        return None
    return config.get("trainer") if isinstance(config, dict) else None


def is_ppo_run(run_dir: str | Path) -> bool:
    """True when ``run_dir/config.json`` was written by
    :func:`~effcomm.comm.torchrl_ppo.train_ppo` (``effcomm train --algo ippo|mappo``)."""
    return _trainer(run_dir) == PPO_TRAINER


def is_comm_run(run_dir: str | Path) -> bool:
    """True when ``run_dir/config.json`` was written by ``train_independent``."""
    try:
        config = json.loads((Path(run_dir) / "config.json").read_text())
    except (OSError, ValueError):
        return False
    return isinstance(config, dict) and config.get("trainer") == TRAINER


@dataclass
class LoadedRun:
    """A finished run of :func:`~effcomm.comm.train.train_independent`.

    Attributes:
        path: the run folder.
        config: its ``config.json`` (settings of the env, channel, learners and loop).
        result: its ``result.json``.
        learners: agent -> :class:`IndependentLearner` with the trained weights.
        channel: the channel, rebuilt from ``config["channel_spec"]`` unless given (None: no
            channel); each env of :meth:`make_env` gets a copy.
        env_factory: makes the original env (``config["env"]`` with ``config["env_kwargs"]``).
    """

    path: Path
    config: dict[str, Any]
    result: dict[str, Any]
    learners: dict[str, IndependentLearner]
    channel: Channel | None
    env_factory: Callable[[], ParallelEnv]

    def make_env(self) -> ParallelEnv:
        """A fresh env as the run was trained on: the original env, wrapped with a fresh copy
        of the channel (unwrapped when the run had no channel)."""
        env = self.env_factory()
        if self.channel is None:
            return env
        c = self.config
        channel = copy.deepcopy(self.channel)
        topology = (
            c["topology"] if isinstance(c["topology"], str) else [tuple(p) for p in c["topology"]]
        )
        signal = "binary" if c["algo"] == "dqn" else "real"
        return with_noisy_comm(env, channel, c["M"], signal, topology, bool(c.get("mask")))

    def evaluate(self, episodes: int, seed: int = 12345) -> dict[str, Estimate]:
        """Greedy returns of fresh episodes: ``"return"`` (the mean over agents),
        ``"return/<agent>"`` and ``"team/<team>"`` (declared teams), each with its 95%
        half-width."""
        records = evaluate_records(
            self.make_env, self.learners, episodes, seed, int(self.config["num_envs"])
        )
        rows = add_team_returns(records, self.config.get("teams") or {})
        return {k: mean_estimate(np.array([r[k] for r in rows])) for k in rows[0]}


def load_run(
    path: str | Path,
    env_factory: Callable[[], ParallelEnv] | None = None,
    channel: Channel | None = None,
) -> LoadedRun:
    """Load a finished ``train_independent`` / ``effcomm train`` run folder.

    Args:
        path: the run folder (its ``--out``).
        env_factory: the original env's factory, for a run whose env was not importable
            (``config.json``'s ``env_kwargs`` is null then); default: rebuilt from the config.
        channel: the channel, for a run whose channel has no text form (one with its own
            ``seed=``, for example); default: rebuilt from ``config["channel_spec"]``.

    Returns:
        A :class:`LoadedRun`.

    Raises:
        effcomm.runs.RunError: (a ``ValueError``) saying what is wrong: not a finished run,
            not a ``train_independent`` run, custom learners, or an env or channel that
            cannot be rebuilt.
    """
    path = Path(path)
    config, state, result = load_run_folder(path)
    if config.get("trainer") == PPO_TRAINER:
        raise RunError(
            f"{path} is a run of `effcomm train --algo ippo|mappo`: load it with "
            "effcomm.comm.torchrl_ppo.load_ppo_run"
        )
    if config.get("trainer") != TRAINER:
        raise RunError(f"{path} is not a run of `effcomm train` (train_independent)")
    if config.get("custom_learners"):
        raise RunError(
            f"{path} was trained with learners of your own for {config['custom_learners']}; "
            "rebuild them and load their state from checkpoint.pt"
        )
    if env_factory is None:
        if config.get("env_kwargs") is None:
            raise RunError(
                f"{path}: the env factory {config['env']!r} cannot be imported; pass env_factory="
            )
        try:
            env_factory = load_factory_spec(config["env"], config["env_kwargs"])
        except ValueError as e:
            raise RunError(f"{path}: {e}") from None
    spec = config.get("channel_spec")
    if channel is None and spec is None:
        raise RunError(f"{path}: the channel {config['channel']} has no text form; pass channel=")
    if channel is None and spec != "none":
        channel = build_channel(spec)
    run = LoadedRun(path, config, result, {}, channel, env_factory)
    learner_cfg = LearnerConfig(
        **{
            k: tuple(v) if k == "hidden" else v
            for k, v in config["learner"].items()
            if k in _LEARNER_FIELDS
        }
    )
    env = run.make_env()
    for agent in env.possible_agents:
        if agent not in state:
            raise RunError(f"{path}/checkpoint.pt has no learner for agent {agent!r}")
        learner = IndependentLearner(
            env.observation_space(agent), env.action_space(agent), config["algo"], learner_cfg
        )
        try:
            learner.load_state_dict(state[agent])
        except ValueError as e:
            raise RunError(f"{path}: agent {agent!r}: {e}") from None
        run.learners[agent] = learner
    env.close()
    return run
