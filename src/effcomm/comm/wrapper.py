"""Any PettingZoo env becomes a game with noisy communication (paper, "Problem Formulation").

:func:`with_noisy_comm` wraps a ``ParallelEnv`` (or an ``AECEnv``, converted first). In the new
game every agent's action is a ``Dict``: its original action under ``"action"`` and, for agents
that send on some link, a message of ``M`` channel uses under ``"message"``; every observation is
a ``Dict``: the original one under ``"observation"`` and, for agents that hear some link, the
channel outputs under ``"received"``. The environment's own dynamics see only the ``"action"``
parts: the channel is orthogonal to the environment.

Timing (the simultaneous-move form of the formulation): the messages chosen at step ``t`` go
through the channel after the environment step and are in the observations that step returns, so
they are acted on at step ``t + 1``. After ``reset`` nothing has been heard yet: ``"received"`` is
all zeros.

A sender that is gone (terminated or truncated), or that gives no message, transmits zeros; an
erasure (:class:`~effcomm.channels.Erasure`) also delivers zeros, so from ``"received"`` alone a
receiver cannot tell the two apart. With ``mask=True`` each observation also holds ``"heard"``,
one flag per incoming sender: 1 where that sender transmitted a message at the last step.

The wrapper is a PettingZoo ``BaseParallelWrapper``: ``state()``, ``state_space``, ``render``,
``max_cycles`` and every other public attribute of the original env pass through, while
``observation_spaces`` / ``action_spaces`` hold the wrapped spaces.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Literal

import gymnasium
import numpy as np
import torch
from gymnasium import spaces
from pettingzoo import AECEnv, ParallelEnv
from pettingzoo.utils.conversions import aec_to_parallel, parallel_to_aec
from pettingzoo.utils.wrappers import BaseParallelWrapper

from effcomm.channels.base import Channel, bpsk, power_normalize
from effcomm.comm.topology import Topology, TopologySpec, resolve_topology
from effcomm.seeding import sequence_seed

if TYPE_CHECKING:
    from effcomm.comm.flat import FlatNoisyCommEnv

if TYPE_CHECKING:
    from effcomm.comm.flat import FlatNoisyCommEnv

__all__ = ["NoisyCommParallelEnv", "with_noisy_comm", "with_noisy_comm_aec"]

Signal = Literal["binary", "real"]


def _name(channel: Channel) -> str:
    """A one-line name, e.g. ``Erasure(p=0.1, per_symbol=False) over BSC(p_e=0.1)``."""
    text = f"{type(channel).__name__}({channel.extra_repr()})"
    inner = getattr(channel, "inner", None)
    return text + (f" over {_name(inner)}" if isinstance(inner, Channel) else "")


def _takes_binary_only(channel: Channel) -> bool:
    """True when ``channel`` (or a channel it applies first, ``inner``) takes +-1 symbols only."""
    if channel.binary_output:
        return True
    inner = getattr(channel, "inner", None)
    return isinstance(inner, Channel) and _takes_binary_only(inner)


class NoisyCommParallelEnv(BaseParallelWrapper):
    """A ``ParallelEnv`` whose agents also talk over ``channel``; see the module docstring.

    Args:
        env: the original game (a PettingZoo ``ParallelEnv``).
        channel: an :class:`effcomm.channels.Channel`. A point-to-point channel gets the signals
            of all links, ``[1, n_links, M]``, so each link has its own noise (and its own state
            for channels with memory). A multi-user channel (``channel.multi_user``, e.g.
            :class:`~effcomm.channels.MultipleAccessAWGN`) gets the transmitted matrix
            ``[1, n_agents, M]`` and the topology's adjacency ``[n_agents, n_agents]`` (times
            the channel's own ``adjacency`` gains where it has them, agents in the order of
            ``possible_agents``), and each receiver hears one row: the superposition of its
            senders plus noise.
        M: channel uses per message (the bandwidth), ``>= 1``.
        signal: ``"binary"``: a message is ``MultiBinary(M)``, bits sent as BPSK symbols
            (0 -> +1, 1 -> -1). ``"real"``: ``Box(-1, 1, (M,))``, power-normalised to
            ``||m||^2 = M`` (paper eq. power_norm) before the channel; all zeros sends zeros.
        topology: ``"broadcast"`` or a list of ``(sender, receiver)`` pairs
            (:mod:`effcomm.comm.topology`).
        mask: add ``"heard": MultiBinary(k)`` to the observations of receivers, one flag per
            sender in :meth:`incoming` order: 1 where that sender transmitted a message at the
            last step (0 after ``reset``, and for senders that are gone or gave no message).
            It tells a silent sender's zeros from an erasure's.

    Spaces: ``observation_space(a)`` is ``Dict(observation=<original>, received=Box(lo, hi,
    (k, M), float32))`` with ``k`` the number of senders ``a`` hears (``k = 1`` for a multi-user
    channel) and ``[lo, hi] = [-1, 1]`` for binary-output channels, else unbounded; agents that
    hear nobody have no ``"received"``. ``action_space(a)`` is ``Dict(action=<original>,
    message=...)``, no ``"message"`` for agents that send to nobody.

    Senders that are gone (terminated or truncated) or give no action transmit zeros.

    Randomness: the channel draws from :attr:`generator`, seeded by ``reset(seed=s)``: with
    ``s`` itself when the channel has no seed of its own, else with
    ``sequence_seed(channel.seed, s)``, so that two channel seeds give two noise streams for
    the same env seed. Without a ``reset`` seed, the first reset seeds it with ``channel.seed``
    (nondeterministically when that is None) and later resets continue the stream.

    Pass-through: ``state()``, ``state_space``, ``render()``, ``render_mode``, ``max_cycles``
    (the original env's, else its ``unwrapped`` env's) and the original env's other public
    attributes; ``observation_spaces`` / ``action_spaces`` are dicts of the wrapped spaces.

    Raises:
        ValueError: naming the bad argument: ``channel``, ``M``, ``signal`` (``"real"`` over a
            channel that takes +-1 symbols, ``Erasure(inner=BSC(...))`` included), the
            topology, or a multi-user channel's ``adjacency``.
    """

    def __init__(
        self,
        env: ParallelEnv,
        channel: Channel,
        M: int,
        signal: Signal = "binary",
        topology: TopologySpec = "broadcast",
        mask: bool = False,
    ) -> None:
        super().__init__(env)
        if not isinstance(channel, Channel):
            raise ValueError(f"channel must be an effcomm Channel, got {channel!r}")
        if isinstance(M, bool) or not isinstance(M, int | np.integer) or M < 1:
            raise ValueError(f"M must be an integer >= 1, got {M!r}")
        if signal not in ("binary", "real"):
            raise ValueError(f"signal must be 'binary' or 'real', got {signal!r}")
        if signal == "real" and _takes_binary_only(channel):
            raise ValueError(
                f"signal='real' needs a real-input channel; {_name(channel)} takes +-1 symbols "
                "(use signal='binary')"
            )
        if not isinstance(mask, bool):
            raise ValueError(f"mask must be True or False, got {mask!r}")
        self.channel = channel
        self.M = int(M)
        self.signal: Signal = signal
        self.mask = mask
        self.possible_agents = list(env.possible_agents)
        self.topology: Topology = resolve_topology(topology, self.possible_agents)
        self.multi_user = bool(getattr(channel, "multi_user", False))
        self.metadata = {
            **getattr(env, "metadata", {}),
            "name": f"{getattr(env, 'metadata', {}).get('name', 'env')}_noisy_comm",
            "is_parallelizable": True,
        }
        self.generator = torch.Generator()
        self._seeded = False
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self._link_senders = self.topology.link_senders()  # [n_links]
        self._adjacency = self.topology.adjacency()  # [n_agents, n_agents], 0/1
        gains = getattr(channel, "adjacency", None) if self.multi_user else None
        if gains is not None:  # the channel's own gains, on the topology's links only
            n = len(self.possible_agents)
            if tuple(gains.shape) != (n, n):
                raise ValueError(
                    f"the channel's adjacency must be [n_agents, n_agents] = [{n}, {n}] in the "
                    f"order of possible_agents, got {tuple(gains.shape)}"
                )
            self._adjacency = self._adjacency * gains.to(self._adjacency.dtype)
        links = self.topology.links
        # Rows of the channel output each receiver hears.
        self._rows: dict[str, list[int]] = {
            r: (
                [self._index[r]]
                if self.multi_user
                else [k for k, (_, rr) in enumerate(links) if rr == r]
            )
            for r in self.topology.receivers
        }
        bound = 1.0 if channel.binary_output else np.inf
        self._received_spaces = {
            r: spaces.Box(-bound, bound, (len(rows), self.M), np.float32)
            for r, rows in self._rows.items()
        }
        self._heard_spaces = {
            r: spaces.MultiBinary(len(self.topology.incoming(r))) for r in self.topology.receivers
        }
        # For each receiver, the agent indices of its senders, in incoming() order.
        self._senders_of = {
            r: [self._index[s] for s in self.topology.incoming(r)] for r in self.topology.receivers
        }
        self._received: dict[str, np.ndarray] = {}
        self._heard: dict[str, np.ndarray] = {}
        self._build_spaces()

    # ---- spaces ------------------------------------------------------------------------------
    def _build_spaces(self) -> None:
        # Fixed objects: each call returns the same space, so that seeding a space sticks.
        self._obs_spaces: dict[str, spaces.Dict] = {}
        self._act_spaces: dict[str, spaces.Dict] = {}
        for agent in self.possible_agents:
            obs: dict[str, gymnasium.Space] = {"observation": self.env.observation_space(agent)}
            if agent in self._received_spaces:
                obs["received"] = self._received_spaces[agent]
                if self.mask:
                    obs["heard"] = self._heard_spaces[agent]
            self._obs_spaces[agent] = spaces.Dict(obs)
            act: dict[str, gymnasium.Space] = {"action": self.env.action_space(agent)}
            if agent in self.topology.senders:
                if self.signal == "binary":
                    act["message"] = spaces.MultiBinary(self.M)
                else:
                    act["message"] = spaces.Box(-1.0, 1.0, (self.M,), np.float32)
            self._act_spaces[agent] = spaces.Dict(act)
        self.observation_spaces = dict(self._obs_spaces)
        self.action_spaces = dict(self._act_spaces)

    def observation_space(self, agent: str) -> spaces.Dict:
        return self._obs_spaces[agent]

    def action_space(self, agent: str) -> spaces.Dict:
        return self._act_spaces[agent]

    def incoming(self, agent: str) -> tuple[str, ...]:
        """The senders whose signals make up ``agent``'s ``"received"`` (in row order; one
        superposed row for a multi-user channel)."""
        return self.topology.incoming(agent)

    # ---- helpers -----------------------------------------------------------------------------
    def _wrap_obs(self, obs: dict[str, Any]) -> dict[str, dict[str, Any]]:
        out = {}
        for a, o in obs.items():
            d: dict[str, Any] = {"observation": o}
            if a in self._received_spaces:
                d["received"] = self._received[a]
                if self.mask:
                    d["heard"] = self._heard[a]
            out[a] = d
        return out

    def _symbols(self, agent: str, message: Any) -> torch.Tensor:
        """One agent's message as channel inputs ``[M]`` float32."""
        m = np.asarray(message)
        if m.shape != (self.M,):
            raise ValueError(f"message of {agent!r} must have shape ({self.M},), got {m.shape}")
        if self.signal == "binary":
            if not np.isin(m, (0, 1)).all():
                raise ValueError(f"message of {agent!r} must be bits 0/1, got {m}")
            return bpsk(torch.as_tensor(m.astype(np.int64)))
        if not np.isfinite(m.astype(np.float64)).all():
            raise ValueError(f"message of {agent!r} must be finite, got {m}")
        return torch.as_tensor(m.astype(np.float32))

    def transmit(self, x: torch.Tensor) -> dict[str, np.ndarray]:
        """Send the transmitted matrix ``x: [1, n_agents, M]`` (zero rows: silent agents).

        Returns:
            receiver -> ``[k, M]`` float32 channel outputs.
        """
        if self.signal == "real":
            x = power_normalize(x)  # zero rows stay zero
        if self.multi_user:
            y = self.channel(x, generator=self.generator, adjacency=self._adjacency)
        else:
            y = self.channel(x[:, self._link_senders], generator=self.generator)  # [1, L, M]
        y = y[0].detach().to(torch.float32).numpy()
        return {r: y[rows] for r, rows in self._rows.items()}

    # ---- PettingZoo API ----------------------------------------------------------------------
    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, Any], dict[str, Any]]:
        obs, infos = self.env.reset(seed=seed, options=options)
        own = self.channel.seed
        if seed is not None:
            self.generator.manual_seed(int(seed) if own is None else sequence_seed(own, int(seed)))
            self._seeded = True
        elif not self._seeded:
            if own is None:
                self.generator.seed()
            else:
                self.generator.manual_seed(own)
            self._seeded = True
        self.channel.reset(generator=self.generator)
        self.agents = list(self.env.agents)
        self._received = {
            r: np.zeros(space.shape, np.float32) for r, space in self._received_spaces.items()
        }
        self._heard = {r: np.zeros(sp.shape, np.int8) for r, sp in self._heard_spaces.items()}
        return self._wrap_obs(obs), infos

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        env_actions = {}
        x = torch.zeros(1, len(self.possible_agents), self.M)
        sent = np.zeros(len(self.possible_agents), np.int8)  # [n_agents]: 1 where a message went
        for agent, act in actions.items():
            if not isinstance(act, dict) or "action" not in act:
                raise ValueError(
                    f"action of {agent!r} must be a dict with 'action' (and 'message' for "
                    f"senders), got {act!r}"
                )
            env_actions[agent] = act["action"]
            if agent in self.topology.senders and act.get("message") is not None:
                x[0, self._index[agent]] = self._symbols(agent, act["message"])
                sent[self._index[agent]] = 1
        obs, rewards, terminations, truncations, infos = self.env.step(env_actions)
        self._received = self.transmit(x)
        self._heard = {r: sent[idx] for r, idx in self._senders_of.items()}
        self.agents = list(self.env.agents)
        return self._wrap_obs(obs), rewards, terminations, truncations, infos

    def state(self) -> np.ndarray:
        """The original env's global state (``state_space``), for centralised critics."""
        return self.env.state()

    def render(self) -> Any:
        return self.env.render()

    def close(self) -> None:
        self.env.close()

    def _max_cycles_holder(self) -> Any:
        """The env whose ``max_cycles`` counts: the original env, else its ``unwrapped`` one."""
        for env in (self.env, self.env.unwrapped):
            if getattr(env, "max_cycles", None) is not None:
                return env
        return None

    @property
    def max_cycles(self) -> int:
        """The original env's episode limit (its own attribute, else its ``unwrapped`` env's);
        setting it sets theirs (``parallel_api_test`` does)."""
        holder = self._max_cycles_holder()
        if holder is None:
            if "_max_cycles" in self.__dict__:
                return self.__dict__["_max_cycles"]
            raise AttributeError(f"{self.env} has no max_cycles")
        return holder.max_cycles

    @max_cycles.setter
    def max_cycles(self, value: int) -> None:
        holder = self._max_cycles_holder()
        if holder is None:
            self.__dict__["_max_cycles"] = value
        else:
            holder.max_cycles = value

    @property
    def render_mode(self) -> str | None:  # type: ignore[override]
        return getattr(self.env, "render_mode", None)

    def __repr__(self) -> str:
        return (
            f"NoisyCommParallelEnv({self.env}, channel={self.channel!r}, M={self.M}, "
            f"signal={self.signal!r}, links={list(self.topology.links)}, mask={self.mask})"
        )


