"""Independent learners on wrapped envs: learning a trivial game, seeding, run folders, CLI."""

from __future__ import annotations

import argparse
import functools
import json

import numpy as np
import pytest
import torch
from gymnasium import spaces
from pettingzoo import ParallelEnv

from effcomm.channels import AWGN, BSC, Erasure, MultipleAccessAWGN, Noiseless
from effcomm.comm.cli import add_train_parser, parse_channel, parse_topology, run_train
from effcomm.comm.learner import IndependentLearner, LearnerConfig
from effcomm.comm.train import TrainConfig, train_independent
from effcomm.envs import speaker_listener_v0

T, K = 4, 2
GAME = functools.partial(speaker_listener_v0.parallel_env, num_targets=K, max_cycles=T)
LINK = [("speaker_0", "listener_0")]
FAST = {"num_envs": 16, "eval_episodes": 400}


# With M = 1 a power-normalised real message is its sign, whose gradient is zero: DDPG needs M > 1.
@pytest.mark.parametrize("algo, M", [("dqn", 1), ("ddpg", 2)])
def test_learns_to_communicate_over_a_clean_link(algo, M):
    cfg = TrainConfig(episodes=800, **FAST)
    result = train_independent(GAME, Noiseless(), algo, M=M, topology=LINK, config=cfg)
    best = speaker_listener_v0.best_return(K, T)  # 3.5: a blind first guess, then all right
    blind = speaker_listener_v0.best_return(K, T, channel=False)  # 2.0
    # Learned: within 0.2 of the best, far above what no channel allows (a random listener
    # would have a 95% interval of +-0.07 around 2.0 over 400 episodes).
    assert result.eval_return.value >= best - 0.2 > blind + 1.0
    assert result.returns.shape == (800,)


def test_no_channel_cannot_beat_guessing():
    cfg = TrainConfig(episodes=300, **FAST)
    result = train_independent(GAME, None, "dqn", config=cfg)
    est = result.eval_return
    # Every guess is right w.p. 1/K whatever the policy: mean T/K, per-episode sd sqrt(T/4)/K*2.
    se = np.sqrt(T * (1 / K) * (1 - 1 / K)) / np.sqrt(est.n)
    assert abs(est.value - T / K) <= 4 * se
    assert set(result.learners) == {"speaker_0", "listener_0"}
    assert "message" not in result.learners["speaker_0"].heads


def test_same_seed_same_run():
    cfg = TrainConfig(episodes=64, num_envs=8, eval_episodes=16, seed=3)
    a = train_independent(GAME, BSC(0.2), "dqn", M=2, topology=LINK, config=cfg)
    b = train_independent(GAME, BSC(0.2), "dqn", M=2, topology=LINK, config=cfg)
    assert np.array_equal(a.returns, b.returns)
    assert a.eval_return == b.eval_return


def test_run_folder(tmp_path):
    cfg = TrainConfig(episodes=32, num_envs=4, eval_episodes=8)
    train_independent(GAME, AWGN(3.0), "ddpg", M=2, topology=LINK, config=cfg, out=tmp_path)
    result = json.loads((tmp_path / "result.json").read_text())
    assert result["eval_episodes"] == 8
    lines = (tmp_path / "metrics.csv").read_text().splitlines()
    # step: the episode, from 1; return: the mean over agents; then each agent's own.
    assert lines[0] == "step,return,return/speaker_0,return/listener_0" and len(lines) == 33
    config = json.loads((tmp_path / "config.json").read_text())
    assert config["algo"] == "ddpg" and config["topology"] == [list(LINK[0])]


def test_three_agents_over_a_multiple_access_channel_runs():
    game = functools.partial(speaker_listener_v0.parallel_env, num_speakers=2, max_cycles=3)
    links = [("speaker_0", "listener_0"), ("speaker_1", "listener_0")]
    cfg = TrainConfig(episodes=32, num_envs=4, eval_episodes=8)
    result = train_independent(game, MultipleAccessAWGN(5.0), "dqn", 2, links, cfg)
    assert set(result.learners) == {"speaker_0", "speaker_1", "listener_0"}


def test_third_party_env_trains():
    pytest.importorskip("mpe2", reason="mpe2 not installed (pip install effcomm[mpe])")
    from mpe2 import simple_speaker_listener_v4

    game = functools.partial(simple_speaker_listener_v4.parallel_env, max_cycles=5)
    cfg = TrainConfig(episodes=4, num_envs=2, eval_episodes=2)
    result = train_independent(game, BSC(0.1), "dqn", M=2, topology="broadcast", config=cfg)
    assert result.returns.shape == (4,)


def test_validation():
    with pytest.raises(ValueError, match="algo"):
        train_independent(GAME, Noiseless(), "ppo")
    with pytest.raises(ValueError, match="env_factory"):
        train_independent(42, Noiseless())
    with pytest.raises(ValueError, match="env_factory must return"):
        train_independent(lambda: "env", Noiseless(), config=TrainConfig(episodes=1))
    with pytest.raises(ValueError, match="episodes"):
        TrainConfig(episodes=0)
    with pytest.raises(ValueError, match="gamma"):
        LearnerConfig(gamma=2.0)
    box = spaces.Dict({"action": spaces.Box(-np.inf, np.inf, (2,))})
    with pytest.raises(ValueError, match="finite bounds"):
        IndependentLearner(spaces.Box(0, 1, (3,)), box)
    with pytest.raises(ValueError, match="Discrete and Box"):
        IndependentLearner(spaces.Box(0, 1, (3,)), spaces.MultiDiscrete([2, 3]))
    with pytest.raises(ValueError, match="binary messages"):
        act = spaces.Dict({"action": spaces.Discrete(2), "message": spaces.Box(-1, 1, (2,))})
        IndependentLearner(spaces.Box(0, 1, (3,)), act, "dqn")
    act = spaces.Dict({"action": spaces.Discrete(2), "message": spaces.Box(-1, 1, (1,))})
    with pytest.raises(ValueError, match="M >= 2"):
        IndependentLearner(spaces.Box(0, 1, (3,)), act, "ddpg")


