"""IPPO and MAPPO from TorchRL on a game with noisy communication (the ``torchrl`` extra).

:func:`train_ppo` wraps ``env_factory()`` with :func:`~effcomm.comm.with_noisy_comm` (binary
messages, ``flatten=True``), hands it to TorchRL as ``PettingZooWrapper(env, use_mask=True,
categorical_actions=True)`` and trains it with TorchRL's own parts: one
``ClipPPOLoss`` with ``GAE`` per agent group, ``MultiAgentMLP`` actors and critics. TorchRL groups
the agents by the part of their name before ``_`` (``speaker_0`` -> group ``speaker``); the agents
of a group share one actor (and one critic). Batches are collected step by step as TorchRL's
``Collector`` collects them (the same batches, bit for bit), by a loop whose state a checkpoint can
hold.

- ``algo="ippo"``: each agent's critic sees its own observation, ``[..., n_g, D_g] ->
  [..., n_g, 1]``.
- ``algo="mappo"``: a centralised critic: each agent's value is computed from the joint
  observation of every agent of every group, ``[..., sum_h n_h D_h]`` broadcast to
  ``[..., n_g, sum_h n_h D_h] -> [..., n_g, 1]`` (the "concatenated local observations" critic of
  Yu et al., *The Surprising Effectiveness of PPO in Cooperative Multi-Agent Games*, 2022).

A flat sender's action is ``MultiDiscrete([n, 2, ..., 2])`` (its env action, then the ``M``
message bits; :mod:`effcomm.comm.flat`): the actor outputs ``n + 2M`` logits and the policy is
the product of one categorical per entry (:class:`MultiCategorical`); an agent with a
``Discrete(n)`` action gets ``n`` logits and one categorical.

After training the greedy policies (the mode of each categorical) are evaluated on fresh wrapped
envs, as :func:`~effcomm.comm.train.evaluate_records` does for the independent learners: the
episode ``return`` is each step's rewards averaged over the agents, summed over the episode.

A run with a folder saves its whole training state every ``checkpoint_batches`` batches and
resumes from it bit for bit (:func:`train_ppo`'s ``out``). :func:`load_ppo_run` reloads a
finished run's actors, env and settings.

Limits: binary messages only (``Discrete`` / ``MultiDiscrete`` actions); the steps of an agent
that has left the episode (TorchRL's mask is false) still enter its loss with zero observations,
so games where agents leave early are not handled exactly (in speaker-listener nobody leaves).

Example:
    >>> import functools
    >>> from effcomm.comm.torchrl_ppo import PPOConfig, train_ppo
    >>> from effcomm.envs import speaker_listener_v0
    >>> game = functools.partial(speaker_listener_v0.parallel_env, num_targets=4, max_cycles=4)
    >>> r = train_ppo(game, "bsc:0.1", "mappo", M=3, topology=[("speaker_0", "listener_0")],
    ...               config=PPOConfig(frames=800, eval_episodes=50))  # doctest: +SKIP
    >>> r.eval_return  # doctest: +SKIP
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import pickle
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import torch
from pettingzoo import ParallelEnv
from torch import Tensor, nn
from torch import distributions as D  # noqa: N812 - torch's own alias

from effcomm.channels.base import Channel
from effcomm.checks import (
    check_hidden,
    check_int,
    check_positive,
    check_probability,
    check_seed,
)
from effcomm.comm.specs import resolve_channel, run_config_head
from effcomm.comm.topology import TopologySpec
from effcomm.comm.train import open_run_folder
from effcomm.comm.wrapper import with_noisy_comm
from effcomm.runs import (
    Checkpointer,
    MetricsLog,
    config_hash,
    is_finished,
    save_run,
)
from effcomm.seeding import sequence_seed
from effcomm.stats import Estimate, mean_estimate

__all__ = [
    "ALGOS",
    "TRAINER",
    "LoadedPPORun",
    "MultiCategorical",
    "PPOConfig",
    "PPOProgress",
    "PPOResult",
    "evaluate_ppo_run",
    "load_ppo_run",
    "require_torchrl",
    "train_ppo",
]

PPOAlgo = Literal["ippo", "mappo"]
#: the algorithms of :func:`train_ppo`.
ALGOS: tuple[str, ...] = ("ippo", "mappo")
#: the ``trainer`` entry of a run folder's config.json.
TRAINER = "effcomm.comm.torchrl_ppo.train_ppo"
#: what to install when TorchRL is missing.
EXTRA_HINT = 'pip install -c constraints.txt -e ".[torchrl]"  (the effcomm[torchrl] extra)'


def require_torchrl() -> None:
    """Import TorchRL, or raise ``ModuleNotFoundError`` (an ``ImportError``) naming the
    ``torchrl`` extra; its ``name`` is the missing module's, as Python's own."""
    try:
        import tensordict  # noqa: F401
        import torchrl  # noqa: F401
    except ImportError as e:
        raise ModuleNotFoundError(
            f"IPPO / MAPPO need TorchRL, which is not installed: {EXTRA_HINT} ({e})",
            name=getattr(e, "name", None) or "torchrl",
        ) from None


@dataclass(frozen=True)
class PPOConfig:
    """Budget and hyperparameters of :func:`train_ppo` (the fields shared with
    :class:`~effcomm.comm.train.TrainConfig` and :class:`~effcomm.comm.learner.LearnerConfig`,
    ``lr``, ``gamma``, ``hidden``, ``eval_episodes`` and ``seed``, have their defaults)."""

    #: env steps to collect in all (every agent acts once per step), rounded up to whole batches.
    frames: int = 20_000
    #: env steps per collected batch (one PPO update per batch).
    frames_per_batch: int = 400
    #: passes of PPO over each batch.
    epochs: int = 4
    #: env steps per minibatch (<= frames_per_batch).
    minibatch_size: int = 100
    #: Adam learning rate of the actors and critics.
    lr: float = 1e-3
    #: discount factor.
    gamma: float = 0.9
    #: GAE's lambda.
    lmbda: float = 0.95
    #: PPO's clipping of the probability ratio, 1 +- clip_epsilon.
    clip_epsilon: float = 0.2
    #: weight of the entropy bonus.
    entropy_coef: float = 0.01
    #: gradient norm clip of each update.
    max_grad_norm: float = 1.0
    #: hidden widths of every actor and critic (Tanh).
    hidden: tuple[int, ...] = (64, 64)
    #: greedy evaluation episodes after training.
    eval_episodes: int = 500
    #: seed of the networks, the action sampling and the envs.
    seed: int = 0
    #: torch device of the networks and the loss: cpu, cuda or cuda:N (the env runs on the CPU).
    device: str = "cpu"
    #: collected batches between checkpoints of a run with a folder (0: none). A checkpoint
    #: holds the whole training state (networks, optimiser, RNGs, the env mid-episode), so a
    #: resumed run is bit for bit the uninterrupted one whatever this is.
    checkpoint_batches: int = 10

    def __post_init__(self) -> None:
        for name in ("frames", "frames_per_batch", "epochs", "minibatch_size", "eval_episodes"):
            check_int(name, getattr(self, name), 1)
        check_int("minibatch_size", self.minibatch_size, 1, self.frames_per_batch)
        check_int("checkpoint_batches", self.checkpoint_batches, 0)
        check_seed("seed", self.seed)
        for name in ("lr", "clip_epsilon", "max_grad_norm"):
            check_positive(name, getattr(self, name))
        check_positive("entropy_coef", self.entropy_coef, allow_zero=True)
        for name in ("gamma", "lmbda"):
            check_probability(name, getattr(self, name))
        check_hidden("hidden", self.hidden)
        d = str(self.device)
        if d != "cpu" and d != "cuda" and not (d.startswith("cuda:") and d[5:].isdigit()):
            raise ValueError(f"device must be cpu, cuda or cuda:N, got {self.device!r}")

    @property
    def batches(self) -> int:
        """Collected batches: ``ceil(frames / frames_per_batch)``."""
        return -(-self.frames // self.frames_per_batch)


@dataclass(frozen=True)
class PPOProgress:
    """What a ``progress`` callback of :func:`train_ppo` gets after each batch.

    Attributes:
        frames: env steps collected so far (of ``total``).
        total: the run's env steps (whole batches).
        episodes: training episodes finished so far.
        recent_return: mean training return of the last (up to) 100 finished episodes (NaN
            before the first one).
    """

    frames: int
    total: int
    episodes: int
    recent_return: float


@dataclass
class PPOResult:
    """What :func:`train_ppo` returns.

    Attributes:
        returns: ``[episodes]`` training episode returns, in the order episodes finished: each
            step's rewards averaged over the agents, summed over the episode.
        eval_return: greedy episode return (as ``returns``) with its 95% half-width.
        eval_agent_returns: agent -> greedy return of that agent.
        agent_returns: agent -> ``[episodes]`` its own training returns.
        actors: group -> its actor network, ``[..., n_g, D_g] -> [..., n_g, n_logits]``.
        critics: group -> its critic (a TensorDict module; ``mappo``: reads every group's
            observation).
        group_map: group -> its agents, as TorchRL's ``PettingZooWrapper`` made them.
        config: the run's settings, JSON-serialisable.
        frames: env steps collected.
        wall_s: training and evaluation time.
        train_s: training time alone (collection and updates).
    """

    returns: np.ndarray
    eval_return: Estimate
    eval_agent_returns: dict[str, Estimate]
    agent_returns: dict[str, np.ndarray]
    actors: dict[str, nn.Module]
    critics: dict[str, nn.Module]
    group_map: dict[str, list[str]]
    config: dict[str, Any]
    frames: int
    wall_s: float
    train_s: float = 0.0
    history: list[dict[str, float]] = field(default_factory=list)


class MultiCategorical(D.Distribution):
    """Independent categoricals, one per entry of a ``MultiDiscrete(nvec)`` action.

    Args:
        logits: ``[..., sum(nvec)]``, float: entry ``i``'s logits are the ``nvec[i]`` columns
            after those of entries ``0 .. i-1``.
        nvec: the number of values of each entry.

    ``sample()`` and ``mode`` are ``[..., len(nvec)]`` int64; ``log_prob(x)`` and
    ``entropy()`` are ``[...]``: sums over the entries.
    """

    arg_constraints: dict[str, Any] = {}  # noqa: RUF012 - torch.distributions' class attribute

    def __init__(self, logits: Tensor, nvec: Sequence[int]) -> None:
        self.nvec = tuple(int(n) for n in nvec)
        if logits.shape[-1] != sum(self.nvec):
            raise ValueError(f"logits must have {sum(self.nvec)} columns, got {logits.shape[-1]}")
        self.parts = [D.Categorical(logits=x) for x in logits.split(self.nvec, dim=-1)]
        super().__init__(logits.shape[:-1], torch.Size([len(self.nvec)]), validate_args=False)

    def sample(self, sample_shape: torch.Size | Sequence[int] = ()) -> Tensor:
        return torch.stack([d.sample(torch.Size(sample_shape)) for d in self.parts], dim=-1)

    def log_prob(self, value: Tensor) -> Tensor:
        return torch.stack(
            [d.log_prob(value[..., i]) for i, d in enumerate(self.parts)], dim=-1
        ).sum(-1)

    def entropy(self) -> Tensor:
        return torch.stack([d.entropy() for d in self.parts], dim=-1).sum(-1)

    @property
    def mode(self) -> Tensor:
        return torch.stack([d.logits.argmax(-1) for d in self.parts], dim=-1)

    @property
    def deterministic_sample(self) -> Tensor:
        return self.mode


class _JointCritic(nn.Module):
    """MAPPO's critic of one group: every group's observation ``[..., n_h, D_h]``, flattened and
    concatenated to ``[..., sum_h n_h D_h]``, broadcast to the group's ``n_g`` agents and fed to
    a ``MultiAgentMLP``: ``-> [..., n_g, 1]``."""

    def __init__(self, mlp: nn.Module, n_agents: int) -> None:
        super().__init__()
        self.mlp, self.n_agents = mlp, n_agents

    def forward(self, *obs: Tensor) -> Tensor:
        joint = torch.cat([o.flatten(-2) for o in obs], dim=-1)  # [..., sum_h n_h D_h]
        joint = joint.unsqueeze(-2).expand(*joint.shape[:-1], self.n_agents, joint.shape[-1])
        return self.mlp(joint)  # [..., n_g, 1]


def _action_layout(spec: Any, group: str) -> tuple[str, tuple[int, ...]]:
    """``("categorical", (n,))`` or ``("multi", nvec)`` of a group's action spec."""
    from torchrl.data import Categorical
    from torchrl.data import MultiCategorical as MultiCategoricalSpec

    if isinstance(spec, MultiCategoricalSpec):  # before Categorical, its base class
        nvec = spec.nvec
        nvec = nvec.reshape(-1, nvec.shape[-1])[0] if nvec.ndim > 1 else nvec
        return "multi", tuple(int(n) for n in nvec.tolist())
    if isinstance(spec, Categorical):
        return "categorical", (int(spec.space.n),)
    raise ValueError(
        f"group {group!r} has action spec {type(spec).__name__}; train_ppo takes Discrete and "
        "MultiDiscrete actions (binary messages)"
    )


