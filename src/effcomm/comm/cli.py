"""``effcomm train``, ``effcomm eval`` (of train runs) and ``effcomm plot``.

``effcomm train --env MODULE:FACTORY --channel bsc:0.1|awgn:5|none --algo dqn|ddpg --episodes N
--out DIR``: every field of :class:`~effcomm.comm.train.TrainConfig` and
:class:`~effcomm.comm.learner.LearnerConfig` is a flag (generated from the dataclasses, help from
their field comments). ``--algo ippo|mappo --frames N`` trains TorchRL's PPO instead
(:func:`~effcomm.comm.torchrl_ppo.train_ppo`, the ``torchrl`` extra), its
:class:`~effcomm.comm.torchrl_ppo.PPOConfig` fields flags too: those it shares with the
dataclasses above (``--lr``, ``--gamma``, ``--hidden``, ``--eval-episodes``, ``--seed``) mean
the same and have the same defaults; a flag of the other family given with a value other than
its default is refused. The lead CLI adds the subcommands with :func:`add_train_parser` and
:func:`add_plot_parser` and runs them with :func:`run_train`, :func:`run_eval` and
:func:`run_plot`; bad input raises ``ValueError`` naming the option (the CLI's exit status 2).
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import inspect
import json
import os
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, TextIO

from effcomm.channels import Channel, ChannelSpec
from effcomm.channels.spec import PARSE_HELP
from effcomm.checks import check_seed
from effcomm.errors import interrupted_status

__all__ = [
    "CLI_DEFAULTS",
    "INDEPENDENT_ALGOS",
    "PPO_ALGOS",
    "add_plot_parser",
    "add_train_parser",
    "config_flags",
    "load_factory",
    "parse_channel",
    "parse_teams",
    "parse_topology",
    "ppo_flags",
    "run_eval",
    "run_plot",
    "run_train",
]

CHANNEL_HELP = "none (no communication), " + PARSE_HELP


def parse_channel(spec: str) -> Channel | None:
    """``"bsc:0.1"`` -> ``BSC(0.1)`` etc. (:meth:`ChannelSpec.parse`); ``"none"`` -> ``None``."""
    if str(spec).strip().lower() == "none":
        return None
    try:
        return ChannelSpec.parse(spec).build()
    except ValueError as e:
        raise ValueError(f"--channel {spec!r}: {e}") from None


def parse_topology(spec: str) -> str | list[tuple[str, str]]:
    """``"broadcast"`` or ``"speaker_0>listener_0,speaker_1>listener_0"`` (sender>receiver)."""
    spec = str(spec).strip()
    if spec == "broadcast":
        return spec
    links = []
    for item in spec.split(","):
        pair = item.strip().split(">")
        if len(pair) != 2 or not all(p.strip() for p in pair):
            raise ValueError(
                f"--topology must be 'broadcast' or SENDER>RECEIVER pairs joined by commas, "
                f"got {spec!r}"
            )
        links.append((pair[0].strip(), pair[1].strip()))
    return links


def load_factory(spec: str) -> Callable[..., Any]:
    """``"package.module:function"`` -> the function (an env factory)."""
    module_name, sep, attr = str(spec).partition(":")
    if not sep or not module_name or not attr:
        raise ValueError(f"--env must be MODULE:FACTORY, e.g. mpe2.simple_speaker_listener_v4:"
                         f"parallel_env, got {spec!r}")  # fmt: skip
    try:
        module = importlib.import_module(module_name)
    except ImportError as e:
        raise ValueError(f"--env: cannot import {module_name!r} ({e})") from None
    factory = getattr(module, attr, None)
    if not callable(factory):
        raise ValueError(f"--env: {module_name!r} has no callable {attr!r}")
    return factory


def _check_out(out: str) -> None:
    """``ValueError`` unless ``--out`` can become a run folder (before any training)."""
    if not str(out).strip():
        raise ValueError("--out must name a folder, got ''")
    p = Path(out).absolute()
    while not p.exists():  # the folder and its missing parents are created after training
        p = p.parent
    if not p.is_dir():
        raise ValueError(f"--out {out!r} is not a writable directory ({p} is a file)")
    if not os.access(p, os.W_OK | os.X_OK):
        raise ValueError(f"--out {out!r} is not a writable directory ({p} is read-only)")


def parse_teams(spec: str | None) -> dict[str, list[str]] | None:
    """``"good=alice_0,bob_0;bad=eve_0"`` -> ``{"good": ["alice_0", "bob_0"], "bad": [...]}``."""
    if spec is None:
        return None
    teams: dict[str, list[str]] = {}
    for item in str(spec).split(";"):
        name, sep, members = item.partition("=")
        agents = [m.strip() for m in members.split(",") if m.strip()]
        if not sep or not name.strip() or not agents or name.strip() in teams:
            raise ValueError(
                f"--teams must be NAME=AGENT,AGENT;NAME=AGENT,... with distinct names, got {spec!r}"
            )
        teams[name.strip()] = agents
    return teams


# ---- flags generated from the config dataclasses ------------------------------------------
#: defaults of the command line that differ from the dataclasses' (checkpoints are on).
CLI_DEFAULTS: dict[str, Any] = {"checkpoint_every": 500}


def _field_docs(cls: type) -> dict[str, str]:
    """``{field: its "#:" comment}`` from the dataclass's source."""
    docs: dict[str, str] = {}
    pending: list[str] = []
    for line in inspect.getsource(cls).splitlines():
        line = line.strip()
        if line.startswith("#:"):
            pending.append(line[2:].strip())
            continue
        m = re.match(r"(\w+)\s*:", line)
        if m and pending:
            docs[m.group(1)] = " ".join(pending).replace("``", "")
        pending = []
    return docs


