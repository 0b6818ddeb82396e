"""The noisy-communication wrapper: PettingZoo conformance, timing, topologies, seeding."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import torch
from gymnasium import spaces
from pettingzoo import ParallelEnv
from pettingzoo.classic import rps_v2
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test, seed_test
from pettingzoo.utils.wrappers import BaseParallelWrapper

from effcomm.channels import AWGN, BSC, BurstNoise, Erasure, MultipleAccessAWGN, Noiseless, bpsk
from effcomm.comm import resolve_topology, with_noisy_comm, with_noisy_comm_aec
from effcomm.envs import guided_robot_nocomm_v0, speaker_listener_v0

K_SE = 4.0  # statistical tolerances: 4 standard errors


def _mpe_speaker_listener():
    pytest.importorskip("mpe2", reason="mpe2 not installed (pip install effcomm[mpe])")
    from mpe2 import simple_speaker_listener_v4

    return simple_speaker_listener_v4.parallel_env(max_cycles=25)


def _mpe_reference():
    pytest.importorskip("mpe2", reason="mpe2 not installed (pip install effcomm[mpe])")
    from mpe2 import simple_reference_v3

    return simple_reference_v3.parallel_env(max_cycles=25)


THIRD_PARTY = {
    "mpe2.simple_speaker_listener_v4": _mpe_speaker_listener,
    "mpe2.simple_reference_v3": _mpe_reference,
    "pettingzoo.classic.rps_v2": lambda: rps_v2.parallel_env(max_cycles=30),
}
SETUPS = {
    "bsc-binary": (lambda: BSC(0.1), "binary"),
    "awgn-real": (lambda: AWGN(3.0), "real"),
    "mac-real": (lambda: MultipleAccessAWGN(5.0), "real"),
    "erasure-binary": (lambda: Erasure(0.3), "binary"),
    "burst-real": (lambda: BurstNoise(5.0, 0.2), "real"),  # a channel with memory
}


@pytest.mark.parametrize("setup", SETUPS)
@pytest.mark.parametrize("name", THIRD_PARTY)
def test_pettingzoo_conformance(name, setup):
    make_env = THIRD_PARTY[name]
    make_channel, signal = SETUPS[setup]

    def par():
        return with_noisy_comm(make_env(), make_channel(), M=3, signal=signal)

    def aec():
        return with_noisy_comm_aec(make_env(), make_channel(), M=3, signal=signal)

    with warnings.catch_warnings():  # PettingZoo warns that Dict spaces are not Box/Discrete
        warnings.simplefilter("ignore")
        parallel_api_test(par(), num_cycles=60)
        api_test(aec(), num_cycles=30)
    parallel_seed_test(par, num_cycles=30)
    seed_test(aec, num_cycles=30)


def test_aec_input_is_converted():
    env = with_noisy_comm(rps_v2.env(), BSC(0.0), M=2)
    obs, _ = env.reset(seed=0)
    assert set(obs) == {"player_0", "player_1"}


def _sl(num_speakers=1, max_cycles=5, **kw):
    return speaker_listener_v0.parallel_env(num_speakers=num_speakers, max_cycles=max_cycles, **kw)


def test_messages_arrive_one_step_late_and_silence_before():
    links = [("speaker_0", "listener_0")]
    env = with_noisy_comm(_sl(), Noiseless(), M=4, topology=links)
    obs, _ = env.reset(seed=0)
    assert np.array_equal(obs["listener_0"]["received"], np.zeros((1, 4), np.float32))
    assert "received" not in obs["speaker_0"]
    assert "message" not in env.action_space("listener_0").spaces
    bits = np.array([0, 1, 1, 0])
    obs, *_ = env.step({"speaker_0": {"action": 0, "message": bits}, "listener_0": {"action": 0}})
    # The message of step t is in the observation step t returns, used at step t + 1.
    assert np.array_equal(obs["listener_0"]["received"][0], bpsk(torch.tensor(bits)).numpy())
    obs, *_ = env.step({"speaker_0": {"action": 0}, "listener_0": {"action": 0}})
    assert np.array_equal(obs["listener_0"]["received"], np.zeros((1, 4)))  # silent sender


def test_real_signals_are_power_normalised():
    env = with_noisy_comm(_sl(), Noiseless(), M=3, signal="real")
    env.reset(seed=0)
    m = np.array([0.2, -0.1, 0.05], np.float32)
    obs, *_ = env.step({"speaker_0": {"action": 0, "message": m}, "listener_0": {"action": 0}})
    y = obs["listener_0"]["received"][0]
    assert np.sum(y**2) == pytest.approx(3.0, rel=1e-5)
    assert np.allclose(y / np.linalg.norm(y), m / np.linalg.norm(m), atol=1e-6)


def test_broadcast_links_have_independent_noise():
    # Listener and speaker_1 both hear speaker_0; their noise must be independent. 1000 steps
    # of M = 8 symbols: 8000 noise samples per link (as 4000 steps of M = 2, at a quarter of the
    # env steps), so the 4-SE tolerances below are 0.063 nv on the variance and 0.045 on the
    # correlation.
    n, snr_db, M = 1000, 0.0, 8
    env = with_noisy_comm(
        speaker_listener_v0.parallel_env(num_speakers=2, max_cycles=n), AWGN(snr_db), M=M
    )
    assert env.incoming("listener_0") == ("speaker_0", "speaker_1")
    env.reset(seed=1)
    silent = {"action": 0, "message": np.zeros(M, np.int64)}  # bits 0 -> symbols +1
    act = {"speaker_0": silent, "speaker_1": silent, "listener_0": silent}
    a, b = [], []
    for _ in range(n):
        obs, *_ = env.step(act)
        a.append(obs["listener_0"]["received"][0] - 1.0)  # speaker_0 -> listener noise
        b.append(obs["speaker_1"]["received"][0] - 1.0)  # speaker_0 -> speaker_1 noise
    a, b = np.concatenate(a), np.concatenate(b)
    k, nv = a.size, 10 ** (-snr_db / 10)
    assert k == 8000
    assert abs(a.var() - nv) <= K_SE * math.sqrt(2 / k) * nv
    assert abs(np.corrcoef(a, b)[0, 1]) <= K_SE / math.sqrt(k)  # 8000 samples


def test_multi_user_channel_superposes_senders():
    links = [("speaker_0", "listener_0"), ("speaker_1", "listener_0")]
    env = with_noisy_comm(_sl(2), MultipleAccessAWGN(math.inf), M=2, topology=links)
    assert env.observation_space("listener_0")["received"].shape == (1, 2)
    env.reset(seed=0)
    obs, *_ = env.step(
        {
            "speaker_0": {"action": 0, "message": [0, 1]},  # (+1, -1)
            "speaker_1": {"action": 0, "message": [0, 0]},  # (+1, +1)
            "listener_0": {"action": 0},
        }
    )
    assert np.array_equal(obs["listener_0"]["received"], np.array([[2.0, 0.0]], np.float32))


def test_multi_user_channel_gains_apply_on_topology_links_only():
    links = [("speaker_0", "listener_0"), ("speaker_1", "listener_0")]
    gains = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.5, 2.0, 7.0]]  # row: listener_0
    env = with_noisy_comm(_sl(2), MultipleAccessAWGN(math.inf, gains), M=1, topology=links)
    env.reset(seed=0)
    obs, *_ = env.step(
        {
            "speaker_0": {"action": 0, "message": [0]},  # +1
            "speaker_1": {"action": 0, "message": [1]},  # -1
            "listener_0": {"action": 0},  # sends nothing: no link from it
        }
    )
    assert obs["listener_0"]["received"].tolist() == [[0.5 - 2.0]]
    with pytest.raises(ValueError, match="n_agents"):
        with_noisy_comm(_sl(2), MultipleAccessAWGN(0.0, [[1.0, 1.0]]), M=1, topology=links)


def test_same_seed_same_noise_other_seed_other_noise():
    def run(seed):
        env = with_noisy_comm(_sl(), AWGN(0.0), M=3, signal="real")
        env.reset(seed=seed)
        env.action_space("speaker_0").seed(0)
        env.action_space("listener_0").seed(1)
        acts = {a: env.action_space(a).sample() for a in env.agents}
        return env.step(acts)[0]["listener_0"]["received"]

    assert np.array_equal(run(3), run(3))
    assert not np.array_equal(run(3), run(4))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"M": 0}, "M must be"),
        ({"M": 2.5}, "M must be"),
        ({"M": 2, "signal": "qam"}, "signal"),
        ({"M": 2, "signal": "real", "channel": BSC(0.1)}, "real-input channel"),
        ({"M": 2, "channel": "awgn"}, "channel must be"),
        ({"M": 2, "topology": "ring"}, "topology"),
        ({"M": 2, "topology": [("speaker_0", "nobody")]}, "unknown agent"),
        ({"M": 2, "topology": [("speaker_0", "speaker_0")]}, "self-link"),
        ({"M": 2, "topology": [("speaker_0", "listener_0")] * 2}, "twice"),
        ({"M": 2, "topology": []}, "at least one link"),
        ({"M": 2, "topology": [1, 2]}, "topology must be"),
    ],
)
def test_validation(kwargs, match):
    kwargs = {"channel": Noiseless(), **kwargs}
    with pytest.raises(ValueError, match=match):
        with_noisy_comm(_sl(), **kwargs)


def test_bad_actions_are_value_errors():
    env = with_noisy_comm(_sl(), Noiseless(), M=2)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step({"speaker_0": {"action": 0, "message": [0, 1, 1]}, "listener_0": {"action": 0}})
    with pytest.raises(ValueError, match="bits"):
        env.step({"speaker_0": {"action": 0, "message": [2, 0]}, "listener_0": {"action": 0}})
    real = with_noisy_comm(_sl(), Noiseless(), M=2, signal="real")
    real.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        real.step(
            {"speaker_0": {"action": 0, "message": [np.nan, 1.0]}, "listener_0": {"action": 0}}
        )
    with pytest.raises(ValueError, match="dict"):
        env.step({"speaker_0": 0, "listener_0": {"action": 0}})


def test_topology_canonical_order():
    topo = resolve_topology([("c", "a"), ("b", "a"), ("a", "b")], ["a", "b", "c"])
    assert topo.links == (("b", "a"), ("c", "a"), ("a", "b"))
    assert topo.senders == ("a", "b", "c") and topo.receivers == ("a", "b")
    assert torch.equal(topo.adjacency(), torch.tensor([[0.0, 1, 1], [1, 0, 0], [0, 0, 0]]))


@pytest.mark.parametrize(
    "make",
    [
        lambda: speaker_listener_v0.parallel_env(num_speakers=2, num_targets=3),
        lambda: guided_robot_nocomm_v0.parallel_env(L=4, delta=0.1, t_max=15),
    ],
    ids=["speaker_listener_v0", "guided_robot_nocomm_v0"],
)
def test_own_envs_conform(make):
    parallel_api_test(make(), num_cycles=60)
    parallel_seed_test(make, num_cycles=30)


def test_speaker_listener_rewards_and_validation():
    env = speaker_listener_v0.parallel_env(num_speakers=2, num_targets=3, max_cycles=2)
    env.reset(seed=5)
    a, b = env.targets
    right = a * 3 + b
    wrong_b = a * 3 + (b + 1) % 3
    _, rew, _, trunc, _ = env.step({"listener_0": right})
    assert rew["listener_0"] == 1.0 and not trunc["listener_0"]
    _, rew, _, trunc, _ = env.step({"listener_0": wrong_b})
    assert rew["speaker_0"] == 0.5 and trunc["speaker_0"] and env.agents == []
    with pytest.raises(ValueError, match="num_targets"):
        speaker_listener_v0.parallel_env(num_targets=1)
    with pytest.raises(ValueError, match="4096"):
        speaker_listener_v0.parallel_env(num_speakers=7, num_targets=4)


class _Relay(ParallelEnv):
    """A sender ``a`` that leaves after ``a_steps`` steps and a receiver ``b`` that stays for
    ``steps``; with a global state, its space, ``max_cycles``, ``render`` and one more attribute."""

    metadata = {"name": "relay", "is_parallelizable": True}  # noqa: RUF012
    possible_agents = ["a", "b"]  # noqa: RUF012

    def __init__(self, steps=3, a_steps=1):
        self.max_cycles, self.a_steps = steps, a_steps
        self.state_space = spaces.Box(0.0, 100.0, (1,), np.float32)
        self.colour = "blue"
        self._obs = spaces.Box(0.0, 1.0, (1,), np.float32)
        self._act = spaces.Discrete(2)

    def observation_space(self, agent):
        return self._obs

    def action_space(self, agent):
        return self._act

    def state(self):
        return np.array([self.t], np.float32)

    def render(self):
        return f"frame {self.t}"

    def reset(self, seed=None, options=None):
        self.t, self.agents = 0, ["a", "b"]
        return {a: np.zeros(1, np.float32) for a in self.agents}, {a: {} for a in self.agents}

    def step(self, actions):
        self.t += 1
        obs = {a: np.zeros(1, np.float32) for a in self.agents}
        done = {a: (a == "a" and self.t >= self.a_steps) or self.t >= self.max_cycles
                for a in self.agents}  # fmt: skip
        rew, info = {a: 0.0 for a in self.agents}, {a: {} for a in self.agents}
        self.agents = [a for a in self.agents if not done[a]]
        return obs, rew, done, dict.fromkeys(done, False), info


def test_pettingzoo_wrapper_passes_the_env_through():
    base = _Relay(steps=3)
    env = with_noisy_comm(base, Noiseless(), M=2, topology=[("a", "b")])
    assert isinstance(env, BaseParallelWrapper) and env.unwrapped is base
    assert env.observation_spaces == {a: env.observation_space(a) for a in "ab"}
    assert all(env.observation_spaces[a] is env.observation_space(a) for a in "ab")
    assert all(env.action_spaces[a] is env.action_space(a) for a in "ab")
    assert "message" in env.action_spaces["a"].spaces
    assert env.state_space is base.state_space and env.max_cycles == 3
    assert env.colour == "blue"
    env.reset(seed=0)
    env.step({"a": {"action": 0, "message": [0, 1]}, "b": {"action": 1}})
    assert env.state().tolist() == [1.0] and env.render() == "frame 1"
    with pytest.raises(AttributeError):
        env.no_such_attribute  # noqa: B018


def test_max_cycles_of_an_aec_env_passes_through():
    # rps is an AEC env with max_cycles on its unwrapped env, not on aec_to_parallel's wrapper.
    env = with_noisy_comm(rps_v2.env(max_cycles=17), BSC(0.1), M=2)
    assert env.max_cycles == 17


def _noise(channel_seed, reset_seed, steps=30):
    """``speaker_0``'s all-zero-bits message over BSC(0.5), as the listener hears it ``[steps,
    M]``: with p_e = 0.5 every symbol is a fair coin."""
    env = with_noisy_comm(_sl(max_cycles=steps), BSC(0.5, seed=channel_seed), M=8)
    env.reset(seed=reset_seed)
    act = {"speaker_0": {"action": 0, "message": np.zeros(8, np.int64)},
           "listener_0": {"action": 0, "message": np.zeros(8, np.int64)}}  # fmt: skip
    return np.stack([env.step(act)[0]["listener_0"]["received"][0] for _ in range(steps)])


def test_a_channel_seed_is_honoured():
    # Each comparison is of 240 fair coins: equal by chance with probability 2^-240.
    assert np.array_equal(_noise(1, 5), _noise(1, 5))
    assert not np.array_equal(_noise(1, 5), _noise(2, 5))  # the channel's seed counts
    assert not np.array_equal(_noise(1, 5), _noise(1, 6))  # so does the env's
    assert not np.array_equal(_noise(None, 5), _noise(1, 5))
    assert np.array_equal(_noise(1, None), _noise(1, None))  # no reset seed: the channel's


def test_erasure_over_a_binary_channel_refuses_real_signals():
    with pytest.raises(ValueError, match=r"signal='real'.*Erasure.* over BSC"):
        with_noisy_comm(_sl(), Erasure(0.1, inner=BSC(0.1)), M=2, signal="real")
    with_noisy_comm(_sl(), Erasure(0.1, inner=AWGN(5.0)), M=2, signal="real")  # real: fine


def test_mask_tells_a_gone_sender_from_an_erasure():
    def run(channel):
        env = with_noisy_comm(_Relay(steps=3, a_steps=1), channel, M=2, topology=[("a", "b")],
                              mask=True)  # fmt: skip
        obs, _ = env.reset(seed=0)
        seen = [obs["b"]]
        obs, *_ = env.step({"a": {"action": 0, "message": [0, 1]}, "b": {"action": 0}})
        seen.append(obs["b"])  # a sent, then left
        obs, *_ = env.step({"b": {"action": 0}})
        return [*seen, obs["b"]]  # a is gone: nothing sent

    zeros = np.zeros((1, 2), np.float32)
    clean, erased = run(Noiseless()), run(Erasure(1.0))
    assert [o["heard"].tolist() for o in clean] == [[0], [1], [0]]
    assert [o["heard"].tolist() for o in erased] == [[0], [1], [0]]
    assert np.array_equal(clean[1]["received"], [[1.0, -1.0]])
    # The erased message and the gone sender deliver the same zeros; only "heard" differs.
    assert np.array_equal(erased[1]["received"], zeros)
    assert np.array_equal(erased[2]["received"], zeros)
    assert erased[1]["heard"][0] != erased[2]["heard"][0]
    plain = with_noisy_comm(_Relay(), Noiseless(), M=2, topology=[("a", "b")])
    assert "heard" not in plain.observation_space("b").spaces  # off by default


def test_masked_env_conforms():
    def make():
        return with_noisy_comm(_sl(num_speakers=2), Erasure(0.3), M=2, mask=True)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        parallel_api_test(make(), num_cycles=30)
    parallel_seed_test(make, num_cycles=20)
    assert make().observation_space("listener_0")["heard"].n == 2
