"""IPPO and MAPPO from TorchRL on a wrapped game (effcomm.comm.torchrl_ppo, the torchrl extra).

Tests that train are skipped (``pytest.importorskip("torchrl")``) when TorchRL is missing; the
checks of bad input and of the missing-extra message run without it.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

from effcomm.comm.torchrl_ppo import MultiCategorical, PPOConfig, require_torchrl, train_ppo
from effcomm.envs import speaker_listener_v0

ROOT = Path(__file__).resolve().parents[2]
LINK = [("speaker_0", "listener_0")]
#: K = 2 targets, one blind then one informed step, 1 bit per step: the listener's accuracy on
#: the informed step is its episode return minus the blind step's (expected 1/2).
TINY_GAME = functools.partial(speaker_listener_v0.parallel_env, num_targets=2, max_cycles=2)
#: a budget that learns TINY_GAME in seconds: 6 batches of 100 env steps, 10 epochs at lr 0.01.
#: Measured (greedy return over 400 episodes, 2 is perfect, 1 is chance): seeds 0-3 gave 1.54,
#: 1.53, 1.51, 1.47 with ippo and 1.00, 1.47, 1.51, 1.53 with mappo, so the test uses seed 1;
#: at 400 frames and no entropy bonus 3 of 4 ippo runs learned and no mappo run did.
TINY = dict(frames=600, frames_per_batch=100, minibatch_size=100, epochs=10, lr=0.01,
            entropy_coef=0.01, seed=1)  # fmt: skip


@pytest.fixture
def torchrl():
    return pytest.importorskip("torchrl", reason="pip install effcomm[torchrl]")


@pytest.mark.parametrize("algo", ["ippo", "mappo"])
def test_a_tiny_run_learns_to_talk(torchrl, algo):
    # An episode of TINY_GAME returns blind + informed, each 0 or 1. A listener that hears
    # nothing useful is right on each step with probability 1/2 whatever it does: mean return
    # 1, and (both steps' guesses may coincide) variance at most 1, so the mean of n = 400
    # greedy episodes has a standard error of at most sqrt(1 / 400) = 0.05. Requiring a mean
    # return above 1 + 4 standard errors = 1.2 (informed-step accuracy, return - 1/2, above
    # 0.7) lets a policy at chance pass with probability < 4e-5; learned ones reach about 1.5.
    cfg = PPOConfig(**{**TINY, "eval_episodes": 400})
    r = train_ppo(TINY_GAME, "noiseless", algo, M=1, topology=LINK, config=cfg)
    assert r.eval_return.n == 400 and r.frames == 600 and len(r.returns) == 300
    assert r.eval_return.value > 1.0 + 4 * math.sqrt(1.0 / 400), r.eval_return
    assert r.eval_agent_returns["listener_0"].value == pytest.approx(r.eval_return.value)


def test_same_seed_same_run_other_seed_other_run(torchrl):
    cfg = PPOConfig(frames=100, frames_per_batch=50, minibatch_size=50, epochs=1,
                    eval_episodes=20, seed=3)  # fmt: skip
    torch.manual_seed(7)
    before = torch.rand(3)
    torch.manual_seed(7)
    runs = [
        train_ppo(TINY_GAME, "bsc:0.1", "mappo", M=1, topology=LINK, config=c)
        for c in (cfg, cfg, dataclasses.replace(cfg, seed=4))
    ]
    assert torch.equal(torch.rand(3), before)  # the global RNG is restored
    a, b, c = runs
    assert (a.returns == b.returns).all() and a.eval_return == b.eval_return
    for g in a.actors:
        for x, y in zip(a.actors[g].state_dict().values(), b.actors[g].state_dict().values(),
                        strict=True):  # fmt: skip
            assert torch.equal(x, y)
    sa, sc = a.actors["speaker"].state_dict(), c.actors["speaker"].state_dict()
    assert not all(torch.equal(sa[k], sc[k]) for k in sa)


def test_run_folder(torchrl, tmp_path):
    cfg = PPOConfig(frames=100, frames_per_batch=50, minibatch_size=25, epochs=1,
                    eval_episodes=10)  # fmt: skip
    out = tmp_path / "run"
    r = train_ppo(TINY_GAME, "bsc:0.1", "ippo", M=1, topology=LINK, config=cfg, out=out)
    assert sorted(p.name for p in out.iterdir()) == [
        "checkpoint.pt",
        "config.json",
        "metrics.csv",
        "result.json",
    ]
    config = json.loads((out / "config.json").read_text())
    assert config["trainer"] == "effcomm.comm.torchrl_ppo.train_ppo"
    assert config["algo"] == "ippo" and config["frames"] == 100 and config["channel_spec"]
    result = json.loads((out / "result.json").read_text())
    assert result["eval_return"] == pytest.approx(r.eval_return.value)
    lines = (out / "metrics.csv").read_text().splitlines()
    assert lines[0].startswith("step,return") and len(lines) == 1 + len(r.returns) == 51
    state = torch.load(out / "checkpoint.pt", weights_only=True)
    assert {"actor/speaker", "actor/listener", "critic/speaker", "critic/listener"} <= set(state)
    with pytest.raises(ValueError, match="finished run"):
        train_ppo(TINY_GAME, "bsc:0.1", "ippo", M=1, topology=LINK, config=cfg, out=out)
    from effcomm.comm import load_run
    from effcomm.comm.torchrl_ppo import evaluate_ppo_run, load_ppo_run

    again = evaluate_ppo_run(out, cfg.eval_episodes, cfg.seed)  # the run's own evaluation
    assert again["return"].value == pytest.approx(r.eval_return.value, abs=1e-12)
    assert set(again) == {"return", *(f"return/{a}" for a in r.eval_agent_returns)}
    run = load_ppo_run(out)
    assert run.group_map == r.group_map and run.config["algo"] == "ippo"
    for g, actor in run.actors.items():  # the trained weights, not a fresh network's
        for k, v in actor.state_dict().items():
            assert torch.equal(v, r.actors[g].state_dict()[k].cpu()), (g, k)
    env = run.make_env()
    obs, _ = env.reset(seed=3)
    actions = run.act(obs)
    assert set(actions) == set(env.agents)
    for a, act in actions.items():
        assert env.action_space(a).contains(act), (a, act)
    env.step(actions)
    with pytest.raises(ValueError, match=r"load it with effcomm\.comm\.torchrl_ppo\.load_ppo_run"):
        load_run(out)
    with pytest.raises(ValueError, match="episodes must be an integer >= 1"):
        run.evaluate(0, 0)


def test_the_collection_loop_gives_torchrl_collector_s_batches(torchrl):
    # train_ppo collects with its own loop (its state fits a checkpoint); it must give the
    # batches TorchRL's Collector gives: same observations, actions, log-probs and rewards.
    import warnings

    from tensordict.nn import TensorDictModule
    from torchrl.collectors import Collector
    from torchrl.envs.libs.pettingzoo import PettingZooWrapper
    from torchrl.modules import ProbabilisticActor

    from effcomm.channels import BSC
    from effcomm.comm.torchrl_ppo import _collect
    from effcomm.comm.wrapper import with_noisy_comm

    def make_env():
        base = with_noisy_comm(TINY_GAME(), BSC(0.2), 1, "binary", LINK, False, True)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return PettingZooWrapper(base, use_mask=True, categorical_actions=True, seed=4)

    def batches(collect):
        env = make_env()
        torch.manual_seed(0)
        logits = torch.nn.Linear(env.observation_spec["listener", "observation"].shape[-1], 2)
        policy = ProbabilisticActor(
            TensorDictModule(logits, [("listener", "observation")], [("listener", "logits")]),
            in_keys={"logits": ("listener", "logits")},
            out_keys=[("listener", "action")],
            distribution_class=torch.distributions.Categorical,
            return_log_prob=True,
            log_prob_key=("listener", "action_log_prob"),
        )
        speaker = TensorDictModule(  # a fixed message: the test is about the loop
            lambda o: torch.zeros(*o.shape[:-1], 2, dtype=torch.long),
            [("speaker", "observation")],
            [("speaker", "action")],
        )
        from tensordict.nn import TensorDictSequential

        return collect(env, TensorDictSequential(speaker, policy))

    def ours(env, policy):
        carrier, out = env.reset(), []
        for _ in range(3):
            batch, carrier = _collect(env, policy, carrier, 7, torch.device("cpu"))
            out.append(batch)
        return out

    def theirs(env, policy):
        c = Collector(env, policy, frames_per_batch=7, total_frames=21, env_device="cpu",
                      auto_register_policy_transforms=False)  # fmt: skip
        out = [b.clone() for b in c]
        c.shutdown()
        return out

    keys = [("listener", "observation"), ("listener", "action"),
            ("listener", "action_log_prob"), ("next", "listener", "reward"), ("next", "done"),
            ("speaker", "observation")]  # fmt: skip
    for a, b in zip(batches(ours), batches(theirs), strict=True):
        for k in keys:
            assert torch.equal(a[k], b[k]), k


KILL_SCRIPT = """
import functools
from effcomm.comm.torchrl_ppo import PPOConfig, train_ppo
from effcomm.envs import speaker_listener_v0

