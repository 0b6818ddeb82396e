"""The training loop that the joint and the noiseless trainers share.

How the paper's algorithm maps onto parallel episodes
-----------------------------------------------------
The paper plays one episode at a time and, after each, makes one gradient step per agent on a
minibatch of 128 from a 100K replay. Here every member of an ensemble of ``K`` models (e.g. the
points of a channel sweep) plays ``num_envs`` episodes at once in its own
:class:`~effcomm.envs.guided_robot.GuidedRobotVecEnv`; all ``K`` models step together with one
batched matmul per layer, and there is no Python loop over episodes.

- **Epsilon** follows the paper's schedule in *finished episodes*: after each vector step a
  member's counter grows by the number of its episodes that ended, and
  ``epsilon = eps_end + (eps_0 - eps_end) exp(-episodes / lambda)`` is per member.
- **Updates, per episode** (``updates_per_episode > 0``, the paper's schedule): each member has
  its own credit, which grows by ``updates_per_episode`` per episode *it* finished (and by
  ``updates_per_step`` per vector step) until it has finished ``episodes``. An update step takes
  every member whose credit reached 1 (one gradient step of each of its agents on its own
  minibatch, then its soft target update) and leaves the others frozen: their weights, targets
  and Adam states do not change (:class:`~effcomm.agents.optim.EnsembleAdam`). So each member
  makes exactly ``updates_per_episode`` updates per episode of its own, and stops learning at
  its own ``episodes``: its env keeps stepping with the others (they step together), but
  nothing it plays then changes it. With ``num_envs = 1, updates_per_episode = 1,
  updates_per_step = 0`` this is the paper's schedule for every member: one update per its
  own episode, 500K episodes of its own.
- **Updates, per step** (``updates_per_episode = 0``, the large-batch budgets): one credit grows
  by ``updates_per_step`` per vector step (a fixed update-to-data ratio); whenever it reaches 1
  every member updates. The members step and update together until the budget is spent.
- **Learning rates** follow a cosine from their configured value to ``lr_final_ratio`` times it
  over the budget (1: constant, the paper).
- **Budget**: training stops once every member has finished ``episodes`` episodes, or has made
  ``env_steps`` env steps (all members step together, so they all make the same number), or
  after ``max_seconds``. The learning-rate cosine and the ``budget_used`` metric follow the
  members' mean.
- **Checkpoints**: the whole state (the learners', the envs', the generator, the loop's
  counters, the members' credits among them) is saved periodically and resumed bit for bit on
  CPU.

A trainer supplies its agents as a :class:`Learners`; :func:`run_training` is the loop.
"""

from __future__ import annotations

import copy
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
import torch
from torch import Tensor

from effcomm.envs.guided_robot import GuidedRobotVecEnv
from effcomm.runs import Checkpointer, MetricsLog, capture_state, restore_state
from effcomm.train.guided_robot.config import TrainingSchedule

__all__ = ["History", "Learners", "Recorder", "budget_fraction", "run_training"]


@dataclass
class History:
    """Training curve: ``episodes[p]`` finished episodes and ``steps[p, k]`` the mean length of
    member ``k``'s training episodes that ended since the previous point (the convergence
    figure's Step and steps columns)."""

    episodes: list[int] = field(default_factory=list)
    steps: list[list[float]] = field(default_factory=list)

    def member(self, k: int) -> History:
        return History(list(self.episodes), [[s[k]] for s in self.steps])

    def as_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """``([P], [P, K])`` arrays."""
        return np.asarray(self.episodes, dtype=np.int64), np.asarray(self.steps, dtype=np.float64)


class Recorder:
    """Accumulates finished-episode lengths per member on device; syncs only at record points."""

    def __init__(self, K: int, every: int) -> None:
        self.every = every
        self.history = History()
        self.total = torch.zeros(K, dtype=torch.long)
        self._len_sum = torch.zeros(K, dtype=torch.float64)
        self._count = torch.zeros(K, dtype=torch.long)
        self._next = every

    def add(self, episode_length: Tensor) -> Tensor:
        """``episode_length: [K, N]`` (0 where not done) -> ``[K]`` episodes finished now."""
        done = episode_length > 0
        finished = done.sum(dim=1)
        self.total += finished
        self._count += finished
        self._len_sum += episode_length.sum(dim=1).double()
        return finished

    def maybe_record(self, mean_total: float) -> bool:
        """Append a history point if ``mean_total`` reached the next one; True if it did."""
        if mean_total < self._next:
            return False
        steps = (self._len_sum / self._count.clamp_min(1)).tolist()
        self.history.episodes.append(round(mean_total))
        self.history.steps.append(steps)
        self._len_sum.zero_()
        self._count.zero_()
        self._next = (math.floor(mean_total / self.every) + 1) * self.every
        return True


