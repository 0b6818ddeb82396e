"""Run folders of `effcomm train`: checkpoints and resume after kill -9, refusal to overwrite,
load_run and `effcomm eval`, per-agent and team returns, learning-curve plots, generated flags."""

from __future__ import annotations

import functools
import json
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from gymnasium import spaces
from pettingzoo import ParallelEnv
from scipy import stats

from effcomm.channels import BSC
from effcomm.cli import main
from effcomm.comm import load_run
from effcomm.comm.cli import config_flags
from effcomm.comm.learner import LearnerConfig
from effcomm.comm.plot import learning_curves, plot_runs
from effcomm.comm.train import TrainConfig, evaluate, train_independent
from effcomm.envs import speaker_listener_v0
from effcomm.runs import RunError

ROOT = Path(__file__).resolve().parents[2]
GAME = functools.partial(speaker_listener_v0.parallel_env, num_targets=2, max_cycles=3)
LINK = [("speaker_0", "listener_0")]
# 96 episodes in 3 segments of 32 over 8 envs: small, but every segment trains (batch 32).
SMALL = TrainConfig(
    episodes=96,
    num_envs=8,
    eval_episodes=16,
    checkpoint_every=32,
    seed=2,
    learner=LearnerConfig(batch_size=32),
)
ENV = [
    "--env",
    "effcomm.envs.speaker_listener_v0:parallel_env",
    "--env-kwargs",
    '{"num_targets": 2, "max_cycles": 3}',
]

KILL_SCRIPT = """
import functools
from effcomm.comm.train import TrainConfig, train_independent
from effcomm.comm.learner import LearnerConfig
from effcomm.envs import speaker_listener_v0

game = functools.partial(speaker_listener_v0.parallel_env, num_targets=2, max_cycles=3)
cfg = TrainConfig(episodes=96, num_envs=8, eval_episodes=16, checkpoint_every=32, seed=2,
                  learner=LearnerConfig(batch_size=32))
train_independent(game, "bsc:0.1", "dqn", M=2, topology=[("speaker_0", "listener_0")],
                  config=cfg, out={out!r}, on_note=note)
"""


def _train(out, **kw):
    return train_independent(
        GAME, "bsc:0.1", "dqn", M=2, topology=LINK, config=SMALL, out=out, **kw
    )


def test_resume_after_kill_9_is_bit_identical(tmp_path, killed_after_two_checkpoints):
    whole = _train(tmp_path / "whole")
    killed = tmp_path / "killed"
    proc = killed_after_two_checkpoints(KILL_SCRIPT.format(out=str(killed)))
    assert proc.returncode == -9, proc.stderr  # killed by SIGKILL, not finished
    assert (killed / "train_state.pt").exists() and not (killed / "result.json").exists()
    assert len((killed / "metrics.csv").read_text().splitlines()) == 1 + 64  # two segments
    notes: list[str] = []
    resumed = _train(killed, on_note=notes.append)
    assert any("resuming from checkpoint" in n for n in notes)  # it did not start over
    assert (killed / "metrics.csv").read_bytes() == (tmp_path / "whole/metrics.csv").read_bytes()
    assert np.array_equal(resumed.returns, whole.returns)
    assert resumed.eval_return == whole.eval_return
    a = torch.load(killed / "checkpoint.pt", weights_only=True)
    b = torch.load(tmp_path / "whole/checkpoint.pt", weights_only=True)
    for agent, heads in b.items():
        for head, sd in heads.items():
            for k, t in sd.items():
                assert torch.equal(a[agent][head][k], t), (agent, head, k)
    assert not (killed / "train_state.pt").exists()  # cleared when finished


def test_segments_change_the_run_and_none_is_the_default():
    # checkpoint_every is part of the computation (envs restart at segment ends): a run in one
    # segment differs from one in three, and both are reproducible.
    one = train_independent(
        GAME,
        BSC(0.1),
        "dqn",
        M=2,
        topology=LINK,
        config=TrainConfig(episodes=96, num_envs=8, eval_episodes=8),
    )
    three = train_independent(
        GAME,
        BSC(0.1),
        "dqn",
        M=2,
        topology=LINK,
        config=TrainConfig(episodes=96, num_envs=8, eval_episodes=8, checkpoint_every=32),
    )
    assert TrainConfig().checkpoint_every == 0
    assert one.returns.shape == three.returns.shape == (96,)
    assert not np.array_equal(one.returns, three.returns)


