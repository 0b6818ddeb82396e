"""Alternating best responses after joint training (``JointConfig.alternation_rounds``) and the
fast scout (``scout_updates``): each phase freezes the right agent, the run resumes bit for bit
from its one checkpoint file, and the configs say what they train."""

import csv
from dataclasses import replace

import pytest
import torch

from effcomm.agents.exploration import EpsilonSchedule
from effcomm.channels import ChannelSpec
from effcomm.runs import Checkpointer, MetricsLog
from effcomm.train.guided_robot import (
    config_from_dict,
    config_to_dict,
    default_joint_config,
    train_joint,
)
from effcomm.train.guided_robot.alternation import phase_config, phase_plan
from effcomm.train.guided_robot.joint import JointLearners, phase_learners
from effcomm.train.guided_robot.loop import run_training

torch.set_num_threads(1)


def _cfg(**kw):
    base = {
        "L": 4, "t_max": 50, "episodes": 10**9, "env_steps": 32 * 100, "num_envs": 32,
        "updates_per_step": 1.0, "learning_starts": 256, "history_every": 10,
        "epsilon": EpsilonSchedule(decay_episodes=1_000),
        "channels": (ChannelSpec("bsc", p_e=0.1),), "scout_recipe": "ctde",
        "alternation_rounds": 1, "alternation_guide_share": 0.5, "alternation_scout_share": 0.5,
    }  # fmt: skip
    base.update(kw)
    return default_joint_config("quick", **base)


def _params(net: torch.nn.Module) -> list[torch.Tensor]:
    return [p.detach().clone() for p in net.parameters()]


def _same(a: list[torch.Tensor], b: list[torch.Tensor]) -> bool:
    return all(torch.equal(x, y) for x, y in zip(a, b, strict=True))


def test_the_plan_is_a_guide_phase_then_rounds_of_scout_and_guide():
    c = _cfg(alternation_rounds=2, alternation_guide_share=0.2, alternation_scout_share=0.1)
    assert phase_plan(c) == [("guide", 0.2), ("scout", 0.1), ("guide", 0.2),
                             ("scout", 0.1), ("guide", 0.2)]  # fmt: skip


def test_a_phase_config_freezes_the_other_agent_and_takes_its_share_of_the_budget():
    c = _cfg(alternation_epsilon=0.07)
    g, s = phase_config(c, "guide", 0.25), phase_config(c, "scout", 0.5)
    assert (g.train_scout, s.train_scout) == (False, True)
    assert g.epsilon(0.0) == g.epsilon(10**6) == pytest.approx(0.07)  # the learner's, held
    assert g.scout_epsilon(0.0) == 0.0 and s.epsilon(0.0) == 0.0  # the frozen one is greedy
    assert s.scout_epsilon(10**6) == pytest.approx(0.07)
    assert g.scout_target == s.scout_target == "guide"
    assert (g.env_steps, s.env_steps) == (800, 1600) and g.episodes == c.episodes
    assert g.alternation_rounds == s.alternation_rounds == 0 and s.scout_updates == 1
    # without an env-step budget (the `paper` schedule) the share is of the episodes
    p = replace(c, env_steps=None, episodes=1000)
    assert phase_config(p, "scout", 0.1).episodes == 100
    with pytest.raises(ValueError, match="learn must be"):
        phase_config(c, "both", 0.1)


@pytest.fixture(scope="module")
def team():
    return train_joint(replace(_cfg(), alternation_rounds=0, env_steps=32 * 20))


@pytest.mark.parametrize("learn", ["guide", "scout"])
def test_each_phase_trains_only_its_agent(learn, team):
    c = _cfg()
    before_guide, before_scout = _params(team.guide), _params(team.scout)
    cfg = phase_config(c, learn, 0.5)
    learners, gen = phase_learners(cfg, learn, team.state(), 0)
    assert _same(_params(learners.guide.q), before_guide)  # starts from the team
    assert _same(_params(learners.scout.q_target), before_scout)
    after = run_training(cfg, learners, gen)
    assert after.updates > 0
    guide_moved = not _same(_params(after.guide), before_guide)
    scout_moved = not _same(_params(after.scout), before_scout)
    assert (guide_moved, scout_moved) == ((True, False) if learn == "guide" else (False, True))


def test_alternating_training_counts_every_phase_and_keeps_the_recipe_in_its_config():
    c = _cfg()
    tj = train_joint(c)
    main = train_joint(replace(c, alternation_rounds=0))
    # 100 vector steps, then phases of 50, 50 and 50
    assert tj.env_steps == main.env_steps + 3 * 32 * 50
    assert tj.history.episodes == main.history.episodes  # the curve is the team's own
    assert tj.config == c and tj.updates > main.updates
    assert not _same(_params(tj.guide), _params(main.guide))
    assert not _same(_params(tj.scout), _params(main.scout))