def _check_starts(env: ParallelEnv) -> None:
    """``ValueError`` for a ``Discrete`` / ``MultiDiscrete`` action that does not start at 0."""
    for agent in env.possible_agents:
        start = getattr(env.action_space(agent), "start", None)
        if start is not None and np.any(np.asarray(start) != 0):
            raise ValueError(
                f"agent {agent!r}: actions starting at {start} are not supported by train_ppo"
            )


def _mlp(n_in: int, n_out: int, n_agents: int, cfg: PPOConfig, device: torch.device) -> nn.Module:
    from torchrl.modules import MultiAgentMLP

    return MultiAgentMLP(
        n_agent_inputs=n_in,
        n_agent_outputs=n_out,
        n_agents=n_agents,
        centralized=False,
        share_params=True,
        device=device,
        depth=len(cfg.hidden),
        num_cells=list(cfg.hidden),
        activation_class=nn.Tanh,
    )


def _episode_records(
    batch: Any, group_map: dict[str, list[str]], acc: dict[str, float]
) -> list[dict[str, float]]:
    """Finished episodes of a collected ``batch`` (``[T]``), as ``{"return": ..., "return/<agent>":
    ...}``; ``acc`` carries the running sums of an episode across batches."""
    agents = [a for g in group_map for a in group_map[g]]
    rewards = torch.cat(
        [batch["next", g, "reward"].reshape(batch.shape[0], -1) for g in group_map], dim=1
    ).cpu()  # [T, n_agents], in the order of `agents`
    done = batch["next", "done"].reshape(batch.shape[0]).cpu()  # [T]
    out = []
    for t in range(batch.shape[0]):
        for a, r in zip(agents, rewards[t].tolist(), strict=True):
            acc[a] = acc.get(a, 0.0) + r
        acc["return"] = acc.get("return", 0.0) + float(rewards[t].mean())
        if bool(done[t]):
            out.append({"return": acc["return"], **{f"return/{a}": acc[a] for a in agents}})
            acc.clear()
    return out