def with_noisy_comm(
    env: ParallelEnv | AECEnv,
    channel: Channel,
    M: int,
    signal: Signal = "binary",
    topology: TopologySpec = "broadcast",
    mask: bool = False,
    flatten: bool = False,
) -> NoisyCommParallelEnv | FlatNoisyCommEnv:
    """``env`` with noisy communication between its agents: a :class:`NoisyCommParallelEnv`.

    An ``AECEnv`` is first turned into a parallel one with PettingZoo's ``aec_to_parallel``.
    See :class:`NoisyCommParallelEnv` for the arguments, spaces and timing. ``flatten=True``
    wraps the result in a :class:`~effcomm.comm.flat.FlatNoisyCommEnv`: flat ``Box``
    observations and ``Discrete`` / ``MultiDiscrete`` / ``Box`` actions, which SuperSuit and
    Stable-Baselines3 take.

    Examples:
        >>> from pettingzoo.classic import rps_v2
        >>> from effcomm.channels import BSC
        >>> env = with_noisy_comm(rps_v2.parallel_env(), BSC(0.1), M=2)
        >>> obs, _ = env.reset(seed=0)
        >>> obs["player_0"]["received"].shape  # [senders heard, M]
        (1, 2)
    """
    if isinstance(env, AECEnv):
        env = aec_to_parallel(env)
    if not isinstance(env, ParallelEnv):
        raise ValueError(f"env must be a PettingZoo ParallelEnv or AECEnv, got {env!r}")
    if not isinstance(flatten, bool):
        raise ValueError(f"flatten must be True or False, got {flatten!r}")
    wrapped = NoisyCommParallelEnv(env, channel, M, signal, topology, mask)
    if flatten:
        from effcomm.comm.flat import FlatNoisyCommEnv

        return FlatNoisyCommEnv(wrapped)
    return wrapped


def with_noisy_comm_aec(
    env: ParallelEnv | AECEnv,
    channel: Channel,
    M: int,
    signal: Signal = "binary",
    topology: TopologySpec = "broadcast",
    mask: bool = False,
    flatten: bool = False,
) -> AECEnv:
    """The AEC counterpart of :func:`with_noisy_comm`: ``parallel_to_aec`` of its result.

    Agents act in turn within a cycle; the environment and the channel advance once all live
    agents have acted, so messages still arrive one cycle late.
    """
    return parallel_to_aec(with_noisy_comm(env, channel, M, signal, topology, mask, flatten))
