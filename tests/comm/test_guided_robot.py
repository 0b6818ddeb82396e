"""The guided robot through the wrapper has the built-in env's dynamics (one-step-delayed form)."""

from __future__ import annotations

import numpy as np
import pytest

from effcomm.channels import BSC, Noiseless
from effcomm.comm import with_noisy_comm
from effcomm.envs import guided_robot_nocomm_v0, guided_robot_v0

M, L = 4, 5


def _pair(delta):
    builtin = guided_robot_v0.parallel_env(L=L, delta=delta, t_max=12, M=M, channel=Noiseless())
    wrapped = with_noisy_comm(
        guided_robot_nocomm_v0.parallel_env(L=L, delta=delta, t_max=12),
        Noiseless(),
        M=M,
        topology=[("guide", "scout")],
    )
    return builtin, wrapped


@pytest.mark.parametrize("delta", [0.0, 0.2])
def test_same_dynamics_as_builtin_parallel_env(delta):
    builtin, wrapped = _pair(delta)
    rng = np.random.default_rng(0)
    steps = episodes = 0
    for episode in range(30):
        seed = 11 if episode == 0 else None  # later episodes continue the seeded streams
        ob, _ = builtin.reset(seed=seed)
        ow, _ = wrapped.reset(seed=seed)
        assert np.array_equal(ob["guide"], ow["guide"]["observation"])
        assert np.array_equal(ob["scout"], ow["scout"]["received"][0])  # zeros: nothing heard
        while builtin.agents:
            index = int(rng.integers(2**M))
            move = int(rng.integers(16))
            # The built-in guide sends a message index, MSB first; the wrapped guide its bits.
            bits = (index >> np.arange(M - 1, -1, -1)) & 1
            ob, rb, tb, trb, _ = builtin.step({"guide": index, "scout": move})
            ow, rw, tw, trw, _ = wrapped.step(
                {"guide": {"action": 0, "message": bits}, "scout": {"action": move}}
            )
            assert rb == rw and tb == tw and trb == trw
            assert np.array_equal(ob["guide"], ow["guide"]["observation"])
            # The scout hears this step's message in the observation this step returns.
            assert np.array_equal(ob["scout"], ow["scout"]["received"][0])
            # The wrapped scout also sees its own cell, the guide's first L^2 entries.
            assert np.array_equal(ow["scout"]["observation"], ob["guide"][: L * L])
            assert builtin.agents == wrapped.agents
            steps += 1
        episodes += 1
    assert steps > 100 and episodes == 30


def test_noisy_link_flips_as_the_channel_says():
    # Over a BSC the scout's received symbols are the guide's BPSK word with flips at rate p_e.
    p_e, n = 0.2, 3000
    env = with_noisy_comm(
        guided_robot_nocomm_v0.parallel_env(L=L, t_max=n + 1),
        BSC(p_e),
        M=M,
        topology=[("guide", "scout")],
    )
    env.reset(seed=0)
    bits = np.array([0, 1, 0, 1])
    sent = (1 - 2 * bits).astype(np.float32)
    flips = 0
    for _ in range(n):
        if not env.agents:
            env.reset()
        obs, *_ = env.step({"guide": {"action": 0, "message": bits}, "scout": {"action": 0}})
        flips += int((obs["scout"]["received"][0] != sent).sum())
    k = n * M
    assert abs(flips / k - p_e) <= 4.0 * np.sqrt(p_e * (1 - p_e) / k)  # 12000 symbols, 4 SE


def test_nocomm_env_rejects_missing_scout():
    env = guided_robot_nocomm_v0.parallel_env(L=L)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="scout"):
        env.step({"guide": 0})
