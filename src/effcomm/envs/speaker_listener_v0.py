"""# Speaker-listener (``speaker_listener_v0``)

| | |
|---|---|
| Import | ``from effcomm.envs import speaker_listener_v0`` |
| API | PettingZoo ``ParallelEnv`` (``parallel_env(...)``) |
| Agents | ``["speaker_0", ..., "speaker_{n-1}", "listener_0"]`` |
| Actions | speakers: ``Discrete(1)``; listener: ``Discrete(K^n)`` |
| Observations | speaker: ``Box(0, 1, (K,))``; listener: ``Box(0, 1, (1,))`` |

The communication core of MPE's ``simple_speaker_listener``, made small enough to learn in
seconds on a CPU: each speaker knows one target among ``K`` landmarks (its observation is the
one-hot target, drawn uniformly at each reset and fixed for the episode); the listener must name
every speaker's target but sees only the episode clock ``t / max_cycles``. Each step the listener
picks a joint guess, the index ``sum_i g_i K^(n-1-i)`` (speaker 0 most significant), and all
agents get the team reward: the fraction of targets guessed right. Everybody is truncated after
``max_cycles`` steps; nobody terminates.

The speakers have no action on the environment and the env itself has no communication: wrap it
with ``effcomm.comm.with_noisy_comm`` and topology ``[(speaker_i, "listener_0"), ...]``. Since
messages arrive one step late, the first step is a blind guess (expected reward ``1/K``); with a
perfect channel the best return is ``1/K + (max_cycles - 1)``. Without any channel it is
``max_cycles / K``. With ``n >= 2`` speakers over a
:class:`~effcomm.channels.MultipleAccessAWGN` the listener hears the sum of their signals and
the speakers must learn codes that survive the interference.

**Arguments.** ``parallel_env(num_speakers=1, num_targets=3, max_cycles=4)``.

**Version history.** v0: first version.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from effcomm.checks import check_int

__all__ = ["best_return", "parallel_env", "raw_env"]


class raw_env(ParallelEnv):  # noqa: N801 - PettingZoo's name for the env class
    """Speakers who know the targets, a listener who must name them; see the module docstring."""

    metadata: ClassVar[dict[str, Any]] = {
        "name": "speaker_listener_v0",
        "render_modes": [],
        "is_parallelizable": True,
    }

    def __init__(self, num_speakers: int = 1, num_targets: int = 3, max_cycles: int = 4) -> None:
        self.num_speakers = check_int("num_speakers", num_speakers, 1)
        self.num_targets = check_int("num_targets", num_targets, 2)
        self.max_cycles = check_int("max_cycles", max_cycles, 1)
        if self.num_targets**self.num_speakers > 4096:
            raise ValueError("num_targets ** num_speakers must be <= 4096 (the listener's actions)")
        self.speakers = [f"speaker_{i}" for i in range(self.num_speakers)]
        self.possible_agents = [*self.speakers, "listener_0"]
        self.agents: list[str] = []
        K = self.num_targets
        self._spaces = {a: spaces.Box(0.0, 1.0, (K,), np.float32) for a in self.speakers}
        self._spaces["listener_0"] = spaces.Box(0.0, 1.0, (1,), np.float32)
        self._actions = {a: spaces.Discrete(1) for a in self.speakers}
        self._actions["listener_0"] = spaces.Discrete(K**self.num_speakers)
        self._rng = np.random.default_rng()
        self._eye = np.eye(K, dtype=np.float32)
        self.targets = np.zeros(self.num_speakers, dtype=np.int64)
        self.t = 0

    def observation_space(self, agent: str) -> spaces.Box:
        return self._spaces[agent]

    def action_space(self, agent: str) -> spaces.Discrete:
        return self._actions[agent]

    def decode_guess(self, action: int) -> np.ndarray:
        """Listener action -> ``[num_speakers]`` guessed targets (speaker 0 most significant)."""
        K, n = self.num_targets, self.num_speakers
        return np.array([(int(action) // K ** (n - 1 - i)) % K for i in range(n)])

    def _observe(self) -> dict[str, np.ndarray]:
        obs = {a: self._eye[self.targets[i]] for i, a in enumerate(self.speakers)}
        obs["listener_0"] = np.array([self.t / self.max_cycles], dtype=np.float32)
        return obs

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict]]:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self.targets = self._rng.integers(0, self.num_targets, self.num_speakers)
        self.t = 0
        self.agents = self.possible_agents[:]
        return self._observe(), {a: {} for a in self.agents}

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        if "listener_0" not in actions:
            raise ValueError("listener_0 must act every step")
        guess = self.decode_guess(actions["listener_0"])
        reward = float((guess == self.targets).mean())
        self.t += 1
        agents = self.agents
        truncated = self.t >= self.max_cycles
        obs = self._observe()
        if truncated:
            self.agents = []
        return (
            {a: obs[a] for a in agents},
            dict.fromkeys(agents, reward),
            dict.fromkeys(agents, False),
            dict.fromkeys(agents, truncated),
            {a: {"targets": self.targets.copy()} for a in agents},
        )

    def state(self) -> np.ndarray:
        return self._eye[self.targets].reshape(-1)


def parallel_env(**kwargs: Any) -> raw_env:
    """The parallel env; see the module docstring for the arguments."""
    return raw_env(**kwargs)


def best_return(num_targets: int = 3, max_cycles: int = 4, channel: bool = True) -> float:
    """The optimal expected episode return: a blind first guess, then perfect ones
    (``channel=True``, a noiseless link), or blind guesses throughout (``channel=False``)."""
    blind = 1.0 / num_targets
    return blind + (max_cycles - 1) if channel else max_cycles * blind
