"""Training independent learners on a game with noisy communication.

:func:`train_independent` wraps ``env_factory()`` with :func:`~effcomm.comm.with_noisy_comm`,
runs ``num_envs`` copies side by side (the networks act on all of them in one batch; the envs
step in a Python loop, as PettingZoo envs do), trains one :class:`IndependentLearner` per agent
and evaluates the greedy policies. ``channel=None`` trains on the unwrapped env: the "no
channel" reference, where agents cannot talk at all.
"""

from __future__ import annotations

import copy
import dataclasses
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import torch
from pettingzoo import ParallelEnv

from effcomm.agents.exploration import EpsilonSchedule
from effcomm.channels.base import Channel
from effcomm.comm.learner import IndependentLearner, Learner, LearnerConfig, flatten_obs
from effcomm.comm.topology import TopologySpec
from effcomm.comm.wrapper import with_noisy_comm
from effcomm.runs import MetricsLog, save_run
from effcomm.seeding import sequence_seed
from effcomm.stats import Estimate, mean_estimate

__all__ = ["TrainConfig", "TrainResult", "evaluate", "train_independent"]

Algo = Literal["dqn", "ddpg"]


@dataclass(frozen=True)
class TrainConfig:
    """The training loop's budget and schedule; the heads' hyperparameters are in ``learner``."""

    #: training episodes, summed over the parallel envs.
    episodes: int = 2000
    #: env copies stepped side by side.
    num_envs: int = 16
    #: gradient steps per head after each vector step (``num_envs`` env steps).
    updates_per_step: int = 1
    #: greedy evaluation episodes after training.
    eval_episodes: int = 500
    #: epsilon schedule over finished episodes (the paper's form, a faster decay).
    eps_0: float = 0.9
    eps_end: float = 0.02
    eps_decay_episodes: float = 300.0
    #: seed of the networks, the replay sampling, exploration and the envs.
    seed: int = 0
    #: hyperparameters of every agent's heads.
    learner: LearnerConfig = field(default_factory=LearnerConfig)

    def __post_init__(self) -> None:
        for name in ("episodes", "num_envs", "eval_episodes"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {v!r}")
        if isinstance(self.updates_per_step, bool) or self.updates_per_step < 0:
            raise ValueError(f"updates_per_step must be >= 0, got {self.updates_per_step!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be an integer >= 0, got {self.seed!r}")
        EpsilonSchedule(self.eps_0, self.eps_end, self.eps_decay_episodes)  # validates


@dataclass
class TrainResult:
    """What :func:`train_independent` returns.

    Attributes:
        returns: ``[episodes]`` training episode returns (team reward: the mean over agents of
            each step's rewards, summed over the episode), in the order episodes finished.
        eval_return: greedy episode return with its 95% half-width.
        learners: agent -> trained learner (an :class:`IndependentLearner` unless given).
        config: the run's settings, JSON-serialisable.
        wall_s: training and evaluation time.
    """

    returns: np.ndarray
    eval_return: Estimate
    learners: dict[str, Learner]
    config: dict[str, Any]
    wall_s: float


def _run_episodes(
    envs: list[ParallelEnv],
    learners: dict[str, Learner],
    episodes: int,
    seeds: list[int],
    generator: torch.Generator,
    epsilon: Callable[[int], float] | None = None,
    updates_per_step: int = 0,
) -> list[float]:
    """Play ``episodes`` episodes over ``envs`` (training when ``epsilon`` is given): the
    returns of the finished episodes, in the order they finished."""
    n = len(envs)
    obs = [env.reset(seed=seeds[i])[0] for i, env in enumerate(envs)]
    flat = [
        {a: flatten_obs(env.observation_space(a), o) for a, o in ob.items()}
        for env, ob in zip(envs, obs, strict=True)
    ]
    pending: list[dict[str, tuple[torch.Tensor, torch.Tensor]]] = [{} for _ in envs]
    ep_return = np.zeros(n)
    returns: list[float] = []
    started = n
    active = [True] * n
    training = epsilon is not None
    while any(active):
        eps = epsilon(len(returns)) if training else 0.0
        choices: list[dict[str, tuple[torch.Tensor, torch.Tensor | None]]] = [{} for _ in envs]
        for agent, learner in learners.items():
            idx = [i for i in range(n) if active[i] and agent in envs[i].agents]
            if not idx:
                continue
            a, m = learner.act(torch.stack([flat[i][agent] for i in idx]), eps, generator)
            for j, i in enumerate(idx):
                choices[i][agent] = (a[j], None if m is None else m[j])
        batch: dict[tuple[str, str], list[list[torch.Tensor]]] = {}
        for i, env in enumerate(envs):
            if not active[i]:
                continue
            acts = {ag: learners[ag].env_action(a, m) for ag, (a, m) in choices[i].items()}
            ob, rew, term, _, _ = env.step(acts)
            for agent, (a, m) in choices[i].items():
                o = flat[i][agent]
                o2 = flatten_obs(env.observation_space(agent), ob[agent]) if agent in ob else o
                r = torch.tensor(float(rew.get(agent, 0.0)))
                done = torch.tensor(bool(term.get(agent, False)))
                if training:
                    batch.setdefault((agent, "action"), []).append([o, a, r, o2, done])
                    if agent in pending[i]:  # the message of the last step was used now
                        po, pm = pending[i][agent]
                        batch.setdefault((agent, "message"), []).append([po, pm, r, o, done])
                    if m is not None:
                        pending[i][agent] = (o, m)
                flat[i][agent] = o2
            ep_return[i] += float(np.mean(list(rew.values()))) if rew else 0.0
            if not env.agents:
                returns.append(float(ep_return[i]))
                ep_return[i] = 0.0
                pending[i] = {}
                if started < episodes:
                    started += 1
                    ob, _ = env.reset()
                    flat[i] = {a: flatten_obs(env.observation_space(a), o) for a, o in ob.items()}
                else:
                    active[i] = False
        for (agent, head), rows in batch.items():
            cols = [torch.stack(c) for c in zip(*rows, strict=True)]
            learners[agent].store(head, *cols)
        if training:
            for _ in range(updates_per_step):
                for learner in learners.values():
                    learner.update(generator)
    return returns


def evaluate(
    env_fn: Callable[[], ParallelEnv],
    learners: dict[str, Learner],
    episodes: int,
    seed: int = 0,
    num_envs: int = 16,
) -> np.ndarray:
    """Greedy episode returns ``[episodes]`` of ``learners`` on fresh envs from ``env_fn``."""
    envs = [env_fn() for _ in range(min(num_envs, episodes))]
    seeds = [sequence_seed(seed, i, 1) for i in range(len(envs))]
    gen = torch.Generator().manual_seed(seed)
    return np.array(_run_episodes(envs, learners, episodes, seeds, gen))


def train_independent(
    env_factory: Callable[[], ParallelEnv],
    channel: Channel | None,
    algo: Algo = "dqn",
    M: int = 2,
    topology: TopologySpec = "broadcast",
    config: TrainConfig | None = None,
    out: str | Path | None = None,
    learners: Mapping[str, Learner] | None = None,
) -> TrainResult:
    """Train one :class:`IndependentLearner` per agent of ``env_factory()`` over ``channel``.

    Args:
        env_factory: makes the original (uncommunicating) PettingZoo ``ParallelEnv``; called
            ``num_envs`` times for training and again for evaluation.
        channel: the channel between agents (each env copy gets its own copy); ``None``: no
            wrapper, no messages (the "no channel" reference).
        algo: ``"dqn"``: binary messages, a DQN over the ``2^M`` words; ``"ddpg"``: real,
            power-normalised messages from a DDPG actor.
        M: channel uses per message.
        topology: ``"broadcast"`` or ``(sender, receiver)`` pairs.
        config: budget, schedule, seed and hyperparameters.
        out: if given, a run folder gets ``config.json``, ``checkpoint.pt``, ``metrics.csv``
            (episode, return) and ``result.json`` (see :mod:`effcomm.runs`).
        learners: agents of your own (any :class:`~effcomm.comm.learner.Learner`) for some or
            all agent names; the others get an :class:`IndependentLearner`.

    Returns:
        A :class:`TrainResult`.

    Raises:
        ValueError: naming the bad argument (``algo``, ``env_factory``, or the wrapper's).
    """
    cfg = config or TrainConfig()
    if algo not in ("dqn", "ddpg"):
        raise ValueError(f"algo must be 'dqn' or 'ddpg', got {algo!r}")
    if not callable(env_factory):
        raise ValueError(f"env_factory must be callable, got {env_factory!r}")
    signal = "binary" if algo == "dqn" else "real"

    def make() -> ParallelEnv:
        env = env_factory()
        if not isinstance(env, ParallelEnv):
            raise ValueError(f"env_factory must return a PettingZoo ParallelEnv, got {env!r}")
        if channel is None:
            return env
        return with_noisy_comm(env, copy.deepcopy(channel), M, signal, topology)

    t0 = time.perf_counter()
    gen = torch.Generator().manual_seed(cfg.seed)
    envs = [make() for _ in range(min(cfg.num_envs, cfg.episodes))]
    proto = envs[0]
    given = dict(learners or {})
    unknown = set(given) - set(proto.possible_agents)
    if unknown:
        raise ValueError(f"learners names unknown agents {sorted(unknown)}")
    agents: dict[str, Learner] = {
        a: given[a]
        if a in given
        else IndependentLearner(
            proto.observation_space(a), proto.action_space(a), algo, cfg.learner, gen
        )
        for a in proto.possible_agents
    }
    schedule = EpsilonSchedule(cfg.eps_0, cfg.eps_end, cfg.eps_decay_episodes)
    seeds = [sequence_seed(cfg.seed, i) for i in range(len(envs))]
    returns = _run_episodes(
        envs, agents, cfg.episodes, seeds, gen, lambda k: float(schedule(k)),
        cfg.updates_per_step,
    )  # fmt: skip
    eval_returns = evaluate(make, agents, cfg.eval_episodes, cfg.seed, cfg.num_envs)
    est = mean_estimate(eval_returns)
    run_config = {
        "env": getattr(env_factory, "__qualname__", repr(env_factory)),
        "channel": repr(channel),
        "algo": algo,
        "M": M,
        "topology": topology if isinstance(topology, str) else [list(p) for p in topology],
        **dataclasses.asdict(cfg),
    }
    result = TrainResult(np.array(returns), est, agents, run_config, time.perf_counter() - t0)
    if out is not None:
        _save(Path(out), result)
    return result


def _save(out: Path, result: TrainResult) -> None:
    out.mkdir(parents=True, exist_ok=True)
    metrics = MetricsLog(out)
    metrics.log_rows((k + 1, {"return": r}) for k, r in enumerate(result.returns))
    metrics.close()
    state = {a: learner.state_dict() for a, learner in result.learners.items()}
    summary = {
        "eval_return": result.eval_return.value,
        "eval_return_ci95": result.eval_return.ci95,
        "eval_episodes": result.eval_return.n,
        "train_return_last100": float(np.mean(result.returns[-100:])),
        "wall_s": result.wall_s,
    }
    save_run(out, result.config, state, summary)