def _int_tuple(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected integers joined by commas, got {text!r}"
        ) from None


def config_flags() -> list[tuple[str, str, dataclasses.Field]]:
    """``(flag, owner, field)`` for every field of TrainConfig (owner ``"train"``) and of
    LearnerConfig (owner ``"learner"``), ``learner`` itself left out."""
    from effcomm.comm.learner import LearnerConfig
    from effcomm.comm.train import TrainConfig

    out = []
    for owner, cls in (("train", TrainConfig), ("learner", LearnerConfig)):
        for f in dataclasses.fields(cls):
            if f.name != "learner":
                out.append(("--" + f.name.replace("_", "-"), owner, f))
    return out


#: the algorithms of ``--algo``: independent learners, then TorchRL's PPO.
INDEPENDENT_ALGOS, PPO_ALGOS = ("dqn", "ddpg"), ("ippo", "mappo")


def ppo_flags() -> list[tuple[str, dataclasses.Field, bool]]:
    """``(flag, field, shared)`` for every field of
    :class:`~effcomm.comm.torchrl_ppo.PPOConfig`; ``shared``: the flag is also one of
    :func:`config_flags` (same meaning, same default)."""
    from effcomm.comm.torchrl_ppo import PPOConfig

    shared = {flag for flag, _, _ in config_flags()}
    out = []
    for f in dataclasses.fields(PPOConfig):
        flag = "--" + f.name.replace("_", "-")
        out.append((flag, f, flag in shared))
    return out


def _add_flag(group: Any, flag: str, name: str, default: Any, doc: str) -> None:
    if isinstance(default, tuple):
        kind: Callable[[str], Any] = _int_tuple
        shown = ",".join(map(str, default))
    else:
        kind, shown = type(default), str(default)
    group.add_argument(flag, dest=name, type=kind, default=default, help=f"{doc} (default {shown})")