class Learners(Protocol):
    """The agents of one trainer, as :func:`run_training` drives them."""

    envs: list[GuidedRobotVecEnv]

    def optimizers(self) -> list[tuple[torch.optim.Optimizer, float]]:
        """Each optimiser with its base learning rate (for the cosine schedule)."""

    def anneal(self, budget_used: float) -> None:
        """Set what changes with the share of the budget used so far (``budget_used`` in
        [0, 1], before each vector step): the training channels of a noise curriculum."""

    def step(self, epsilon: Tensor, episodes: Tensor) -> Tensor:
        """Act in every env (``epsilon: [K]``; ``episodes: [K]`` finished so far), store the
        transitions; returns ``[K, N]`` the lengths of the episodes that ended (0 elsewhere)."""

    def ready(self) -> bool:
        """Whether the replays hold enough to update."""

    def update(self, episodes: Tensor, active: Tensor | None = None) -> None:
        """One gradient step of every agent of the members where ``active: [K]`` (bool) is True
        (None: every member); the others are left exactly as they are."""

    def state(self) -> dict[str, Any]:
        """The learners' training state (networks, optimisers, replays, noise)."""

    def load_state(self, state: dict[str, Any]) -> None:
        """Inverse of :meth:`state`."""

    def snapshot(self, history: History, seconds: float, env_steps: int, updates: int) -> Any:
        """A copy of the trained agents (the trainer's ``Trained*`` result)."""


def budget_fraction(
    cfg: TrainingSchedule, mean_total: float, elapsed: float, env_steps: int = 0
) -> float:
    """Fraction of the budget used: episodes, env steps or wall time, whichever is furthest."""
    frac = mean_total / cfg.episodes
    if cfg.env_steps is not None:
        frac = max(frac, env_steps / cfg.env_steps)
    if cfg.max_seconds is not None:
        frac = max(frac, elapsed / cfg.max_seconds)
    return min(frac, 1.0)


def _set_lr(optimizers: list[tuple[torch.optim.Optimizer, float]], ratio: float, frac: float):
    """Cosine decay from each optimiser's base lr to ``ratio`` times it."""
    if ratio == 1.0:
        return
    scale = ratio + (1.0 - ratio) * 0.5 * (1.0 + math.cos(math.pi * frac))
    for opt, base in optimizers:
        for g in opt.param_groups:
            g["lr"] = base * scale


def _budget_spent(c: TrainingSchedule, rec: Recorder, env_steps: int, elapsed: float) -> bool:
    """Whether every member has its episodes, or the env steps or seconds are spent."""
    if int(rec.total.min()) >= c.episodes:
        return True
    if c.env_steps is not None and env_steps >= c.env_steps:
        return True
    return c.max_seconds is not None and elapsed >= c.max_seconds


def _per_member_credit(
    c: TrainingSchedule, credit: Tensor, before: Tensor, after: Tensor
) -> tuple[Tensor, int]:
    """Grow the members' ``credit: [K]`` (float64, in place) by the episodes each finished
    within its budget (``before``, ``after``: ``[K]`` finished episodes around the vector
    step), take its whole updates out: ``([K] updates per member, their max)``."""
    learning = before < c.episodes  # [K], members that had not yet finished their episodes
    counted = after.clamp(max=c.episodes) - before.clamp(max=c.episodes)
    credit += c.updates_per_episode * counted.double() + c.updates_per_step * learning.double()
    n_up = credit.floor()
    credit -= n_up
    return n_up, int(n_up.max())