def test_a_finished_run_is_not_overwritten_unless_asked(tmp_path):
    _train(tmp_path)
    before = (tmp_path / "result.json").read_text()
    with pytest.raises(ValueError, match="finished run"):
        _train(tmp_path)
    assert (tmp_path / "result.json").read_text() == before
    _train(tmp_path, overwrite=True)
    assert json.loads((tmp_path / "result.json").read_text())["eval_episodes"] == 16


def test_load_run_gives_back_the_learners_and_the_env(tmp_path):
    result = _train(tmp_path)
    run = load_run(tmp_path)
    assert set(run.learners) == {"speaker_0", "listener_0"}
    assert run.config["channel_spec"] == "bsc:0.1" and repr(run.channel) == repr(BSC(0.1))
    env = run.make_env()
    assert env.incoming("listener_0") == ("speaker_0",) and env.M == 2
    for agent, learner in run.learners.items():
        obs = torch.rand(32, learner.obs_dim)
        a1, m1 = learner.act(obs, 0.0)
        a2, m2 = result.learners[agent].act(obs, 0.0)
        assert torch.equal(a1, a2) and (m1 is None or torch.equal(m1, m2))
    # The loaded learners play as the trained ones: the same greedy episodes.
    est = run.evaluate(64, seed=7)
    same = evaluate(run.make_env, result.learners, 64, seed=7, num_envs=SMALL.num_envs)
    assert est["return"].value == same.mean()


def test_load_run_says_what_is_wrong(tmp_path):
    with pytest.raises(RunError, match="not a run folder"):
        load_run(tmp_path / "nothing")
    train_independent(
        GAME,
        BSC(0.1, seed=4),
        "dqn",
        M=2,
        topology=LINK,
        config=TrainConfig(episodes=8, num_envs=4, eval_episodes=4),
        out=tmp_path / "seeded",
    )
    with pytest.raises(RunError, match="no text form; pass channel="):
        load_run(tmp_path / "seeded")
    assert load_run(tmp_path / "seeded", channel=BSC(0.1, seed=4)).channel.seed == 4
    local = tmp_path / "local"
    train_independent(
        lambda: GAME(), None, config=TrainConfig(episodes=8, num_envs=4, eval_episodes=4), out=local
    )
    with pytest.raises(RunError, match="cannot be imported; pass env_factory="):
        load_run(local)
    assert set(load_run(local, env_factory=GAME).learners) == {"speaker_0", "listener_0"}


class _Rivals(ParallelEnv):
    """Two agents for 3 steps: ``a`` gets +1 and ``b`` -1 at every step, whatever they do."""

    metadata = {"name": "rivals"}  # noqa: RUF012
    possible_agents = ["a", "b"]  # noqa: RUF012

    def __init__(self):
        self._obs, self._act = spaces.Box(0.0, 1.0, (1,), np.float32), spaces.Discrete(2)

    def observation_space(self, agent):
        return self._obs

    def action_space(self, agent):
        return self._act

    def reset(self, seed=None, options=None):
        self.t, self.agents = 0, ["a", "b"]
        return {a: np.zeros(1, np.float32) for a in self.agents}, {a: {} for a in self.agents}

    def step(self, actions):
        self.t += 1
        obs = {a: np.zeros(1, np.float32) for a in self.agents}
        done = {a: self.t >= 3 for a in self.agents}
        self.agents = [] if self.t >= 3 else ["a", "b"]
        return obs, {"a": 1.0, "b": -1.0}, done, dict.fromkeys(done, False), {}


def test_per_agent_and_team_returns(tmp_path):
    cfg = TrainConfig(episodes=8, num_envs=2, eval_episodes=4)
    teams = {"red": ["a"], "blue": ["b"], "both": ["a", "b"]}
    r = train_independent(_Rivals, None, config=cfg, teams=teams, out=tmp_path)
    assert (
        r.agent_returns["a"].tolist() == [3.0] * 8 and r.agent_returns["b"].tolist() == [-3.0] * 8
    )
    assert r.returns.tolist() == [0.0] * 8  # the mean over agents: meaningless for rivals
    assert r.team_returns["red"].tolist() == [3.0] * 8
    assert r.team_returns["both"].tolist() == [0.0] * 8
    assert r.eval_team_returns["blue"].value == -3.0 and r.eval_agent_returns["a"].value == 3.0
    header = (tmp_path / "metrics.csv").read_text().splitlines()[0]
    assert header == "step,return,return/a,return/b,team/red,team/blue,team/both"
    teams_json = json.loads((tmp_path / "result.json").read_text())["eval_teams"]
    assert teams_json["red"]["return"] == 3.0
    with pytest.raises(ValueError, match="team 'x' must list agents"):
        train_independent(_Rivals, None, config=cfg, teams={"x": ["c"]})