@pytest.mark.parametrize(
    "spec, expected",
    [
        ("none", None),
        ("noiseless", Noiseless),
        ("bsc:0.1", BSC),
        ("awgn:5", AWGN),
        ("erasure:0.2", Erasure),
        ("erasure:0.2:10", Erasure),
        ("mac:3", MultipleAccessAWGN),
    ],
)
def test_parse_channel(spec, expected):
    ch = parse_channel(spec)
    assert ch is None if expected is None else isinstance(ch, expected)


@pytest.mark.parametrize(
    "spec, match",
    [("bsc", "--channel"), ("bsc:x", "bad number"), ("bsc:0.7", "p_e"), ("qam:3", "--channel")],
)
def test_parse_channel_errors(spec, match):
    with pytest.raises(ValueError, match=match):
        parse_channel(spec)


def test_parse_topology():
    assert parse_topology("broadcast") == "broadcast"
    assert parse_topology("a>b, c>b") == [("a", "b"), ("c", "b")]
    with pytest.raises(ValueError, match="--topology"):
        parse_topology("a-b")


def _parser():
    parser = argparse.ArgumentParser(prog="effcomm")
    add_train_parser(parser.add_subparsers(dest="command"))
    return parser


def test_cli_train(tmp_path, capsys):
    argv = [
        "train", "--env", "effcomm.envs.speaker_listener_v0:parallel_env",
        "--env-kwargs", '{"num_targets": 2, "max_cycles": 3}', "--channel", "bsc:0.1",
        "--topology", "speaker_0>listener_0", "--episodes", "32", "--num-envs", "4",
        "--eval-episodes", "8", "--M", "2", "--out", str(tmp_path / "run"),
    ]  # fmt: skip
    assert run_train(_parser().parse_args(argv)) == 0
    assert "greedy return" in capsys.readouterr().out
    assert (tmp_path / "run" / "result.json").exists()


@pytest.mark.parametrize(
    "extra, match",
    [
        (["--env", "nomodule:make"], "--env: cannot import"),
        (["--env", "effcomm.envs.speaker_listener_v0"], "MODULE:FACTORY"),
        (["--env", "effcomm.envs.speaker_listener_v0:nothing"], "no callable"),
        (["--env-kwargs", "[1]"], "--env-kwargs"),
        (["--env-kwargs", '{"colour": 1}'], "--env-kwargs do not fit"),
        (["--channel", "awgn"], "--channel"),
        (["--algo", "ppo"], "--algo"),
        (["--episodes", "0"], "--episodes"),
        (["--gamma", "1.5"], "--gamma"),
        (["--topology", "speaker_0>nobody"], "unknown agent"),
    ],
)
def test_cli_bad_input_is_value_error(tmp_path, extra, match):
    base = {
        "--env": "effcomm.envs.speaker_listener_v0:parallel_env",
        "--channel": "noiseless",
        "--episodes": "4",
        "--eval-episodes": "2",
        "--out": str(tmp_path),
    }
    for k, v in zip(extra[::2], extra[1::2], strict=True):
        base[k] = v
    argv = ["train", *[x for kv in base.items() for x in kv]]
    with pytest.raises(ValueError, match=match):
        run_train(_parser().parse_args(argv))


class _Bandit(ParallelEnv):
    """One agent, one step: reward ``-(a - 1.5)^2`` for a ``Box(-2, 2)`` action."""

    metadata = {"name": "bandit"}  # noqa: RUF012
    possible_agents = ["a"]  # noqa: RUF012

    def __init__(self):
        self._obs = spaces.Box(0.0, 1.0, (1,), np.float32)
        self._act = spaces.Box(-2.0, 2.0, (1,), np.float32)

    def observation_space(self, agent):
        return self._obs

    def action_space(self, agent):
        return self._act

    def reset(self, seed=None, options=None):
        self.agents = ["a"]
        return {"a": np.ones(1, np.float32)}, {"a": {}}

    def step(self, actions):
        r = -float((actions["a"][0] - 1.5) ** 2)
        self.agents = []
        obs = {"a": np.ones(1, np.float32)}
        return obs, {"a": r}, {"a": True}, {"a": False}, {"a": {}}


def test_box_action_head_learns_a_continuous_bandit():
    cfg = TrainConfig(episodes=2000, num_envs=4, updates_per_step=2, eval_episodes=16)
    result = train_independent(_Bandit, None, config=cfg)
    learner = result.learners["a"]
    action, _ = learner.act(torch.ones(1, 1), 0.0)
    # The best action is 1.5; the greedy one must be within 0.2 (reward loss < 0.04).
    assert abs(action.item() - 1.5) <= 0.2
    assert -2.0 <= action.item() <= 2.0


def test_box_actions_on_mpe_continuous_run():
    pytest.importorskip("mpe2", reason="mpe2 not installed (pip install effcomm[mpe])")
    from mpe2 import simple_speaker_listener_v4

    game = functools.partial(
        simple_speaker_listener_v4.parallel_env, max_cycles=5, continuous_actions=True
    )
    cfg = TrainConfig(episodes=4, num_envs=2, eval_episodes=2)
    result = train_independent(game, AWGN(5.0), "ddpg", M=2, config=cfg)
    assert result.learners["listener_0"].continuous
