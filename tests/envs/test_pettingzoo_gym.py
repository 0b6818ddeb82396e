"""PettingZoo and Gymnasium conformance of the effcomm envs, and their agreement with the cores."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test, seed_test

from effcomm.channels import AWGN, BSC, BurstNoise, Noiseless
from effcomm.envs import (
    GUIDED_ROBOT_ID,
    MOVES,
    GuidedRobotVecEnv,
    channel_coding_v0,
    guided_robot_v0,
    message_index_to_symbols,
    register_envs,
)

# Constructors, not instances: a channel with memory must not be shared by two envs.
CONFIGS = {
    "robot-binary-noiseless": (guided_robot_v0, lambda: {}),
    "robot-binary-bsc": (guided_robot_v0, lambda: {"channel": BSC(0.2), "L": 4, "t_max": 6}),
    "robot-real-bn-noisy": (
        guided_robot_v0,
        lambda: {"channel": BurstNoise(5.0, 0.2), "guide_inputs": "real", "delta": 0.1},
    ),
    "coding-awgn": (channel_coding_v0, lambda: {}),
    "coding-bn": (channel_coding_v0, lambda: {"channel": BurstNoise(0.0, 0.5), "B": 3, "M": 5}),
}


@pytest.fixture(autouse=True)
def _quiet():
    # The conformance tests warn about style (agent names, infinite Box bounds, zero first
    # observation of the listener); those are documented choices.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


@pytest.mark.parametrize("name", CONFIGS)
def test_pettingzoo_conformance(name):
    mod, kwargs = CONFIGS[name]
    api_test(mod.env(**kwargs()), num_cycles=200)
    parallel_api_test(mod.parallel_env(**kwargs()), num_cycles=200)
    seed_test(lambda: mod.env(**kwargs()), num_cycles=50)
    parallel_seed_test(lambda: mod.parallel_env(**kwargs()), num_cycles=50)


def test_spaces():
    env = guided_robot_v0.env(L=5, M=6)
    env.reset(seed=0)
    assert env.possible_agents == ["guide", "scout"]
    assert env.observation_space("guide") is env.observation_space("guide")
    assert env.observation_space("guide").shape == (50,)
    assert env.action_space("guide") == gymnasium.spaces.Discrete(64)
    assert env.action_space("scout") == gymnasium.spaces.Discrete(16)
    assert np.isinf(env.observation_space("scout").high).all()
    bsc = guided_robot_v0.env(channel=BSC(0.1))
    assert (bsc.observation_space("scout").high == 1).all()
    real = guided_robot_v0.env(guide_inputs="real", channel=AWGN(3.0))
    space = real.action_space("guide")
    assert isinstance(space, gymnasium.spaces.Box) and space.shape == (7,)
    cc = channel_coding_v0.env(B=3, M=5)
    assert cc.possible_agents == ["transmitter", "receiver"]
    assert cc.action_space("receiver") == gymnasium.spaces.Discrete(8)
    assert cc.observation_space("transmitter").shape == (8,)


def test_guided_robot_aec_order_and_team_reward():
    env = guided_robot_v0.env(L=8, M=7)
    env.reset(seed=3)
    core = env.unwrapped.core
    assert env.agent_selection == "guide"
    guide_obs = env.observe("guide")
    assert torch.equal(torch.from_numpy(guide_obs), core.observe_guide()[0])
    env.step(37)  # the guide's message index
    assert env.agent_selection == "scout"
    expected = message_index_to_symbols(torch.tensor(37), 7).numpy()
    np.testing.assert_array_equal(env.observe("scout"), expected)  # noiseless channel
    assert env.rewards == {"guide": 0.0, "scout": 0.0}
    # Steer the scout greedily: the move whose landing cell is nearest the treasure.
    for _ in range(20):
        if env.agent_selection == "scout":
            s, g = core.scout_pos[0], core.treasure_pos[0]
            target = s + MOVES  # [16, 2]
            inside = ((target >= 0) & (target < 8)).all(1, keepdim=True)
            target = torch.where(inside, target, s)
            env.step(int((target - g).abs().max(1).values.argmin()))
            r = env.rewards["guide"]
            assert env.rewards["scout"] == r and r in (-1.0, 10.0)
            if r == 10.0:
                assert env.terminations == {"guide": True, "scout": True}
                assert env.agent_selection == "guide"
                obs, rew, term, trunc, _ = env.last()
                L2 = 64
                assert obs[:L2].argmax() == obs[L2:].argmax()  # terminal obs: on the treasure
                assert rew == 10.0 and term and not trunc
                break
        else:
            env.step(0)
    else:
        pytest.fail("the greedy scout did not reach the treasure in 10 moves")


def test_guided_robot_truncation_in_aec():
    env = guided_robot_v0.env(L=8, t_max=4)
    env.reset(seed=0)
    core = env.unwrapped.core
    core.set_state(torch.tensor([0]), torch.tensor([63]))  # (0, 0) and (7, 7)
    for _ in range(4):
        env.step(0)
        env.step(1)  # [-1, 0] from x = 0: stays against the wall
    assert env.truncations == {"guide": True, "scout": True}
    assert not any(env.terminations.values())


def test_parallel_messages_arrive_one_step_late():
    par = guided_robot_v0.parallel_env(M=7)
    obs, _ = par.reset(seed=1)
    assert set(obs) == {"guide", "scout"} and not obs["scout"].any()  # nothing heard yet
    obs, rewards, *_ = par.step({"guide": 5, "scout": 1})
    # The message of this step is in the scout's new observation, to act on next step.
    np.testing.assert_array_equal(obs["scout"], message_index_to_symbols(torch.tensor(5), 7))
    assert rewards["guide"] == rewards["scout"]


def test_channel_coding_aec_round():
    env = channel_coding_v0.env(B=2, M=4, channel=Noiseless())
    env.reset(seed=0)
    msg = int(np.argmax(env.observe("transmitter")))
    env.step(np.array([1.0, -1.0, 0.5, 0.0], dtype=np.float32))
    y = env.observe("receiver")
    np.testing.assert_allclose((y**2).sum(), 4.0, rtol=1e-5)  # power-normalised
    env.step(msg)
    assert env.rewards == {"transmitter": 1.0, "receiver": 1.0}
    assert env.terminations == {"transmitter": True, "receiver": True}
    assert env.infos["receiver"] == {"message": msg, "correct": True}
    env.reset(seed=0)
    env.step(np.zeros(4, dtype=np.float32))
    env.step((msg + 1) % 4)
    assert env.rewards["transmitter"] == 0.0


def test_gymnasium_registration_and_check_env():
    assert GUIDED_ROBOT_ID in gymnasium.registry
    register_envs()  # idempotent
    env = gymnasium.make(GUIDED_ROBOT_ID, L=8, delta=0.0)
    check_env(env.unwrapped)
    assert env.observation_space.shape == (128,) and env.observation_space.dtype == np.float32
    assert env.action_space == gymnasium.spaces.Discrete(16)
    noisy = gymnasium.make(GUIDED_ROBOT_ID, L=5, delta=0.3, t_max=7, render_mode="ansi")
    check_env(noisy.unwrapped)
    noisy.reset(seed=0)
    assert noisy.render().count("S") == 1


def test_gymnasium_env_follows_the_core():
    """Same seed, same moves: the gym env (N = 1 core) and a core env give the same episode."""
    env = gymnasium.make(GUIDED_ROBOT_ID, L=6, t_max=15)
    core = GuidedRobotVecEnv(1, L=6, t_max=15)
    obs, _ = env.reset(seed=8)
    np.testing.assert_array_equal(obs, core.reset(seed=8)[0].numpy())
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(100):
        a = int(rng.integers(16))
        obs, r, term, trunc, _ = env.step(a)
        c_obs, c_r, c_term, c_trunc, info = core.step(torch.tensor([a]))
        assert (r, term, trunc) == (c_r.item(), bool(c_term), bool(c_trunc))
        if term or trunc:
            np.testing.assert_array_equal(obs, info["final_observation"][0].numpy())
            ended += 1
            obs, _ = env.reset(seed=100 + ended)
            c_obs = core.reset(seed=100 + ended)
        np.testing.assert_array_equal(obs, c_obs[0].numpy())
    assert ended >= 3


def test_import_effcomm_registers_the_gymnasium_env():
    """gymnasium >= 1.0 has no plugin entry points: `import effcomm` registers the env."""
    import subprocess
    import sys

    code = "import gymnasium, effcomm; gymnasium.make('effcomm/GuidedRobot-v0').reset(seed=0)"
    assert subprocess.run([sys.executable, "-c", code], timeout=120).returncode == 0