def _greedy_actions(
    actors: dict[str, nn.Module],
    layouts: dict[str, tuple[str, tuple[int, ...]]],
    group_map: dict[str, list[str]],
    obs: dict[str, Any],
    live: Sequence[str],
    device: torch.device,
) -> dict[str, Any]:
    """The mode of each live agent's policy: ``obs`` maps agent -> flat observation ``[D_g]``
    (an agent missing from it reads zeros); an action is an ``int`` (``Discrete``) or an int64
    array ``[len(nvec)]`` (``MultiDiscrete``)."""
    actions: dict[str, Any] = {}
    with torch.no_grad():
        for g, members in group_map.items():
            x = torch.stack(
                [
                    torch.as_tensor(obs[a], dtype=torch.float32)
                    if a in obs
                    else torch.zeros(actors[g].n_agent_inputs)
                    for a in members
                ]
            ).to(device)  # [n_g, D_g]
            logits = actors[g](x.unsqueeze(0))[0]  # [n_g, n_logits]
            kind, nvec = layouts[g]
            if kind == "categorical":
                act = logits.argmax(-1)  # [n_g]
            else:
                act = MultiCategorical(logits, nvec).mode  # [n_g, len(nvec)]
            for i, a in enumerate(members):
                if a in live:
                    actions[a] = int(act[i]) if kind == "categorical" else act[i].cpu().numpy()
    return actions


