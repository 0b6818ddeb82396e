"""Joint learning of acting and communicating in the guided robot: BINARY (a DQN guide over the
2^M BPSK words) and REAL (a DDPG guide with power-normalised outputs), each with a DQN scout on
the channel output (paper, Algorithms "robot_bsc" and "robot_awgn").

The loop is :func:`effcomm.train.guided_robot.loop.run_training`; this module holds the agents
and how they act, store and learn.

- **Transitions**: the guide stores ``(o1, a1, r, o1', terminated)`` at once (``o1'`` is the
  env's ``final_observation``). The scout's next observation is the *next* channel output, so its
  transition is stored one step later, as in the paper's "if t > 1, store". A truncated episode
  (``t_max``) is not terminal for the guide; for the scout its stored next observation is the
  first message of the next episode (rare after the first episodes; noted, not corrected).
- **Centralised scout target** (``scout_target = "guide"``): the scout regresses on
  ``r + gamma V(s')`` with ``V`` the guide's target value of the next full state, and so stores
  its transition at once.
"""

from __future__ import annotations

import copy
from typing import Any

import torch
from torch import Tensor

from effcomm.agents.ddpg import DDPG
from effcomm.agents.dqn import DQN
from effcomm.agents.fit import fit_q_to_moves
from effcomm.agents.nets import orthogonal_init_
from effcomm.agents.noise import OUNoise
from effcomm.agents.replay import ReplayBuffer
from effcomm.channels.base import Channel, bpsk
from effcomm.channels.bsc import BSC
from effcomm.codes.hamming import extended_hamming_codebook
from effcomm.codes.initial_codes import (
    HAMMING_CODES,
    decode_words,
    initial_code,
    message_moves,
    ml_samples,
)
from effcomm.envs.guided_robot import GuidedRobotVecEnv, message_index_to_symbols
from effcomm.runs import Checkpointer, MetricsLog, capture_state, restore_state
from effcomm.seeding import sub_seed
from effcomm.train.guided_robot.alternation import train_alternating
from effcomm.train.guided_robot.config import JointConfig
from effcomm.train.guided_robot.loop import History, run_training
from effcomm.train.guided_robot.observations import (
    guide_observation_table,
    pair_ids,
    pair_ids_of_obs,
    scout_view,
)
from effcomm.train.guided_robot.trained import TrainedJoint

__all__ = ["JointLearners", "ScoutPhaseLearners", "phase_learners", "train_joint"]


def _fit_initial_code(
    scout: DQN, words: Tensor, c: JointConfig, gen: torch.Generator, views: list[Channel]
) -> None:
    """Fit the scout to ``c.scout_init_code`` over ``words: [W, M]`` (Q = 0 for its move, -1
    for the others). The ``-ml`` kinds add, at every step, 512 codewords sent through each
    member's channel, labelled with the move of their maximum-likelihood decoding: a fit at the
    words alone leaves the network's answer to channel outputs far from +-1 (noise bursts) to
    chance."""
    kind, K, A = c.scout_init_code, scout.num_models, scout.num_actions
    if kind in HAMMING_CODES:
        moves = message_moves(kind, K, A, gen)  # [K, 16]
        code = moves[:, decode_words(kind, words)]  # as initial_code, keeping ``moves``
    else:
        code = initial_code(kind, words, K, A, gen)
    extra = None
    if isinstance(kind, str) and kind.endswith("-ml"):
        symbols = 1.0 - 2.0 * extended_hamming_codebook(words.shape[1]).float()  # [16, M]

        def extra() -> tuple[Tensor, Tensor]:
            y, message = ml_samples(views, symbols, 512, gen)
            return scout_view(views, y, c.scout_input), moves.gather(1, message)

    fit_q_to_moves(scout, words.expand(K, -1, -1), code, c.scout_init_steps, extra)


def _noise_level(channel: Channel) -> float:
    """The noise parameter a curriculum ramps: a BSC's ``p_e``, an AWGN channel's variance."""
    return channel.p_e if isinstance(channel, BSC) else channel.noise_var


def _set_noise_level(channel: Channel, level: float) -> None:
    if isinstance(channel, BSC):
        channel.p_e = level
    else:
        channel.noise_var = level