@pytest.mark.slow
@pytest.mark.parametrize(
    ("every_steps", "guide"),
    [(10, "binary"), (10**6, "binary"), (10, "real")],  # within a phase / at phase boundaries
)
def test_an_interrupted_alternation_resumes_bit_for_bit(tmp_path, every_steps, guide):
    c = _cfg() if guide == "binary" else _real()
    calls = []
    whole = train_joint(c, progress=lambda e, s, snap: calls.append(e))
    n = len(calls)
    ck = Checkpointer(tmp_path / "train_state.pt", every_s=None, every_steps=every_steps,
                      tag="t")  # fmt: skip
    seen, phases = [], len(phase_plan(c)) + 1

    def stop(ep, s, snap):
        seen.append(ep)
        if len(seen) == (3 * n) // 4:  # in the last phases
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        train_joint(c, progress=stop, checkpoint=ck, metrics=MetricsLog(tmp_path))
    assert ck.load()["phase"] >= 2
    resumed = train_joint(c, checkpoint=ck, metrics=MetricsLog(tmp_path))
    assert _same(_params(whole.guide), _params(resumed.guide))
    assert _same(_params(whole.scout), _params(resumed.scout))
    assert (whole.env_steps, whole.updates) == (resumed.env_steps, resumed.updates)
    assert whole.history.episodes == resumed.history.episodes
    with (tmp_path / "metrics.csv").open() as f:  # what `effcomm status` reads
        rows = list(csv.DictReader(f))
    assert len(rows) == n  # no row lost or repeated over the resume
    used = [float(r["budget_used"]) for r in rows]
    steps = [float(r["step"]) for r in rows]
    assert used == sorted(used) and steps == sorted(steps) and 0.95 < used[-1] <= 1.0
    assert sorted({int(float(r["phase"])) for r in rows}) == list(range(phases))


def test_scout_updates_gives_the_scout_that_many_steps_per_guide_step():
    c = _cfg(alternation_rounds=0, env_steps=32 * 20, scout_updates=3)
    gen = torch.Generator().manual_seed(0)
    learners = JointLearners(c, gen)
    run_training(c, learners, gen)

    def steps(opt) -> set[int]:
        return {int(s["step"].max()) for s in opt.state.values()}

    (g,) = steps(learners.guide.optimizer)
    assert g > 0 and steps(learners.scout.optimizer) == {3 * g}


def test_the_later_fields_are_left_out_of_the_dict_at_their_neutral_default():
    plain = config_to_dict(_cfg(alternation_rounds=0))
    assert not {"scout_updates", "alternation_rounds", "alternation_epsilon"} & set(plain)
    c = _cfg(scout_updates=4, alternation_rounds=2)
    d = config_to_dict(c)
    assert (d["scout_updates"], d["alternation_rounds"]) == (4, 2)
    assert config_from_dict(d) == c


@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"scout_updates": 0}, "scout_updates"),
        ({"alternation_rounds": -1}, "alternation_rounds"),
        ({"alternation_guide_share": 0.0}, r"alternation_guide_share must be in \(0, 1\]"),
        ({"alternation_scout_share": 1.5}, r"alternation_scout_share must be in \(0, 1\]"),
        ({"alternation_epsilon": -0.1}, r"alternation_epsilon must be in \[0, 1\]"),
        ({"train_scout": False}, "train_scout=True"),
    ],
)
def test_bad_alternation_settings_name_the_parameter(kw, match):
    with pytest.raises(ValueError, match=match):
        _cfg(**kw)


def _real(**kw):
    return _cfg(guide="real", channels=(ChannelSpec("awgn", snr_db=5.0),), **kw)


def test_a_frozen_real_guide_sends_without_noise_and_a_learning_one_keeps_its_ou_noise():
    c = _real()
    assert c.guide_ddpg.ou_sigma > 0
    assert phase_config(c, "scout", 0.5).guide_ddpg.ou_sigma == 0.0
    assert phase_config(c, "guide", 0.5).guide_ddpg == c.guide_ddpg


@pytest.fixture(scope="module")
def real_team():
    """A short REAL team and its state as a phase starts from it (the whole DDPG too)."""
    c = replace(_real(), alternation_rounds=0, env_steps=32 * 20)
    gen = torch.Generator().manual_seed(0)
    learners = JointLearners(c, gen)
    trained = run_training(c, learners, gen)
    team = trained.state()
    team["guide_agent"] = {k: v.clone() for k, v in learners.guide.state_dict().items()}
    return team


@pytest.mark.parametrize("learn", ["guide", "scout"])
def test_each_phase_of_a_real_team_trains_only_its_agent_from_the_teams_critic(learn, real_team):
    cfg = phase_config(_real(), learn, 0.5)
    learners, gen = phase_learners(cfg, learn, real_team, 0)
    ddpg = learners.guide
    critic = {k: v for k, v in real_team["guide_agent"].items() if k.startswith("critic.")}
    assert critic and all(torch.equal(ddpg.state_dict()[k], v) for k, v in critic.items())
    assert _same(_params(ddpg.critic_target), _params(ddpg.critic))  # targets reset to it
    before_actor, before_scout = _params(ddpg.actor), _params(learners.scout.q)
    after = run_training(cfg, learners, gen)
    assert after.updates > 0
    guide_moved = not _same(_params(after.guide), before_actor)
    scout_moved = not _same(_params(after.scout), before_scout)
    assert (guide_moved, scout_moved) == ((True, False) if learn == "guide" else (False, True))


def test_a_real_team_alternates_and_counts_every_phase():
    c = _real()
    tj = train_joint(c)
    main = train_joint(replace(c, alternation_rounds=0))
    assert tj.env_steps == main.env_steps + 3 * 32 * 50
    assert tj.history.episodes == main.history.episodes
    assert not _same(_params(tj.guide), _params(main.guide))
    assert not _same(_params(tj.scout), _params(main.scout))
