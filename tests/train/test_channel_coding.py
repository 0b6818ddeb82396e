"""Channel-coding learners and their training loop (agents/coding, train/channel_coding.py).

Learning tests use fixed seeds and state their tolerance: the BLER of the trained pair at 5 dB on
2e5 blocks (standard error <= 0.0012 at these rates) must lie clearly below the untrained pair's.
"""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
import torch

from effcomm.agents.coding import (
    A2CConfig,
    CodingDDPGConfig,
    MessageBaseline,
    ReinforceConfig,
    ReinforceLearner,
    gaussian_log_prob,
)
from effcomm.baselines import hamming_bler, simulate_bler
from effcomm.channels import AWGN
from effcomm.codes import Hamming74
from effcomm.fidelity import FIDELITIES
from effcomm.train import (
    TrainedCode,
    codebook_summary,
    default_config,
    hamming_codebook_summary,
    train_channel_code,
)

K_SE = 4.0
BLOCKS = 200_000


def _bler(code: TrainedCode, snr_db: float = 5.0):
    g = torch.Generator().manual_seed(123)
    return simulate_bler(code.modulate, code.decode, AWGN(snr_db), 16, 10**9, BLOCKS, generator=g)


@pytest.fixture(autouse=True, scope="module")
def _one_thread():
    # Tiny MLPs: one thread is fastest, and leaves a core to the rest of the machine.
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)


@pytest.fixture(scope="module")
def untrained():
    code = train_channel_code("ae", 5.0, episodes=1, batch_size=1, eval_snr_db=None, seed=0)
    return _bler(code)


# Budgets: seconds each on one core (measured 1-6 s).
BUDGETS = {
    "ae": dict(episodes=400_000, batch_size=1_000),
    "reinforce": dict(episodes=800_000, batch_size=1_000),
    "a2c": dict(episodes=800_000, batch_size=1_000),
    # DDPG's tuned default (200K replay, slow exploration decay) needs millions of episodes;
    # the plain variant (fresh batches, one critic step) moves off the untrained code sooner.
    "ddpg": dict(episodes=600_000, batch_size=1_000, config=CodingDDPGConfig(init_std=None)),
    # the opt-in (ALTERNATING) columns' schedule: receiver and transmitter phases
    "a2c-alternating": dict(
        episodes=800_000, batch_size=1_000, config=default_config("a2c", schedule="alternating")
    ),
}
# Upper limits on the BLER at 5 dB after those budgets (untrained: about 0.93).
LIMITS = {"ae": 0.03, "reinforce": 0.1, "a2c": 0.1, "ddpg": 0.8, "a2c-alternating": 0.1}


@pytest.mark.slow
@pytest.mark.parametrize("method", ["ae", "reinforce", "a2c", "ddpg", "a2c-alternating"])
def test_each_method_learns_at_5db(method, untrained):
    code = train_channel_code(method.split("-")[0], 5.0, seed=0, eval_snr_db=None,
                              **BUDGETS[method])  # fmt: skip
    est = _bler(code)
    assert est.value + K_SE * est.ci95 / 1.96 < untrained.value - K_SE * untrained.ci95 / 1.96
    assert est.value < LIMITS[method], (method, est)


@pytest.mark.slow
def test_ae_near_soft_hamming_quickly():
    # 2M episodes (about 6 s): within a factor 1.6 of soft-decision Hamming at 5 dB (about
    # 0.25 dB), measured 1.3.
    cfg = replace(default_config("ae"), lr_final_ratio=0.01)
    code = train_channel_code(
        "ae",
        (0.0, 1.0, 2.0, 3.0, 4.0, 5.0),
        episodes=2_000_000,
        batch_size=4_000,
        config=cfg,
        eval_snr_db=None,
        seed=0,
    )
    est = _bler(code)
    soft = hamming_bler(AWGN(5.0), soft=True, max_errors=10**9, max_blocks=BLOCKS)
    assert est.value < 1.6 * soft.value, (est, soft)


