"""DQN, DDPG, replay and exploration: values against hand computation."""

import math
from dataclasses import replace

import pytest
import torch
from torch import Tensor

from effcomm.agents.ddpg import DDPG, DDPGConfig
from effcomm.agents.dqn import DQN, DQNConfig
from effcomm.agents.exploration import EpsilonSchedule, epsilon_greedy
from effcomm.agents.nets import EnsembleMLP, soft_update
from effcomm.agents.noise import GaussianNoise, OUNoise
from effcomm.agents.replay import ReplayBuffer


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


def test_ensemble_members_are_independent():
    """Summed losses give each model the gradient it would get alone."""
    gen = torch.Generator().manual_seed(0)
    net = EnsembleMLP(3, 4, 2, (5,), init_std=None, generator=gen)
    x = torch.randn(3, 6, 4, generator=gen)
    net(x).pow(2).sum().backward()
    g_all = net.weights[0].grad[1].clone()
    single = net.member(1)
    single(x[1:2]).pow(2).sum().backward()
    assert torch.allclose(single.weights[0].grad[0], g_all, atol=1e-6)
    assert torch.allclose(single(x[1:2]), net(x)[1:2])


def test_paper_init():
    net = EnsembleMLP(
        2, 128, 64, (64, 64), init_std=0.01, generator=torch.Generator().manual_seed(1)
    )
    w = net.weights[0]
    assert abs(w.std().item() - 0.01) < 0.0005  # 16K samples: std within 5%
    assert all(float(b.detach().abs().max()) == 0.0 for b in net.biases)


def test_epsilon_schedule_values():
    eps = EpsilonSchedule()
    assert eps(0) == pytest.approx(0.9)
    assert eps(1000) == pytest.approx(0.05 + 0.85 * math.exp(-1))
    assert eps(1e7) == pytest.approx(0.05)
    t = eps(torch.tensor([0, 1000]))
    assert torch.allclose(t, torch.tensor([0.9, 0.05 + 0.85 * math.exp(-1)]))
    with pytest.raises(ValueError, match="eps_end"):
        EpsilonSchedule(eps_end=1.5)
    with pytest.raises(ValueError, match="decay_episodes"):
        EpsilonSchedule(decay_episodes=0)


def test_epsilon_greedy_rate():
    gen = torch.Generator().manual_seed(0)
    q = torch.zeros(2, 20_000, 4)
    q[..., 2] = 1.0
    a = epsilon_greedy(q, torch.tensor([0.0, 0.4]), gen)
    assert bool((a[0] == 2).all())
    # model 1: P(a != 2) = 0.4 * 3/4 = 0.3, within 0.015 on 20K draws (> 4 sigma)
    assert abs((a[1] != 2).float().mean().item() - 0.3) < 0.015


def test_ou_noise_reset_and_stationary_std():
    ou = OUNoise((1, 4000, 2), theta=0.15, sigma=0.2, generator=torch.Generator().manual_seed(0))
    for _ in range(200):
        x = ou.sample()
    # stationary std of the discretised process: sigma / sqrt(1 - (1 - theta)^2) = 0.3843
    assert abs(x.std().item() - 0.2 / math.sqrt(1 - 0.85**2)) < 0.02
    ou.reset(torch.tensor([[True] * 2000 + [False] * 2000]))
    assert bool((ou.state[0, :2000] == 0).all()) and bool((ou.state[0, 2000:] != 0).any())


def test_noises_share_one_contract():
    gen = torch.Generator().manual_seed(0)
    g = GaussianNoise((3, 2), 0.5, generator=gen)
    g.reset()
    x = g.sample(0.5)
    assert x.shape == (3, 2)
    assert torch.equal(x, 0.5 * 0.5 * torch.randn(3, 2, generator=torch.Generator().manual_seed(0)))
    ou = OUNoise((3, 2), generator=torch.Generator().manual_seed(0))
    y = ou.sample(2.0)
    assert torch.equal(y, 2.0 * ou.state) and ou.shape == (3, 2)
    ou.state = torch.zeros(5, 2)  # a restored state brings its shape
    assert ou.shape == (5, 2) and ou.sample().shape == (5, 2)
    with pytest.raises(ValueError, match="sigma"):
        GaussianNoise((1,), -1.0)


