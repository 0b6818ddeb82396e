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
import json
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
import torch
from pettingzoo import ParallelEnv

from effcomm.agents.exploration import EpsilonSchedule
from effcomm.channels.base import Channel
from effcomm.comm.learner import IndependentLearner, Learner, LearnerConfig, flatten_obs
from effcomm.comm.specs import resolve_channel, run_config_head
from effcomm.comm.topology import TopologySpec
from effcomm.comm.wrapper import with_noisy_comm
from effcomm.io import atomic_write
from effcomm.runs import (
    CONFIG,
    RESULT,
    Checkpointer,
    MetricsLog,
    config_hash,
    is_finished,
    save_run,
)
from effcomm.seeding import sequence_seed
from effcomm.stats import Estimate, mean_estimate

__all__ = [
    "Progress",
    "TrainConfig",
    "TrainResult",
    "evaluate",
    "evaluate_records",
    "open_run_folder",
    "train_independent",
]

Algo = Literal["dqn", "ddpg"]
#: the ``trainer`` entry of a run folder's config.json that :func:`effcomm.comm.load_run` reads.
TRAINER = "effcomm.comm.train_independent"
#: the checkpoint of an unfinished run, in its run folder.
STATE_FILE = "train_state.pt"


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
    #: epsilon at the first episode (the schedule runs over finished episodes).
    eps_0: float = 0.9
    #: epsilon's floor.
    eps_end: float = 0.02
    #: episodes over which epsilon decays (exponentially) from eps_0 towards eps_end.
    eps_decay_episodes: float = 300.0
    #: seed of the networks, the replay sampling, exploration and the envs.
    seed: int = 0
    #: episodes per segment (0: one segment). At each segment's end every env copy finishes its
    #: episode, the run folder gets a checkpoint, and the envs restart from fresh seeds, so a
    #: run resumed from a checkpoint is bit for bit the uninterrupted one.
    checkpoint_every: int = 0
    #: hyperparameters of every agent's heads.
    learner: LearnerConfig = field(default_factory=LearnerConfig)

    def __post_init__(self) -> None:
        for name in ("episodes", "num_envs", "eval_episodes"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {v!r}")
        for name in ("updates_per_step", "checkpoint_every", "seed"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise ValueError(f"{name} must be an integer >= 0, got {v!r}")
        if not isinstance(self.learner, LearnerConfig):
            raise ValueError(f"learner must be a LearnerConfig, got {self.learner!r}")
        EpsilonSchedule(self.eps_0, self.eps_end, self.eps_decay_episodes)  # validates


@dataclass
class TrainResult:
    """What :func:`train_independent` returns.

    Attributes:
        returns: ``[episodes]`` training episode returns, in the order episodes finished: each
            step's rewards averaged over the agents, summed over the episode (a team return
            when all agents are one team; see ``team_returns`` for declared teams).
        eval_return: greedy episode return (as ``returns``) with its 95% half-width.
        learners: agent -> trained learner (an :class:`IndependentLearner` unless given).
        config: the run's settings, JSON-serialisable.
        wall_s: training and evaluation time.
        agent_returns: agent -> ``[episodes]`` its own training returns (0 for an agent that
            left before a step).
        team_returns: team -> ``[episodes]`` the mean of its members' returns (declared teams
            only).
        eval_agent_returns: agent -> greedy return of that agent.
        eval_team_returns: team -> greedy team return (declared teams only).
    """

    returns: np.ndarray
    eval_return: Estimate
    learners: dict[str, Learner]
    config: dict[str, Any]
    wall_s: float
    agent_returns: dict[str, np.ndarray] = field(default_factory=dict)
    team_returns: dict[str, np.ndarray] = field(default_factory=dict)
    eval_agent_returns: dict[str, Estimate] = field(default_factory=dict)
    eval_team_returns: dict[str, Estimate] = field(default_factory=dict)


@dataclass(frozen=True)
class Progress:
    """What a ``progress`` callback of :func:`train_independent` gets after each vector step
    in which episodes finished.

    Attributes:
        episodes: training episodes finished so far (of ``total``).
        total: the run's training episodes.
        recent_return: mean training return of the last (up to) 100 episodes.
        epsilon: the schedule's exploration level now.
        resumed_from: episodes a resumed run took from its checkpoint (0 for a fresh run).
    """

    episodes: int
    total: int
    recent_return: float
    epsilon: float
    resumed_from: int = 0


#: One finished episode: {"return": team mean, "return/<agent>": ...}.
Record = dict[str, float]


def _run_episodes(
    envs: list[ParallelEnv],
    learners: dict[str, Learner],
    episodes: int,
    seeds: list[int],
    generator: torch.Generator,
    epsilon: Callable[[int], float] | None = None,
    updates_per_step: int = 0,
    on_finished: Callable[[list[Record]], None] | None = None,
) -> list[Record]:
    """Play ``episodes`` episodes over ``envs`` (training when ``epsilon`` is given), each env
    first reset with its entry of ``seeds``, later ones continuing its generator.

    Returns:
        One :data:`Record` per finished episode, in the order they finished. ``epsilon`` gets
        the number of episodes finished so far in this call; ``on_finished`` gets the records of
        each vector step in which episodes finished.
    """
    envs = envs[: min(len(envs), episodes)]
    n = len(envs)
    obs = [env.reset(seed=seeds[i])[0] for i, env in enumerate(envs)]
    flat = [
        {a: flatten_obs(env.observation_space(a), o) for a, o in ob.items()}
        for env, ob in zip(envs, obs, strict=True)
    ]
    pending: list[dict[str, tuple[torch.Tensor, torch.Tensor]]] = [{} for _ in envs]
    ep_return = np.zeros(n)
    ep_agent: list[dict[str, float]] = [dict.fromkeys(learners, 0.0) for _ in envs]
    records: list[Record] = []
    started = n
    active = [True] * n
    training = epsilon is not None
    while any(active):
        eps = epsilon(len(records)) if training else 0.0
        choices: list[dict[str, tuple[torch.Tensor, torch.Tensor | None]]] = [{} for _ in envs]
        for agent, learner in learners.items():
            idx = [i for i in range(n) if active[i] and agent in envs[i].agents]
            if not idx:
                continue
            a, m = learner.act(torch.stack([flat[i][agent] for i in idx]), eps, generator)
            for j, i in enumerate(idx):
                choices[i][agent] = (a[j], None if m is None else m[j])
        batch: dict[tuple[str, str], list[list[torch.Tensor]]] = {}
        finished: list[Record] = []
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
            for agent, r in rew.items():
                if agent in ep_agent[i]:
                    ep_agent[i][agent] += float(r)
            if not env.agents:
                record = {"return": float(ep_return[i])}
                record.update({f"return/{a}": v for a, v in ep_agent[i].items()})
                finished.append(record)
                ep_return[i] = 0.0
                ep_agent[i] = dict.fromkeys(learners, 0.0)
                pending[i] = {}
                if started < episodes:
                    started += 1
                    ob, _ = env.reset()
                    flat[i] = {a: flatten_obs(env.observation_space(a), o) for a, o in ob.items()}
                else:
                    active[i] = False
        records += finished
        for (agent, head), rows in batch.items():
            cols = [torch.stack(c) for c in zip(*rows, strict=True)]
            learners[agent].store(head, *cols)
        if training:
            for _ in range(updates_per_step):
                for learner in learners.values():
                    learner.update(generator)
        if finished and on_finished is not None:
            on_finished(finished)
    return records


def add_team_returns(records: list[Record], teams: Mapping[str, Sequence[str]]) -> list[Record]:
    """``records`` with ``team/<name>``: the mean of the members' ``return/<agent>``."""
    return [
        {
            **r,
            **{
                f"team/{t}": float(np.mean([r[f"return/{a}"] for a in m])) for t, m in teams.items()
            },
        }
        for r in records
    ]


def open_run_folder(
    out: Path, run_config: dict[str, Any], overwrite: bool, tag: str, note: Callable[[str], None]
) -> tuple[MetricsLog, Checkpointer]:
    """Start (or resume) a training run in ``out``: its ``config.json`` written atomically, a
    finished run's result and any checkpoint dropped if ``overwrite``; the run's metrics log and
    its checkpointer (``STATE_FILE``, saved when the trainer says, ignored unless its ``tag``
    matches)."""
    out.mkdir(parents=True, exist_ok=True)
    if overwrite:
        (out / RESULT).unlink(missing_ok=True)
        (out / STATE_FILE).unlink(missing_ok=True)
    blob = json.dumps({**run_config, "config_hash": config_hash(run_config)}, indent=2)
    atomic_write(out / CONFIG, lambda tmp: tmp.write_text(blob + "\n"))
    ckpt = Checkpointer(out / STATE_FILE, every_s=None, every_steps=1, tag=tag, on_note=note)
    return MetricsLog(out), ckpt


def _segment_seeds(seed: int, segment: int, n: int) -> list[int]:
    """The env seeds of a segment's first episodes (segment 0: the seeds of a run in one
    segment; evaluation uses ``sequence_seed(seed, i, 1)``)."""
    if segment == 0:
        return [sequence_seed(seed, i) for i in range(n)]
    return [sequence_seed(seed, i, 2, segment) for i in range(n)]


def evaluate(
    env_fn: Callable[[], ParallelEnv],
    learners: dict[str, Learner],
    episodes: int,
    seed: int = 0,
    num_envs: int = 16,
) -> np.ndarray:
    """Greedy episode returns ``[episodes]`` of ``learners`` on fresh envs from ``env_fn``
    (each step's rewards averaged over the agents, summed over the episode)."""
    return np.array(
        [r["return"] for r in evaluate_records(env_fn, learners, episodes, seed, num_envs)]
    )


def evaluate_records(
    env_fn: Callable[[], ParallelEnv],
    learners: dict[str, Learner],
    episodes: int,
    seed: int = 0,
    num_envs: int = 16,
) -> list[Record]:
    """As :func:`evaluate`, one :data:`Record` per episode (with each agent's return)."""
    envs = [env_fn() for _ in range(min(num_envs, episodes))]
    seeds = [sequence_seed(seed, i, 1) for i in range(len(envs))]
    gen = torch.Generator().manual_seed(seed)
    return _run_episodes(envs, learners, episodes, seeds, gen)


def _check_teams(
    teams: Mapping[str, Sequence[str]] | None, agents: Sequence[str]
) -> dict[str, list[str]]:
    if teams is None:
        return {}
    if not isinstance(teams, Mapping) or not teams:
        raise ValueError(f"teams must map team names to lists of agents, got {teams!r}")
    out = {}
    for name, members in teams.items():
        members = [members] if isinstance(members, str) else list(members)
        unknown = [m for m in members if m not in agents]
        if not members or unknown:
            raise ValueError(f"team {name!r} must list agents of {list(agents)}, got {members!r}")
        out[str(name)] = members
    return out


def train_independent(
    env_factory: Callable[[], ParallelEnv],
    channel: Channel | str | None,
    algo: Algo = "dqn",
    M: int = 2,
    topology: TopologySpec = "broadcast",
    config: TrainConfig | None = None,
    out: str | Path | None = None,
    learners: Mapping[str, Learner] | None = None,
    teams: Mapping[str, Sequence[str]] | None = None,
    mask: bool = False,
    overwrite: bool = False,
    progress: Callable[[Progress], None] | None = None,
    on_note: Callable[[str], None] | None = None,
) -> TrainResult:
    """Train one :class:`IndependentLearner` per agent of ``env_factory()`` over ``channel``.

    Args:
        env_factory: makes the original (uncommunicating) PettingZoo ``ParallelEnv``; called
            ``num_envs`` times for training and again for evaluation.
        channel: the channel between agents (each env copy gets its own copy), or its text
            (``"bsc:0.1"``, :meth:`~effcomm.channels.ChannelSpec.parse`); ``None`` or
            ``"none"``: no wrapper, no messages (the "no channel" reference).
        algo: ``"dqn"``: binary messages, a DQN over the ``2^M`` words; ``"ddpg"``: real,
            power-normalised messages from a DDPG actor.
        M: channel uses per message.
        topology: ``"broadcast"`` or ``(sender, receiver)`` pairs.
        config: budget, schedule, seed and hyperparameters.
        out: if given, a run folder: ``config.json``, ``checkpoint.pt`` (the learners'
            :meth:`~IndependentLearner.state_dict`), ``metrics.csv`` (one row per training
            episode: ``step``, ``return``, ``return/<agent>``, ``team/<team>``; rewritten at
            each segment's end), ``result.json``, and while training ``train_state.pt`` (the
            checkpoint of the last finished segment, see ``TrainConfig.checkpoint_every``). A
            folder holding a checkpoint of the same settings resumes from it;
            :func:`effcomm.comm.load_run` reads a finished one.
        learners: agents of your own (any :class:`~effcomm.comm.learner.Learner`) for some or
            all agent names; the others get an :class:`IndependentLearner`. Checkpoints hold
            only learners with ``training_state`` / ``load_training_state``.
        teams: team name -> its agents; each team's return (the mean of its members' returns)
            is reported and logged. The ``return`` of all agents is a team return only when
            all agents are one team.
        mask: the wrapper's ``mask`` (``"heard"`` flags in the observations).
        overwrite: replace a finished run in ``out``; without it that is a ``ValueError``.
        progress: called with a :class:`Progress` after each vector step in which episodes
            finished.
        on_note: called with one line for events worth reporting (resuming, checkpoints).

    Returns:
        A :class:`TrainResult`.

    Raises:
        ValueError: naming the bad argument (``algo``, ``env_factory``, ``channel``,
            ``teams``, ``out``, or the wrapper's).
    """
    cfg = config or TrainConfig()
    note = on_note or (lambda _line: None)
    if not isinstance(cfg, TrainConfig):
        raise ValueError(f"config must be a TrainConfig, got {cfg!r}")
    if algo not in ("dqn", "ddpg"):
        raise ValueError(f"algo must be 'dqn' or 'ddpg', got {algo!r}")
    if not callable(env_factory):
        raise ValueError(f"env_factory must be callable, got {env_factory!r}")
    channel = resolve_channel(channel, allow_none=True)
    signal = "binary" if algo == "dqn" else "real"
    out_dir = None if out is None else Path(out)
    if out_dir is not None and is_finished(out_dir) and not overwrite:
        raise ValueError(
            f"out {str(out_dir)!r} holds a finished run; choose another folder or overwrite it "
            "(overwrite=True, `effcomm train --force`)"
        )

    def make() -> ParallelEnv:
        env = env_factory()
        if not isinstance(env, ParallelEnv):
            raise ValueError(f"env_factory must return a PettingZoo ParallelEnv, got {env!r}")
        if channel is None:
            return env
        return with_noisy_comm(env, copy.deepcopy(channel), M, signal, topology, mask)

    t0 = time.perf_counter()
    gen = torch.Generator().manual_seed(cfg.seed)
    envs = [make() for _ in range(min(cfg.num_envs, cfg.episodes))]
    proto = envs[0]
    team_map = _check_teams(teams, proto.possible_agents)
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
    run_config = {
        **run_config_head(TRAINER, env_factory, channel, algo, M, topology, mask),
        "teams": team_map or None,
        "custom_learners": sorted(given),
        **dataclasses.asdict(cfg),
    }
    run_config = json.loads(json.dumps(run_config, default=str))
    schedule = EpsilonSchedule(cfg.eps_0, cfg.eps_end, cfg.eps_decay_episodes)
    seg_len = cfg.checkpoint_every or cfg.episodes
    n_segments = -(-cfg.episodes // seg_len)
    resumable = all(
        hasattr(lr, "training_state") and hasattr(lr, "load_training_state")
        for lr in agents.values()
    )

    if not resumable and cfg.checkpoint_every and out_dir is not None:
        lacking = sorted(a for a, lr in agents.items() if not hasattr(lr, "training_state"))
        note(f"no checkpoints: the learners of {lacking} have no training_state()")
    metrics = ckpt = None
    records: list[Record] = []
    first_segment = 0
    if out_dir is not None:
        metrics, ckpt = open_run_folder(
            out_dir, run_config, overwrite, config_hash(run_config), note
        )
        state = ckpt.load() if resumable else None
        if state is not None:
            for a, lr in agents.items():
                lr.load_training_state(state["learners"][a])
            gen.set_state(state["generator"])
            metrics.load_state(state["metrics"])
            records = [{k: v for k, v in r.items() if k != "step"} for r in state["metrics"]]
            first_segment = int(state["segment"]) + 1
    resumed_from = len(records)

    def report(batch: list[Record]) -> None:
        records.extend(batch)
        if progress is not None:
            recent = [r["return"] for r in records[-100:]]
            progress(
                Progress(
                    len(records),
                    cfg.episodes,
                    float(np.mean(recent)),
                    float(schedule(len(records))),
                    resumed_from,
                )
            )

    for segment in range(first_segment, n_segments):
        done = len(records)
        todo = min(seg_len, cfg.episodes - done)
        _run_episodes(
            envs,
            agents,
            todo,
            _segment_seeds(cfg.seed, segment, len(envs)),
            gen,
            lambda k, done=done: float(schedule(done + k)),
            cfg.updates_per_step,
            report,
        )
        if metrics is not None:
            metrics.log_rows(
                (done + k + 1, r) for k, r in enumerate(add_team_returns(records[done:], team_map))
            )
        if ckpt is not None and resumable and segment < n_segments - 1:
            ckpt.save(
                segment,
                {
                    "learners": {a: lr.training_state() for a, lr in agents.items()},
                    "generator": gen.get_state(),
                    "metrics": metrics.state(),
                    "segment": segment,
                },
            )
            note(f"checkpoint after {len(records)} of {cfg.episodes} episodes")
    eval_records = evaluate_records(make, agents, cfg.eval_episodes, cfg.seed, cfg.num_envs)
    records = add_team_returns(records, team_map)
    eval_records = add_team_returns(eval_records, team_map)

    def column(rows: list[Record], key: str) -> np.ndarray:
        return np.array([r[key] for r in rows])

    result = TrainResult(
        returns=column(records, "return"),
        eval_return=mean_estimate(column(eval_records, "return")),
        learners=agents,
        config=run_config,
        wall_s=time.perf_counter() - t0,
        agent_returns={a: column(records, f"return/{a}") for a in agents},
        team_returns={t: column(records, f"team/{t}") for t in team_map},
        eval_agent_returns={a: mean_estimate(column(eval_records, f"return/{a}")) for a in agents},
        eval_team_returns={t: mean_estimate(column(eval_records, f"team/{t}")) for t in team_map},
    )
    if out_dir is not None:
        assert metrics is not None and ckpt is not None
        metrics.close()
        _save(out_dir, result)
        ckpt.clear()
    return result


def _save(out: Path, result: TrainResult) -> None:
    state = {a: learner.state_dict() for a, learner in result.learners.items()}
    summary: dict[str, Any] = {
        "eval_return": result.eval_return.value,
        "eval_return_ci95": result.eval_return.ci95,
        "eval_episodes": result.eval_return.n,
        "train_return_last100": float(np.mean(result.returns[-100:])),
        "wall_s": result.wall_s,
    }
    for kind, table in (("agents", result.eval_agent_returns), ("teams", result.eval_team_returns)):
        summary[f"eval_{kind}"] = {k: {"return": e.value, "ci95": e.ci95} for k, e in table.items()}
    save_run(out, result.config, state, summary)