def test_same_seed_same_codebook_and_history():
    kw = dict(episodes=20_000, batch_size=500, eval_every=10_000, eval_blocks=2_000)
    a = train_channel_code("a2c", 5.0, seed=3, **kw)
    b = train_channel_code("a2c", 5.0, seed=3, **kw)
    c = train_channel_code("a2c", 5.0, seed=4, **kw)
    assert torch.equal(a.codebook(), b.codebook())
    assert a.history == b.history
    assert not torch.equal(a.codebook(), c.codebook())
    assert [e for e, _ in a.history] == [0, 10_000, 20_000]


def test_codebook_is_power_normalised_and_api_shapes():
    code = train_channel_code("ddpg", 5.0, episodes=2_000, batch_size=100, eval_snr_db=None)
    cb = code.codebook()
    assert cb.shape == (16, 7)
    assert torch.allclose(cb.pow(2).sum(1), torch.full((16,), 7.0), atol=1e-4)
    m = torch.tensor([0, 5, 15])
    assert torch.equal(code.modulate(m), cb[m])
    y = code.modulate(m)
    assert code.decode(y).shape == (3,)
    assert torch.equal(code.decode(y), code.receiver(y).argmax(-1))


def test_state_dict_round_trip():
    code = train_channel_code(
        "reinforce", 5.0, episodes=4_000, batch_size=500, eval_every=2_000, eval_blocks=1_000
    )
    state = code.state_dict()
    other = TrainedCode.from_state_dict(state)
    assert torch.equal(other.codebook(), code.codebook())
    y = torch.randn(50, 7, generator=torch.Generator().manual_seed(0))
    assert torch.equal(other.decode(y), code.decode(y))
    assert other.history == code.history and other.method == "reinforce"


def test_baseline_update_follows_eq_value_estimate():
    v = MessageBaseline(4, alpha=0.01)
    v.values = torch.tensor([1.0, -2.0, 0.5, 0.0])
    m = torch.tensor([0, 0, 2, 0, 2])
    r = torch.tensor([-1.0, -2.0, -3.0, -4.0, -5.0])
    v.update(m, r)
    # message 0: batch mean (-1 - 2 - 4) / 3; message 2: (-3 - 5) / 2; 1 and 3 absent, unchanged.
    expected = torch.tensor([0.99 * 1.0 + 0.01 * (-7 / 3), -2.0, 0.99 * 0.5 + 0.01 * (-4.0), 0.0])
    assert torch.allclose(v.values, expected)


@pytest.mark.parametrize("baseline", [False, True])
def test_policy_gradient_matches_hand_computation(baseline):
    # d/d mean of -mean_b[(r_b - v_b) log N(a_b; mean_b, s2 I)] = -(r_b - v_b)(a_b - mean_b)/(s2 B)
    s2 = 0.05
    cfg = (A2CConfig if baseline else ReinforceConfig)(perturbation_var=s2)
    learner = ReinforceLearner(cfg, 16, 7, "cpu", torch.Generator().manual_seed(0))
    if baseline:
        learner.value.values = torch.linspace(-1, 0, 16)
    g = torch.Generator().manual_seed(1)
    mean = torch.randn(3, 7, generator=g, dtype=torch.float64).requires_grad_(True)
    a = mean.detach() + math.sqrt(s2) * torch.randn(3, 7, generator=g, dtype=torch.float64)
    r = torch.tensor([-0.1, -2.0, -0.7], dtype=torch.float64)
    m = torch.tensor([1, 7, 15])
    learner.policy_loss(a, mean, r, m).backward()
    v = learner.value(m).double() if baseline else torch.zeros(3, dtype=torch.float64)
    expected = -((r - v)[:, None] * (a - mean.detach()) / s2) / 3
    assert torch.allclose(mean.grad, expected)
    # and the log-density itself
    lp = gaussian_log_prob(a, mean.detach(), s2)
    ref = torch.distributions.Normal(mean.detach(), math.sqrt(s2)).log_prob(a).sum(-1)
    assert torch.allclose(lp, ref)


def test_codebook_summary_of_hamming():
    s = hamming_codebook_summary()
    assert s["min_distance"] == pytest.approx(math.sqrt(12))
    assert s["mean_distance"] == pytest.approx((7 * math.sqrt(12) + 7 * 4 + math.sqrt(28)) / 15)
    assert codebook_summary(Hamming74().symbols) == s