def _write_metrics(path: Path, returns: np.ndarray, seed: int) -> None:
    path.mkdir(parents=True)
    rows = "\n".join(f"{k + 1},{float(v)!r}" for k, v in enumerate(returns))
    (path / "metrics.csv").write_text("step,return\n" + rows + "\n")
    (path / "config.json").write_text(json.dumps({"algo": "dqn", "seed": seed}))


def test_learning_curves_mean_and_t_interval_across_seeds(tmp_path):
    rng = np.random.default_rng(0)
    runs = rng.normal(size=(3, 40))  # 3 seeds, 40 episodes
    for s in range(3):
        _write_metrics(tmp_path / f"s{s}", runs[s], seed=s)
    other = tmp_path / "other"
    _write_metrics(other, runs[0], seed=0)
    (other / "config.json").write_text(json.dumps({"algo": "ddpg", "seed": 0}))
    curves = learning_curves([tmp_path / f"s{s}" for s in range(3)] + [other], window=10)
    assert len(curves) == 2  # the seeds are one curve, the other setting another
    c = curves[0]
    windows = runs.reshape(3, 4, 10).mean(axis=2)  # [seeds, bins], by hand
    assert np.allclose(c.mean, windows.mean(axis=0))
    half = stats.t.ppf(0.975, 2) * windows.std(axis=0, ddof=1) / np.sqrt(3)
    assert np.allclose(c.ci95, half) and c.episodes.tolist() == [10, 20, 30, 40]
    assert "algo=dqn" in c.label and "3 seeds" in c.label
    png, data = plot_runs([tmp_path / "s0", tmp_path / "s1"], tmp_path / "fig.png", window=10)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(data.read_text().splitlines()) == 1 + 4
    with pytest.raises(ValueError, match="'return/x' is not a column"):
        learning_curves([tmp_path / "s0"], metric="return/x")


def test_cli_train_eval_plot(tmp_path, capsys):
    out = str(tmp_path / "run")
    argv = [
        "train",
        *ENV,
        "--channel",
        "bsc:0.1",
        "--topology",
        "speaker_0>listener_0",
        "--episodes",
        "64",
        "--num-envs",
        "8",
        "--eval-episodes",
        "8",
        "--batch-size",
        "32",
        "--checkpoint-every",
        "32",
        "--teams",
        "all=speaker_0,listener_0",
        "--out",
        out,
    ]
    assert main(argv) == 0
    cap = capsys.readouterr()
    assert "episode 64/64: return" in cap.err  # plain progress lines: stderr is no tty here
    assert "checkpoint after 32 of 64 episodes" in cap.err
    assert "team all:" in cap.out
    config = json.loads((tmp_path / "run/config.json").read_text())
    assert config["learner"]["batch_size"] == 32 and config["checkpoint_every"] == 32
    assert main(argv) == 2  # finished: refused
    assert "finished run" in capsys.readouterr().err
    assert main(["eval", out, "--episodes", "20"]) == 0
    assert "return/listener_0" in capsys.readouterr().out
    assert main(["play", out]) == 2
    assert "use `effcomm eval`" in capsys.readouterr().err
    png = tmp_path / "c.png"
    assert main(["plot", out, "--out", str(png), "--window", "8"]) == 0
    assert png.exists() and png.with_suffix(".csv").exists()
    assert main(["plot", out, "--metric", "nope"]) == 2
    assert "not a column" in capsys.readouterr().err


def _status(argv: list[str]) -> int:
    """``effcomm ARGV``'s exit status (argparse's own errors exit through SystemExit)."""
    try:
        return main(argv)
    except SystemExit as e:
        return int(e.code)


