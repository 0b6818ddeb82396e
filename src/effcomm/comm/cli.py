"""``effcomm train``: independent learners on any PettingZoo env with noisy communication.

``effcomm train --env MODULE:FACTORY --channel bsc:0.1|awgn:5|none --algo dqn|ddpg --episodes N
--out DIR``. The lead CLI adds the subcommand with :func:`add_train_parser` and runs it with
:func:`run_train`; bad input raises ``ValueError`` naming the option.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from effcomm.channels import Channel, ChannelSpec
from effcomm.channels.spec import PARSE_HELP
from effcomm.checks import check_positive, check_seed

__all__ = [
    "add_train_parser",
    "load_factory",
    "parse_channel",
    "parse_topology",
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


def add_train_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add the ``train`` subcommand to ``subparsers``; returns its parser."""
    p = subparsers.add_parser(
        "train",
        help="train independent learners on a PettingZoo env with noisy communication",
        description="Wrap MODULE:FACTORY's env with a noisy channel between its agents and train "
        "one learner per agent (an action head and a message head).",
    )
    p.add_argument("--env", required=True,
                   help="MODULE:FACTORY returning a ParallelEnv, e.g. "
                   "effcomm.envs.speaker_listener_v0:parallel_env")  # fmt: skip
    p.add_argument("--env-kwargs", default="{}", help="JSON keyword arguments of FACTORY")
    p.add_argument("--channel", required=True, help=CHANNEL_HELP)
    p.add_argument("--algo", default="dqn", help="dqn (binary messages) or ddpg (real)")
    p.add_argument("--M", type=int, default=2, help="channel uses per message (default 2)")
    p.add_argument("--topology", default="broadcast",
                   help="broadcast (default) or SENDER>RECEIVER,... links")  # fmt: skip
    p.add_argument("--episodes", type=int, default=2000, help="training episodes (default 2000)")
    p.add_argument("--num-envs", type=int, default=16, help="parallel env copies (default 16)")
    p.add_argument("--eval-episodes", type=int, default=500,
                   help="greedy evaluation episodes (default 500)")  # fmt: skip
    p.add_argument("--gamma", type=float, default=0.9, help="discount factor (default 0.9)")
    p.add_argument("--lr", type=float, default=1e-3, help="Adam learning rate (default 1e-3)")
    p.add_argument("--seed", type=int, default=0, help="seed (default 0)")
    p.add_argument("--out", default="results/train", help="run folder (default results/train)")
    return p


def run_train(args: argparse.Namespace) -> int:
    """Run ``effcomm train`` from parsed ``args``; prints the result, returns the exit status 0.

    Raises:
        ValueError: naming the bad option.
    """
    from effcomm.comm.learner import LearnerConfig
    from effcomm.comm.train import TrainConfig, train_independent

    factory = load_factory(args.env)
    try:
        env_kwargs = json.loads(args.env_kwargs)
    except json.JSONDecodeError as e:
        raise ValueError(f"--env-kwargs must be a JSON object ({e})") from None
    if not isinstance(env_kwargs, dict):
        raise ValueError(f"--env-kwargs must be a JSON object, got {args.env_kwargs!r}")
    channel = parse_channel(args.channel)
    if args.algo not in ("dqn", "ddpg"):
        raise ValueError(f"--algo must be dqn or ddpg, got {args.algo!r}")
    for name in ("episodes", "num_envs", "eval_episodes", "M"):
        if getattr(args, name) < 1:
            raise ValueError(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    check_seed("--seed", args.seed)
    if not (0.0 <= args.gamma <= 1.0) or not math.isfinite(args.gamma):
        raise ValueError(f"--gamma must be in [0, 1], got {args.gamma}")
    check_positive("--lr", args.lr)
    topology = parse_topology(args.topology)
    _check_out(args.out)

    def env_factory() -> Any:
        try:
            return factory(**env_kwargs)
        except TypeError as e:
            raise ValueError(f"--env-kwargs do not fit {args.env}: {e}") from None

    env_factory.__qualname__ = f"{args.env}(**{env_kwargs})"
    config = TrainConfig(
        episodes=args.episodes,
        num_envs=args.num_envs,
        eval_episodes=args.eval_episodes,
        seed=args.seed,
        learner=LearnerConfig(gamma=args.gamma, lr=args.lr),
    )
    result = train_independent(
        env_factory, channel, args.algo, M=args.M, topology=topology, config=config, out=args.out
    )
    est = result.eval_return
    print(
        f"greedy return {est.value:.4g} +- {est.ci95:.2g} over {est.n} episodes "
        f"({args.channel}, {args.algo}, {args.episodes} training episodes, {result.wall_s:.1f} s)"
    )
    print(f"run folder: {args.out}")
    return 0
