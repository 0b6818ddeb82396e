"""studies/checkpoint_eval.py reads a run's training checkpoint, plain or of an alternating
column (whose state wraps the phase under way): the networks it loads are the learners' own."""

import importlib.util
from dataclasses import replace
from pathlib import Path

import torch

from effcomm.channels import ChannelSpec
from effcomm.runs import Checkpointer
from effcomm.train.guided_robot import default_joint_config
from effcomm.train.guided_robot.joint import JointLearners
from effcomm.train.guided_robot.loop import run_training

torch.set_num_threads(1)
STUDY = Path(__file__).resolve().parents[2] / "studies" / "checkpoint_eval.py"


def _study():
    spec = importlib.util.spec_from_file_location("checkpoint_eval", STUDY)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _cfg(**kw):
    return default_joint_config(
        "quick", L=4, t_max=50, episodes=10**9, env_steps=32 * 20, num_envs=32,
        updates_per_step=1.0, learning_starts=64, history_every=10, scout_recipe="ctde",
        channels=(ChannelSpec("bsc", p_e=0.1), ChannelSpec("bsc", p_e=0.2)), **kw,
    )  # fmt: skip


def test_a_plain_checkpoint_gives_the_learners_networks(tmp_path):
    cfg = _cfg()
    gen = torch.Generator().manual_seed(0)
    learners = JointLearners(cfg, gen)
    ck = Checkpointer(tmp_path / "train_state.pt", every_s=None, every_steps=20)
    run_training(cfg, learners, gen, checkpoint=ck)  # the last save is at the last step, 20
    guide, scout, where = _study().load_checkpoint_nets(ck.path)
    assert where == "training, 20 vector steps"
    assert guide.num_models == scout.num_models == 2
    for mine, theirs in ((guide, learners.guide.q), (scout, learners.scout.q)):
        for a, b in zip(mine.state_dict().values(), theirs.state_dict().values(), strict=True):
            assert torch.equal(a, b)


def test_an_alternating_checkpoint_names_its_phase(tmp_path):
    from effcomm.train.guided_robot import train_joint

    cfg = replace(_cfg(), alternation_rounds=1, alternation_guide_share=0.5,
                  alternation_scout_share=0.5)  # fmt: skip
    ck = Checkpointer(tmp_path / "train_state.pt", every_s=None, every_steps=5)
    trained = train_joint(cfg, checkpoint=ck)
    guide, scout, where = _study().load_checkpoint_nets(ck.path)
    assert where.startswith("phase ") and where.endswith(" vector steps")
    assert guide.num_models == scout.num_models == 2
    # the phases' last checkpoint is of the last phase's learners: the trained team
    y = torch.randn(2, 5, cfg.M)
    assert torch.equal(scout(y).argmax(-1), trained.scout(y).argmax(-1))


def test_a_checkpoint_between_two_phases_gives_the_team_the_next_starts_from(tmp_path):
    from effcomm.train.guided_robot import train_joint

    cfg = replace(_cfg(), alternation_rounds=1, alternation_guide_share=0.5,
                  alternation_scout_share=0.5)  # fmt: skip
    # no periodic save: the last checkpoint is the one before the last phase (a guide phase:
    # the scout it starts from is the trained one; the guide goes on learning)
    ck = Checkpointer(tmp_path / "train_state.pt", every_s=None, every_steps=10**9)
    trained = train_joint(cfg, checkpoint=ck)
    guide, scout, where = _study().load_checkpoint_nets(ck.path)
    assert where == "start of phase 3" and guide.num_models == 2
    for a, b in zip(scout.state_dict().values(), trained.scout.state_dict().values(), strict=True):
        assert torch.equal(a, b)
    pairs = zip(guide.state_dict().values(), trained.guide.state_dict().values(), strict=True)
    assert not all(torch.equal(a, b) for a, b in pairs)