def test_replay_of_one_model_draws_as_a_flat_ring():
    # K = 1 (the channel-coding learners): the same indices as torch.randint(size, (n,))
    buf = ReplayBuffer(8, {"m": ((), torch.long), "y": ((2,), torch.float32)})
    buf.add(m=torch.arange(11)[None], y=torch.arange(22.0).view(1, 11, 2))
    assert len(buf) == 8 and sorted(buf.storage["m"][0].tolist()) == list(range(3, 11))
    s = buf.sample(50, torch.Generator().manual_seed(4))
    idx = torch.randint(8, (50,), generator=torch.Generator().manual_seed(4))
    assert torch.equal(s["m"][0], buf.storage["m"][0, idx])
    assert torch.equal(s["y"][0], buf.storage["y"][0, idx])
    w = torch.ones(1, 1, 2, requires_grad=True)
    buf.add(m=torch.zeros(1, 1, dtype=torch.long), y=2 * w)  # stored detached
    assert not buf.storage["y"].requires_grad


def test_replay_ring_and_sampling():
    buf = ReplayBuffer(5, {"x": ((), torch.long), "v": ((2,), torch.float32)}, num_models=2)
    buf.add(x=torch.arange(4).expand(2, 4), v=torch.zeros(2, 4, 2))
    assert len(buf) == 4
    buf.add(x=torch.arange(4, 7).expand(2, 3), v=torch.ones(2, 3, 2))
    assert len(buf) == 5
    assert sorted(buf.storage["x"][0].tolist()) == [2, 3, 4, 5, 6]  # oldest two overwritten
    s = buf.sample(10_000, torch.Generator().manual_seed(0))
    assert s["x"].shape == (2, 10_000) and s["v"].shape == (2, 10_000, 2)
    counts = torch.bincount(s["x"][0], minlength=7)[2:].float() / 10_000
    assert bool(((counts - 0.2).abs() < 0.02).all())  # uniform over the 5 stored
    # fields stay aligned: v is 1 exactly where x >= 4
    assert torch.equal(s["v"][..., 0] == 1, s["x"] >= 4)
    with pytest.raises(ValueError, match="capacity"):
        ReplayBuffer(0, {"x": ((), torch.long)})
    with pytest.raises(ValueError, match="fields"):
        buf.add(x=torch.zeros(2, 1, dtype=torch.long))


def test_ddpg_messages_normalised_and_losses():
    gen = torch.Generator().manual_seed(0)
    ddpg = DDPG(6, 3, DDPGConfig(init_std=None), num_models=2, generator=gen)
    obs = torch.randn(2, 5, 6, generator=gen)
    m = ddpg.message(obs, noise=torch.randn(2, 5, 3, generator=gen))
    assert torch.allclose(m.pow(2).sum(-1), torch.full((2, 5), 3.0), atol=1e-5)
    reward = torch.randn(2, 5, generator=gen)
    done = torch.zeros(2, 5, dtype=torch.bool)
    critic, policy = ddpg.losses(obs, m, reward, obs, done)
    with torch.no_grad():
        y = reward + 0.99 * ddpg.value(obs, ddpg.message(obs, target=True), True)
        exp_c = (y - ddpg.value(obs, m)).pow(2).mean(1)
        exp_p = -ddpg.value(obs, ddpg.message(obs)).mean(1)
    assert torch.allclose(critic, exp_c) and torch.allclose(policy, exp_p)
    c0 = ddpg.critic.weights[0].detach().clone()
    ddpg.update(obs, m, reward, obs, done)
    assert not torch.equal(c0, ddpg.critic.weights[0])