def _evaluate(
    make: Callable[[], ParallelEnv],
    actors: dict[str, nn.Module],
    layouts: dict[str, tuple[str, tuple[int, ...]]],
    group_map: dict[str, list[str]],
    episodes: int,
    seed: int,
    device: torch.device,
) -> list[dict[str, float]]:
    """Greedy episodes on a fresh env (first reset with ``sequence_seed(seed, 0, 1)``)."""
    env = make()
    agents = list(env.possible_agents)
    records = []
    obs, _ = env.reset(seed=sequence_seed(seed, 0, 1))
    for _ in range(episodes):
        ret, own = 0.0, dict.fromkeys(agents, 0.0)
        while env.agents:
            actions = _greedy_actions(actors, layouts, group_map, obs, env.agents, device)
            obs, rew, _, _, _ = env.step(actions)
            ret += float(np.mean(list(rew.values()))) if rew else 0.0
            for a, r in rew.items():
                own[a] += float(r)
        records.append({"return": ret, **{f"return/{a}": v for a, v in own.items()}})
        obs, _ = env.reset()
    env.close()
    return records


def train_ppo(
    env_factory: Callable[[], ParallelEnv],
    channel: Channel | str,
    algo: PPOAlgo = "mappo",
    M: int = 2,
    topology: TopologySpec = "broadcast",
    config: PPOConfig | None = None,
    out: str | Path | None = None,
    mask: bool = False,
    overwrite: bool = False,
    progress: Callable[[PPOProgress], None] | None = None,
    on_note: Callable[[str], None] | None = None,
) -> PPOResult:
    """Train IPPO or MAPPO (TorchRL) on ``env_factory()`` wrapped with ``channel``.

    Args:
        env_factory: makes the original (uncommunicating) PettingZoo ``ParallelEnv`` with
            ``Discrete`` actions; called once for training and once for evaluation.
        channel: the channel between agents (each env gets its own copy), or its text
            (``"bsc:0.1"``, :meth:`~effcomm.channels.ChannelSpec.parse`). Messages are binary
            (``signal="binary"``), ``M`` bits per step.
        algo: ``"ippo"`` (each agent's critic sees its own observation) or ``"mappo"`` (a
            centralised critic on the joint observation); module docstring.
        M: channel uses per message.
        topology: ``"broadcast"`` or ``(sender, receiver)`` pairs.
        config: budget, hyperparameters, seed and device.
        out: if given, a run folder, each file written atomically: ``config.json``,
            ``metrics.csv`` (one row per training episode: ``step``, ``return``,
            ``return/<agent>``; TensorBoard events in ``tb/`` when available), ``checkpoint.pt``
            (the actors' and critics' state dicts) and ``result.json`` (the greedy
            evaluation); while training, ``train_state.pt`` every ``config.checkpoint_batches``
            batches. A folder holding a checkpoint of the same settings resumes from it, bit
            for bit the uninterrupted run (also after kill -9): the checkpoint pickles the env
            mid-episode, so load only checkpoints of your own runs. Refused if it holds a
            finished run, unless ``overwrite``.
        mask: the wrapper's ``mask`` (``"heard"`` flags in the observations).
        overwrite: replace a finished run in ``out``.
        progress: called with a :class:`PPOProgress` after each batch.
        on_note: called with one line for events worth reporting (resuming, checkpoints).

    Returns:
        A :class:`PPOResult`. The same arguments give the same result on the same device (the
        global torch RNG, which TorchRL samples actions from, is seeded inside and restored
        after).

    Raises:
        ImportError: TorchRL is not installed (naming the ``torchrl`` extra).
        ValueError: naming the bad argument (``algo``, ``M``, ``channel``, ``config``,
            ``env_factory``, ``out``, ``device``, or the wrapper's).
    """
    cfg = config or PPOConfig()
    if not isinstance(cfg, PPOConfig):
        raise ValueError(f"config must be a PPOConfig, got {cfg!r}")
    if algo not in ALGOS:
        raise ValueError(f"algo must be 'ippo' or 'mappo', got {algo!r}")
    check_int("M", M, 1)
    if not callable(env_factory):
        raise ValueError(f"env_factory must be callable, got {env_factory!r}")
    channel = resolve_channel(channel, allow_none=False)
    device = torch.device(cfg.device)
    if device.type == "cuda" and not torch.cuda.is_available():
        raise ValueError(f"device {cfg.device!r}: no CUDA device (torch.cuda.is_available())")
    out_dir = None if out is None else Path(out)
    if out_dir is not None and is_finished(out_dir) and not overwrite:
        raise ValueError(
            f"out {str(out_dir)!r} holds a finished run; choose another folder or overwrite it "
            "(overwrite=True, `effcomm train --force`)"
        )
    require_torchrl()

    def make() -> ParallelEnv:
        env = env_factory()
        if not isinstance(env, ParallelEnv):
            raise ValueError(f"env_factory must return a PettingZoo ParallelEnv, got {env!r}")
        return with_noisy_comm(env, copy.deepcopy(channel), M, "binary", topology, mask, True)

    run_config = {
        **run_config_head(TRAINER, env_factory, channel, algo, M, topology, mask),
        **dataclasses.asdict(cfg),
    }
    run_config = json.loads(json.dumps(run_config, default=str))
    note = on_note or (lambda _line: None)
    metrics = ckpt = None
    if out_dir is not None:
        # the checkpoint period does not change the run, so a run resumes under another one
        tag = config_hash({k: v for k, v in run_config.items() if k != "checkpoint_batches"})
        metrics, ckpt = open_run_folder(out_dir, run_config, overwrite, tag, note)
    t0 = time.perf_counter()
    devices = [device] if device.type == "cuda" else []
    with torch.random.fork_rng(devices=devices):
        torch.manual_seed(cfg.seed)
        parts = _train(make, algo, cfg, device, progress, ckpt, metrics, note)
    train_s = time.perf_counter() - t0
    actors, critics, group_map, layouts, records, frames, history = parts
    for m in actors.values():
        m.eval()
    eval_records = _evaluate(make, actors, layouts, group_map, cfg.eval_episodes, cfg.seed, device)
    agents = [a for g in group_map for a in group_map[g]]

    def column(rows: list[dict[str, float]], key: str) -> np.ndarray:
        return np.array([r[key] for r in rows])

    result = PPOResult(
        returns=column(records, "return"),
        eval_return=mean_estimate(column(eval_records, "return")),
        eval_agent_returns={a: mean_estimate(column(eval_records, f"return/{a}")) for a in agents},
        agent_returns={a: column(records, f"return/{a}") for a in agents},
        actors=actors,
        critics=critics,
        group_map=group_map,
        config={**run_config, "group_map": group_map},
        frames=frames,
        wall_s=time.perf_counter() - t0,
        train_s=train_s,
        history=history,
    )
    if out_dir is not None:
        assert metrics is not None and ckpt is not None
        metrics.close()
        _save(out_dir, result)
        ckpt.clear()
    return result


