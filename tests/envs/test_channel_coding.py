"""ChannelCodingVecEnv: the one-step joint channel coding and modulation game."""

from __future__ import annotations

import math

import pytest
import torch

from effcomm.channels import AWGN, BurstNoise, Channel, Noiseless
from effcomm.envs import ChannelCodingVecEnv


def test_reset_observes_one_hot_of_uniform_messages():
    """16 messages, N = 32,000: every count within 5 standard errors of N / 16."""
    N = 32_000
    env = ChannelCodingVecEnv(N, B=4, seed=0)
    obs = env.reset()
    assert obs.shape == (N, 16) and obs.dtype == torch.float32
    assert env.message.shape == (N,) and env.message.dtype == torch.long
    assert torch.equal(obs, torch.nn.functional.one_hot(env.message, 16).float())
    assert torch.equal(env.observe_transmitter(), obs)
    se = math.sqrt(N * (1 / 16) * (15 / 16))
    assert ((torch.bincount(env.message, minlength=16).double() - N / 16).abs() < 5 * se).all()


def test_step_with_decisions():
    env = ChannelCodingVecEnv(6, B=3, seed=1)
    env.reset()
    msg = env.message.clone()
    decision = torch.where(torch.arange(6) % 2 == 0, msg, (msg + 1) % 8)
    obs, reward, terminated, truncated, info = env.step(decision)
    assert reward.tolist() == [1.0, 0.0, 1.0, 0.0, 1.0, 0.0]
    assert reward.dtype == torch.float32
    assert terminated.all() and not truncated.any()
    assert torch.equal(info["message"], msg)
    assert info["correct"].tolist() == [True, False] * 3
    # Same-step autoreset: obs is the next episode's.
    assert torch.equal(obs, torch.nn.functional.one_hot(env.message, 8).float())


def test_step_with_log_probabilities():
    env = ChannelCodingVecEnv(5, B=2, seed=2)
    env.reset()
    msg = env.message.clone()
    logits = torch.randn(5, 4, generator=torch.Generator().manual_seed(0))
    log_probs = logits.log_softmax(1)
    _, reward, terminated, _, info = env.step(log_probs)
    assert torch.allclose(reward, log_probs[torch.arange(5), msg])
    assert (reward <= 0).all() and terminated.all()
    assert torch.equal(info["correct"], log_probs.argmax(1) == msg)


def test_transmit_power_normalises_and_resets_channel():
    class Spy(Channel):
        def __init__(self):
            super().__init__()
            self.calls: list[str] = []

        def forward(self, x, generator=None):
            assert generator is not None
            self.calls.append("forward")
            return x

        def reset(self, mask=None, generator=None):
            self.calls.append("reset")

        @property
        def snr_db(self):
            return math.inf

    spy = Spy()
    env = ChannelCodingVecEnv(50, M=7, channel=spy, seed=0)
    env.reset()
    x = torch.randn(50, 7, generator=torch.Generator().manual_seed(3)) * 0.3
    y = env.transmit(x)
    assert torch.allclose(y.pow(2).sum(1), torch.full((50,), 7.0), rtol=1e-5)
    assert torch.allclose(y, x * math.sqrt(7) / x.norm(dim=1, keepdim=True), rtol=1e-5)
    env.transmit(x)
    assert spy.calls == ["reset", "forward", "reset", "forward"]  # every episode is new


def test_default_channel_and_noise_statistics():
    """Default AWGN(5 dB): noise variance 10^-0.5 within 5% on 4096 * 7 samples (SE 0.84%)."""
    env = ChannelCodingVecEnv(4096, seed=0)
    assert isinstance(env.channel, AWGN) and env.channel.snr_db == 5.0
    env.reset()
    x = torch.ones(4096, 7)
    var = (env.transmit(x) - x).pow(2).mean().item()
    assert abs(var - 10**-0.5) < 0.05 * 10**-0.5


def test_seeded_determinism_uses_env_generator():
    def run(env_seed, ch_seed):
        env = ChannelCodingVecEnv(64, channel=BurstNoise(3.0, 0.3, seed=ch_seed), seed=env_seed)
        out = [env.reset()]
        for _ in range(5):
            out.append(env.transmit(torch.randn(64, 7, generator=torch.Generator().manual_seed(1))))
            out.append(env.step(torch.zeros(64, dtype=torch.long))[0])
        return out

    a, b, c = run(0, 1), run(0, 2), run(1, 1)
    assert all(torch.equal(x, y) for x, y in zip(a, b, strict=True))  # channel seed unused
    assert not all(torch.equal(x, y) for x, y in zip(a, c, strict=True))


def test_perfect_receiver_on_noiseless_channel():
    """With a noiseless link, BPSK of the message bits decoded by sign is always right."""
    B, M, N = 4, 4, 256
    env = ChannelCodingVecEnv(N, B=B, M=M, channel=Noiseless(), seed=0)
    env.reset()
    bits = (env.message[:, None] >> torch.arange(B)) & 1
    y = env.transmit(1.0 - 2.0 * bits.float())
    decoded = ((y < 0).long() << torch.arange(B)).sum(1)
    _, reward, _, _, _ = env.step(decoded)
    assert reward.mean() == 1.0


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"num_envs": 0}, "num_envs"),
        ({"B": 0}, "B"),
        ({"B": 17}, "B"),
        ({"B": 2.0}, "B"),
        ({"M": 0}, "M"),
        ({"channel": 3}, "channel"),
        ({"seed": -2}, "seed"),
    ],
)
def test_parameter_validation(kwargs, name):
    with pytest.raises(ValueError, match=name):
        ChannelCodingVecEnv(**{"num_envs": 2, **kwargs})


def test_call_validation():
    env = ChannelCodingVecEnv(3, B=2, M=5, seed=0)
    env.reset()
    with pytest.raises(ValueError, match="x must have shape"):
        env.transmit(torch.ones(3, 7))
    with pytest.raises(ValueError, match="receiver_output"):
        env.step(torch.zeros(3, 5))  # wrong number of messages
    with pytest.raises(ValueError, match="receiver_output"):
        env.step(torch.zeros(3))  # float decisions
    with pytest.raises(ValueError, match="receiver_output"):
        env.step(torch.zeros(4, dtype=torch.long))
    with pytest.raises(RuntimeError):
        ChannelCodingVecEnv(1).observe_transmitter()