def test_fidelity_budgets_present():
    assert set(FIDELITIES) == {"quick", "default", "paper"}
    assert FIDELITIES["paper"].coding.episodes == 500_000  # the paper's
    assert FIDELITIES["paper"].coding.batch_size == 1  # one episode at a time


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        (dict(method="sgd"), "method"),
        (dict(fidelity="slow"), "fidelity"),
        (dict(episodes=0), "episodes"),
        (dict(batch_size=-1), "batch_size"),
        (dict(train_snr_db=[]), "train_snr_db"),
        (dict(target_bler=2.0), "target_bler"),
        (dict(config=CodingDDPGConfig()), "config"),
        (dict(config=replace(A2CConfig(), lr=-1.0)), "lr"),
        (dict(config=replace(A2CConfig(), perturbation_var=0.0)), "perturbation_var"),
        (dict(config=replace(A2CConfig(), alpha=1.5)), "alpha"),
        (dict(config=replace(A2CConfig(), hidden=(64, 0))), "hidden"),
        (dict(config=replace(A2CConfig(), schedule="async")), "schedule must be one of"),
        (
            dict(config=replace(A2CConfig(), schedule="alternating", transmitter_replay=10)),
            "transmitter_replay > 0 needs",
        ),
        (
            dict(config=replace(A2CConfig(), schedule="paper", transmitter_replay=-1)),
            "transmitter_replay",
        ),
    ],
)
def test_bad_parameters_raise(kwargs, name):
    kw = dict(method="a2c", episodes=10, batch_size=10, eval_snr_db=None)
    kw.update(kwargs)
    with pytest.raises(ValueError, match=name):
        train_channel_code(kw.pop("method"), **kw)


def test_the_paper_schedule_plays_one_perturbed_batch_and_updates_both_networks():
    """schedule="paper" (the paper's Algorithm "channel_coding"): a step plays ``num_envs``
    episodes once, stores them in both replays, and moves the receiver and the transmitter; at
    every fidelity REINFORCE and A2C use it (at `paper` with 100K replays); the opt-in
    alternating schedule is asked for by name, and only of them."""
    from effcomm.envs.channel_coding import ChannelCodingVecEnv

    cfg = replace(A2CConfig(init_std=None), schedule="paper", receiver_replay=64,
                  transmitter_replay=64, replay_batch=8)  # fmt: skip
    learner = ReinforceLearner(cfg, 16, 7, "cpu", torch.Generator().manual_seed(0))
    env = ChannelCodingVecEnv(5, channel=AWGN(5.0), seed=0)
    env.reset()
    before = [{k: v.clone() for k, v in net.state_dict().items()}
              for net in (learner.transmitter, learner.receiver)]  # fmt: skip
    assert learner.step(env, 0) == 5
    assert len(learner.tx_replay) == len(learner.rx_replay) == 5
    for net, old in zip((learner.transmitter, learner.receiver), before, strict=True):
        assert any(not torch.equal(v, old[k]) for k, v in net.state_dict().items())
    assert learner.value.values.abs().sum() > 0  # the baseline saw the batch's rewards
    for method in ("reinforce", "a2c"):
        paper = default_config(method, "paper")
        assert (paper.schedule, paper.transmitter_replay, paper.receiver_replay) == (
            "paper", 100_000, 100_000)  # fmt: skip
        for fid in ("quick", "default"):
            assert default_config(method, fid).schedule == "paper"
            alt = default_config(method, fid, schedule="alternating")
            assert alt == replace(default_config(method, fid), schedule="alternating")
    with pytest.raises(ValueError, match="schedule='alternating' is REINFORCE's and A2C's"):
        default_config("ddpg", schedule="alternating")
    with pytest.raises(ValueError, match="schedule must be one of"):
        default_config("a2c", schedule="async")


def test_bad_ddpg_exploration_raises():
    with pytest.raises(ValueError, match="exploration"):
        train_channel_code(
            "ddpg",
            config=replace(CodingDDPGConfig(), exploration="uniform"),
            episodes=10,
            batch_size=10,
        )
