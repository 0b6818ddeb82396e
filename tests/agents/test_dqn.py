"""DQN: the loss, the double-DQN target and the update, against hand computation."""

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
