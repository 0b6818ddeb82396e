"""TorchRL takes a wrapped env: ``PettingZooWrapper(with_noisy_comm(..., flatten=True),
use_mask=True)`` passes TorchRL's ``check_env_specs`` and rolls out (the ``torchrl`` extra)."""

from __future__ import annotations

import pytest

from effcomm.channels import BSC
from effcomm.comm import with_noisy_comm
from effcomm.envs import speaker_listener_v0

pytest.importorskip("torchrl", reason="pip install effcomm[torchrl]")

from torchrl.envs.libs.pettingzoo import PettingZooWrapper
from torchrl.envs.utils import check_env_specs


def _env(seed=0):
    base = speaker_listener_v0.parallel_env(num_targets=4, max_cycles=4)
    env = with_noisy_comm(base, BSC(0.05), M=3, topology=[("speaker_0", "listener_0")],
                          flatten=True)  # fmt: skip
    return PettingZooWrapper(env, use_mask=True, categorical_actions=True, seed=seed)


def test_torchrl_wrapper_passes_check_env_specs():
    env = _env()
    assert set(env.group_map) == {"speaker", "listener"}
    check_env_specs(env)


def test_torchrl_rollout_sees_the_channel():
    env = _env(seed=1)
    rollout = env.rollout(4)  # random actions, 4 steps: one episode
    assert rollout.batch_size[0] == 4
    obs = rollout["listener", "observation"]  # [T, 1, D]: its own observation (1), received (3)
    assert obs.shape == (4, 1, 1 + 3)
    # After reset nothing was heard; from the second step on the speaker's 3 BPSK symbols
    # (+-1, or flipped) are there: |received| == 1.
    assert (obs[0, 0, -3:] == 0).all() and (obs[1:, 0, -3:].abs() == 1).all()