def _collect(env: Any, policy: nn.Module, carrier: Any, steps: int, device: torch.device
             ) -> tuple[Any, Any]:  # fmt: skip
    """``steps`` env steps from ``carrier`` (the tensordict of the current observation, on the
    CPU): ``(batch [steps] on device, the next carrier)``. As TorchRL's ``Collector`` does: the
    policy samples (``ExplorationType.RANDOM``) and ``step_and_maybe_reset`` resets a finished
    episode."""
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    out = []
    with set_exploration_type(ExplorationType.RANDOM), torch.no_grad():
        for _ in range(steps):
            acted = policy(carrier.to(device))
            if acted is not carrier:
                carrier.update(acted.to("cpu"))
            stepped, carrier = env.step_and_maybe_reset(carrier)
            out.append(stepped.to(device))
    return torch.stack(out), carrier


def _snapshot(obj: Any) -> Tensor:
    """``obj`` pickled into a uint8 tensor (a checkpoint loads with ``weights_only=True``)."""
    return torch.frombuffer(bytearray(pickle.dumps(obj)), dtype=torch.uint8)


def _train(
    make: Callable[[], ParallelEnv],
    algo: str,
    cfg: PPOConfig,
    device: torch.device,
    progress: Callable[[PPOProgress], None] | None,
    ckpt: Checkpointer | None,
    metrics: MetricsLog | None,
    note: Callable[[str], None],
) -> tuple[Any, ...]:
    """The TorchRL loop (under the caller's seeded global RNG); with ``ckpt``, resumed from its
    checkpoint and saved to it every ``cfg.checkpoint_batches`` batches."""
    from tensordict.nn import TensorDictModule, TensorDictSequential
    from torchrl.envs.libs.pettingzoo import PettingZooWrapper
    from torchrl.modules import ProbabilisticActor
    from torchrl.objectives import ClipPPOLoss, ValueEstimators

    base = make()
    _check_starts(base)
    with warnings.catch_warnings():  # "PettingZoo in TorchRL is tested using version == ..."
        warnings.filterwarnings("ignore", message="PettingZoo in TorchRL is tested")
        env = PettingZooWrapper(base, use_mask=True, categorical_actions=True, seed=cfg.seed)
    group_map = {g: list(a) for g, a in env.group_map.items()}
    obs_dim = {g: int(env.observation_spec[g, "observation"].shape[-1]) for g in group_map}
    layouts = {g: _action_layout(env.full_action_spec[g, "action"], g) for g in group_map}

    actors: dict[str, nn.Module] = {}
    critics: dict[str, nn.Module] = {}
    losses: dict[str, Any] = {}
    policies = []
    joint_in = sum(len(group_map[g]) * obs_dim[g] for g in group_map)
    for g, members in group_map.items():
        n = len(members)
        kind, nvec = layouts[g]
        actors[g] = _mlp(obs_dim[g], sum(nvec), n, cfg, device)
        logits = TensorDictModule(actors[g], in_keys=[(g, "observation")], out_keys=[(g, "logits")])
        policy = ProbabilisticActor(
            logits,
            in_keys={"logits": (g, "logits")},
            out_keys=[(g, "action")],
            distribution_class=D.Categorical if kind == "categorical" else MultiCategorical,
            distribution_kwargs={} if kind == "categorical" else {"nvec": nvec},
            return_log_prob=True,
            log_prob_key=(g, "action_log_prob"),
        )
        policies.append(policy)
        if algo == "ippo":  # [..., n_g, D_g] -> [..., n_g, 1]
            critic_net: nn.Module = _mlp(obs_dim[g], 1, n, cfg, device)
            in_keys = [(g, "observation")]
        else:  # every group's observations -> [..., n_g, 1]
            critic_net = _JointCritic(_mlp(joint_in, 1, n, cfg, device), n)
            in_keys = [(h, "observation") for h in group_map]
        critics[g] = TensorDictModule(critic_net, in_keys=in_keys, out_keys=[(g, "state_value")])
        loss = ClipPPOLoss(
            actor_network=policy,
            critic_network=critics[g],
            clip_epsilon=cfg.clip_epsilon,
            entropy_coeff=cfg.entropy_coef,
            loss_critic_type="l2",
            normalize_advantage=False,
        )
        loss.set_keys(
            reward=(g, "reward"),
            action=(g, "action"),
            sample_log_prob=(g, "action_log_prob"),
            value=(g, "state_value"),
            advantage=(g, "advantage"),
            value_target=(g, "value_target"),
            done=(g, "done"),
            terminated=(g, "terminated"),
        )
        loss.make_value_estimator(ValueEstimators.GAE, gamma=cfg.gamma, lmbda=cfg.lmbda)
        losses[g] = loss

    policy_all = TensorDictSequential(*policies)
    params = {id(p): p for loss in losses.values() for p in loss.parameters()}
    optim = torch.optim.Adam(list(params.values()), lr=cfg.lr)
    records: list[dict[str, float]] = []
    history: list[dict[str, float]] = []
    acc: dict[str, float] = {}
    frames = first = logged = 0
    gen = torch.Generator().manual_seed(cfg.seed)
    carrier = env.reset()
    cuda = [device] if device.type == "cuda" else []
    state = ckpt.load() if ckpt is not None else None
    if state is not None:
        for g in group_map:
            losses[g].load_state_dict(state["losses"][g])
        optim.load_state_dict(state["optim"])
        gen.set_state(state["generator"])
        torch.set_rng_state(state["torch_rng"])
        for d, rng in zip(cuda, state["cuda_rng"], strict=True):
            torch.cuda.set_rng_state(rng, d)
        env.close()
        env, carrier = pickle.loads(state["env"].numpy().tobytes())
        records, history, acc = state["records"], state["history"], state["acc"]
        frames, first = int(state["frames"]), int(state["batch"]) + 1
        logged = len(records)
        if metrics is not None:
            metrics.load_state(state["metrics"])
    collect_s = 0.0
    for k in range(first, cfg.batches):
        tick = time.perf_counter()
        batch, carrier = _collect(env, policy_all, carrier, cfg.frames_per_batch, device)
        collect_s += time.perf_counter() - tick
        frames += batch.numel()
        records += _episode_records(batch, group_map, acc)
        with torch.no_grad():
            for loss in losses.values():
                loss.value_estimator(
                    batch,
                    params=loss.critic_network_params,
                    target_params=loss.target_critic_network_params,
                )
        flat = batch.reshape(-1)  # [frames_per_batch]
        for _ in range(cfg.epochs):
            order = torch.randperm(flat.numel(), generator=gen).to(flat.device)
            for start in range(0, flat.numel(), cfg.minibatch_size):
                mb = flat[order[start : start + cfg.minibatch_size]]
                total_loss = torch.zeros((), device=device)
                for loss in losses.values():
                    terms = loss(mb)
                    total_loss = (
                        total_loss
                        + terms["loss_objective"]
                        + terms["loss_critic"]
                        + terms["loss_entropy"]
                    )
                optim.zero_grad()
                total_loss.backward()
                torch.nn.utils.clip_grad_norm_(list(params.values()), cfg.max_grad_norm)
                optim.step()
        recent = [r["return"] for r in records[-100:]]
        mean = float(np.mean(recent)) if recent else math.nan
        history.append(
            {
                "frames": frames,
                "episodes": len(records),
                "recent_return": mean,
                "collect_s": collect_s,
            }
        )
        if progress is not None:
            progress(PPOProgress(frames, cfg.batches * cfg.frames_per_batch, len(records), mean))
        due = cfg.checkpoint_batches and (k + 1) % cfg.checkpoint_batches == 0
        if ckpt is not None and metrics is not None and due and k + 1 < cfg.batches:
            metrics.log_rows((i + 1, r) for i, r in enumerate(records[logged:], start=logged))
            logged = len(records)
            ckpt.save(
                k,
                {
                    "losses": {g: loss.state_dict() for g, loss in losses.items()},
                    "optim": optim.state_dict(),
                    "generator": gen.get_state(),
                    "torch_rng": torch.get_rng_state(),
                    "cuda_rng": [torch.cuda.get_rng_state(d) for d in cuda],
                    "env": _snapshot((env, carrier)),
                    "records": records,
                    "history": history,
                    "acc": acc,
                    "frames": frames,
                    "batch": k,
                    "metrics": metrics.state(),
                },
            )
            note(f"checkpoint after {frames} of {cfg.batches * cfg.frames_per_batch} frames")
    if metrics is not None:
        metrics.log_rows((i + 1, r) for i, r in enumerate(records[logged:], start=logged))
    env.close()
    return actors, critics, group_map, layouts, records, frames, history


