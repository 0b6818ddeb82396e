"""Alternating best responses after joint training: the phases of ``alternation_rounds > 0``.

After the team's own budget, ``1 + 2R`` phases (``R = JointConfig.alternation_rounds``): a
guide phase, then ``R`` rounds of a scout phase and a guide phase. In a guide phase the scout
is frozen and greedy and the guide learns (epsilon ``alternation_epsilon``) for
``alternation_guide_share`` of the budget; in a scout phase the guide is frozen and greedy and
the scout learns on the frozen guide's value of the next state (the CTDE target) for
``alternation_scout_share``. The share is of the env-step budget where there is one
(`quick`, `default`), else of the episodes (`paper`). Each phase starts from the previous
team's online networks (their targets reset to them), with a fresh replay, Adam state and envs:
the learned form of the exact alternation in :mod:`effcomm.baselines.joint_opt`, measured in
studies/README.md ("From a learned team to a better one").

Checkpoints: the run's one checkpoint file holds ``{"phase", "start", "run"}``: the phase
under way (0: the team's own training), the team it started from with the counters so far,
and :func:`~effcomm.train.guided_robot.loop.run_training`'s state within it (None at the
phase's first step, saved with the metrics rows so far). A resumed run skips the phases done,
so ``train_state.pt`` stays the one file a run folder resumes from.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Any

import torch

from effcomm.agents.exploration import EpsilonSchedule
from effcomm.runs import Checkpointer, MetricsLog
from effcomm.train.guided_robot.config import JointConfig
from effcomm.train.guided_robot.loop import History, Learners, run_training
from effcomm.train.guided_robot.trained import TrainedJoint

__all__ = ["PhaseFactory", "phase_config", "phase_plan", "train_alternating"]

#: ``(phase config, "guide" or "scout", the team's {"guide", "scout"} state dicts, phase index
#: from 0) -> (learners with those weights, their generator)``.
PhaseFactory = Callable[[JointConfig, str, dict[str, Any], int], tuple[Learners, torch.Generator]]


def phase_plan(c: JointConfig) -> list[tuple[str, float]]:
    """The phases after the team's training: ``[(agent that learns, share of the budget)]``."""
    guide = ("guide", c.alternation_guide_share)
    return [guide] + [("scout", c.alternation_scout_share), guide] * c.alternation_rounds


def phase_config(c: JointConfig, learn: str, share: float) -> JointConfig:
    """The config of a phase in which only ``learn`` ("guide" or "scout") learns, for ``share``
    of ``c``'s budget: the other agent frozen and greedy, the learner's epsilon held at
    ``c.alternation_epsilon``, the scout (in its phases) on the CTDE target."""
    if learn not in ("guide", "scout"):
        raise ValueError(f"learn must be 'guide' or 'scout', got {learn!r}")
    eps = EpsilonSchedule(c.alternation_epsilon, c.alternation_epsilon, 1.0)
    greedy = EpsilonSchedule(0.0, 0.0, 1.0)
    guide = learn == "guide"
    frozen_real = {} if guide or c.guide == "binary" else {
        "guide_ddpg": replace(c.guide_ddpg, ou_sigma=0.0)}  # fmt: skip
    if c.env_steps is not None:
        budget: dict[str, Any] = {"env_steps": max(1, int(share * c.env_steps))}
    else:
        budget = {"episodes": max(1, int(share * c.episodes))}
    return replace(
        c, train_scout=not guide, scout_target="guide",
        epsilon=eps if guide else greedy, scout_epsilon=greedy if guide else eps,
        scout_delay_episodes=0, noise_curriculum=0.0, scout_updates=1, alternation_rounds=0,
        max_seconds=None if c.max_seconds is None else share * c.max_seconds, **budget,
        **frozen_real,
    )  # fmt: skip


class _PhaseCheckpoint:
    """Phase ``phase``'s view of the run's checkpoint (the module docstring): what
    :func:`run_training` saves is wrapped with the phase and the team it started from."""

    def __init__(self, base: Checkpointer, phase: int, start: dict | None, run: dict | None):
        self.base, self.phase, self.start, self.run = base, phase, start, run

    def load(self) -> dict[str, Any] | None:
        return self.run

    def maybe_save(self, step: int, state: Callable[[], dict[str, Any]]) -> bool:
        return self.base.maybe_save(
            step, lambda: {"phase": self.phase, "start": self.start, "run": state()}
        )