def _add_config_flags(p: argparse.ArgumentParser) -> None:
    from effcomm.comm.learner import LearnerConfig
    from effcomm.comm.torchrl_ppo import PPOConfig
    from effcomm.comm.train import TrainConfig

    docs = {**_field_docs(TrainConfig), **_field_docs(LearnerConfig)}
    defaults = {**dataclasses.asdict(TrainConfig()), **dataclasses.asdict(LearnerConfig())}
    group = p.add_argument_group(
        "training settings of dqn and ddpg (TrainConfig and LearnerConfig fields; --lr, "
        "--gamma, --hidden, --eval-episodes and --seed also of ippo and mappo)"
    )
    for flag, _owner, f in config_flags():
        default = CLI_DEFAULTS.get(f.name, defaults[f.name])
        _add_flag(group, flag, f.name, default, docs.get(f.name, f.name))
    ppo_docs, ppo_defaults = _field_docs(PPOConfig), dataclasses.asdict(PPOConfig())
    group = p.add_argument_group("training settings of ippo and mappo only (PPOConfig fields)")
    for flag, f, shared in ppo_flags():
        if not shared:
            _add_flag(group, flag, f.name, ppo_defaults[f.name], ppo_docs.get(f.name, f.name))


def _configs(args: argparse.Namespace) -> Any:
    """The TrainConfig of ``args``; a field's ValueError is re-raised naming its flag."""
    from effcomm.comm.learner import LearnerConfig
    from effcomm.comm.train import TrainConfig

    values: dict[str, dict[str, Any]] = {"train": {}, "learner": {}}
    flags = {}
    for flag, owner, f in config_flags():
        values[owner][f.name] = getattr(args, f.name)
        flags[f.name] = flag
    try:
        learner = LearnerConfig(**values["learner"])
        return TrainConfig(**values["train"], learner=learner)
    except ValueError as e:
        msg = str(e)
        name = re.match(r"\w+", msg)
        if name and name.group(0) in flags:
            raise ValueError(flags[name.group(0)] + msg[len(name.group(0)) :]) from None
        raise ValueError(f"bad training settings: {msg}") from None