def test_bad_parameters_name_themselves():
    for kwargs, name in [
        ({"lr": 0.0}, "lr"),
        ({"gamma": 1.5}, "gamma"),
        ({"tau": -0.1}, "tau"),
        ({"batch_size": 0}, "batch_size"),
        ({"replay_capacity": 0}, "replay_capacity"),
        ({"init_std": -1.0}, "init_std"),
    ]:
        with pytest.raises(ValueError, match=name):
            DQNConfig(**kwargs)
    with pytest.raises(ValueError, match="actor_lr"):
        DDPGConfig(actor_lr=0.0)
    with pytest.raises(ValueError, match="theta"):
        OUNoise((1, 1, 1), theta=-1.0)


def test_forward_at_equals_the_gathered_forward_with_its_gradients():
    gen = torch.Generator().manual_seed(0)
    a, b = (EnsembleMLP(3, 10, 1024, init_std=None, generator=torch.Generator().manual_seed(1))
            for _ in range(2))  # fmt: skip
    x = torch.randn(3, 32, 10, generator=gen)
    index = torch.randint(0, 1024, (3, 32), generator=gen)
    full = a(x).gather(-1, index.unsqueeze(-1)).squeeze(-1)
    at = b.forward_at(x, index)
    torch.testing.assert_close(at, full)  # float32 rounding only
    full.square().sum().backward()
    at.square().sum().backward()
    for pa, pb in zip(a.parameters(), b.parameters(), strict=True):
        torch.testing.assert_close(pb.grad, pa.grad)


def test_ddpg_message_noise_is_scale_free_on_the_message():
    """With ``noise_on="message"`` the same noise moves the message as much whatever the actor's
    output scale; on the actor output (the paper's) a 100x larger output hides it."""
    gen = torch.Generator().manual_seed(0)
    obs = torch.randn(1, 64, 6, generator=gen)
    noise = 0.3 * torch.randn(1, 64, 3, generator=gen)
    moved = {}
    for noise_on in ("actor", "message"):
        ddpg = DDPG(6, 3, DDPGConfig(init_std=None, noise_on=noise_on), generator=gen)
        for scale in (1.0, 100.0):
            with torch.no_grad():  # the actor's output times ``scale``
                ddpg.actor.weights[-1].mul_(scale)
                ddpg.actor.biases[-1].mul_(scale)
            m = ddpg.message(obs, noise)
            assert torch.allclose(m.pow(2).sum(-1), torch.full((1, 64), 3.0), atol=1e-4)
            moved[noise_on, scale] = (m - ddpg.message(obs)).norm(dim=-1).mean().item()
    assert moved["actor", 100.0] < 0.05 * moved["actor", 1.0]
    assert moved["message", 100.0] == pytest.approx(moved["message", 1.0], rel=0.05)
    with pytest.raises(ValueError, match="noise_on"):
        DDPGConfig(noise_on="critic")


def test_ddpg_best_words_is_the_critics_best_candidate():
    """With 256 candidates of the 8 words of M = 3 every word is drawn (miss probability per
    sample 8 (7/8)^256 < 1e-13), so the best candidate is the critic's argmax over all words."""
    target = torch.tensor([0.9, -0.3, 0.5])
    ddpg = DDPG(2, 3, DDPGConfig(init_std=None, candidates=256), num_models=2)
    ddpg.values_of_words = lambda obs, m: -(m - target).pow(2).sum(-1)  # a known critic
    obs = torch.randn(2, 5, 2)
    w, q = ddpg.best_words(obs, torch.Generator().manual_seed(0))
    assert w.shape == (2, 5, 3) and q.shape == (2, 5)
    assert torch.equal(w, target.sign().expand(2, 5, 3))
    torch.testing.assert_close(q, -(target.sign() - target).pow(2).sum().expand(2, 5))


