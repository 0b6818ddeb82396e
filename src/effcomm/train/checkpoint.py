"""Run directories: save a trained guided-robot run, load it back, re-evaluate it, play it.

A run directory holds

- ``config.json``: ``{"kind": "joint" | "separation", "train": <config dict>, ...}``;
- ``checkpoint.pt``: a dict of state dicts (loadable with ``torch.load(..., weights_only=True)``);
- ``result.json``: written last and atomically, so its presence means the run is complete.

``kind = "joint"``: one trained guide/scout team (a :class:`TrainedJoint` member);
``kind = "separation"``: a noiseless-DQN move table sent with Hamming(7,4) under ``"mapping"``
("HC" or "RC", with ``"rc_seed"``) over ``"channel"`` with transition noise ``"delta"``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from effcomm import runs
from effcomm.agents.nets import EnsembleMLP
from effcomm.baselines import HammingSeparation
from effcomm.codes import hc_mapping, rc_mapping
from effcomm.envs.guided_robot import GuidedRobotVecEnv
from effcomm.evaluation import EpisodeStats, episode_lengths
from effcomm.train.guided_robot import (
    ChannelSpec,
    JointConfig,
    TrainedJoint,
    config_from_dict,
    config_to_dict,
)

__all__ = [
    "LoadedRun",
    "evaluate_run",
    "load_run",
    "play_run",
    "save_joint",
    "save_run",
    "save_separation",
]


def _json_default(o: Any) -> Any:
    if isinstance(o, float) and math.isinf(o):
        return "inf"
    if hasattr(o, "tolist"):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def _jsonable(obj: Any) -> Any:
    """``obj`` with arrays and tensors turned into lists (as JSON will hold it)."""
    return json.loads(json.dumps(obj, default=_json_default))


def save_run(
    run_dir: str | Path,
    config: dict[str, Any],
    state: dict[str, dict[str, torch.Tensor]],
    result: dict[str, Any],
) -> Path:
    """Write ``config.json``, ``checkpoint.pt`` and, last, ``result.json`` (each atomically).

    Args:
        run_dir: created if missing.
        config: JSON-ready description of the run (see the module docstring).
        state: name -> state dict of tensors.
        result: JSON-ready metrics.

    Returns:
        ``run_dir`` as a :class:`~pathlib.Path`.
    """
    cpu = {k: {n: t.detach().cpu() for n, t in sd.items()} for k, sd in state.items()}
    return runs.save_run(run_dir, _jsonable(config), cpu, _jsonable(result))


def save_joint(run_dir: str | Path, trained: TrainedJoint, result: dict[str, Any]) -> Path:
    """Save one trained team (``trained`` must have one member)."""
    if len(trained) != 1:
        raise ValueError(f"save one member at a time, got {len(trained)} members")
    config = {"kind": "joint", "train": config_to_dict(trained.config)}
    hist = {"episodes": trained.history.episodes, "steps": trained.history.steps}
    return save_run(run_dir, config, trained.state(), {**result, "history": hist})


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
) -> Path:
    """Save a separate-learning scheme: the ``[L^2, L^2]`` move table, its mapping and setting."""
    if mapping not in ("HC", "RC"):
        raise ValueError(f"mapping must be 'HC' or 'RC', got {mapping!r}")
    config = {
        "kind": "separation",
        "mapping": mapping,
        "rc_seed": rc_seed,
        "channel": config_to_dict_channel(channel),
        "delta": delta,
        "L": L,
        "t_max": t_max,
    }
    return save_run(run_dir, config, {"separation": {"policy": policy.long()}}, result)


def config_to_dict_channel(channel: ChannelSpec) -> dict[str, Any]:
    d = dict(channel.__dict__)
    if math.isinf(d["snr_db"]):
        d["snr_db"] = "inf"
    return d


@dataclass
class LoadedRun:
    """A run rebuilt from its directory.

    Attributes:
        config: the parsed ``config.json``.
        agent: :class:`TrainedJoint` (``kind="joint"``) or
            :class:`~effcomm.baselines.HammingSeparation`; both have ``act``-style calls
            (``agent.act(env)`` / ``agent(env)``).
        result: the parsed ``result.json`` (None if the run is incomplete).
    """

    config: dict[str, Any]
    agent: TrainedJoint | HammingSeparation
    result: dict[str, Any] | None

    def make_env(self, num_envs: int, seed: int | None = None) -> GuidedRobotVecEnv:
        """A fresh env of the run's setting."""
        if isinstance(self.agent, TrainedJoint):
            return self.agent.make_env(num_envs, seed)
        c = self.config
        ch = ChannelSpec(**{**c["channel"], "snr_db": float(c["channel"]["snr_db"])})
        return GuidedRobotVecEnv(
            num_envs, c["L"], c["delta"], c["t_max"], 7, ch.build(), "binary", seed=seed
        )

    def act(self, env: GuidedRobotVecEnv) -> torch.Tensor:
        """One greedy step of the run's guide -> channel -> scout chain: ``[N]`` moves."""
        if isinstance(self.agent, TrainedJoint):
            return self.agent.act(env)
        return self.agent(env)


def _ensemble_from_state(sd: dict[str, torch.Tensor]) -> EnsembleMLP:
    ws = sorted((k for k in sd if k.startswith("weights.")), key=lambda k: int(k.split(".")[1]))
    dims = [sd[ws[0]].shape[1]] + [sd[k].shape[2] for k in ws]
    net = EnsembleMLP(sd[ws[0]].shape[0], dims[0], dims[-1], dims[1:-1], init_std=None)
    net.load_state_dict(sd)
    return net


def load_run(run_dir: str | Path) -> LoadedRun:
    """Rebuild the trained agents of a run directory written by :func:`save_run`."""
    run_dir = Path(run_dir)
    if not (run_dir / "config.json").is_file():
        raise FileNotFoundError(f"{run_dir} has no config.json")
    config = json.loads((run_dir / "config.json").read_text())
    state = torch.load(run_dir / "checkpoint.pt", weights_only=True)
    result_path = run_dir / "result.json"
    result = json.loads(result_path.read_text()) if result_path.is_file() else None
    kind = config.get("kind")
    if kind == "joint":
        cfg = config_from_dict(config["train"])
        if not isinstance(cfg, JointConfig):
            raise ValueError(f"{run_dir}: a joint run needs a JointConfig")
        agent: TrainedJoint | HammingSeparation = TrainedJoint(
            cfg, _ensemble_from_state(state["guide"]), _ensemble_from_state(state["scout"])
        )
    elif kind == "separation":
        mapping = hc_mapping() if config["mapping"] == "HC" else rc_mapping(config["rc_seed"])
        agent = HammingSeparation(state["separation"]["policy"], mapping)
    else:
        raise ValueError(f"{run_dir}: unknown run kind {kind!r}")
    return LoadedRun(config, agent, result)


def evaluate_run(run_dir: str | Path, episodes: int = 10_000, seed: int = 0) -> EpisodeStats:
    """Greedy evaluation of a saved run on ``episodes`` fresh episodes from ``seed``."""
    run = load_run(run_dir)
    return episode_lengths(run.make_env(episodes, seed), run.act)


def play_run(run_dir: str | Path, episodes: int = 3, seed: int = 0) -> str:
    """Text of ``episodes`` greedy episodes of a saved run (see :mod:`effcomm.play`)."""
    from effcomm.play import play_episodes

    run = load_run(run_dir)
    return play_episodes(run.agent, run.make_env(1, seed), episodes)