def add_train_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``train`` subcommand to ``subparsers``; returns its parser."""
    p = subparsers.add_parser(
        "train",
        help="train independent learners on a PettingZoo env with noisy communication",
        description="Wrap MODULE:FACTORY's env with a noisy channel between its agents and train "
        "one learner per agent (an action head and a message head). The run folder --out gets "
        "config.json, metrics.csv (rewritten at each checkpoint), train_state.pt (the last "
        "checkpoint, while training), then checkpoint.pt and result.json. Run the same command "
        "again to resume an interrupted run.",
    )
    p.add_argument(
        "--env",
        required=True,
        help="MODULE:FACTORY returning a ParallelEnv, e.g. "
        "effcomm.envs.speaker_listener_v0:parallel_env",
    )
    p.add_argument("--env-kwargs", default="{}", help="JSON keyword arguments of FACTORY")
    p.add_argument("--channel", required=True, help=CHANNEL_HELP)
    p.add_argument(
        "--algo",
        default="dqn",
        help="dqn (binary messages) or ddpg (real): independent learners; ippo or mappo: "
        "TorchRL's PPO with per-agent or centralised critics, binary messages (needs the "
        "torchrl extra)",
    )
    p.add_argument("--M", type=int, default=2, help="channel uses per message (default 2)")
    p.add_argument(
        "--topology", default="broadcast", help="broadcast (default) or SENDER>RECEIVER,... links"
    )
    p.add_argument(
        "--mask",
        action="store_true",
        help="add 'heard' flags to observations (tell a gone sender from an erasure)",
    )
    p.add_argument(
        "--teams",
        default=None,
        help="NAME=AGENT,AGENT;NAME=... : report and log each team's return (the "
        "mean of its members'); every agent's own return is always logged",
    )
    p.add_argument("--out", default="results/train", help="run folder (default results/train)")
    p.add_argument(
        "--force", action="store_true", help="overwrite a finished run in --out (default: refuse)"
    )
    p.add_argument("--no-progress", action="store_true", help="print no progress lines")
    _add_config_flags(p)
    return p


class _ProgressPrinter:
    """Progress of ``effcomm train``: a tqdm bar with the recent return on a terminal, else a
    plain line at every tenth of the episodes."""

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        self.bar: Any = None
        self.next_line = 0

    def __call__(self, p: Any) -> None:
        if self.stream.isatty():
            if self.bar is None:
                from tqdm import tqdm

                self.bar = tqdm(
                    total=p.total, initial=p.resumed_from, unit="ep", file=self.stream, desc="train"
                )
            self.bar.update(p.episodes - self.bar.n)
            self.bar.set_postfix(ret=f"{p.recent_return:.3g}", eps=f"{p.epsilon:.2f}")
            return
        step = max(1, p.total // 10)
        if self.next_line == 0:
            self.next_line = (p.resumed_from // step + 1) * step
        if p.episodes >= self.next_line or p.episodes == p.total:
            print(
                f"episode {p.episodes}/{p.total}: return {p.recent_return:.4g} (mean of the last "
                f"{min(100, p.episodes)}), epsilon {p.epsilon:.3f}",
                file=self.stream,
                flush=True,
            )
            while self.next_line <= p.episodes:
                self.next_line += step

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def run_train(args: argparse.Namespace) -> int:
    """Run ``effcomm train`` from parsed ``args``; prints the result, returns the exit status
    (0, or 130 after Ctrl-C with the last checkpoint kept).

    Raises:
        ValueError: naming the bad option, before any training.
    """
    from effcomm.comm.specs import ENV_SPEC_ATTR
    from effcomm.comm.train import train_independent
    from effcomm.runs import is_finished

    factory = load_factory(args.env)
    try:
        env_kwargs = json.loads(args.env_kwargs)
    except json.JSONDecodeError as e:
        raise ValueError(f"--env-kwargs must be a JSON object ({e})") from None
    if not isinstance(env_kwargs, dict):
        raise ValueError(f"--env-kwargs must be a JSON object, got {args.env_kwargs!r}")
    channel = parse_channel(args.channel)
    if args.algo not in INDEPENDENT_ALGOS + PPO_ALGOS:
        raise ValueError(f"--algo must be dqn, ddpg, ippo or mappo, got {args.algo!r}")
    if args.M < 1:
        raise ValueError(f"--M must be >= 1, got {args.M}")
    check_seed("--seed", args.seed)
    _check_family(args)
    if args.algo in PPO_ALGOS:
        return _run_train_ppo(args, factory, env_kwargs, channel)
    config = _configs(args)
    topology = parse_topology(args.topology)
    teams = parse_teams(args.teams)
    _check_out(args.out)
    if is_finished(args.out) and not args.force:
        raise ValueError(
            f"--out {args.out!r} holds a finished run; choose another folder, or pass --force "
            "to overwrite it"
        )

    def env_factory() -> Any:
        from pettingzoo.utils.env import ParallelEnv

        try:
            env = factory(**env_kwargs)
        except TypeError as e:
            raise ValueError(f"--env-kwargs do not fit {args.env}: {e}") from None
        if not isinstance(env, ParallelEnv):  # checked before anything uses it
            raise ValueError(
                f"--env {args.env} returned a {type(env).__name__}, not a PettingZoo ParallelEnv"
            )
        return env

    env_factory.__qualname__ = f"{args.env}(**{env_kwargs})"
    setattr(env_factory, ENV_SPEC_ATTR, (args.env, env_kwargs))
    printer = None if args.no_progress else _ProgressPrinter(sys.stderr)
    try:
        result = train_independent(
            env_factory,
            channel,
            args.algo,
            M=args.M,
            topology=topology,
            config=config,
            out=args.out,
            teams=teams,
            mask=args.mask,
            overwrite=args.force,
            progress=printer,
            on_note=_note,
        )
    except ValueError as e:
        if "teams" in str(e).split(" ")[0:2] or str(e).startswith("team "):
            raise ValueError(f"--teams: {e}") from None
        raise
    except KeyboardInterrupt as e:
        return _interrupted(args.out, e)
    finally:
        if printer is not None:
            printer.close()
    est = result.eval_return
    print(
        f"greedy return {est.value:.4g} +- {est.ci95:.2g} over {est.n} episodes "
        f"({args.channel}, {args.algo}, {config.episodes} training episodes, "
        f"{result.wall_s:.1f} s)"
    )
    for kind, table in (("agent", result.eval_agent_returns), ("team", result.eval_team_returns)):
        for name, e in table.items():
            print(f"  {kind} {name}: {e.value:.4g} +- {e.ci95:.2g}")
    print(f"run folder: {args.out}")
    return 0


def _check_family(args: argparse.Namespace) -> None:
    """``ValueError`` for a flag of the other family of ``--algo`` given with a value other
    than its default (it would be ignored)."""
    from effcomm.comm.learner import LearnerConfig
    from effcomm.comm.torchrl_ppo import PPOConfig
    from effcomm.comm.train import TrainConfig

    ppo = args.algo in PPO_ALGOS
    if ppo:
        defaults = {**dataclasses.asdict(TrainConfig()), **dataclasses.asdict(LearnerConfig())}
        shared = {f.name for _, f, is_shared in ppo_flags() if is_shared}
        others = [(flag, f.name) for flag, _, f in config_flags() if f.name not in shared]
        others += [("--teams", "teams")]
        defaults = {**defaults, **CLI_DEFAULTS, "teams": None}
    else:
        defaults = dataclasses.asdict(PPOConfig())
        others = [(flag, f.name) for flag, f, is_shared in ppo_flags() if not is_shared]
    for flag, name in others:
        if getattr(args, name) != defaults[name]:
            if ppo:
                raise ValueError(
                    f"{flag} applies to --algo dqn and ddpg, not {args.algo} (its budget is "
                    "--frames; `effcomm train --help` lists its settings)"
                )
            raise ValueError(f"{flag} applies to --algo ippo and mappo, not {args.algo}")


def _ppo_config(args: argparse.Namespace) -> Any:
    """The PPOConfig of ``args``; a field's ValueError is re-raised naming its flag."""
    from effcomm.comm.torchrl_ppo import PPOConfig

    flags = {f.name: flag for flag, f, _ in ppo_flags()}
    try:
        return PPOConfig(**{name: getattr(args, name) for name in flags})
    except ValueError as e:
        msg = str(e)
        name = re.match(r"\w+", msg)
        if name and name.group(0) in flags:
            raise ValueError(flags[name.group(0)] + msg[len(name.group(0)) :]) from None
        raise ValueError(f"bad training settings: {msg}") from None