class JointLearners:
    """The ``K`` guide/scout teams of a :class:`JointConfig`, with their envs and replays."""

    def __init__(self, c: JointConfig, gen: torch.Generator) -> None:
        K, N, L, M = c.num_models, c.num_envs, c.L, c.M
        self.c, self.gen, self.binary = c, gen, c.guide == "binary"
        self.envs = [
            GuidedRobotVecEnv(N, L, c.delta(k), c.t_max, M, c.channels[k].build(), c.guide,
                              seed=sub_seed(c.seed, "env", k))
            for k in range(K)
        ]  # fmt: skip
        self.obs_table = guide_observation_table(L)
        self.symbols = message_index_to_symbols(torch.arange(2**M), M)  # [2^M, M]
        if self.binary:
            self.guide: DQN | DDPG = DQN(2 * L * L, 2**M, c.guide_dqn, K, gen)
            self.guide_batch, capacity = c.guide_dqn.batch_size, c.guide_dqn.replay_capacity
            action_field = ((), torch.long)
        else:
            self.guide = DDPG(2 * L * L, M, c.guide_ddpg, K, gen)
            self.guide_batch, capacity = c.guide_ddpg.batch_size, c.guide_ddpg.replay_capacity
            action_field = ((M,), torch.float32)
            d = c.guide_ddpg
            self.ou = OUNoise((K, N, M), d.ou_theta, d.ou_sigma, generator=gen)
        self.scout = DQN(M, GuidedRobotVecEnv.num_moves, c.scout, K, gen)
        if c.scout_init == "orthogonal":  # before a code is fitted into it, if one is
            orthogonal_init_(self.scout.q, gen)
            self.scout.q_target.load_state_dict(self.scout.q.state_dict())
        self.views = [spec.build() for spec in c.channels]  # the scouts' front ends
        if c.scout_init_code:
            _fit_initial_code(self.scout, self.symbols, c, gen, self.views)
        self.gbuf = ReplayBuffer(
            capacity,
            {"q": ((), torch.long), "action": action_field, "reward": ((), torch.float32),
             "next_q": ((), torch.long), "done": ((), torch.bool)},
            K,
        )  # fmt: skip
        self.central = c.scout_target == "guide"
        nxt = {"next_q": ((), torch.long)} if self.central else {"next_obs": ((M,), torch.float32)}
        self.sbuf = ReplayBuffer(
            c.scout.replay_capacity,
            {"obs": ((M,), torch.float32), "action": ((), torch.long),
             "reward": ((), torch.float32), **nxt, "done": ((), torch.bool)},
            K,
        )  # fmt: skip
        self.guide_rng = {} if self.binary else {"generator": gen}  # DDPG's candidate words
        self.pending: tuple[Tensor, Tensor, Tensor, Tensor] | None = None
        # each member's channel noise at the end of a noise curriculum (its own channel's)
        self.noise_targets = (
            [_noise_level(e.channel) for e in self.envs] if c.noise_curriculum else []
        )
        for env in self.envs:
            env.reset()

    def optimizers(self) -> list[tuple[torch.optim.Optimizer, float]]:
        c = self.c
        if self.binary:
            opts = [(self.guide.optimizer, c.guide_dqn.lr)]
        else:
            opts = [
                (self.guide.actor_opt, c.guide_ddpg.actor_lr),
                (self.guide.critic_opt, c.guide_ddpg.critic_lr),
            ]
        return [*opts, (self.scout.optimizer, c.scout.lr)]

    def anneal(self, budget_used: float) -> None:
        """Ramp each member's training channel under a noise curriculum
        (``JointConfig.noise_curriculum``): noiseless at the start, its own noise from the
        curriculum's end on."""
        span = self.c.noise_curriculum
        if span == 0.0:
            return
        ramp = min(budget_used / span, 1.0)
        for env, target in zip(self.envs, self.noise_targets, strict=True):
            _set_noise_level(env.channel, target * ramp)

    def _guide_act(self, o1: Tensor, eps: Tensor) -> tuple[Tensor, Tensor]:
        """``(action to store, message [K, N, M])`` of the guide on ``o1: [K, N, 2L^2]``."""
        if self.binary:
            a1 = self.guide.act(o1, eps, self.gen)  # [K, N]
            return a1, self.symbols[a1]
        K, N, M = self.c.num_models, self.c.num_envs, self.c.M
        with torch.no_grad():
            msg = self.guide.message(o1, self.ou.sample())
        if self.c.guide_ddpg.candidates:  # epsilon-greedy over the BPSK words
            flip = torch.rand(K, N, generator=self.gen) < eps[:, None]
            words = bpsk(torch.randint(0, 2, (K, N, M), generator=self.gen))
            msg = torch.where(flip[..., None], words, msg)
        return msg, msg

    def step(self, eps: Tensor, episodes: Tensor) -> Tensor:
        c = self.c
        q = torch.stack([pair_ids(e) for e in self.envs])  # [K, N]
        eps_scout = eps if c.scout_epsilon is None else c.scout_epsilon(episodes)
        a1, msg = self._guide_act(self.obs_table[q], eps)
        y = torch.stack([e.transmit(msg[k]) for k, e in enumerate(self.envs)])  # [K, N, M]
        y = scout_view(self.views, y, c.scout_input)
        if self.pending is not None:
            p = self.pending
            self.sbuf.add(obs=p[0], action=p[1], reward=p[2], next_obs=y, done=p[3])
        a2 = self.scout.act(y, eps_scout, self.gen)  # [K, N]
        out = [e.step(a2[k]) for k, e in enumerate(self.envs)]
        reward = torch.stack([o[1] for o in out])
        term = torch.stack([o[2] for o in out])
        next_q = torch.stack([pair_ids_of_obs(o[4]["final_observation"], c.L) for o in out])
        ep_len = torch.stack([o[4]["episode_length"] for o in out])  # [K, N]
        self.gbuf.add(q=q, action=a1, reward=reward, next_q=next_q, done=term)
        if not c.train_scout:
            pass  # a fixed scout never samples its replay
        elif self.central:  # the scout's transition is complete now: its target needs only s'
            self.sbuf.add(obs=y, action=a2, reward=reward, next_q=next_q, done=term)
        else:
            self.pending = (y, a2, reward, term)
        if not self.binary:
            self.ou.reset(ep_len > 0)
        return ep_len

    def ready(self) -> bool:
        c = self.c
        return len(self.gbuf) >= max(c.learning_starts, 1) and (
            len(self.sbuf) >= 1 or not c.train_scout
        )

    def update(self, episodes: Tensor, active: Tensor | None = None) -> None:
        c, gen, table = self.c, self.gen, self.obs_table
        b = self.gbuf.sample(self.guide_batch, gen)
        self.guide.update(table[b["q"]], b["action"], b["reward"], table[b["next_q"]],
                          b["done"], **self.guide_rng, active=active)  # fmt: skip
        scout_on = (episodes >= c.scout_delay_episodes) & c.train_scout  # [K], per member
        if active is not None:
            scout_on &= active
        for _ in range(c.scout_updates):  # each on a fresh minibatch (a fast follower if > 1)
            if not bool(scout_on.any()):
                return
            s = self.sbuf.sample(c.scout.batch_size, gen)
            self.update_scout(s, None if bool(scout_on.all()) else scout_on)

    def update_scout(self, s: dict[str, Tensor], active: Tensor | None) -> None:
        """One scout step on its minibatch ``s`` (``[K, B, ...]`` each); ``active``: ``[K]`` bool
        of the members that learn (None: all)."""
        if self.central:
            y_t = self.guide.td_target(s["reward"], self.obs_table[s["next_q"]], s["done"],
                                       **self.guide_rng)  # fmt: skip
            self.scout.update(s["obs"], s["action"], s["reward"], None, s["done"], active,
                              target=y_t)  # fmt: skip
        else:
            self.scout.update(s["obs"], s["action"], s["reward"], s["next_obs"], s["done"],
                              active)  # fmt: skip

    def state(self) -> dict[str, Any]:
        return {
            "guide": self.guide.state_dict(), "scout": self.scout.state_dict(),
            "optimizers": [o.state_dict() for o, _ in self.optimizers()],
            "gbuf": capture_state(self.gbuf), "sbuf": capture_state(self.sbuf),
            "ou": None if self.binary else capture_state(self.ou),
            "pending": None if self.pending is None else list(self.pending),
        }  # fmt: skip

    def load_state(self, st: dict[str, Any]) -> None:
        self.guide.load_state_dict(st["guide"])
        self.scout.load_state_dict(st["scout"])
        for (opt, _), sd in zip(self.optimizers(), st["optimizers"], strict=True):
            opt.load_state_dict(sd)
        restore_state(self.gbuf, st["gbuf"])
        restore_state(self.sbuf, st["sbuf"])
        if not self.binary:
            restore_state(self.ou, st["ou"])
        self.pending = None if st["pending"] is None else tuple(st["pending"])

    def snapshot(self, history: History, seconds: float, env_steps: int,
                 updates: int) -> TrainedJoint:  # fmt: skip
        net = self.guide.q if self.binary else self.guide.actor
        return TrainedJoint(self.c, copy.deepcopy(net), copy.deepcopy(self.scout.q), history,
                            seconds, env_steps, updates)  # fmt: skip