game = functools.partial(speaker_listener_v0.parallel_env, num_targets=2, max_cycles=3)
train_ppo(game, "bsc:0.1", "mappo", M=2, topology=[("speaker_0", "listener_0")],
          config=PPOConfig(**{cfg!r}), out={out!r}, on_note=note)
"""
#: 5 batches of 40 env steps; episodes of 3 steps, so batches end mid-episode.
KILLED = dict(frames=200, frames_per_batch=40, minibatch_size=20, epochs=2, eval_episodes=20,
              seed=6, checkpoint_batches=1)  # fmt: skip


def test_resume_after_kill_9_is_bit_identical(torchrl, tmp_path, killed_after_two_checkpoints):
    # The uninterrupted run saves no checkpoint (checkpoint_batches=0); the killed one saves one
    # per batch and is resumed with another period: the period does not change the run.
    game = functools.partial(speaker_listener_v0.parallel_env, num_targets=2, max_cycles=3)

    def run(out, checkpoint_batches, **kw):
        cfg = PPOConfig(**{**KILLED, "checkpoint_batches": checkpoint_batches})
        return train_ppo(game, "bsc:0.1", "mappo", M=2, topology=LINK, config=cfg, out=out, **kw)

    whole = run(tmp_path / "whole", 0)
    assert not (tmp_path / "whole/train_state.pt").exists()
    killed = tmp_path / "killed"
    proc = killed_after_two_checkpoints(KILL_SCRIPT.format(cfg=KILLED, out=str(killed)))
    assert proc.returncode == -9, proc.stderr  # killed by SIGKILL, not finished
    assert (killed / "train_state.pt").exists() and not (killed / "result.json").exists()
    rows = (killed / "metrics.csv").read_text().splitlines()
    assert len(rows) == 1 + 80 // 3  # the episodes finished in the first two batches
    notes: list[str] = []
    resumed = run(killed, 3, on_note=notes.append)
    assert any("resuming from checkpoint" in n for n in notes)  # it did not start over
    assert (killed / "metrics.csv").read_bytes() == (tmp_path / "whole/metrics.csv").read_bytes()
    assert np.array_equal(resumed.returns, whole.returns) and len(whole.returns) == 200 // 3
    assert resumed.eval_return == whole.eval_return
    a = torch.load(killed / "checkpoint.pt", weights_only=True)
    b = torch.load(tmp_path / "whole/checkpoint.pt", weights_only=True)
    assert set(a) == set(b)
    for name, sd in b.items():
        for k, t in sd.items():
            assert torch.equal(a[name][k], t), (name, k)
    assert not (killed / "train_state.pt").exists()  # cleared when finished


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(frames=0), r"frames must be an integer >= 1, got 0"),
        (dict(frames_per_batch=-1), r"frames_per_batch must be an integer >= 1"),
        (dict(minibatch_size=500), r"minibatch_size must be an integer \[1, 400\], got 500"),
        (dict(epochs=1.5), r"epochs must be an integer >= 1"),
        (dict(lr=0.0), r"lr must be a finite number > 0"),
        (dict(gamma=1.5), r"gamma must be in \[0.0, 1.0\]"),
        (dict(lmbda=-0.1), r"lmbda must be in \[0.0, 1.0\]"),
        (dict(clip_epsilon=0), r"clip_epsilon must be a finite number > 0"),
        (dict(entropy_coef=-1.0), r"entropy_coef must be a finite number >= 0"),
        (dict(hidden=(64, 0)), r"hidden must be a non-empty tuple of ints >= 1"),
        (dict(seed=-1), r"seed must be an integer \[0, "),
        (dict(checkpoint_batches=-1), r"checkpoint_batches must be an integer >= 0, got -1"),
        (dict(device="tpu"), r"device must be cpu, cuda or cuda:N, got 'tpu'"),
    ],
)
def test_bad_config(kwargs, match):
    with pytest.raises(ValueError, match=match):
        PPOConfig(**kwargs)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(algo="qmix"), r"algo must be 'ippo' or 'mappo', got 'qmix'"),
        (dict(M=0), r"M must be an integer >= 1, got 0"),
        (dict(channel=None), r"channel must be an effcomm Channel or its text"),
        (dict(channel="bsc:2"), r"channel 'bsc:2'"),
        (dict(config=dict(frames=1)), r"config must be a PPOConfig"),
        (dict(env_factory=3), r"env_factory must be callable"),
    ],
)
def test_bad_arguments(kwargs, match):
    args = dict(env_factory=TINY_GAME, channel="bsc:0.1", algo="ippo", M=1, topology=LINK)
    with pytest.raises(ValueError, match=match):
        train_ppo(**{**args, **kwargs})


def test_cuda_without_a_gpu_is_refused():
    if torch.cuda.is_available():
        pytest.skip("a CUDA device is present")
    with pytest.raises(ValueError, match="device 'cuda': no CUDA device"):
        train_ppo(TINY_GAME, "bsc:0.1", "ippo", M=1, config=PPOConfig(device="cuda"))


def test_missing_torchrl_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "torchrl", None)  # `import torchrl` raises ImportError
    with pytest.raises(ImportError, match=r"effcomm\[torchrl\]"):
        require_torchrl()


def test_multicategorical_is_a_product_of_categoricals():
    logits = torch.tensor([[0.0, 1.0, 2.0, 0.5, -0.5]])  # nvec (3, 2): [1, 5]
    d = MultiCategorical(logits, (3, 2))
    a, b = (
        torch.distributions.Categorical(logits=logits[:, :3]),
        torch.distributions.Categorical(logits=logits[:, 3:]),
    )
    x = torch.tensor([[2, 0]])
    assert torch.allclose(d.log_prob(x), a.log_prob(x[:, 0]) + b.log_prob(x[:, 1]))
    assert torch.allclose(d.entropy(), a.entropy() + b.entropy())
    assert d.mode.tolist() == [[2, 0]] and d.sample((4,)).shape == (4, 1, 2)
    with pytest.raises(ValueError, match="logits must have 5 columns"):
        MultiCategorical(logits[:, :4], (3, 2))


# ---- effcomm train --algo ippo|mappo ---------------------------------------------------------
GAME_ARGS = ["--env", "effcomm.envs.speaker_listener_v0:parallel_env", "--env-kwargs",
             '{"num_targets": 2, "max_cycles": 2}', "--topology", "speaker_0>listener_0",
             "--M", "1"]  # fmt: skip


def test_cli_trains_ppo(torchrl, tmp_path, capsys):
    from effcomm.cli import main

    run = str(tmp_path / "run")
    code = main(["train", *GAME_ARGS, "--channel", "bsc:0.1", "--algo", "mappo", "--frames",
                 "100", "--frames-per-batch", "50", "--minibatch-size", "50", "--epochs", "1",
                 "--eval-episodes", "20", "--out", run])  # fmt: skip
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "greedy return" in out and "mappo, 100 frames" in out and "frames 100/100" in err
    assert json.loads((tmp_path / "run" / "result.json").read_text())["frames"] == 100
    # eval reloads the actors: the run's own evaluation (20 episodes, seed 0) comes back exactly
    assert main(["eval", run, "--episodes", "20", "--seed", "0"]) == 0
    got = capsys.readouterr().out
    stored = json.loads((tmp_path / "run" / "result.json").read_text())["eval_return"]
    assert f"return {stored:.4g} " in got and "over 20 episodes" in got
    assert "return/speaker_0" in got
    assert main(["play", run]) == 2  # play shows guided-robot runs only
    assert "use `effcomm eval` for this one" in capsys.readouterr().err
    assert main(["plot", run, "--out", str(tmp_path / "curve.png")]) == 0
    assert (tmp_path / "curve.png").stat().st_size > 1000


def test_cli_ctrl_c_keeps_the_checkpoint_and_the_same_command_resumes(
    torchrl, tmp_path, capsys, monkeypatch
):
    import effcomm.comm.torchrl_ppo as ppo
    from effcomm.cli import main

    args = ["train", *GAME_ARGS, "--channel", "bsc:0.1", "--algo", "ippo", "--frames", "150",
            "--frames-per-batch", "50", "--minibatch-size", "25", "--epochs", "1",
            "--eval-episodes", "20", "--checkpoint-batches", "1"]  # fmt: skip
    assert main([*args, "--out", str(tmp_path / "whole")]) == 0
    collect, calls = ppo._collect, []

    def ctrl_c_in_the_third_batch(*a, **kw):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return collect(*a, **kw)

    monkeypatch.setattr(ppo, "_collect", ctrl_c_in_the_third_batch)
    run = tmp_path / "run"
    capsys.readouterr()
    assert main([*args, "--out", str(run)]) == 130
    err = capsys.readouterr().err
    assert "checkpoint after 100 of 150 frames" in err
    assert "the last checkpoint is kept in" in err and "run the same command again" in err
    monkeypatch.setattr(ppo, "_collect", collect)
    assert main([*args, "--out", str(run)]) == 0
    assert "resuming from checkpoint" in capsys.readouterr().err
    whole = json.loads((tmp_path / "whole/result.json").read_text())
    resumed = json.loads((run / "result.json").read_text())
    assert resumed["eval_return"] == whole["eval_return"]
    assert (run / "metrics.csv").read_bytes() == (tmp_path / "whole/metrics.csv").read_bytes()


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--algo", "ippo", "--episodes", "10"], "--episodes applies to --algo dqn and ddpg"),
        (["--algo", "ippo", "--teams", "a=speaker_0"], "--teams applies to --algo dqn and ddpg"),
        (["--algo", "dqn", "--frames", "10"], "--frames applies to --algo ippo and mappo"),
        (["--algo", "ippo", "--frames", "0"], "--frames must be an integer >= 1, got 0"),
        (["--algo", "mappo", "--device", "gpu"], "--device must be cpu, cuda or cuda:N"),
        (["--algo", "qmix"], "--algo must be dqn, ddpg, ippo or mappo"),
    ],
)
def test_cli_bad_input_exits_2_with_one_line(tmp_path, extra, message, capsys):
    from effcomm.cli import main

    out = tmp_path / "run"
    code = main(["train", *GAME_ARGS, "--channel", "bsc:0.1", *extra, "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and message in err[0], err
    assert not out.exists()


def test_shared_flags_have_the_same_defaults():
    from effcomm.comm.cli import ppo_flags
    from effcomm.comm.learner import LearnerConfig
    from effcomm.comm.train import TrainConfig

    theirs = {**dataclasses.asdict(TrainConfig()), **dataclasses.asdict(LearnerConfig())}
    ours = dataclasses.asdict(PPOConfig())
    shared = [f.name for _, f, is_shared in ppo_flags() if is_shared]
    assert sorted(shared) == ["eval_episodes", "gamma", "hidden", "lr", "seed"]
    assert all(ours[name] == theirs[name] for name in shared)
