"""The replay buffer: a ring per ensemble member, sampled by index."""

import pytest
import torch

from effcomm.agents.replay import ReplayBuffer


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


def test_one_transition_at_a_time_and_a_wrapping_batch_land_where_the_ring_says():
    # n = 1 per add (the `paper` schedule) writes a slice, a batch across the ring's end an
    # index: the same ring either way, each field cast to its own dtype
    buf = ReplayBuffer(4, {"x": ((), torch.long), "done": ((), torch.float32)})
    for i in range(6):
        buf.add(x=torch.tensor([[i]]), done=torch.tensor([[i % 2 == 1]]))
    assert buf.storage["x"][0].tolist() == [4, 5, 2, 3]
    assert buf.storage["done"][0].tolist() == [0.0, 1.0, 0.0, 1.0]
    buf.add(x=torch.tensor([[6, 7, 8]]), done=torch.tensor([[True, True, False]]))  # 2, 3, 0
    assert buf.storage["x"][0].tolist() == [8, 5, 6, 7]
    assert buf.storage["done"][0].tolist() == [0.0, 1.0, 1.0, 1.0]
    assert len(buf) == 4 and buf._pos == 1