class _PhaseMetrics:
    """The run's metrics log as a phase writes it: steps after the earlier phases' episodes,
    ``budget_used`` the share of the whole run's budget, seconds and updates cumulative."""

    def __init__(self, base: MetricsLog, phase: int, start: dict, share: float) -> None:
        self.base, self.phase, self.start, self.share = base, phase, start, share

    def log(self, step: int, **values: float) -> None:
        s = self.start
        values.update(
            budget_used=s["used"] + self.share * values["budget_used"],
            train_seconds=s["seconds"] + values["train_seconds"],
            updates=s["updates"] + values["updates"],
            phase=self.phase,
        )
        self.base.log(s["episodes"] + step, **values)

    def state(self) -> list[dict[str, float]]:
        return self.base.state()

    def load_state(self, rows: list[dict[str, float]]) -> None:
        self.base.load_state(rows)


def _after(start: dict, trained: TrainedJoint, share: float, history: History | None,
           learners: Learners) -> dict:  # fmt: skip
    """The ``start`` of the next phase: ``trained``'s weights and the counters so far; with a
    REAL guide also its whole DDPG (``"guide_agent"``: the critic, which the actor's next phase
    learns from)."""
    h = trained.history
    team = trained.state()
    if trained.config.guide != "binary":
        team["guide_agent"] = {k: v.detach().clone() for k, v in
                               learners.guide.state_dict().items()}  # fmt: skip
    return {
        "team": team,
        "history": start["history"] if history is None else
        {"episodes": list(history.episodes), "steps": [list(s) for s in history.steps]},
        "seconds": start["seconds"] + trained.wall_seconds,
        "env_steps": start["env_steps"] + trained.env_steps,
        "updates": start["updates"] + trained.updates,
        "episodes": start["episodes"] + (h.episodes[-1] if h.episodes else 0),
        "used": start["used"] + share,
    }  # fmt: skip


def train_alternating(
    c: JointConfig,
    learners: Learners,
    gen: torch.Generator,
    make_phase: PhaseFactory,
    progress: Callable[[int, float, Callable[[], Any]], None] | None = None,
    checkpoint: Checkpointer | None = None,
    metrics: MetricsLog | None = None,
) -> TrainedJoint:
    """Train ``learners`` (the team of ``c``, generator ``gen``) on ``c``'s budget, then the
    phases of :func:`phase_plan`, each built by ``make_phase``.

    Returns:
        :class:`TrainedJoint` with ``c``, the last phase's networks, the team's own training
        curve, and the seconds, env steps and updates of all the phases together.
    """
    if c.alternation_rounds < 1:
        raise ValueError(f"alternation_rounds must be >= 1, got {c.alternation_rounds}")
    plan = phase_plan(c)
    total = 1.0 + sum(share for _, share in plan)
    saved = None if checkpoint is None else checkpoint.load()
    at = 0 if saved is None else int(saved["phase"])
    run = None if saved is None else saved["run"]
    start: dict[str, Any] = {"history": {"episodes": [], "steps": []}, "seconds": 0.0,
                             "env_steps": 0, "updates": 0, "episodes": 0, "used": 0.0}  # fmt: skip
    if at > 0:
        start = saved["start"]
        if run is None and metrics is not None and saved.get("metrics") is not None:
            # saved at the phase's first step
            metrics.load_state(saved["metrics"])
    trained: TrainedJoint | None = None
    for i in range(at, len(plan) + 1):
        if i == 0:
            cfg, share, team_learners, team_gen = c, 1.0 / total, learners, gen
        else:
            learn, frac = plan[i - 1]
            cfg, share = phase_config(c, learn, frac), frac / total
            team_learners, team_gen = make_phase(cfg, learn, start["team"], i - 1)
        ck = None if checkpoint is None else _PhaseCheckpoint(checkpoint, i, start, run)
        log = None if metrics is None else _PhaseMetrics(metrics, i, start, share)
        s0, e0 = start["seconds"], start["episodes"]
        prog = None if progress is None else (
            lambda e, t, snap, s0=s0, e0=e0: progress(e0 + e, s0 + t, snap))  # fmt: skip
        trained = run_training(cfg, team_learners, team_gen, prog, ck, log)
        history = trained.history if i == 0 else None
        start, run = _after(start, trained, share, history, team_learners), None
        if checkpoint is not None and i < len(plan):  # the next phase starts from here
            rows = None if metrics is None else metrics.state()
            checkpoint.save(i + 1, {"phase": i + 1, "start": start, "run": None,
                                    "metrics": rows})  # fmt: skip
    assert trained is not None
    h = start["history"]
    return TrainedJoint(c, trained.guide, trained.scout,
                        History(list(h["episodes"]), [list(s) for s in h["steps"]]),
                        start["seconds"], start["env_steps"], start["updates"])  # fmt: skip
