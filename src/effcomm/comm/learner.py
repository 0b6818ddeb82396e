"""Independent learners for wrapped envs: an action head and a message head per agent.

Each agent learns on its own (independent learners, the paper's setting): from its flattened
observation (its own observation and what it heard) one head chooses the environment action and
one the message, each an off-policy learner of :mod:`effcomm.agents` with its own replay:

- action head: a DQN over a ``Discrete`` action (none when the action space has one action),
  or a DDPG actor squashed into the bounds of a ``Box`` action (:class:`BoundedDDPG`);
- message head: ``algo="dqn"``, a DQN over the ``2^M`` binary words (the paper's BINARY guide);
  ``algo="ddpg"``, a DDPG actor whose output is power-normalised (the paper's REAL guide).

Credit for messages: a message sent at step ``t`` is heard at ``t + 1``, so the message head
learns from ``(o_t, m_t, r_{t+1}, o_{t+1})``: the reward of the step in which the message is used.

The interface a trainer needs (:class:`Learner`) is small, so other agents plug in. It sits on
top of the algorithms' minibatch ``update`` (the trainer here steps the envs, a learner keeps its
replays); :mod:`effcomm.agents` compares it with the channel-coding learners' ``step``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal, Protocol

import gymnasium
import numpy as np
import torch
from gymnasium import spaces
from torch import Tensor

from effcomm.agents.ddpg import DDPG, DDPGConfig
from effcomm.agents.dqn import DQN, DQNConfig
from effcomm.agents.exploration import epsilon_greedy
from effcomm.agents.noise import GaussianNoise
from effcomm.agents.replay import ReplayBuffer
from effcomm.checks import check_hidden, check_learning_config, check_positive
from effcomm.envs.guided_robot import message_index_to_symbols
from effcomm.runs import capture_state, restore_state

__all__ = ["BoundedDDPG", "IndependentLearner", "Learner", "LearnerConfig", "flatten_obs"]

Algo = Literal["dqn", "ddpg"]


def flatten_obs(space: gymnasium.Space, obs: Any) -> Tensor:
    """One agent's observation as a flat float32 vector ``[flatdim(space)]`` (Discrete parts
    one-hot, Dict parts concatenated in key order)."""
    return torch.as_tensor(spaces.flatten(space, obs), dtype=torch.float32)


class BoundedDDPG(DDPG):
    """DDPG for a continuous env action in a box: the actor's output goes through ``tanh`` and
    is scaled to ``[low, high]`` instead of being power-normalised.

    Shapes as :class:`~effcomm.agents.ddpg.DDPG`, with ``M`` the action's size.
    """

    def __init__(
        self,
        obs_dim: int,
        low: np.ndarray,
        high: np.ndarray,
        config: DDPGConfig | None = None,
        generator: torch.Generator | None = None,
    ) -> None:
        super().__init__(obs_dim, int(np.prod(low.shape)), config, 1, generator)
        self.register_buffer("low", torch.as_tensor(low, dtype=torch.float32).reshape(-1))
        self.register_buffer("high", torch.as_tensor(high, dtype=torch.float32).reshape(-1))

    def message(self, obs: Tensor, noise: Tensor | None = None, target: bool = False) -> Tensor:
        """Actions ``[K, N, dim]`` in the box; ``noise`` is added before the ``tanh``."""
        raw = (self.actor_target if target else self.actor)(obs)
        if noise is not None:
            raw = raw + noise
        return self.low + (self.high - self.low) * (torch.tanh(raw) + 1.0) / 2.0


@dataclass(frozen=True)
class LearnerConfig:
    """Hyperparameters of one agent's heads."""

    #: hidden widths of every network (the paper: 64, 64).
    hidden: tuple[int, ...] = (64, 64)
    #: Adam learning rate of every network.
    lr: float = 1e-3
    #: discount factor.
    gamma: float = 0.9
    #: soft target update rate.
    tau: float = 0.01
    #: minibatch size.
    batch_size: int = 128
    #: transitions kept per head.
    replay_capacity: int = 50_000
    #: DDPG exploration: std of the Gaussian noise added before normalising, times epsilon / eps_0.
    noise_std: float = 0.5

    def __post_init__(self) -> None:
        check_positive("lr", self.lr)
        check_learning_config(self)
        check_positive("noise_std", self.noise_std, allow_zero=True)
        check_hidden("hidden", self.hidden)