def run_training(
    c: TrainingSchedule,
    learners: Learners,
    gen: torch.Generator,
    progress: Callable[[int, float, Callable[[], Any]], None] | None = None,
    checkpoint: Checkpointer | None = None,
    metrics: MetricsLog | None = None,
) -> Any:
    """Train ``learners`` under schedule ``c`` (see the module docstring) and return their
    :meth:`~Learners.snapshot`.

    Args:
        c: the schedule and budget.
        learners: the agents, their envs already reset.
        gen: the generator of every draw of the learners (part of the checkpoint).
        progress: optional ``progress(episodes_done, seconds, snapshot)`` called at each history
            point; ``snapshot()`` returns a copy of the agents trained so far (time spent in the
            callback is not counted as training time).
        checkpoint: saves the whole training state periodically and resumes from it: an
            interrupted run continues bit for bit on CPU (give it a tag that identifies ``c``).
        metrics: logs, at each history point, the members' mean training-episode length,
            epsilon, updates, training seconds and ``budget_used`` (read by ``effcomm status``).
    """
    K, N = len(learners.envs), c.num_envs
    rec = Recorder(K, c.history_every)
    per_member = c.updates_per_episode > 0
    # per member ([K], float64) under the paper's schedule; one float under updates_per_step
    credit: Tensor | float = torch.zeros(K, dtype=torch.float64) if per_member else 0.0
    updates, steps = 0, 0
    start = time.perf_counter()

    def snapshot(seconds: float) -> Any:
        return learners.snapshot(copy.deepcopy(rec.history), seconds, steps * N, updates)

    def train_state() -> dict[str, Any]:
        return {
            "learners": learners.state(), "rec": capture_state(rec),
            "envs": [capture_state(e) for e in learners.envs], "gen": gen.get_state(),
            "credit": credit, "updates": updates, "steps": steps,
            "seconds": time.perf_counter() - start,
            "metrics": None if metrics is None else metrics.state(),
        }  # fmt: skip

    saved = None if checkpoint is None else checkpoint.load()
    if saved is not None:
        learners.load_state(saved["learners"])
        restore_state(rec, saved["rec"])
        for env, st in zip(learners.envs, saved["envs"], strict=True):
            restore_state(env, st)
        gen.set_state(saved["gen"])
        if metrics is not None and saved["metrics"] is not None:
            metrics.load_state(saved["metrics"])
        credit, updates, steps = saved["credit"], saved["updates"], saved["steps"]
        if per_member:  # a float from before per-member credit: every member had it
            credit = torch.as_tensor(credit, dtype=torch.float64).expand(K).clone()
        start -= saved["seconds"]
    opts = learners.optimizers()
    mean_total = float(rec.total.double().mean())
    frac = budget_fraction(c, mean_total, time.perf_counter() - start, steps * N)
    eps = c.epsilon(rec.total)  # [K]
    while True:
        learners.anneal(frac)
        ep_len = learners.step(eps, rec.total)  # [K, N]
        steps += 1
        # what follows from the episode counts is recomputed only when one ended: with one
        # env per member (`paper`) most steps end none, and these small ops add up
        finished = rec.add(ep_len)  # [K]
        ended = bool(finished.any())
        member_up, n_up = None, 0
        if isinstance(credit, Tensor):
            if ended or c.updates_per_step:  # else every member's credit grows by 0
                before = rec.total - finished
                member_up, n_up = _per_member_credit(c, credit, before, rec.total)
        else:
            credit += c.updates_per_step
            n_up = int(credit)
            credit -= n_up
        if ended:
            mean_total = float(rec.total.double().mean())
            eps = c.epsilon(rec.total)
        frac = budget_fraction(c, mean_total, time.perf_counter() - start, steps * N)
        _set_lr(opts, c.lr_final_ratio, frac)
        if learners.ready():
            for j in range(n_up):
                if member_up is None:
                    learners.update(rec.total)
                else:
                    active = member_up > j  # [K]
                    learners.update(rec.total, None if bool(active.all()) else active)
                updates += 1
        recorded = rec.maybe_record(mean_total)
        elapsed = time.perf_counter() - start
        if recorded:
            used = budget_fraction(c, mean_total, elapsed, steps * N)
            if metrics is not None:
                metrics.log(
                    round(mean_total),
                    mean_steps=float(np.mean(rec.history.steps[-1])),
                    epsilon=float(eps.mean()),
                    updates=updates,
                    train_seconds=elapsed,
                    budget_used=used,
                )
            if progress is not None:  # callback time is not training time
                t_cb = time.perf_counter()
                progress(round(mean_total), elapsed, lambda t=elapsed: snapshot(t))
                start += time.perf_counter() - t_cb
        if checkpoint is not None:
            checkpoint.maybe_save(steps, train_state)
        if _budget_spent(c, rec, steps * N, elapsed):
            break
    return snapshot(time.perf_counter() - start)
