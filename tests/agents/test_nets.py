"""Ensemble MLPs: independent members, gathered forwards, in-place tails."""

import torch

from effcomm.agents.nets import EnsembleMLP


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