@dataclass
class LoadedPPORun:
    """A finished :func:`train_ppo` run folder, loaded back (:func:`load_ppo_run`).

    Attributes:
        path: the run folder.
        config: its ``config.json`` (env, channel, algorithm and :class:`PPOConfig` fields).
        result: its ``result.json``.
        actors: group -> its trained actor, ``[..., n_g, D_g] -> [..., n_g, n_logits]``, in
            eval mode on ``device``.
        group_map: group -> its agents (TorchRL's grouping by the name before ``_``).
        layouts: group -> ``("categorical", (n,))`` or ``("multi", nvec)``, its action's layout.
        channel: the channel, rebuilt from ``config["channel_spec"]``; each env gets a copy.
        env_factory: makes the original env (``config["env"]`` with ``config["env_kwargs"]``).
        device: where the actors are.
    """

    path: Path
    config: dict[str, Any]
    result: dict[str, Any]
    actors: dict[str, nn.Module]
    group_map: dict[str, list[str]]
    layouts: dict[str, tuple[str, tuple[int, ...]]]
    channel: Channel
    env_factory: Callable[[], ParallelEnv]
    device: torch.device

    def make_env(self) -> ParallelEnv:
        """A fresh env as the run was trained on: the original env wrapped with a fresh copy of
        the channel, binary messages, flat spaces."""
        c = self.config
        topology = c["topology"]
        topology = topology if isinstance(topology, str) else [tuple(p) for p in topology]
        return with_noisy_comm(self.env_factory(), copy.deepcopy(self.channel), c["M"],
                               "binary", topology, c["mask"], True)  # fmt: skip

    def act(self, observations: dict[str, Any], agents: Sequence[str] | None = None
            ) -> dict[str, Any]:  # fmt: skip
        """Greedy actions (each policy's mode) of ``agents`` (default: those in
        ``observations``) from the flat observations of :meth:`make_env`'s env, ready for its
        ``step``."""
        live = list(observations) if agents is None else list(agents)
        return _greedy_actions(self.actors, self.layouts, self.group_map, observations, live,
                               self.device)  # fmt: skip

    def evaluate(self, episodes: int, seed: int) -> dict[str, Estimate]:
        """Greedy returns of ``episodes`` fresh episodes (the first reset seeded from ``seed``,
        as the run's own evaluation): ``"return"`` (the mean over agents) and
        ``"return/<agent>"``. With the run's ``eval_episodes`` and ``seed`` it gives back its
        ``result.json``'s ``eval_return``."""
        check_int("episodes", episodes, 1)
        check_seed("seed", seed)
        records = _evaluate(self.make_env, self.actors, self.layouts, self.group_map, episodes,
                            seed, self.device)  # fmt: skip
        return {k: mean_estimate(np.array([r[k] for r in records])) for k in records[0]}