def _bandit_message(config: DDPGConfig, updates: int = 400) -> Tensor:
    """Train a DDPG guide on a one-state bandit whose reward is 1 when the message's signs are
    ``(-, +, -)`` and 0 otherwise, its actor starting in the opposite orthant; the greedy
    message ``[M = 3]`` at the end."""
    gen = torch.Generator().manual_seed(0)
    ddpg = DDPG(1, 3, config, generator=gen)
    with torch.no_grad():
        ddpg.actor.biases[-1].copy_(torch.tensor([3.0, -3.0, 3.0]))
    obs = torch.ones(1, 128, 1)
    good = torch.tensor([-1.0, 1.0, -1.0])
    done = torch.ones(1, 128, dtype=torch.bool)
    for _ in range(updates):
        with torch.no_grad():  # half the batch random words, half the actor's noisy message
            m = ddpg.message(obs, 0.05 * torch.randn(1, 128, 3, generator=gen))
            words = 1.0 - 2.0 * torch.randint(0, 2, (1, 64, 3), generator=gen).float()
            m[:, :64] = words
            reward = (m.sign() == good).all(-1).float()
        ddpg.update(obs, m, reward, obs, done, generator=gen)
    return ddpg.message(obs[:, :1])[0, 0].detach()


def test_ddpg_candidates_move_the_message_into_the_rewarded_region():
    """A reward piecewise constant in the message: the candidate step carries the actor into
    the rewarded orthant, whose value the critic learns from the random words (fixed seeds)."""
    m = _bandit_message(DDPGConfig(init_std=None, candidates=8))
    assert torch.equal(m.sign(), torch.tensor([-1.0, 1.0, -1.0])), m
    # the paper's DDPG, the same data: the flat critic leaves the actor where it started
    m = _bandit_message(DDPGConfig(init_std=None))
    assert torch.equal(m.sign(), torch.tensor([1.0, -1.0, 1.0])), m


def test_ddpg_action_layer_feeds_the_message_to_the_second_layer():
    gen = torch.Generator().manual_seed(0)
    ddpg = DDPG(6, 3, DDPGConfig(init_std=None, action_layer=1), num_models=2, generator=gen)
    assert ddpg.critic_obs.weights[0].shape == (2, 6, 64)  # the observation alone
    assert ddpg.critic.weights[0].shape == (2, 64 + 3, 64)
    obs = torch.randn(2, 5, 6, generator=gen)
    m = ddpg.message(obs)
    reward, done = torch.randn(2, 5, generator=gen), torch.zeros(2, 5, dtype=torch.bool)
    before = [p.detach().clone() for p in (*ddpg.critic_obs.parameters(), *ddpg.actor.parameters())]
    ddpg.update(obs, m, reward, obs, done)
    after = [*ddpg.critic_obs.parameters(), *ddpg.actor.parameters()]
    assert all(not torch.equal(b, a) for b, a in zip(before, after, strict=True))
    assert not torch.equal(ddpg.critic_obs_target.weights[0], ddpg.critic_obs.weights[0])
    with torch.no_grad():  # the target path reads both target networks
        ddpg.critic_obs_target.load_state_dict(ddpg.critic_obs.state_dict())
        ddpg.critic_target.load_state_dict(ddpg.critic.state_dict())
    torch.testing.assert_close(ddpg.value(obs, m, target=True), ddpg.value(obs, m))


def test_ddpg_max_target_bootstraps_from_the_best_word_or_the_actor():
    """With a known critic (valued alike online and target) and all 8 words of M = 3 drawn,
    ``max_target`` bootstraps from ``max(Q(o', mu(o')), max_w Q(o', w))``; the paper's target
    from ``Q(o', mu(o'))`` alone."""
    # The critic peaks at a BPSK word, so the actor's message (a.s. not that word) is valued
    # strictly below it whatever the initialisation.
    best = torch.tensor([1.0, -1.0, 1.0])
    gen = torch.Generator().manual_seed(0)
    cfg = DDPGConfig(init_std=None, candidates=256, max_target=True, gamma=0.5)
    ddpg = DDPG(2, 3, cfg, num_models=1, generator=gen)
    ddpg.value = lambda obs, m, target_=False: -(m - best).pow(2).sum(-1)
    ddpg.values_of_words = lambda obs, m: -(m - best).pow(2).sum(-1)
    next_obs = torch.randn(1, 4, 2, generator=gen)
    reward, done = torch.ones(1, 4), torch.tensor([[False, False, False, True]])
    q_actor = ddpg.value(next_obs, ddpg.message(next_obs, target=True))
    q_word = torch.tensor(0.0)
    assert (q_word > q_actor).all()  # so the max differs from the paper's target here
    y = ddpg.td_target(reward, next_obs, done, torch.Generator().manual_seed(0))
    expected = 1.0 + 0.5 * torch.maximum(q_actor, q_word) * torch.tensor([1.0, 1, 1, 0])
    torch.testing.assert_close(y, expected)
    paper = DDPG(2, 3, replace(cfg, max_target=False, candidates=0), num_models=1)
    paper.value = ddpg.value
    paper.actor = ddpg.actor_target
    paper.actor_target = ddpg.actor_target
    torch.testing.assert_close(paper.td_target(reward, next_obs, done),
                               1.0 + 0.5 * q_actor * torch.tensor([1.0, 1, 1, 0]))  # fmt: skip


