"""with_noisy_comm(..., flatten=True): flat spaces, the same game as the Dict form, PettingZoo
conformance, and SuperSuit's vector env with a Stable-Baselines3 policy on one wrapped game."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from gymnasium import spaces
from pettingzoo.classic import rps_v2
from pettingzoo.test import parallel_api_test, parallel_seed_test

from effcomm.channels import AWGN, BSC, Erasure
from effcomm.comm import with_noisy_comm
from effcomm.comm.flat import FlatNoisyCommEnv
from effcomm.envs import speaker_listener_v0


def _rps(flatten=True, **kw):
    return with_noisy_comm(rps_v2.parallel_env(max_cycles=20), BSC(0.2), M=3, flatten=flatten,
                           **kw)  # fmt: skip


def test_flat_spaces():
    env = _rps(mask=True)
    assert isinstance(env, FlatNoisyCommEnv)
    obs = env.observation_space("player_0")
    # rps observes Discrete(4) (one-hot: 4), hears one sender (3 symbols), one "heard" flag.
    assert isinstance(obs, spaces.Box) and obs.shape == (8,) and obs.dtype == np.float32
    assert obs.low.tolist() == [0, 0, 0, 0, -1, -1, -1, 0] and obs.high.tolist() == [1] * 8
    act = env.action_space("player_0")
    assert isinstance(act, spaces.MultiDiscrete) and act.nvec.tolist() == [3, 2, 2, 2]
    assert env.observation_spaces["player_1"] is env.observation_space("player_1")
    sl = with_noisy_comm(speaker_listener_v0.parallel_env(num_targets=3), BSC(0.1), M=2,
                         topology=[("speaker_0", "listener_0")], flatten=True)  # fmt: skip
    assert sl.action_space("listener_0") == spaces.Discrete(3)  # sends nothing: as it was
    assert sl.action_space("speaker_0").nvec.tolist() == [1, 2, 2]


def test_box_actions_with_real_messages():
    mpe2 = pytest.importorskip("mpe2", reason="mpe2 not installed (pip install effcomm[mpe])")
    from mpe2 import simple_speaker_listener_v4

    del mpe2
    base = simple_speaker_listener_v4.parallel_env(max_cycles=5, continuous_actions=True)
    env = with_noisy_comm(base, AWGN(5.0), M=2, signal="real", flatten=True)
    orig = base.action_space("listener_0")
    act = env.action_space("listener_0")
    assert isinstance(act, spaces.Box) and act.shape == (orig.shape[0] + 2,)
    assert act.low.tolist() == [*orig.low.tolist(), -1, -1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        parallel_api_test(env, num_cycles=10)


@pytest.mark.parametrize("signal, channel", [("real", AWGN(5.0)), ("binary", BSC(0.1))])
def test_pairs_without_a_flat_form_are_refused(signal, channel):
    if signal == "real":  # a Discrete action with real messages
        with pytest.raises(ValueError, match=r"flatten=True: agent 'player_0'.*real messages"):
            with_noisy_comm(rps_v2.parallel_env(), channel, M=2, signal=signal, flatten=True)
    else:  # a Box action with bits
        mpe2 = pytest.importorskip("mpe2", reason="mpe2 not installed")
        env = mpe2.simple_speaker_listener_v4.parallel_env(continuous_actions=True)
        with pytest.raises(ValueError, match="binary messages"):
            with_noisy_comm(env, channel, M=2, flatten=True)
    with pytest.raises(ValueError, match="flatten must be"):
        with_noisy_comm(rps_v2.parallel_env(), channel, M=2, flatten="yes")


def test_flat_env_plays_the_same_game_as_the_dict_env():
    # Same seeds, the same choices in both forms: same observations, rewards and channel noise.
    flat, plain = _rps(mask=True), _rps(flatten=False, mask=True)
    fo, _ = flat.reset(seed=3)
    po, _ = plain.reset(seed=3)
    rng = np.random.default_rng(0)
    for _ in range(20):
        for a in plain.agents:
            # The layout by hand: one-hot observation (4), received (1 x 3), heard (1).
            hand = np.concatenate([np.eye(4)[po[a]["observation"]], po[a]["received"][0],
                                   po[a]["heard"]])  # fmt: skip
            assert np.array_equal(fo[a], hand.astype(np.float32))
        acts = {a: np.array([rng.integers(3), *rng.integers(0, 2, 3)]) for a in plain.agents}
        fo, fr, ft, fu, _ = flat.step(acts)
        po, pr, pt, pu, _ = plain.step(
            {a: {"action": int(v[0]), "message": v[1:]} for a, v in acts.items()}
        )
        assert (fr, ft, fu) == (pr, pt, pu)
        if not plain.agents:
            break
    assert flat.incoming("player_0") == ("player_1",)  # the Dict env's API passes through


def test_flat_env_conforms():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        parallel_api_test(_rps(mask=True), num_cycles=30)
        parallel_api_test(
            with_noisy_comm(speaker_listener_v0.parallel_env(num_speakers=2), Erasure(0.3), M=2,
                            flatten=True),
            num_cycles=30,
        )  # fmt: skip
    parallel_seed_test(_rps, num_cycles=20)


def test_supersuit_vector_env_and_an_sb3_policy():
    ss = pytest.importorskip("supersuit", reason="pip install effcomm[sb3]")
    sb3 = pytest.importorskip("stable_baselines3", reason="pip install effcomm[sb3]")
    env = ss.dtype_v0(ss.flatten_v0(ss.black_death_v3(_rps(mask=True))), np.float32)
    vec = ss.pettingzoo_env_to_vec_env_v1(env)
    vec = ss.concat_vec_envs_v1(vec, 2, num_cpus=0, base_class="stable_baselines3")
    assert vec.num_envs == 4  # 2 copies x 2 agents, one shared policy
    obs = vec.reset()
    assert obs.shape == (4, 8)
    model = sb3.PPO("MlpPolicy", vec, n_steps=16, batch_size=16, n_epochs=1, device="cpu")
    model.learn(64)
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (4, 4)
    assert all(env.action_space("player_0").contains(a.astype(np.int64)) for a in action)
