"""A trained guided-robot run in its run folder (:mod:`effcomm.runs`): save it, load it back,
re-evaluate it, play it.

``config.json`` holds ``{"kind": "joint" | "separation", ...}``:

- ``"joint"``: one trained guide/scout team (a :class:`TrainedJoint` member), its config under
  ``"train"``;
- ``"separation"``: a noiseless-DQN move table sent with Hamming(7,4) under ``"mapping"``
  ("HC" or "RC", with ``"rc_seed"``) over ``"channel"`` (a
  :meth:`~effcomm.channels.ChannelSpec.to_dict`) with transition noise ``"delta"``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from effcomm import runs
from effcomm.agents.nets import EnsembleMLP
from effcomm.baselines import HammingSeparation
from effcomm.channels.spec import ChannelSpec
from effcomm.codes import hc_mapping, rc_mapping
from effcomm.envs.guided_robot import GuidedRobotVecEnv
from effcomm.evaluation import EpisodeStats, episode_lengths
from effcomm.play import play_episodes
from effcomm.train.guided_robot.config import JointConfig, config_from_dict, config_to_dict
from effcomm.train.guided_robot.trained import TrainedJoint

__all__ = [
    "LoadedRun",
    "evaluate_run",
    "load_trained",
    "play_run",
    "save_joint",
    "save_separation",
]


def save_joint(run_dir: str | Path, trained: TrainedJoint, result: dict[str, Any]) -> Path:
    """Save one trained team (``trained`` must have one member)."""
    if len(trained) != 1:
        raise ValueError(f"save one member at a time, got {len(trained)} members")
    config = {"kind": "joint", "train": config_to_dict(trained.config)}
    hist = {"episodes": trained.history.episodes, "steps": trained.history.steps}
    return runs.save_run(run_dir, config, trained.state(), {**result, "history": hist})


def save_separation(
    run_dir: str | Path,
    policy: torch.Tensor,
    mapping: str,
    channel: ChannelSpec,
    delta: float,
    result: dict[str, Any],
    L: int = 8,
    t_max: int = 200,
    rc_seed: int = 0,
    M: int = 7,
) -> Path:
    """Save a separate-learning scheme: the ``[L^2, L^2]`` move table, its mapping and setting
    (``M``: channel uses, 7 for Hamming(7,4))."""
    if mapping not in ("HC", "RC"):
        raise ValueError(f"mapping must be 'HC' or 'RC', got {mapping!r}")
    config = {
        "kind": "separation",
        "mapping": mapping,
        "rc_seed": rc_seed,
        "channel": channel.to_dict(),
        "delta": delta,
        "L": L,
        "t_max": t_max,
        "M": M,
    }
    return runs.save_run(run_dir, config, {"separation": {"policy": policy.long()}}, result)


@dataclass
class LoadedRun:
    """A run rebuilt from its folder.

    Attributes:
        config: the parsed ``config.json``.
        agent: :class:`TrainedJoint` (``kind="joint"``) or
            :class:`~effcomm.baselines.HammingSeparation`; both have ``act``-style calls
            (``agent.act(env)`` / ``agent(env)``).
        result: the parsed ``result.json``.
    """

    config: dict[str, Any]
    agent: TrainedJoint | HammingSeparation
    result: dict[str, Any]

    def make_env(self, num_envs: int, seed: int | None = None) -> GuidedRobotVecEnv:
        """A fresh env of the run's setting."""
        if isinstance(self.agent, TrainedJoint):
            return self.agent.make_env(num_envs, seed)
        c = self.config
        channel = ChannelSpec.from_dict(c["channel"]).build()
        M = c.get("M", 7)  # written since M became a field; Hamming(7,4) before
        return GuidedRobotVecEnv(
            num_envs, c["L"], c["delta"], c["t_max"], M, channel, "binary", seed=seed
        )

    def act(self, env: GuidedRobotVecEnv) -> torch.Tensor:
        """One greedy step of the run's guide -> channel -> scout chain: ``[N]`` moves."""
        if isinstance(self.agent, TrainedJoint):
            return self.agent.act(env)
        return self.agent(env)

    def evaluate(self, episodes: int = 10_000, seed: int = 0) -> EpisodeStats:
        """Greedy evaluation on ``episodes`` fresh episodes from ``seed``."""
        return episode_lengths(self.make_env(episodes, seed), self.act)

    def play(self, episodes: int = 3, seed: int = 0) -> str:
        """Text of ``episodes`` greedy episodes (see :mod:`effcomm.play`)."""
        return play_episodes(self.agent, self.make_env(1, seed), episodes)


def _ensemble_from_state(sd: dict[str, torch.Tensor]) -> EnsembleMLP:
    ws = sorted((k for k in sd if k.startswith("weights.")), key=lambda k: int(k.split(".")[1]))
    dims = [sd[ws[0]].shape[1]] + [sd[k].shape[2] for k in ws]
    net = EnsembleMLP(sd[ws[0]].shape[0], dims[0], dims[-1], dims[1:-1], init_std=None)
    net.load_state_dict(sd)
    return net


def load_trained(run_dir: str | Path) -> LoadedRun:
    """Rebuild the trained agents of a finished run folder.

    Raises:
        effcomm.runs.RunError: the folder is missing, unfinished or corrupt, or holds no
            guided-robot run.
    """
    config, state, result = runs.load_run(run_dir)
    kind = config.get("kind")
    try:
        if kind == "joint":
            cfg = config_from_dict(config["train"])
            if not isinstance(cfg, JointConfig):
                raise runs.RunError(f"{run_dir}: a joint run needs a JointConfig")
            agent: TrainedJoint | HammingSeparation = TrainedJoint(
                cfg, _ensemble_from_state(state["guide"]), _ensemble_from_state(state["scout"])
            )
        elif kind == "separation":
            mapping = hc_mapping() if config["mapping"] == "HC" else rc_mapping(config["rc_seed"])
            agent = HammingSeparation(state["separation"]["policy"], mapping)
        else:
            raise runs.RunError(f"{run_dir} is not a guided-robot run (kind {kind!r})")
    except (KeyError, TypeError, RuntimeError, IndexError) as e:
        raise runs.RunError(f"{run_dir} holds a corrupt run ({type(e).__name__}: {e})") from None
    return LoadedRun(config, agent, result)


def evaluate_run(run_dir: str | Path, episodes: int = 10_000, seed: int = 0) -> EpisodeStats:
    """Greedy evaluation of a saved run on ``episodes`` fresh episodes from ``seed``."""
    return load_trained(run_dir).evaluate(episodes, seed)


def play_run(run_dir: str | Path, episodes: int = 3, seed: int = 0) -> str:
    """Text of ``episodes`` greedy episodes of a saved run (see :mod:`effcomm.play`)."""
    return load_trained(run_dir).play(episodes, seed)
