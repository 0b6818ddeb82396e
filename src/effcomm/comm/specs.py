"""Envs and channels by value, so that a run folder can rebuild what it was trained on.

- An env factory is saved as ``"MODULE:QUALNAME"`` plus keyword arguments, when it is an
  importable function or class, or a ``functools.partial`` of one with keyword arguments only
  (or carries :data:`ENV_SPEC_ATTR`, as ``effcomm train``'s factories do).
- A channel is saved as the text of :meth:`effcomm.channels.ChannelSpec.parse` (``"bsc:0.1"``)
  when it is one that text describes (no ``seed=`` of its own, no custom gains).
"""

from __future__ import annotations

import functools
import importlib
import math
from collections.abc import Callable, Sequence
from typing import Any

from effcomm.channels import AWGN, BSC, BurstNoise, Erasure, MultipleAccessAWGN, Noiseless
from effcomm.channels.base import Channel
from effcomm.channels.spec import ChannelSpec

__all__ = [
    "ENV_SPEC_ATTR",
    "build_channel",
    "channel_spec",
    "env_spec",
    "load_factory_spec",
    "resolve_channel",
    "run_config_head",
]

#: an attribute a factory may carry: ``("MODULE:QUALNAME", kwargs)``.
ENV_SPEC_ATTR = "effcomm_env_spec"


def _importable(obj: Any) -> str | None:
    """``"module:qualname"`` when importing that gives back ``obj``, else None."""
    module, qualname = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
    if not module or not qualname or "<" in qualname:
        return None
    try:
        found: Any = importlib.import_module(module)
        for part in qualname.split("."):
            found = getattr(found, part)
    except (ImportError, AttributeError):
        return None
    return f"{module}:{qualname}" if found is obj else None


def env_spec(factory: Callable[..., Any]) -> tuple[str, dict[str, Any]] | None:
    """``("MODULE:QUALNAME", kwargs)`` of an env factory, or None when it cannot be rebuilt."""
    given = getattr(factory, ENV_SPEC_ATTR, None)
    if given is not None:
        return str(given[0]), dict(given[1])
    if isinstance(factory, functools.partial):
        if factory.args:
            return None
        inner = env_spec(factory.func)
        return None if inner is None else (inner[0], {**inner[1], **factory.keywords})
    name = _importable(factory)
    return None if name is None else (name, {})


def load_factory_spec(spec: str, kwargs: dict[str, Any]) -> Callable[[], Any]:
    """The factory of :func:`env_spec`'s ``(spec, kwargs)``; ValueError when it is gone."""
    module, _, qualname = spec.partition(":")
    try:
        found: Any = importlib.import_module(module)
        for part in qualname.split("."):
            found = getattr(found, part)
    except (ImportError, AttributeError) as e:
        raise ValueError(f"cannot import the env factory {spec!r} ({e})") from None
    return functools.partial(found, **kwargs)


def channel_spec(channel: Channel | None) -> str | None:
    """The ``ChannelSpec.parse`` text that rebuilds ``channel`` ("none" for None), or None."""
    if channel is None:
        return "none"
    if channel.seed is not None:
        return None
    t = type(channel)
    text = None
    if t is Noiseless:
        text = "noiseless"
    elif t is BSC:
        text = f"bsc:{channel.p_e!r}"
    elif t is AWGN:
        text = f"awgn:{channel.snr_db!r}"
    elif t is BurstNoise:  # the paper's chain, or Gilbert-Elliott (the repr check keeps exact ones)
        paper = channel.p_lh == channel.p_hh == channel.p_b
        memory = "" if paper else f"{channel.p_hh!r}:"
        text = f"{'bn' if paper else 'ge'}:{channel.low_snr_db!r}:{channel.p_b!r}:{memory}"
        scale = "" if channel.time_scale == "use" else f":{channel.time_scale}"
        text += f"{channel.sigma_b!r}{scale}"
    elif t is Erasure and not channel.per_symbol:
        inner = channel.inner
        if inner is None:
            text = f"erasure:{channel.p!r}"
        elif type(inner) is AWGN and inner.seed is None and math.isfinite(inner.snr_db):
            text = f"erasure:{channel.p!r}:{inner.snr_db!r}"
    elif t is MultipleAccessAWGN and getattr(channel, "adjacency", None) is None:
        text = f"mac:{channel.snr_db!r}"
    if text is None or repr(ChannelSpec.parse(text).build()) != repr(channel):
        return None
    return text


def build_channel(text: str) -> Channel | None:
    """Inverse of :func:`channel_spec`: ``"none"`` -> None, else ``ChannelSpec.parse(text)``."""
    if text.strip().lower() == "none":
        return None
    return ChannelSpec.parse(text).build()


def resolve_channel(channel: Channel | str | None, allow_none: bool) -> Channel | None:
    """A trainer's ``channel`` argument: a :class:`Channel`, or its text (:func:`build_channel`);
    None (no communication) only with ``allow_none``. ``ValueError`` naming ``channel``."""
    if isinstance(channel, str):
        try:
            channel = build_channel(channel)
        except ValueError as e:
            raise ValueError(f"channel {channel!r}: {e}") from None
    if channel is None and allow_none:
        return None
    if not isinstance(channel, Channel):
        allowed = (
            "an effcomm Channel, its text or None"
            if allow_none
            else "an effcomm Channel or its text"
        )
        raise ValueError(f"channel must be {allowed}, got {channel!r}")
    return channel


def run_config_head(
    trainer: str,
    env_factory: Callable[..., Any],
    channel: Channel | None,
    algo: str,
    M: int,
    topology: str | Sequence[tuple[str, str]],
    mask: bool,
) -> dict[str, Any]:
    """What every ``effcomm train`` run folder's ``config.json`` starts with: the trainer, the
    env factory and channel by value (:func:`env_spec`, :func:`channel_spec`; None where they
    cannot be rebuilt), the algorithm, ``M``, the topology and the mask flag."""
    spec = env_spec(env_factory)
    return {
        "trainer": trainer,
        "env": spec[0] if spec else getattr(env_factory, "__qualname__", repr(env_factory)),
        "env_kwargs": spec[1] if spec else None,
        "channel": repr(channel),
        "channel_spec": channel_spec(channel),
        "algo": algo,
        "M": M,
        "topology": topology if isinstance(topology, str) else [list(p) for p in topology],
        "mask": mask,
    }