@pytest.mark.parametrize(
    "flag, value, match",
    [
        ("--num-envs", "0", "--num-envs must be an integer >= 1"),
        ("--updates-per-step", "-1", "--updates-per-step must be"),
        ("--eps-0", "1.5", "eps_0|--eps-0"),
        ("--eps-decay-episodes", "0", "decay"),
        ("--checkpoint-every", "-2", "--checkpoint-every must be"),
        ("--lr", "0", "--lr must be a finite number > 0"),
        ("--lr", "inf", "--lr must be a finite number > 0"),
        ("--hidden", "0,4", "--hidden must be a non-empty tuple of ints >= 1"),
        ("--tau", "2", "--tau must be in"),
        ("--batch-size", "0", "--batch-size must be >= 1"),
        ("--replay-capacity", "0", "--replay-capacity must be >= 1"),
        ("--noise-std", "-1", "--noise-std must be a finite number >= 0"),
        ("--hidden", "64,x", "--hidden"),
        ("--teams", "red", "--teams must be"),
        ("--teams", "red=nobody", "--teams"),
    ],
)
def test_cli_flags_are_validated_with_exit_2(flag, value, match, tmp_path, capsys):
    argv = [
        "train",
        *ENV,
        "--channel",
        "none",
        "--episodes",
        "4",
        "--eval-episodes",
        "2",
        "--out",
        str(tmp_path / "r"),
        flag,
        value,
    ]
    assert _status(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert re.search(match, err), err
    assert not (tmp_path / "r" / "result.json").exists()


def test_every_config_field_has_a_flag():
    import dataclasses

    names = {f.name for _, _, f in config_flags()}
    fields = {f.name for f in dataclasses.fields(TrainConfig)} - {"learner"}
    assert names == fields | {f.name for f in dataclasses.fields(LearnerConfig)}
    assert len(names) == 16


def test_cli_help_lists_generated_flags():
    proc = subprocess.run(
        [sys.executable, "-m", "effcomm.cli", "train", "--help"],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT / "src")},
    )
    assert proc.returncode == 0
    assert "--eps-decay-episodes" in proc.stdout and "minibatch size" in proc.stdout


def test_ctrl_c_keeps_the_checkpoint_and_says_how_to_resume(tmp_path, capsys, monkeypatch):
    import effcomm.comm.train as train_module

    def interrupted(*args, out, **kwargs):
        (Path(out) / "train_state.pt").parent.mkdir(parents=True, exist_ok=True)
        (Path(out) / "train_state.pt").write_bytes(b"")  # as a checkpoint would be there
        raise KeyboardInterrupt

    monkeypatch.setattr(train_module, "train_independent", interrupted)
    out = tmp_path / "run"
    assert main(["train", *ENV, "--channel", "none", "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert "the last checkpoint is kept in" in err and "run the same command again" in err


class _Tty:
    """A stream that says it is a terminal."""

    def __init__(self):
        self.text = ""

    def isatty(self):
        return True

    def write(self, s):
        self.text += s

    def flush(self):
        pass


def test_progress_bar_on_a_terminal_and_lines_otherwise():
    from effcomm.comm.cli import _ProgressPrinter
    from effcomm.comm.train import Progress

    tty = _Tty()
    bar = _ProgressPrinter(tty)
    for k in (10, 20):
        bar(Progress(k, 20, 1.5, 0.3))
    bar.close()
    assert "ret=1.5" in tty.text and "20/20" in tty.text

    class Plain(_Tty):
        def isatty(self):
            return False

    plain = Plain()
    lines = _ProgressPrinter(plain)
    for k in range(1, 101):
        lines(Progress(k, 100, 2.0, 0.1))
    # one plain line at every tenth of the episodes, nothing else
    assert plain.text.count("\n") == 10 and "episode 100/100: return 2" in plain.text


def test_an_env_factory_that_returns_no_parallel_env_is_a_usage_error(tmp_path, capsys):
    """``--env MODULE:FACTORY`` may call any callable: its result is checked before use."""
    from effcomm.cli import main

    argv = ["train", "--env", "collections:OrderedDict", "--channel", "none", "--M", "2",
            "--topology", "a>b", "--episodes", "4", "--out", str(tmp_path / "run")]  # fmt: skip
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["effcomm: error: --env collections:OrderedDict returned a OrderedDict, not a "
                   "PettingZoo ParallelEnv"]  # fmt: skip
