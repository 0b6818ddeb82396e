"""DQN: the loss, the double-DQN target and the update, against hand computation."""

import copy

import pytest
import torch

from effcomm.agents.dqn import DQN, DQNConfig
from effcomm.agents.nets import EnsembleMLP, soft_update


def _linear_dqn(gamma=0.5, tau=0.1):
    """A DQN whose Q network is one linear layer (hidden=()) with known weights."""
    dqn = DQN(2, 2, DQNConfig(hidden=(), gamma=gamma, tau=tau, lr=0.1), num_models=1)
    with torch.no_grad():
        dqn.q.weights[0].copy_(torch.tensor([[[1.0, 0.0], [0.0, 2.0]]]))
        dqn.q.biases[0].zero_()
        dqn.q_target.weights[0].copy_(torch.tensor([[[0.5, 0.0], [0.0, 1.0]]]))
        dqn.q_target.biases[0].zero_()
    return dqn


def test_dqn_loss_matches_hand_computation():
    dqn = _linear_dqn()
    obs = torch.tensor([[[1.0, 1.0], [2.0, 0.0]]])  # Q(o) = [1, 2] and [2, 0]
    nxt = torch.tensor([[[2.0, 1.0], [1.0, 1.0]]])  # Q^-(o') = [1, 1] and [0.5, 1]
    action = torch.tensor([[1, 0]])
    reward = torch.tensor([[-1.0, 10.0]])
    done = torch.tensor([[False, True]])
    # targets: -1 + 0.5 * max(1, 1) = -0.5 ; 10 (done). Q(o, a): 2 and 2.
    expected = 0.5 * ((-0.5 - 2.0) ** 2 + (10.0 - 2.0) ** 2) / 2
    loss = dqn.loss(obs, action, reward, nxt, done)
    assert loss.shape == (1,)
    assert loss.item() == pytest.approx(expected)


def test_double_dqn_target():
    dqn = _linear_dqn()
    dqn = DQN(2, 2, DQNConfig(hidden=(), gamma=0.5, double_q=True), num_models=1)
    with torch.no_grad():
        dqn.q.weights[0].copy_(torch.tensor([[[1.0, 0.0], [0.0, 2.0]]]))
        dqn.q.biases[0].zero_()
        dqn.q_target.weights[0].copy_(torch.tensor([[[0.5, 0.0], [0.0, 1.0]]]))
        dqn.q_target.biases[0].zero_()
    nxt = torch.tensor([[[2.0, 0.9]]])  # online [2, 1.8] picks a'=0; target [1, 0.9] -> 1
    y = dqn.td_target(torch.tensor([[0.0]]), nxt, torch.tensor([[False]]))
    assert y.item() == pytest.approx(0.5)


def test_soft_update_and_update_step():
    dqn = _linear_dqn(tau=0.1)
    before_t = dqn.q_target.weights[0].clone()
    obs = torch.tensor([[[1.0, 1.0]]])
    dqn.update(obs, torch.tensor([[1]]), torch.tensor([[0.0]]), obs, torch.tensor([[True]]))
    # theta^- <- 0.1 theta + 0.9 theta^- with theta after the Adam step.
    expected = 0.1 * dqn.q.weights[0].detach() + 0.9 * before_t
    assert torch.allclose(dqn.q_target.weights[0], expected)
    a = EnsembleMLP(1, 2, 2, ())
    b = EnsembleMLP(1, 2, 2, ())
    wa, wb = a.weights[0].detach().clone(), b.weights[0].detach().clone()
    soft_update(a, b, 0.25)
    assert torch.allclose(a.weights[0], 0.25 * wb + 0.75 * wa)


def test_paper_init():
    net = EnsembleMLP(
        2, 128, 64, (64, 64), init_std=0.01, generator=torch.Generator().manual_seed(1)
    )
    w = net.weights[0]
    assert abs(w.std().item() - 0.01) < 0.0005  # 16K samples: std within 5%
    assert all(float(b.detach().abs().max()) == 0.0 for b in net.biases)


# ------------------------------------------------------------------ per-member freeze (active)
def _batch(K, B=16, obs_dim=3, num_actions=4, seed=0):
    g = torch.Generator().manual_seed(seed)
    return (
        torch.randn(K, B, obs_dim, generator=g),
        torch.randint(0, num_actions, (K, B), generator=g),
        torch.randn(K, B, generator=g),
        torch.randn(K, B, obs_dim, generator=g),
        torch.rand(K, B, generator=g) < 0.2,
    )