class Learner(Protocol):
    """What :func:`effcomm.comm.train.train_independent` needs from an agent.

    Shapes: ``N`` observations at a time (one per env copy where the agent is alive), ``D``
    observation features (the flattened observation, :func:`flatten_obs`), ``M`` channel uses.
    The trainer calls :meth:`act` once per vector step, :meth:`env_action` per env, then
    :meth:`store` with the step's transitions (message transitions one step late, see the
    module docstring) and :meth:`update`.
    """

    def act(
        self, obs: Tensor, epsilon: float, generator: torch.Generator | None = None
    ) -> tuple[Tensor, Tensor | None]:
        """``obs: [N, D]`` -> actions ``[N]`` and messages ``[N, ...]`` (``None`` if the agent
        does not send), in whatever form :meth:`env_action` turns into env actions.
        ``epsilon`` is the exploration level of the schedule (0 when evaluating)."""
        ...

    def env_action(self, action: Tensor, message: Tensor | None) -> Any:
        """One agent's choice (entries of :meth:`act`'s outputs) as the env's action."""
        ...

    def store(
        self, head: str, obs: Tensor, choice: Tensor, reward: Tensor, next_obs: Tensor,
        done: Tensor,
    ) -> None:  # fmt: skip
        """Add ``n`` transitions to ``head`` (``"action"`` or ``"message"``): ``obs, next_obs:
        [n, D]``, ``choice: [n]`` or ``[n, M]``, ``reward: [n]``, ``done: [n]`` bool."""
        ...

    def update(self, generator: torch.Generator) -> None:
        """One gradient step per head whose replay holds a minibatch."""
        ...

    def state_dict(self) -> dict[str, Any]:
        """Network weights, for a checkpoint."""
        ...


