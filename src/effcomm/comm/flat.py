"""Flat spaces for a wrapped env: what SuperSuit, Stable-Baselines3 and most MARL libraries take.

:class:`FlatNoisyCommEnv` (``with_noisy_comm(..., flatten=True)``) turns the ``Dict`` spaces of
a :class:`~effcomm.comm.wrapper.NoisyCommParallelEnv` into flat ones:

- observation: ``Box(float32, (D,))``, the concatenation, in this order, of the original
  observation flattened by ``gymnasium.spaces.flatten`` (a ``Discrete`` one one-hot), the
  ``"received"`` rows ``[k, M]`` row by row, and the ``"heard"`` flags (``mask=True``);
- action, for an agent that sends (an agent that does not keeps the original action space):

  ===========================  ==============  ====================================================
  original action              message         flat action
  ===========================  ==============  ====================================================
  ``Discrete(n, start=s)``     binary, ``M``   ``MultiDiscrete([n, 2, ..., 2], start=[s, 0, ...])``
  ``MultiDiscrete(nvec)``      binary, ``M``   ``MultiDiscrete([*nvec, 2, ..., 2])``
  ``Box(low, high, shape)``    real, ``M``     ``Box([*low.ravel(), -1...], [*high.ravel(), 1...])``
  ===========================  ==============  ====================================================

  the message's ``M`` entries last. Other pairs (a ``Discrete`` action with real messages, a
  ``Box`` action with bits) have no flat form among these spaces and raise ``ValueError``.

Everything else (seeding, timing, ``state()``, ``incoming``...) is the wrapped env's.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from pettingzoo.utils.wrappers import BaseParallelWrapper

__all__ = ["FlatNoisyCommEnv"]


def _box_parts(parts: list[gymnasium.Space]) -> spaces.Box:
    """The ``Box`` of the concatenated flattened ``parts``."""
    flat = [spaces.flatten_space(p) for p in parts]
    low = np.concatenate([f.low.ravel() for f in flat]).astype(np.float32)
    high = np.concatenate([f.high.ravel() for f in flat]).astype(np.float32)
    return spaces.Box(low, high, dtype=np.float32)


class FlatNoisyCommEnv(BaseParallelWrapper):
    """A :class:`NoisyCommParallelEnv` with flat observation and action spaces (module
    docstring).

    Args:
        env: a :class:`~effcomm.comm.wrapper.NoisyCommParallelEnv` (``with_noisy_comm(...,
            flatten=False)``; not imported here: the wrapper module imports this one).

    Raises:
        ValueError: for an action space and message kind without a flat form, naming the agent.
    """

    def __init__(self, env: Any) -> None:
        if type(env).__name__ != "NoisyCommParallelEnv":
            raise ValueError(f"env must be a NoisyCommParallelEnv, got {env!r}")
        super().__init__(env)
        self.possible_agents = list(env.possible_agents)
        self.metadata = dict(env.metadata)
        self._obs_parts: dict[str, list[str]] = {}
        self.observation_spaces: dict[str, spaces.Box] = {}
        self.action_spaces: dict[str, gymnasium.Space] = {}
        for agent in self.possible_agents:
            d = env.observation_space(agent).spaces
            keys = [k for k in ("observation", "received", "heard") if k in d]
            self._obs_parts[agent] = keys
            self.observation_spaces[agent] = _box_parts([d[k] for k in keys])
            self.action_spaces[agent] = self._flat_action_space(agent)

    def _flat_action_space(self, agent: str) -> gymnasium.Space:
        act = self.env.action_space(agent).spaces
        base, msg = act["action"], act.get("message")
        if msg is None:
            return base
        M = int(np.prod(msg.shape))
        if isinstance(msg, spaces.MultiBinary):
            if isinstance(base, spaces.Discrete):
                return spaces.MultiDiscrete(
                    np.array([int(base.n)] + [2] * M, np.int64),
                    start=np.array([int(base.start)] + [0] * M, np.int64),
                )
            if isinstance(base, spaces.MultiDiscrete) and base.nvec.ndim == 1:
                return spaces.MultiDiscrete(
                    np.concatenate([base.nvec, [2] * M]).astype(np.int64),
                    start=np.concatenate([base.start, [0] * M]).astype(np.int64),
                )
        elif isinstance(base, spaces.Box):
            low = np.concatenate([base.low.ravel(), -np.ones(M)]).astype(np.float32)
            high = np.concatenate([base.high.ravel(), np.ones(M)]).astype(np.float32)
            return spaces.Box(low, high, dtype=np.float32)
        kind = "binary" if isinstance(msg, spaces.MultiBinary) else "real"
        raise ValueError(
            f"flatten=True: agent {agent!r} has action {base} and {kind} messages; a flat "
            "action exists for a Discrete or MultiDiscrete action with binary messages "
            "(signal='binary') and for a Box action with real ones (signal='real')"
        )

    def observation_space(self, agent: str) -> spaces.Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.Space:
        return self.action_spaces[agent]

    # ---- translation -------------------------------------------------------------------------
    def flatten_observation(self, agent: str, obs: dict[str, Any]) -> np.ndarray:
        """One agent's ``Dict`` observation -> its flat ``[D]`` float32 vector."""
        d = self.env.observation_space(agent).spaces
        return np.concatenate(
            [spaces.flatten(d[k], obs[k]).astype(np.float32).ravel()
             for k in self._obs_parts[agent]]
        )  # fmt: skip

    def unflatten_action(self, agent: str, action: Any) -> dict[str, Any]:
        """One agent's flat action -> the wrapped env's ``{"action": ..., "message": ...}``."""
        act = self.env.action_space(agent).spaces
        base, msg = act["action"], act.get("message")
        if msg is None:
            return {"action": action}
        a = np.asarray(action)
        M = int(np.prod(msg.shape))
        if a.shape != self.action_spaces[agent].shape:
            raise ValueError(
                f"action of {agent!r} must have shape {self.action_spaces[agent].shape}, "
                f"got {a.shape}"
            )
        head, bits = a[:-M], a[-M:]
        if isinstance(base, spaces.Discrete):
            env_action: Any = int(head[0])
        elif isinstance(base, spaces.MultiDiscrete):
            env_action = head.astype(base.dtype)
        else:
            env_action = head.astype(base.dtype).reshape(base.shape)
        if isinstance(msg, spaces.MultiBinary):
            bits = bits.astype(np.int8)
        else:
            bits = bits.astype(np.float32)
        return {"action": env_action, "message": bits}

    # ---- PettingZoo API ----------------------------------------------------------------------
    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        obs, infos = self.env.reset(seed=seed, options=options)
        self.agents = list(self.env.agents)
        return {a: self.flatten_observation(a, o) for a, o in obs.items()}, infos

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        wrapped = {a: self.unflatten_action(a, act) for a, act in actions.items()}
        obs, rewards, terms, truncs, infos = self.env.step(wrapped)
        self.agents = list(self.env.agents)
        flat = {a: self.flatten_observation(a, o) for a, o in obs.items()}
        return flat, rewards, terms, truncs, infos

    @property
    def max_cycles(self) -> int:
        """The wrapped env's (settable, as ``parallel_api_test`` does)."""
        return self.env.max_cycles

    @max_cycles.setter
    def max_cycles(self, value: int) -> None:
        self.env.max_cycles = value

    @property
    def render_mode(self) -> str | None:  # type: ignore[override]
        return self.env.render_mode

    def __repr__(self) -> str:
        return f"FlatNoisyCommEnv({self.env!r})"