def _member_state(dqn: DQN, k: int) -> list[torch.Tensor]:
    """Member ``k``'s online and target weights and Adam moments, cloned."""
    out = [p[k].detach().clone() for p in (*dqn.q.parameters(), *dqn.q_target.parameters())]
    for p in dqn.q.parameters():
        st = dqn.optimizer.state[p]
        out += [st["exp_avg"][k].clone(), st["exp_avg_sq"][k].clone()]
    return out


def _dqn(K, seed=1, **kw):
    cfg = DQNConfig(hidden=(8,), lr=1e-2, **kw)
    return DQN(3, 4, cfg, num_models=K, generator=torch.Generator().manual_seed(seed))


def test_ensemble_adam_with_every_member_active_is_torch_adam_bit_for_bit():
    a, b = _dqn(2), _dqn(2)
    ref = torch.optim.Adam(b.q.parameters(), lr=b.config.lr, foreach=True)
    for i in range(5):
        batch = _batch(2, seed=i)
        a.update(*batch, active=torch.tensor([True, True]))
        loss = b.loss(*batch).sum()
        ref.zero_grad(set_to_none=True)
        loss.backward()
        ref.step()
        soft_update(b.q_target, b.q, b.config.tau)
    for x, y in zip([*a.parameters()], [*b.parameters()], strict=True):
        assert torch.equal(x, y)


def test_a_frozen_member_is_bit_identical_while_the_others_learn():
    dqn = _dqn(3)
    for i in range(3):  # every member has momentum: a zero gradient alone would move it
        dqn.update(*_batch(3, seed=i))
    frozen = _member_state(dqn, 1)
    moving = _member_state(dqn, 0)
    active = torch.tensor([True, False, True])
    for i in range(4):
        dqn.update(*_batch(3, seed=10 + i), active=active)
    after = _member_state(dqn, 1)
    assert all(torch.equal(x, y) for x, y in zip(frozen, after, strict=True))
    assert not any(torch.equal(x, y) for x, y in zip(moving, _member_state(dqn, 0), strict=True))
    assert dqn.optimizer.member_steps().tolist() == [7.0, 3.0, 7.0]


def test_a_masked_member_learns_as_if_trained_alone():
    """Member 0 of an ensemble, active on some steps only, against a one-model DQN with the
    same weights that takes only those steps: per-member bias corrections, no drift."""
    ens = _dqn(2, seed=3)
    alone = _dqn(1, seed=3)
    with torch.no_grad():
        for p1, pk in zip(alone.parameters(), ens.parameters(), strict=True):
            p1.copy_(pk[:1])
    masks = [[True, False], [False, True], [True, True], [True, False], [False, True]]
    for i, m in enumerate(masks):
        batch = _batch(2, seed=20 + i)
        ens.update(*batch, active=torch.tensor(m))
        if m[0]:
            alone.update(*(x[:1] for x in batch))
    for p1, pk in zip(alone.parameters(), ens.parameters(), strict=True):
        assert torch.allclose(p1[0], pk[0], rtol=1e-5, atol=1e-7)
    assert ens.optimizer.member_steps().tolist() == [3.0, 3.0]


def test_a_never_active_member_keeps_its_initial_weights_and_empty_moments():
    dqn = _dqn(2)
    init = [p[1].detach().clone() for p in dqn.parameters()]
    for i in range(3):
        dqn.update(*_batch(2, seed=i), active=torch.tensor([True, False]))
    assert all(torch.equal(a, p[1]) for a, p in zip(init, dqn.parameters(), strict=True))
    for p in dqn.q.parameters():
        assert not dqn.optimizer.state[p]["exp_avg"][1].any()
    assert dqn.optimizer.member_steps().tolist() == [3.0, 0.0]


def test_per_member_adam_state_round_trips_through_state_dict():
    a, b = _dqn(2), _dqn(2)
    a.update(*_batch(2), active=torch.tensor([True, False]))
    b.load_state_dict(a.state_dict())
    b.optimizer.load_state_dict(copy.deepcopy(a.optimizer.state_dict()))  # as from a file
    for i in range(2):
        batch = _batch(2, seed=5 + i)
        a.update(*batch)
        b.update(*batch)
    for x, y in zip([*a.parameters()], [*b.parameters()], strict=True):
        assert torch.equal(x, y)
    assert torch.equal(a.optimizer.member_steps(), b.optimizer.member_steps())