def load_ppo_run(run_dir: str | Path, device: str = "cpu") -> LoadedPPORun:
    """Load a finished :func:`train_ppo` (``effcomm train --algo ippo|mappo``) run folder: its
    actors with the trained weights, its settings and its env.

    Raises:
        RunError: (a ``ValueError``) the folder is not a finished PPO run, or its env or
            channel cannot be rebuilt, or its checkpoint does not fit.
        ModuleNotFoundError: TorchRL is not installed (the ``torchrl`` extra).
    """
    from effcomm.comm.specs import build_channel, load_factory_spec
    from effcomm.runs import RunError, load_run

    require_torchrl()
    from torchrl.envs.libs.pettingzoo import PettingZooWrapper

    path = Path(run_dir)
    config, state, result = load_run(path)
    if config.get("trainer") != TRAINER:
        raise RunError(f"{path} is not a run of `effcomm train --algo ippo|mappo`")
    if config.get("env_kwargs") is None or config.get("channel_spec") in (None, "none"):
        raise RunError(f"{path}: its env factory or channel has no text form to rebuild")
    try:
        env_factory = load_factory_spec(config["env"], config["env_kwargs"])
    except ValueError as e:
        raise RunError(f"{path}: {e}") from None
    names = {f.name for f in dataclasses.fields(PPOConfig)}
    cfg = PPOConfig(**{k: tuple(v) if k == "hidden" else v for k, v in config.items()
                       if k in names and k != "device"})  # fmt: skip
    dev = torch.device(device)
    run = LoadedPPORun(path, config, result, {}, {}, {}, build_channel(config["channel_spec"]),
                       env_factory, dev)  # fmt: skip
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="PettingZoo in TorchRL is tested")
        env = PettingZooWrapper(run.make_env(), use_mask=True, categorical_actions=True)
    run.group_map = {g: list(a) for g, a in env.group_map.items()}
    run.layouts = {g: _action_layout(env.full_action_spec[g, "action"], g) for g in run.group_map}
    for g, members in run.group_map.items():
        obs_dim = int(env.observation_spec[g, "observation"].shape[-1])
        actor = _mlp(obs_dim, sum(run.layouts[g][1]), len(members), cfg, dev)
        try:
            actor.load_state_dict(state[f"actor/{g}"])
        except (KeyError, RuntimeError) as e:
            raise RunError(f"{path}/checkpoint.pt: actor of group {g!r}: {e}") from None
        run.actors[g] = actor.eval()
    env.close()
    return run


def evaluate_ppo_run(
    run_dir: str | Path, episodes: int, seed: int, device: str = "cpu"
) -> dict[str, Estimate]:
    """``load_ppo_run(run_dir, device).evaluate(episodes, seed)``: what ``effcomm eval RUN``
    prints for a PPO run."""
    return load_ppo_run(run_dir, device).evaluate(episodes, seed)


def _save(out: Path, result: PPOResult) -> None:
    state = {
        **{f"actor/{g}": m.state_dict() for g, m in result.actors.items()},
        **{f"critic/{g}": m.state_dict() for g, m in result.critics.items()},
    }
    summary: dict[str, Any] = {
        "eval_return": result.eval_return.value,
        "eval_return_ci95": result.eval_return.ci95,
        "eval_episodes": result.eval_return.n,
        "train_return_last100": float(np.mean(result.returns[-100:]))
        if len(result.returns)
        else None,
        "frames": result.frames,
        "train_s": result.train_s,
        "wall_s": result.wall_s,
        "eval_agents": {
            a: {"return": e.value, "ci95": e.ci95} for a, e in result.eval_agent_returns.items()
        },
    }
    save_run(out, result.config, state, summary)