class ScoutPhaseLearners(JointLearners):
    """:class:`JointLearners` whose guide is frozen: each update is the scout's alone (a scout
    phase of :mod:`.alternation`)."""

    def update(self, episodes: Tensor, active: Tensor | None = None) -> None:
        s = self.sbuf.sample(self.c.scout.batch_size, self.gen)
        self.update_scout(s, active)


def phase_learners(
    c: JointConfig, learn: str, team: dict[str, Any], index: int
) -> tuple[JointLearners, torch.Generator]:
    """The learners of alternation phase ``index`` (config ``c``, ``learn`` "guide" or
    "scout"), both online and target networks set to ``team``'s ``{"guide", "scout"}`` state
    dicts (a REAL guide: its whole DDPG, ``team["guide_agent"]``, the targets set to its online
    actor and critic): :data:`~effcomm.train.guided_robot.alternation.PhaseFactory`."""
    # the stream of studies/guide_polish.py, so that the study's phases stay those it measured
    gen = torch.Generator().manual_seed(sub_seed(c.seed, "polish", f"{index}"))
    learners = JointLearners(c, gen) if learn == "guide" else ScoutPhaseLearners(c, gen)
    nets = [(learners.scout, team["scout"])]
    if learners.binary:
        nets.append((learners.guide, team["guide"]))
    else:
        ddpg = learners.guide
        ddpg.load_state_dict(team["guide_agent"])
        pairs = [(ddpg.actor, ddpg.actor_target), (ddpg.critic, ddpg.critic_target)]
        if hasattr(ddpg, "critic_obs"):
            pairs.append((ddpg.critic_obs, ddpg.critic_obs_target))
        for online, target in pairs:
            target.load_state_dict(online.state_dict())
    for net, sd in nets:
        net.q.load_state_dict(sd)
        net.q_target.load_state_dict(sd)
    return learners, gen


def train_joint(
    config: JointConfig,
    progress: Any = None,
    checkpoint: Checkpointer | None = None,
    metrics: MetricsLog | None = None,
) -> TrainedJoint:
    """Train ``K = len(config.channels)`` guide/scout teams side by side.

    Args:
        config: see :class:`~effcomm.train.guided_robot.config.JointConfig`.
        progress: as :func:`~effcomm.train.guided_robot.loop.run_training`.
        checkpoint: as ``run_training`` (an interrupted run resumes bit for bit on CPU).
        metrics: as ``run_training``.

    Returns:
        :class:`TrainedJoint` with the online networks (after the alternation phases of
        :mod:`.alternation` when ``config.alternation_rounds > 0``).
    """
    gen = torch.Generator().manual_seed(sub_seed(config.seed, "agents"))
    learners = JointLearners(config, gen)
    if config.alternation_rounds:
        return train_alternating(config, learners, gen, phase_learners, progress, checkpoint,
                                 metrics)  # fmt: skip
    return run_training(config, learners, gen, progress, checkpoint, metrics)
