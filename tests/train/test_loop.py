"""The training loop's update schedule, counted with stub learners: per-member credit under the
paper's schedule (one update per a member's own finished episode, up to its own budget), one
shared credit under ``updates_per_step``."""

from __future__ import annotations

from typing import Any

import pytest
import torch
from torch import Tensor

from effcomm.train.guided_robot.config import TrainingSchedule
from effcomm.train.guided_robot.loop import History, run_training


class _Clockwork:
    """``K`` members of ``N`` envs; env ``(k, n)`` finishes an episode every ``period[k][n]``
    vector steps. Records, per vector step, each member's finished episodes and updates."""

    def __init__(self, period: list[list[int]]) -> None:
        self.period = torch.tensor(period)  # [K, N]
        self.envs = [object()] * len(period)
        self.t = 0
        self.finished: list[Tensor] = []  # per vector step, [K]
        self.updated: list[Tensor] = []  # per vector step, [K] updates
        self.masks: list[Tensor | None] = []
        self.fractions: list[float] = []  # anneal's argument, before each vector step

    def optimizers(self) -> list:
        return []

    def anneal(self, budget_used: float) -> None:
        self.fractions.append(budget_used)

    def step(self, epsilon: Tensor, episodes: Tensor) -> Tensor:
        self.t += 1
        done = self.t % self.period == 0
        self.finished.append(done.sum(1))
        self.updated.append(torch.zeros(len(self.envs), dtype=torch.long))
        return torch.where(done, self.period, 0)

    def ready(self) -> bool:
        return True

    def update(self, episodes: Tensor, active: Tensor | None = None) -> None:
        self.masks.append(active)
        self.updated[-1] += 1 if active is None else active.long()

    def state(self) -> dict[str, Any]:
        return {}

    def load_state(self, state: dict[str, Any]) -> None:
        pass

    def snapshot(self, history: History, seconds: float, env_steps: int, updates: int):
        return updates


def _run(period, **kw):
    learners = _Clockwork(period)
    c = TrainingSchedule(**{"history_every": 5, "learning_starts": 0, **kw})
    calls = run_training(c, learners, torch.Generator())
    return learners, torch.stack(learners.finished), torch.stack(learners.updated), calls


def test_paper_schedule_gives_each_member_one_update_per_its_own_episode_up_to_its_budget():
    E = 40
    learners, finished, updated, calls = _run([[1], [3], [7]], episodes=E)  # members' rates
    totals = finished.cumsum(0)  # [T, K] episodes after each vector step
    before = totals - finished
    within = totals.clamp(max=E) - before.clamp(max=E)  # the episodes inside each budget
    assert torch.equal(updated, within)  # one update per own finished episode, at that step
    assert updated.sum(0).tolist() == [E, E, E]  # and each stops at its own budget
    assert updated[before[:, 0] >= E, 0].sum() == 0  # member 0, done first, is then frozen
    assert int(totals[-1].min()) == E and int(totals[-2].min()) < E  # ends with the slowest
    assert calls == len(learners.masks) and any(m is not None for m in learners.masks)


def test_paper_schedule_counts_several_episodes_of_one_step_and_clips_at_the_budget():
    E = 10  # member 0 finishes 3 episodes a step: 3, 6, 9, 12 -> only 10 count
    _, _, updated, _ = _run([[1, 1, 1], [2, 4, 4]], episodes=E, num_envs=3)
    assert updated.sum(0).tolist() == [E, E]
    assert updated[:4, 0].tolist() == [3, 3, 3, 1]


def test_paper_schedule_with_one_member_is_one_update_per_episode():
    learners, finished, updated, calls = _run([[3]], episodes=20)
    assert torch.equal(updated, finished) and calls == 20
    assert all(m is None for m in learners.masks)  # every update is of the whole ensemble


def test_half_an_update_per_episode_is_per_member():
    _, _, updated, _ = _run([[1], [2]], episodes=9, updates_per_episode=0.5)
    assert updated.sum(0).tolist() == [4, 4]  # floor(9 / 2): the last half-credit is unused
    assert updated[:9, 0].tolist() == [0, 1] * 4 + [0]


def test_per_step_schedule_updates_every_member_together_until_the_slowest_is_done():
    learners, finished, updated, calls = _run(
        [[1], [4]], episodes=12, updates_per_episode=0.0, updates_per_step=0.5
    )
    T = len(finished)
    assert T == 48  # member 1 needs 48 steps for its 12 episodes
    assert all(m is None for m in learners.masks) and calls == T // 2
    assert updated.sum(0).tolist() == [T // 2, T // 2]  # member 0 kept learning past its 12


def test_the_learners_anneal_on_the_budget_used_before_each_step():
    """``anneal`` gets 0 before the first vector step, then the fraction of the budget used by
    the steps before it (here episodes: the members' mean over ``E``), never decreasing."""
    E = 20
    learners, finished, _, _ = _run([[1], [2]], episodes=E)
    assert len(learners.fractions) == len(finished)
    mean_before = (finished.cumsum(0) - finished).double().mean(1) / E  # [T]
    assert learners.fractions == pytest.approx(mean_before.clamp(max=1.0).tolist())
    assert learners.fractions[0] == 0.0