class IndependentLearner:
    """One agent's action head and message head (module docstring).

    Args:
        obs_space: the agent's observation space (any space ``gymnasium.spaces.flatten`` takes).
        action_space: a wrapped ``Dict(action=Discrete(n) | Box[, message=MultiBinary(M) |
            Box(M)])``, or a bare ``Discrete(n)`` or ``Box`` (an unwrapped env: no message
            head). A Box action needs finite bounds.
        algo: ``"dqn"`` (binary messages) or ``"ddpg"`` (real messages).
        config: hyperparameters.
        generator: initial weights.
    """

    def __init__(
        self,
        obs_space: gymnasium.Space,
        action_space: gymnasium.Space,
        algo: Algo = "dqn",
        config: LearnerConfig | None = None,
        generator: torch.Generator | None = None,
    ) -> None:
        if algo not in ("dqn", "ddpg"):
            raise ValueError(f"algo must be 'dqn' or 'ddpg', got {algo!r}")
        self.config = c = config or LearnerConfig()
        self.algo = algo
        self.obs_space = obs_space
        self.wrapped = isinstance(action_space, spaces.Dict)
        env_space = action_space["action"] if self.wrapped else action_space
        self.continuous = isinstance(env_space, spaces.Box)
        if self.continuous:
            if not (np.isfinite(env_space.low).all() and np.isfinite(env_space.high).all()):
                raise ValueError(f"a Box action needs finite bounds, got {env_space!r}")
            self.action_shape = env_space.shape
            self.num_actions = int(np.prod(env_space.shape))
            self.action_start = 0
        elif isinstance(env_space, spaces.Discrete):
            self.num_actions = int(env_space.n)
            self.action_start = int(env_space.start)
        else:
            raise ValueError(
                f"the action head supports Discrete and Box actions, got {env_space!r}"
            )
        self.obs_dim = spaces.flatdim(obs_space)
        D = self.obs_dim
        dqn_cfg = DQNConfig(
            hidden=c.hidden, init_std=None, lr=c.lr, gamma=c.gamma, tau=c.tau,
            batch_size=c.batch_size, replay_capacity=c.replay_capacity, double_q=True,
        )  # fmt: skip
        self.heads: dict[str, DQN | DDPG] = {}
        self.replays: dict[str, ReplayBuffer] = {}
        obs_field = ((D,), torch.float32)
        common = {"obs": obs_field, "reward": ((), torch.float32), "next_obs": obs_field,
                  "done": ((), torch.bool)}  # fmt: skip
        ddpg_cfg = DDPGConfig(
            hidden=c.hidden, init_std=None, actor_lr=c.lr, critic_lr=c.lr,
            gamma=c.gamma, tau=c.tau, batch_size=c.batch_size,
            replay_capacity=c.replay_capacity,
        )  # fmt: skip
        if self.continuous:
            self.heads["action"] = BoundedDDPG(
                D, env_space.low, env_space.high, ddpg_cfg, generator
            )
            self.replays["action"] = ReplayBuffer(
                c.replay_capacity, {**common, "choice": ((self.num_actions,), torch.float32)}
            )
        elif self.num_actions > 1:
            self.heads["action"] = DQN(D, self.num_actions, dqn_cfg, generator=generator)
            self.replays["action"] = ReplayBuffer(
                c.replay_capacity, {**common, "choice": ((), torch.long)}
            )
        msg_space = action_space.spaces.get("message") if self.wrapped else None
        self.sends = msg_space is not None
        self.M = 0
        if msg_space is not None:
            self.M = M = int(np.prod(msg_space.shape))
            if algo == "dqn":
                if not isinstance(msg_space, spaces.MultiBinary):
                    raise ValueError("algo='dqn' needs binary messages (signal='binary')")
                if M > 12:
                    raise ValueError(f"algo='dqn' enumerates 2^M words; M must be <= 12, got {M}")
                self.heads["message"] = DQN(D, 2**M, dqn_cfg, generator=generator)
                choice = ((), torch.long)
            else:
                if not isinstance(msg_space, spaces.Box):
                    raise ValueError("algo='ddpg' needs real messages (signal='real')")
                if M < 2:
                    raise ValueError(
                        "algo='ddpg' needs M >= 2: with M = 1 a power-normalised message is its "
                        "sign, which passes no gradient to the actor"
                    )
                self.heads["message"] = DDPG(D, M, ddpg_cfg, generator=generator)
                choice = ((M,), torch.float32)
            self.replays["message"] = ReplayBuffer(c.replay_capacity, {**common, "choice": choice})
        self._shifts = torch.arange(self.M - 1, -1, -1)

    @torch.no_grad()
    def act(
        self, obs: Tensor, epsilon: float, generator: torch.Generator | None = None
    ) -> tuple[Tensor, Tensor | None]:
        """``obs: [N, D]`` -> actions (``[N]`` long from 0 for Discrete, ``[N, dim]`` float in
        the box for Box), messages ``[N]`` long word indices (dqn) or ``[N, M]``
        power-normalised floats (ddpg), or ``None``; epsilon-greedy / noisy with
        ``epsilon > 0``."""
        o = obs.unsqueeze(0)  # [1, N, D]
        N = obs.shape[0]
        if self.continuous:
            noise = self._noise((1, N, self.num_actions), epsilon, generator)
            action = self.heads["action"].message(o, noise)[0]  # [N, dim] in the box
        elif "action" in self.heads:
            q = self.heads["action"].q(o)  # [1, N, A]
            action = epsilon_greedy(q, epsilon, generator)[0]
        else:
            action = torch.zeros(N, dtype=torch.long)
        message = None
        if self.sends:
            head = self.heads["message"]
            if isinstance(head, DQN):
                message = epsilon_greedy(head.q(o), epsilon, generator)[0]  # [N]
            else:
                noise = self._noise((1, N, self.M), epsilon, generator)
                message = head.message(o, noise)[0]  # [N, M]
        return action, message

    def _noise(
        self, shape: tuple[int, ...], epsilon: float, generator: torch.Generator | None
    ) -> Tensor | None:
        """DDPG exploration ``[1, N, dim]``: Gaussian, std ``noise_std * epsilon``; None at 0."""
        if not epsilon > 0:
            return None
        return GaussianNoise(shape, self.config.noise_std, generator=generator).sample(epsilon)

    def env_action(self, action: Tensor, message: Tensor | None) -> Any:
        """One agent's choice as the env's action: ``{"action": int[, "message": ...]}`` (bits
        MSB first for a word index) for a wrapped env, a bare int otherwise."""
        if self.continuous:
            a: Any = action.numpy().astype(np.float32).reshape(self.action_shape)
        else:
            a = int(action) + self.action_start
        if not self.wrapped:
            return a
        out: dict[str, Any] = {"action": a}
        if message is not None:
            if self.algo == "dqn":
                out["message"] = ((int(message) >> self._shifts) & 1).numpy().astype(np.int8)
            else:
                out["message"] = message.numpy().astype(np.float32)
        return out

    def symbols(self, message: Tensor) -> Tensor:
        """Messages as channel inputs: word indices ``[N]`` -> ``[N, M]`` +-1; reals pass."""
        if self.algo == "dqn":
            return message_index_to_symbols(message, self.M)
        return message

    def store(
        self, head: str, obs: Tensor, choice: Tensor, reward: Tensor, next_obs: Tensor,
        done: Tensor,
    ) -> None:  # fmt: skip
        """Add ``n`` transitions to ``head``'s replay (shapes as in :class:`Learner`)."""
        if head not in self.replays or obs.shape[0] == 0:
            return
        self.replays[head].add(
            obs=obs[None], choice=choice[None], reward=reward[None], next_obs=next_obs[None],
            done=done[None],
        )  # fmt: skip

    def update(self, generator: torch.Generator | None = None) -> None:
        """One gradient step per head whose replay holds at least a minibatch."""
        B = self.config.batch_size
        for name, head in self.heads.items():
            replay = self.replays[name]
            if len(replay) < B:
                continue
            b = replay.sample(B, generator)
            head.update(b["obs"], b["choice"], b["reward"], b["next_obs"], b["done"])

    def state_dict(self) -> dict[str, Any]:
        """``{head: state_dict}`` of the networks."""
        return {name: head.state_dict() for name, head in self.heads.items()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Load the networks of :meth:`state_dict` (a run folder's ``checkpoint.pt`` entry).

        Raises:
            ValueError: when the heads differ (another game, ``M`` or ``algo``).
        """
        if set(state) != set(self.heads):
            raise ValueError(
                f"state has heads {sorted(state)}, this learner has {sorted(self.heads)}"
            )
        for name, head in self.heads.items():
            try:
                head.load_state_dict(state[name])
            except RuntimeError as e:  # shape mismatch
                raise ValueError(f"head {name!r} does not fit the state ({e})") from None

    def training_state(self) -> dict[str, Any]:
        """Everything training changes: networks, optimisers and replays (for a checkpoint;
        loadable with ``torch.load(..., weights_only=True)``)."""
        heads = {}
        for name, head in self.heads.items():
            optims = {k: v.state_dict() for k, v in vars(head).items()
                      if isinstance(v, torch.optim.Optimizer)}  # fmt: skip
            heads[name] = {"net": head.state_dict(), "optim": optims}
        return {"heads": heads, "replays": {k: capture_state(r) for k, r in self.replays.items()}}

    def load_training_state(self, state: dict[str, Any]) -> None:
        """Restore :meth:`training_state` in place, into a learner built the same way."""
        for name, entry in state["heads"].items():
            head = self.heads[name]
            head.load_state_dict(entry["net"])
            for k, opt_state in entry["optim"].items():
                getattr(head, k).load_state_dict(opt_state)
        for name, entry in state["replays"].items():
            restore_state(self.replays[name], entry)
