"""Text rendering of episodes."""

import pytest
import torch

from effcomm.baselines import optimal_separation
from effcomm.channels import BSC, ChannelSpec
from effcomm.codes import hc_mapping
from effcomm.envs.guided_robot import GuidedRobotVecEnv
from effcomm.play import play_episodes, trace_episode
from effcomm.train.guided_robot import guide_observation_table, play_run, save_separation


def test_play_separation_shows_grid_and_codewords():
    env = GuidedRobotVecEnv(1, 8, 0.0, channel=BSC(0.2), seed=4)
    text = play_episodes(optimal_separation(8, 0.0, hc_mapping()), env, episodes=2)
    assert text.count("episode ") == 2
    assert "T" in text and "sent" in text and "received" in text
    # every step row carries a 7-bit sent and received word
    rows = [r for r in text.splitlines() if r.strip()[:1].isdigit() and "(" in r and "  " in r]
    words = [w for r in rows for w in r.split() if len(w) == 7 and set(w) <= {"0", "1"}]
    assert len(words) >= 4


def test_trace_reaches_treasure_noiseless():
    env = GuidedRobotVecEnv(1, 8, 0.0, seed=1)
    env.reset()
    tr = trace_episode(optimal_separation(8, 0.0, hc_mapping()), env)
    assert tr.reached and tr.final == tr.treasure
    assert 1 <= len(tr.steps) <= 4


def test_play_run_from_directory(tmp_path):
    table = torch.as_tensor(optimal_separation(8, 0.0, hc_mapping()).policy)
    run = save_separation(tmp_path / "r", table, "HC", ChannelSpec("bsc", p_e=0.1), 0.0, {})
    text = play_run(run, episodes=3, seed=0)
    assert text.count("episode ") == 3
    with pytest.raises(ValueError, match="episodes"):
        play_run(run, episodes=0)
    assert guide_observation_table(2).shape == (16, 8)
