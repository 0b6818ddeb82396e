"""Fidelity levels: one object per level owns every budget; `paper` is the paper's algorithm."""

from __future__ import annotations

from dataclasses import replace

import pytest

from effcomm.channels import ChannelSpec
from effcomm.fidelity import FIDELITIES, get_fidelity
from effcomm.train import channel_coding as cc
from effcomm.train import guided_robot as gr


def test_get_fidelity_by_name_or_object_and_bad_names():
    assert get_fidelity("quick") is FIDELITIES["quick"]
    assert get_fidelity(FIDELITIES["paper"]) is FIDELITIES["paper"]
    with pytest.raises(
        ValueError, match=r"fidelity must be one of \('quick', 'default', 'paper'\)"
    ):
        get_fidelity("fast")


def test_paper_fidelity_trains_the_paper_s_schedule():
    """`paper`'s joint and noiseless configs are the configs' defaults: the paper's algorithm
    (500K episodes one at a time, one update per episode, lambda = 1000)."""
    ch = (ChannelSpec("bsc", p_e=0.1),)
    assert gr.default_joint_config("paper", ch) == gr.JointConfig(channels=ch)
    assert gr.default_noiseless_config("paper") == gr.NoiselessConfig()
    paper = FIDELITIES["paper"].coding
    assert (paper.episodes, paper.batch_size, paper.large_batch) == (500_000, 1, False)


def test_a_trainer_reads_its_budget_from_the_fidelity():
    quick = FIDELITIES["quick"]
    longer = replace(quick, joint=replace(quick.joint, env_steps=123_456))
    cfg = gr.default_joint_config(longer, (ChannelSpec("bsc"),))
    assert cfg.env_steps == 123_456 and cfg.history_every == 123_456 // 2_000
    coding = replace(quick, coding=replace(quick.coding, large_batch=False))
    assert cc.default_config("ddpg", coding) == cc.default_config("ddpg", "paper")


def test_fidelities_change_budgets_not_the_evaluation_contract():
    for fid in FIDELITIES.values():
        assert set(fid.evaluation()) == {
            "name", "eval_episodes", "bler_max_errors", "bler_max_blocks", "joint_snr_stride"
        }  # fmt: skip
    assert FIDELITIES["default"].eval_episodes == FIDELITIES["paper"].eval_episodes == 10_000
