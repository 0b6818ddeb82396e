"""Mid-run resume: the generic Checkpointer, and the channel-coding trainer resumed from it."""

from __future__ import annotations

import dataclasses
import importlib.util

import pytest
import torch

from effcomm.experiments.store import training_progress
from effcomm.runs import Checkpointer, MetricsLog
from effcomm.train import channel_coding as cc


class _StopError(Exception):
    """Stands for a kill in the middle of training."""


@pytest.mark.parametrize(
    "method, extra",
    [
        ("ddpg", {}),
        # an OU process and both replays (the receiver's too) in the state
        ("ddpg", {"exploration": "ou", "receiver_replay": 3_000}),
        ("a2c", {}),
    ],
)
def test_interrupted_training_resumes_bit_for_bit(tmp_path, method, extra):
    cfg = cc.default_config(method, "quick")
    if method == "ddpg":  # a replay and an exploration schedule in the state
        cfg = dataclasses.replace(cfg, critic_replay=5_000, **extra)
    kw = dict(
        episodes=20_000, batch_size=1_000, eval_every=4_000, eval_blocks=500, seed=3, config=cfg
    )
    reference = cc.train_channel_code(method, **kw).state_dict()

    def stop_late(episodes: int, bler: float) -> None:
        if episodes >= 12_000:
            raise _StopError

    first = Checkpointer(tmp_path / "state.pt", every_s=None, every_steps=4)
    with pytest.raises(_StopError):
        cc.train_channel_code(
            method, **kw, checkpoint=first, metrics=MetricsLog(tmp_path), eval_callback=stop_late
        )
    assert first.saves >= 1
    notes: list[str] = []
    second = Checkpointer(tmp_path / "state.pt", every_s=None, every_steps=4, on_note=notes.append)
    resumed = cc.train_channel_code(method, **kw, checkpoint=second, metrics=MetricsLog(tmp_path))
    assert notes and notes[0].startswith("resuming from checkpoint")
    got = resumed.state_dict()
    assert got["history"] == reference["history"] and got["episodes"] == 20_000
    for net in ("transmitter", "receiver"):
        for k, v in reference[net].items():
            assert torch.equal(got[net][k], v), (net, k)
    # One metrics row per history point, none duplicated by the resume.
    lines = (tmp_path / "metrics.csv").read_text().splitlines()
    assert [int(line.split(",")[0]) for line in lines[1:]] == [
        0,
        4_000,
        8_000,
        12_000,
        16_000,
        20_000,
    ]
    header = lines[0].split(",")
    assert {"eval_bler", "train_ce", "train_bler", "lr"} <= set(header)
    assert ("exploration_std" in header) == (method == "ddpg")
    # `effcomm status` reads the share of the budget from the last row.
    used = [float(line.split(",")[header.index("budget_used")]) for line in lines[1:]]
    assert used == [e / 20_000 for e in (0, 4_000, 8_000, 12_000, 16_000, 20_000)]
    progress = training_progress(tmp_path)
    assert progress is not None and progress[0] == 1.0 and progress[1] > 0


