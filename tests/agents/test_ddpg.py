"""DDPG: normalised messages, losses, candidate words and the max target."""

from dataclasses import replace

import pytest
import torch
from torch import Tensor

from effcomm.agents.ddpg import DDPG, DDPGConfig
from effcomm.agents.dqn import DQNConfig
from effcomm.agents.noise import OUNoise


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


def _ddpg_member_state(ddpg: DDPG, k: int) -> list[Tensor]:
    """Member ``k``'s slice of every network (online and target) and of both Adam states."""
    out = [p[k].detach().clone() for p in ddpg.parameters()]
    for opt in (ddpg.actor_opt, ddpg.critic_opt):
        for group in opt.param_groups:
            for p in group["params"]:
                st = opt.state[p]
                out += [st["exp_avg"][k].clone(), st["exp_avg_sq"][k].clone()]
    return out


@pytest.mark.parametrize(
    "kw", [{}, {"candidates": 4, "max_target": True, "action_layer": 1}], ids=["paper", "options"]
)
def test_ddpg_frozen_member_is_bit_identical_while_the_others_learn(kw):
    gen = torch.Generator().manual_seed(0)
    ddpg = DDPG(6, 3, DDPGConfig(hidden=(8, 8), **kw), num_models=3, generator=gen)

    def batch():
        obs = torch.randn(3, 5, 6, generator=gen)
        m = ddpg.message(obs, noise=torch.randn(3, 5, 3, generator=gen)).detach()
        return obs, m, torch.randn(3, 5, generator=gen), obs.roll(1, 1), torch.zeros(3, 5) > 0

    for _ in range(3):  # momentum in every member first
        ddpg.update(*batch(), generator=gen)
    frozen, moving = _ddpg_member_state(ddpg, 2), _ddpg_member_state(ddpg, 0)
    for _ in range(3):
        ddpg.update(*batch(), generator=gen, active=torch.tensor([True, True, False]))
    assert all(torch.equal(a, b) for a, b in zip(frozen, _ddpg_member_state(ddpg, 2), strict=True))
    changed = [not torch.equal(a, b) for a, b in zip(moving, _ddpg_member_state(ddpg, 0),
                                                     strict=True)]  # fmt: skip
    assert all(changed)
    assert ddpg.actor_opt.member_steps().tolist() == [6.0, 6.0, 3.0]
    assert ddpg.critic_opt.member_steps().tolist() == [6.0, 6.0, 3.0]