def _note(line: str) -> None:
    print(f"note: {line}", file=sys.stderr, flush=True)


def _interrupted(out: str, e: KeyboardInterrupt) -> int:
    """Say what an interrupted ``effcomm train`` kept; its exit status (130 or 143)."""
    from effcomm.comm.train import STATE_FILE

    state = Path(out) / STATE_FILE
    kept = (
        f"the last checkpoint is kept in {state}"
        if state.exists()
        else "no checkpoint was reached yet"
    )
    print(f"effcomm: interrupted; {kept}: run the same command again to resume", file=sys.stderr)
    return interrupted_status(e)


def _run_train_ppo(
    args: argparse.Namespace,
    factory: Callable[..., Any],
    env_kwargs: dict[str, Any],
    channel: Channel | None,
) -> int:
    """``effcomm train --algo ippo|mappo``: :func:`~effcomm.comm.torchrl_ppo.train_ppo`."""
    from effcomm.comm.specs import ENV_SPEC_ATTR
    from effcomm.comm.torchrl_ppo import require_torchrl, train_ppo
    from effcomm.runs import is_finished

    if channel is None:
        raise ValueError(
            f"--channel none: --algo {args.algo} trains agents that talk; train the no-channel "
            "reference with --algo dqn"
        )
    config = _ppo_config(args)
    topology = parse_topology(args.topology)
    _check_out(args.out)
    if is_finished(args.out) and not args.force:
        raise ValueError(
            f"--out {args.out!r} holds a finished run; choose another folder, or pass --force "
            "to overwrite it"
        )
    try:
        require_torchrl()
    except ImportError as e:
        raise ValueError(f"--algo {args.algo}: {e}") from None

    def env_factory() -> Any:
        from pettingzoo.utils.env import ParallelEnv

        try:
            env = factory(**env_kwargs)
        except TypeError as e:
            raise ValueError(f"--env-kwargs do not fit {args.env}: {e}") from None
        if not isinstance(env, ParallelEnv):
            raise ValueError(
                f"--env {args.env} returned a {type(env).__name__}, not a PettingZoo ParallelEnv"
            )
        return env

    env_factory.__qualname__ = f"{args.env}(**{env_kwargs})"
    setattr(env_factory, ENV_SPEC_ATTR, (args.env, env_kwargs))
    step = max(1, config.batches // 10)

    def progress(p: Any) -> None:
        k = p.frames // config.frames_per_batch
        if not args.no_progress and (k % step == 0 or p.frames == p.total):
            print(
                f"frames {p.frames}/{p.total}: return {p.recent_return:.4g} (mean of the last "
                f"{min(100, p.episodes)} episodes)",
                file=sys.stderr,
                flush=True,
            )

    try:
        result = train_ppo(
            env_factory,
            channel,
            args.algo,
            M=args.M,
            topology=topology,
            config=config,
            out=args.out,
            mask=args.mask,
            overwrite=args.force,
            progress=progress,
            on_note=_note,
        )
    except KeyboardInterrupt as e:
        return _interrupted(args.out, e)
    est = result.eval_return
    print(
        f"greedy return {est.value:.4g} +- {est.ci95:.2g} over {est.n} episodes "
        f"({args.channel}, {args.algo}, {result.frames} frames, {result.wall_s:.1f} s)"
    )
    for name, e in result.eval_agent_returns.items():
        print(f"  agent {name}: {e.value:.4g} +- {e.ci95:.2g}")
    print(f"run folder: {args.out}")
    return 0


def run_eval(args: argparse.Namespace) -> int:
    """``effcomm eval RUN`` for a run of ``effcomm train``: greedy returns of fresh episodes
    (``args.episodes``, ``args.seed``, validated by the caller)."""
    from effcomm.comm.run import load_run

    run = load_run(args.run_dir)
    _print_returns(args.run_dir, run.evaluate(args.episodes, args.seed))
    return 0


def run_ppo_eval(args: argparse.Namespace) -> int:
    """``effcomm eval RUN`` for a run of ``effcomm train --algo ippo|mappo``: greedy returns of
    fresh episodes (``args.episodes``, ``args.seed``, validated by the caller)."""
    from effcomm.comm.torchrl_ppo import evaluate_ppo_run
    from effcomm.runs import RunError

    try:
        stats = evaluate_ppo_run(args.run_dir, args.episodes, args.seed)
    except ImportError as e:
        raise RunError(f"{args.run_dir}: {e}") from None
    _print_returns(args.run_dir, stats)
    return 0


def _print_returns(run_dir: str, stats: dict) -> None:
    m = stats.pop("return")
    print(f"{run_dir}: return {m.value:.4g} +- {m.ci95:.2g} (95% CI) over {m.n} episodes")
    for name, e in stats.items():
        print(f"  {name}: {e.value:.4g} +- {e.ci95:.2g}")


def add_plot_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``plot`` subcommand to ``subparsers``; returns its parser."""
    p = subparsers.add_parser(
        "plot",
        help="learning curves of `effcomm train` runs, 95%% intervals across seeds",
        description="Draw the learning curves of RUN folders (metrics.csv): runs whose settings "
        "differ only in --seed are one curve, with the 95%% t-interval across them.",
    )
    p.add_argument("runs", nargs="+", metavar="RUN", help="run folders of `effcomm train`")
    p.add_argument(
        "--out",
        default="learning_curves.png",
        help="the PNG (default learning_curves.png); its data goes beside it as .csv",
    )
    p.add_argument(
        "--metric",
        default="return",
        help="a metrics.csv column: return (default), return/AGENT, team/TEAM",
    )
    p.add_argument(
        "--window",
        type=int,
        default=None,
        help="episodes per averaging window (default: the shortest run / 50)",
    )
    return p


def run_plot(args: argparse.Namespace) -> int:
    """Run ``effcomm plot``; prints the paths written."""
    from effcomm.comm.plot import plot_runs

    if args.window is not None and args.window < 1:
        raise ValueError(f"--window must be an integer >= 1, got {args.window}")
    _check_out(str(Path(args.out).parent) if str(Path(args.out).parent) else ".")
    png, data = plot_runs(args.runs, args.out, args.metric, args.window)
    print(f"PNG: {png}")
    print(f"CSV: {data}")
    return 0