def test_a_corrupt_checkpoint_is_reported_set_aside_and_ignored(tmp_path):
    notes: list[str] = []
    ck = Checkpointer(tmp_path / "s.pt", every_steps=1, tag="a", on_note=notes.append)
    ck.save(3, {"w": torch.arange(4)})
    assert torch.equal(ck.load()["w"], torch.arange(4))
    assert Checkpointer(tmp_path / "s.pt", every_steps=1, tag="b").load() is None
    data = (tmp_path / "s.pt").read_bytes()
    (tmp_path / "s.pt").write_bytes(data[: len(data) // 2])
    assert ck.load() is None
    assert "corrupt checkpoint" in notes[-1] and (tmp_path / "s.pt.corrupt").exists()
    assert not (tmp_path / "s.pt").exists()
    with pytest.raises(ValueError, match="every_steps must be an int >= 1"):
        Checkpointer(tmp_path / "x.pt", every_steps=0)
    with pytest.raises(ValueError, match="give every_s or every_steps"):
        Checkpointer(tmp_path / "x.pt", every_s=None)


def test_checkpoints_are_gzip_compressed_and_uncompressed_ones_still_load(tmp_path):
    import gzip

    from effcomm.runs import load_checkpoint_file

    # A replay-like state: binary words compress well, as a guided-robot replay does.
    words = (torch.rand(50_000, 7, generator=torch.Generator().manual_seed(0)) < 0.5).float()
    ck = Checkpointer(tmp_path / "s.pt", every_steps=1, tag="t")
    ck.save(5, {"words": words})
    data = (tmp_path / "s.pt").read_bytes()
    assert data[:2] == b"\x1f\x8b"  # gzip's magic
    plain = tmp_path / "plain.pt"
    torch.save({"tag": "t", "step": 5, "state": {"words": words}}, plain)
    assert len(data) < plain.stat().st_size / 4
    assert torch.equal(load_checkpoint_file(tmp_path / "s.pt")["state"]["words"], words)
    assert gzip.decompress(data)[:2] == b"PK"  # a torch.save zip inside
    # A checkpoint written before compression (a plain torch.save file) resumes.
    old = Checkpointer(plain, every_steps=1, tag="t")
    assert torch.equal(old.load()["words"], words)


def test_metrics_log_without_tensorboard_writes_only_the_csv(tmp_path):
    log = MetricsLog(tmp_path, tensorboard=False)
    log.log(0, loss=1.5)
    log.log(10, loss=0.25, bler=0.1)
    assert (tmp_path / "metrics.csv").read_text().splitlines() == [
        "step,loss,bler",
        "0,1.5,nan",
        "10,0.25,0.1",
    ]
    assert not (tmp_path / "tb").exists()


def test_capture_and_restore_state_round_trip_through_a_checkpoint(tmp_path):
    from effcomm.runs import capture_state, restore_state

    class Helper:
        def __init__(self) -> None:
            self.count, self.values, self.fields = 0, torch.zeros(2), {"a": torch.zeros(3)}

    class Trainer:
        def __init__(self) -> None:
            torch.manual_seed(0)
            self.net = torch.nn.Linear(2, 1)
            self.net.markov = torch.zeros(4, dtype=torch.bool)  # plain state on a module
            self.opt = torch.optim.Adam(self.net.parameters())
            self.gen = torch.Generator().manual_seed(1)
            self.history: list[list[float]] = []
            self.helper = Helper()

        def step(self) -> None:
            x = torch.randn(8, 2, generator=self.gen)
            loss = self.net(x).pow(2).mean()
            self.opt.zero_grad()
            loss.backward()
            self.opt.step()
            self.net.markov = ~self.net.markov
            self.history.append([float(loss.detach())])
            self.helper.count += 1
            self.helper.values += 1
            self.helper.fields["a"] = self.helper.fields["a"] + 2

    a, b = Trainer(), Trainer()
    for _ in range(3):
        a.step()
    ck = Checkpointer(tmp_path / "s.pt", every_steps=1)
    ck.save(3, capture_state(a))
    restore_state(b, ck.load())
    a.step()
    b.step()
    assert a.history == b.history and a.helper.count == b.helper.count == 4
    assert torch.equal(a.net.weight, b.net.weight) and torch.equal(a.net.markov, b.net.markov)
    assert torch.equal(a.helper.fields["a"], b.helper.fields["a"])


@pytest.mark.skipif(
    importlib.util.find_spec("tensorboard") is None,
    reason='tensorboard is not installed (pip install "effcomm[tensorboard]")',
)
def test_metrics_log_writes_tensorboard_scalars_and_drops_them_after_a_resume(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    log = MetricsLog(tmp_path)
    for step in (0, 10, 20):
        log.log(step, loss=1.0 / (step + 1))
    state = log.state()[:2]  # a checkpoint taken at step 10
    log.close()
    resumed = MetricsLog(tmp_path)
    resumed.load_state(state)
    resumed.log(20, loss=0.5)
    resumed.close()
    events = EventAccumulator(str(tmp_path / "tb"))
    events.Reload()
    assert [(e.step, round(e.value, 4)) for e in events.Scalars("loss")] == [
        (0, 1.0),
        (10, 0.0909),
        (20, 0.5),
    ]
    assert (tmp_path / "metrics.csv").read_text().splitlines()[-1] == "20,0.5"
