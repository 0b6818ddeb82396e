"""The AEC skeleton shared by the two-agent PettingZoo envs: a speaker, a channel, a listener.

Each cycle the speaker acts first (its action is the message), the listener then observes the
channel output of that message and acts on the environment, and both receive the team reward.
Subclasses supply the vectorised core (with one env) through three hooks, so the dynamics live
only in the core.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from pettingzoo import AECEnv
from pettingzoo.utils import AgentSelector

__all__ = ["SpeakerListenerEnv"]


class SpeakerListenerEnv(AECEnv):
    """Two agents, ``[speaker, listener]``, acting in that order; the env advances on the listener.

    Subclasses set :attr:`speaker`, :attr:`listener`, :attr:`metadata` and implement
    :meth:`_reset_core`, :meth:`_speak` and :meth:`_act`.
    """

    speaker: str
    listener: str

    def __init__(
        self,
        speaker_obs_space: gymnasium.spaces.Box,
        speaker_action_space: gymnasium.spaces.Space,
        listener_obs_space: gymnasium.spaces.Box,
        listener_action_space: gymnasium.spaces.Space,
        render_mode: str | None = None,
    ) -> None:
        super().__init__()
        modes = self.metadata.get("render_modes", [])
        if render_mode is not None and render_mode not in modes:
            raise ValueError(f"render_mode must be None or one of {modes}, got {render_mode!r}")
        self.render_mode = render_mode
        self.possible_agents = [self.speaker, self.listener]
        # Fixed objects: observation_space(agent) returns the same space each call, so that
        # seeding a space sticks.
        self.observation_spaces = {
            self.speaker: speaker_obs_space,
            self.listener: listener_obs_space,
        }
        self.action_spaces = {
            self.speaker: speaker_action_space,
            self.listener: listener_action_space,
        }
        # The speaker observes the full state of the game.
        self.state_space = speaker_obs_space
        self._observations: dict[str, np.ndarray] = {}

    # ---- hooks -------------------------------------------------------------------------------
    def _reset_core(self, seed: int | None) -> np.ndarray:
        """Start an episode of the core; return the speaker's first observation."""
        raise NotImplementedError

    def _speak(self, action: Any) -> np.ndarray:
        """Send the speaker's action over the channel; return the listener's observation."""
        raise NotImplementedError

    def _act(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Apply the listener's action: speaker's next obs, reward, terminated, truncated, info."""
        raise NotImplementedError

    # ---- PettingZoo API ----------------------------------------------------------------------
    def observation_space(self, agent: str) -> gymnasium.spaces.Space:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Space:
        return self.action_spaces[agent]

    def observe(self, agent: str) -> np.ndarray:
        return self._observations[agent]

    def state(self) -> np.ndarray:
        return self._observations[self.speaker]

    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> None:
        speaker_obs = self._reset_core(seed)
        self.agents = self.possible_agents[:]
        self.rewards = dict.fromkeys(self.agents, 0.0)
        self._cumulative_rewards = dict.fromkeys(self.agents, 0.0)
        self.terminations = dict.fromkeys(self.agents, False)
        self.truncations = dict.fromkeys(self.agents, False)
        self.infos = {agent: {} for agent in self.agents}
        listener_space = self.observation_spaces[self.listener]
        # Before the first message the listener has heard nothing.
        self._observations = {
            self.speaker: speaker_obs,
            self.listener: np.zeros(listener_space.shape, dtype=listener_space.dtype),
        }
        self._agent_selector = AgentSelector(self.agents)
        self.agent_selection = self._agent_selector.reset()

    def step(self, action: Any) -> None:
        agent = self.agent_selection
        if self.terminations[agent] or self.truncations[agent]:
            self._was_dead_step(action)
            return
        self._cumulative_rewards[agent] = 0.0
        if agent == self.speaker:
            self._observations[self.listener] = self._speak(action)
            self._clear_rewards()
        else:
            speaker_obs, reward, terminated, truncated, info = self._act(action)
            self._observations[self.speaker] = speaker_obs
            for a in self.agents:
                self.rewards[a] = reward
                self.terminations[a] = terminated
                self.truncations[a] = truncated
                self.infos[a] = dict(info)
        self.agent_selection = self._agent_selector.next()
        self._accumulate_rewards()

    def render(self) -> str | None:
        return None

    def close(self) -> None:
        pass