@pytest.mark.parametrize("action_layer", [0, 1])
def test_ddpg_values_of_words_equal_the_critic_of_each_pair(action_layer):
    gen = torch.Generator().manual_seed(0)
    cfg = DDPGConfig(init_std=None, action_layer=action_layer, critic_hidden=(16, 8))
    ddpg = DDPG(6, 3, cfg, num_models=2, generator=gen)
    obs = torch.randn(2, 5, 6, generator=gen)
    words = torch.randn(2, 5, 4, 3, generator=gen)
    pairs = ddpg.value(obs.unsqueeze(2).expand(-1, -1, 4, -1).reshape(2, 20, 6),
                       words.reshape(2, 20, 3)).view(2, 5, 4)  # fmt: skip
    torch.testing.assert_close(ddpg.values_of_words(obs, words), pairs)


def test_ddpg_critic_hidden_sizes_the_critic_alone():
    ddpg = DDPG(6, 3, DDPGConfig(critic_hidden=(32, 16, 8)), num_models=2)
    assert [w.shape[-1] for w in ddpg.critic.weights] == [32, 16, 8, 1]
    assert [w.shape[-1] for w in ddpg.actor.weights] == [64, 64, 3]
    obs = torch.randn(2, 5, 6)
    assert ddpg.value(obs, ddpg.message(obs)).shape == (2, 5)


def test_ddpg_candidate_options_name_themselves():
    for kwargs, name in [
        ({"critic_hidden": (64, 0)}, "critic_hidden"),
        ({"critic_hidden": [64]}, "critic_hidden"),
        ({"max_target": 1}, "max_target"),
        ({"max_target": True}, "max_target"),  # no candidates
        ({"candidates": -1}, "candidates"),
        ({"candidates": 5000}, "candidates"),
        ({"candidates": True}, "candidates"),
        ({"action_layer": 2}, "action_layer"),
        ({"action_layer": 1, "hidden": ()}, "action_layer"),
    ]:
        with pytest.raises(ValueError, match=name):
            DDPGConfig(**kwargs)


def test_ensemble_tail_in_place_gives_the_same_values_and_gradients():
    """``tail(inplace=True)`` reuses its input's memory and changes nothing else: the same
    values bit for bit, the same gradients; without it the input is left as it was."""
    gen = torch.Generator().manual_seed(0)
    net = EnsembleMLP(2, 5, 1, (16, 8, 4), None, gen)
    z = torch.randn(2, 3, 7, 16, generator=gen)
    kept = z.clone()
    out = net.tail(z, 1)
    assert torch.equal(z, kept)
    got = net.tail(z.clone(), 1, inplace=True)
    assert torch.equal(got, out) and got.shape == (2, 3, 7, 1)
    grads = []
    for inplace in (False, True):
        net.zero_grad()
        x = kept.clone().requires_grad_(True)
        net.tail(x * 1.0, 1, inplace=inplace).sum().backward()
        grads.append([x.grad, *(p.grad for p in net.parameters() if p.grad is not None)])
    assert len(grads[0]) == 1 + 2 * 3  # the input and the three layers of the tail
    assert all(torch.equal(a, b) for a, b in zip(*grads, strict=True))
