"""Training the guided-robot agents: joint learning (BINARY, REAL) and the noiseless DQN of the
separate-learning baselines (paper, Section "Guided Robot with Point-to-Point Communications",
Algorithms "robot_bsc" and "robot_awgn").

How the paper's algorithm maps onto parallel episodes
-----------------------------------------------------
The paper plays one episode at a time and, after each, makes one gradient step per agent on a
minibatch of 128 from a 100K replay. Here every member of an ensemble of ``K`` models (e.g. the
points of a channel sweep) plays ``num_envs`` episodes at once in its own
:class:`~effcomm.envs.guided_robot.GuidedRobotVecEnv`; all ``K`` models step together with one
batched matmul per layer, and there is no Python loop over episodes.

- **Epsilon** follows the paper's schedule in *finished episodes*: after each vector step a
  member's counter grows by the number of its episodes that ended, and
  ``epsilon = eps_end + (eps_0 - eps_end) exp(-episodes / lambda)`` is per member.
- **Updates**: a credit grows by ``updates_per_episode`` per finished episode (the mean over the
  members) plus ``updates_per_step`` per vector step; whenever it reaches 1 every agent of every
  member takes one gradient step on its own minibatch and soft-updates its target. With
  ``num_envs = 1, updates_per_episode = 1, updates_per_step = 0`` this is exactly the paper's
  schedule. Large-batch settings use ``updates_per_step`` (a fixed update-to-data ratio).
- **Budget**: training stops once every member has finished ``episodes`` episodes, or has made
  ``env_steps`` env steps (all members step together, so they all make the same number), or
  after ``max_seconds``. The ``quick`` and ``default`` budgets are in env steps: a member stuck in
  200-step episodes would otherwise hold the whole ensemble back.
- **Transitions**: the guide stores ``(o1, a1, r, o1', terminated)`` at once (``o1'`` is the
  env's ``final_observation``). The scout's next observation is the *next* channel output, so its
  transition is stored one step later, as in the paper's "if t > 1, store". A truncated episode
  (``t_max``) is not terminal for the guide; for the scout its stored next observation is the
  first message of the next episode (rare after the first episodes; noted, not corrected).
- Guide observations are stored as pair ids ``treasure_cell * L^2 + scout_cell`` and expanded to
  one-hot vectors when sampled, so a 100K replay costs 1.6 MB per model instead of 100 MB.
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

import numpy as np
import torch
from torch import Tensor

from effcomm.agents.ddpg import DDPG, DDPGConfig
from effcomm.agents.dqn import DQN, DQNConfig
from effcomm.agents.exploration import EpsilonSchedule
from effcomm.agents.nets import EnsembleMLP
from effcomm.agents.noise import OUNoise
from effcomm.agents.replay import ReplayBuffer
from effcomm.channels import AWGN, BSC, BurstNoise, Channel, Noiseless
from effcomm.channels.base import bpsk, power_normalize
from effcomm.checks import check_int
from effcomm.envs.guided_robot import GuidedRobotVecEnv, message_index_to_symbols
from effcomm.runs import Checkpointer, MetricsLog, capture_state, restore_state
from effcomm.seeding import sub_seed

__all__ = [
    "FIDELITIES",
    "REAL_RECIPES",
    "ChannelSpec",
    "History",
    "JointConfig",
    "NoiselessConfig",
    "TrainedJoint",
    "TrainedNoiseless",
    "TrainingSchedule",
    "config_from_dict",
    "config_to_dict",
    "default_joint_config",
    "default_noiseless_config",
    "guide_observation_table",
    "train_joint",
    "train_noiseless_dqn",
]

FIDELITIES = ("quick", "default", "paper")
_CHANNEL_KINDS = ("noiseless", "bsc", "awgn", "bn")


@dataclass(frozen=True)
class ChannelSpec:
    """A channel by value, so a config can be saved as JSON and rebuilt.

    ``kind``: "noiseless", "bsc" (``p_e``), "awgn" (``snr_db``) or "bn" (``snr_db`` of the low
    state, ``p_b``, ``sigma_b``).
    """

    kind: str = "noiseless"
    p_e: float = 0.0
    snr_db: float = math.inf
    p_b: float = 0.1
    sigma_b: float = 2.0

    def __post_init__(self) -> None:
        if self.kind not in _CHANNEL_KINDS:
            raise ValueError(f"channel kind must be one of {_CHANNEL_KINDS}, got {self.kind!r}")
        self.build()  # validates the parameters with the channel's own messages

    def build(self) -> Channel:
        """A fresh channel module (its randomness comes from the env's generator)."""
        if self.kind == "bsc":
            return BSC(self.p_e)
        if self.kind == "awgn":
            return AWGN(self.snr_db)
        if self.kind == "bn":
            return BurstNoise(self.snr_db, self.p_b, self.sigma_b)
        return Noiseless()

    @property
    def binary_only(self) -> bool:
        """True when the channel takes +-1 inputs only (BSC)."""
        return self.kind == "bsc"

    def label(self) -> str:
        if self.kind == "bsc":
            return f"BSC(p_e={self.p_e:g})"
        if self.kind == "awgn":
            return f"AWGN({self.snr_db:g} dB)"
        if self.kind == "bn":
            return f"BN({self.snr_db:g} dB, p_b={self.p_b:g})"
        return "noiseless"


@dataclass(frozen=True)
class TrainingSchedule:
    """What the joint and the noiseless trainers share: the grid, the members' transition noise,
    the budget and the schedule. Defaults are the paper's (one episode at a time, one update per
    episode, 500K episodes)."""

    #: transition noise per member (JointConfig: one value is the same for all members;
    #: NoiselessConfig: one member per entry).
    deltas: tuple[float, ...] = (0.0,)
    #: grid side.
    L: int = 8
    #: episode cap.
    t_max: int = 200
    #: epsilon of the DQNs, in finished episodes.
    epsilon: EpsilonSchedule = field(default_factory=EpsilonSchedule)
    #: finished training episodes per member (the paper: 500K).
    episodes: int = 500_000
    #: also stop after this many env steps (transitions) per member, None: no limit. A member
    #: stuck in long episodes then cannot hold the whole ensemble back.
    env_steps: int | None = None
    #: parallel episodes per member (the paper: 1).
    num_envs: int = 1
    #: gradient steps per finished episode (the paper: 1).
    updates_per_episode: float = 1.0
    #: gradient steps per vector step.
    updates_per_step: float = 0.0
    #: transitions per member in the replay before the first update.
    learning_starts: int = 128
    #: learning rates follow a cosine from their configured value down to this fraction of it
    #: over training (1.0: constant, the paper).
    lr_final_ratio: float = 1.0
    #: record the mean training-episode length every this many episodes (the convergence figure).
    history_every: int = 1000
    #: stop after this many seconds of training (None: no limit).
    max_seconds: float | None = None
    #: seed of the weights, the exploration and the envs.
    seed: int = 0

    def __post_init__(self) -> None:
        if not 0.0 < self.lr_final_ratio <= 1.0:
            raise ValueError(f"lr_final_ratio must be in (0, 1], got {self.lr_final_ratio!r}")
        if len(self.deltas) < 1:
            raise ValueError("deltas must have at least one entry")
        for d in self.deltas:
            if not 0.0 <= d <= 1.0:
                raise ValueError(f"deltas entries must be in [0, 1], got {d!r}")
        check_int("L", self.L, 2)
        check_int("t_max", self.t_max, 1)
        check_int("episodes", self.episodes, 1)
        check_int("num_envs", self.num_envs, 1)
        check_int("learning_starts", self.learning_starts, 0)
        check_int("history_every", self.history_every, 1)
        check_int("seed", self.seed, 0)
        if self.updates_per_episode < 0 or self.updates_per_step < 0:
            raise ValueError("updates_per_episode and updates_per_step must be >= 0")
        if self.updates_per_episode == 0 and self.updates_per_step == 0:
            raise ValueError("updates_per_episode or updates_per_step must be > 0")
        if self.max_seconds is not None and not self.max_seconds > 0:
            raise ValueError(f"max_seconds must be > 0 or None, got {self.max_seconds!r}")
        if self.env_steps is not None:
            check_int("env_steps", self.env_steps, 1)


#: scout initial codes that decode a Hamming code (see ``JointConfig.scout_init_code``)
_HAMMING_CODES = (
    "hamming",
    "hamming-hc",
    "extended-hamming",
    "extended-hamming-hc",
    "extended-hamming-ml",
    "extended-hamming-hc-ml",
)


@dataclass(frozen=True)
class JointConfig(TrainingSchedule):
    """Joint learning of acting and communicating: one ensemble of ``K = len(channels)`` teams
    (the schedule fields are :class:`TrainingSchedule`'s)."""

    #: "binary": DQN guide over the 2^M BPSK words; "real": DDPG guide with power normalisation.
    guide: str = "binary"
    #: one channel per ensemble member.
    channels: tuple[ChannelSpec, ...] = (ChannelSpec("bsc", p_e=0.0),)
    #: channel uses per message.
    M: int = 7
    #: guide DQN (``guide="binary"``).
    guide_dqn: DQNConfig = field(default_factory=DQNConfig)
    #: guide DDPG (``guide="real"``).
    guide_ddpg: DDPGConfig = field(default_factory=DDPGConfig)
    #: scout DQN (16 moves, on the channel output).
    scout: DQNConfig = field(default_factory=DQNConfig)
    #: the scout's own epsilon schedule (None: ``epsilon``, as the paper). A scout that explores
    #: less makes the guide's reward less noisy.
    scout_epsilon: EpsilonSchedule | None = None
    #: the scout's regression target. ``"own"``: the paper's independent DQN,
    #: ``r + gamma max_a Q_scout(y', a)`` on the next channel output. ``"guide"``: centralised
    #: training, decentralised execution: ``r + gamma V(s')`` with ``V`` the guide's target value
    #: of the next full state (its double-DQN value, or DDPG's target critic), so that the
    #: scout, which sees only ``y``, does not bootstrap through an aliased observation. The scout
    #: still acts on ``y`` alone.
    scout_target: str = "own"
    #: the scout's network is frozen (it still acts) until *its member* has finished this many
    #: episodes, so the guide first learns to use the scout's initial code (0 in the paper; see
    #: bench/README.md for why this breaks the co-adaptation deadlock).
    scout_delay_episodes: int = 0
    #: False: the scout keeps its initial code for the whole training and only the guide learns
    #: (to act, and to choose its channel inputs for that receiver and the channel).
    train_scout: bool = True
    #: start the scout from a random *balanced* code: before training its Q network is fitted
    #: (``scout_init_steps`` Adam steps) so that its greedy move over the 2^M BPSK words is a
    #: random assignment using every move equally often. A random network uses only 2-10 of the
    #: 16 moves, and moves the initial code lacks hardly ever emerge later (off in the paper).
    #: ``"hamming"``: fit it instead to syndrome decoding of Hamming(7,4) (of the first 7 channel
    #: uses when M > 7) followed by a random permutation of the 16 moves: an RC-like code that
    #: the team then adapts (M >= 7). ``"hamming-hc"``: the same with the HC mapping of moves to
    #: messages instead of a random one. ``"extended-hamming"`` / ``"extended-hamming-hc"``: the
    #: same with nearest-codeword decoding of Hamming(7,4) extended by M - 7 parity bits
    #: (:func:`effcomm.codes.extended_hamming_codebook`; a (10,4,4) code at M = 10), so that
    #: every channel use counts; at M = 7 they equal ``"hamming"`` / ``"hamming-hc"``.
    #: ``"extended-hamming-ml"`` / ``"extended-hamming-hc-ml"``: also fitted, on outputs of each
    #: member's own channel, to maximum-likelihood decoding of that code (AWGN and BN channels).
    scout_init_code: bool | str = False
    scout_init_steps: int = 300
    #: what the scout observes: ``"output"``, the channel output ``y`` (the paper); ``"llr"``,
    #: each use's LLR scaled so that ``+-1`` map to ``+-1`` (:meth:`Channel.scaled_llr`: ``y``
    #: itself over AWGN, BSC and the noiseless channel, a burst's large outputs squashed over
    #: bursty noise), a fixed front end of a receiver that knows its channel's statistics.
    scout_input: str = "output"

    def __post_init__(self) -> None:
        super().__post_init__()
        check_int("scout_delay_episodes", self.scout_delay_episodes, 0)
        check_int("scout_init_steps", self.scout_init_steps, 0)
        if self.guide not in ("binary", "real"):
            raise ValueError(f"guide must be 'binary' or 'real', got {self.guide!r}")
        if self.scout_target not in ("own", "guide"):
            raise ValueError(f"scout_target must be 'own' or 'guide', got {self.scout_target!r}")
        if self.scout_init_code not in (False, True, "balanced", *_HAMMING_CODES):
            raise ValueError(
                "scout_init_code must be False, True/'balanced' or one of "
                f"{', '.join(map(repr, _HAMMING_CODES))}, got {self.scout_init_code!r}"
            )
        if str(self.scout_init_code).endswith("-ml") and any(
            c.kind not in ("awgn", "bn") for c in self.channels
        ):
            raise ValueError(
                f"scout_init_code={self.scout_init_code!r} fits ML decoding of the channel: "
                "channels must be 'awgn' or 'bn' (BSC's ML decoder is 'extended-hamming-hc')"
            )
        if self.scout_input not in ("output", "llr"):
            raise ValueError(f"scout_input must be 'output' or 'llr', got {self.scout_input!r}")
        if self.scout_input == "llr" and any(
            c.kind == "bn" and not math.isfinite(c.snr_db) for c in self.channels
        ):
            raise ValueError(
                "scout_input='llr' needs a finite snr_db on 'bn' channels (the LLR of a "
                "noiseless low state is infinite)"
            )
        if self.scout_init_code in _HAMMING_CODES and self.M < 7:
            raise ValueError(
                f"scout_init_code={self.scout_init_code!r} needs M >= 7, got M = {self.M}"
            )
        if len(self.channels) < 1:
            raise ValueError("channels must name at least one channel")
        if len(self.deltas) not in (1, len(self.channels)):
            raise ValueError(
                f"deltas must have 1 or len(channels) = {len(self.channels)} entries, "
                f"got {len(self.deltas)}"
            )
        if self.guide == "real" and any(c.binary_only for c in self.channels):
            raise ValueError("guide='real' needs real-input channels; BSC takes +-1 symbols")
        check_int("M", self.M, 1, 16)
        if self.guide == "binary" and self.M > 12:
            raise ValueError(f"M must be <= 12 for guide='binary' (2^M outputs), got {self.M}")

    @property
    def num_models(self) -> int:
        return len(self.channels)

    def delta(self, k: int) -> float:
        return self.deltas[0] if len(self.deltas) == 1 else self.deltas[k]

    def member(self, k: int) -> JointConfig:
        """The config of member ``k`` alone."""
        return replace(self, channels=(self.channels[k],), deltas=(self.delta(k),))


@dataclass(frozen=True)
class NoiselessConfig(TrainingSchedule):
    """The DQN of separate learning: the scout's moves learned on the noiseless MDP
    (``effcomm/GuidedRobot-v0``), one ensemble member per ``deltas`` entry (the schedule fields
    are :class:`TrainingSchedule`'s)."""

    dqn: DQNConfig = field(default_factory=DQNConfig)


# ----------------------------------------------------------------------------- fidelity budgets
# Settings that train fast in large batches (bench/README.md has the measurements).
# The paper's N(0, 0.01^2) initialisation and 64-64 layers stay the `paper` default.
_FAST_DQN = DQNConfig(init_std=None, batch_size=256, double_q=True)
#: With M >= 7 the scout of ``quick``/``default`` is a Hamming(7,4) decoder with the HC mapping
#: that stays fixed while the guide learns (``train_scout=False``), and the learning rates decay
#: to 0.1x. Measured at the ``default`` budget (bench/README.md, "Joint-learning variants"): a
#: learning scout, even at this 10x lower rate (used when M < 7), degrades the code at
#: p_e > 0 (3.68 / 10.4 steps at p_e = 0.1 / 0.2 against 2.89 / 4.48 with the fixed scout).
_FAST_SCOUT = replace(_FAST_DQN, lr=1e-4)

#: The REAL guide's recipes over the fidelity's DDPG (``default_joint_config(real_recipe=...)``):
#: "paper-ddpg", the paper's networks and targets; "max-target", a 256-256 critic bootstrapped
#: from the best of 16 candidate BPSK words (bench/README.md, "REAL guide variants": level with
#: BINARY at the ``default`` budget in one-member, one-seed runs where "paper-ddpg" is 13-42%
#: worse in awgn_grid_world, at 13-15x BINARY's training time).
REAL_RECIPES: dict[str, dict[str, Any]] = {
    "paper-ddpg": {},
    "max-target": {"candidates": 16, "max_target": True, "critic_hidden": (256, 256)},
}

#: name -> (episodes, env steps per member, num_envs, updates_per_step, lambda in episodes, scout
#: delay in episodes). The env-step budget binds: at 1 update of 256 per vector step of 256 envs,
#: a 14-member bsc_grid_world ensemble takes about 2 ms per member-update on one core
#: (bench/README.md), so ``quick`` (3M env steps, ~11.7K updates; with the SNR sweeps' joint
#: columns trained at 2 of their 9 SNRs, see ``Fidelity.joint_snr_stride``) keeps every figure
#: within 10 minutes on 2 cores, and ``default`` (12M, every point) within about an hour.
#: ``default`` takes 2 updates per vector step: at 1 the guide is not converged at p_e = 0.2
#: (4.73 steps against 4.48 at 2). ``quick`` is a smoke-level budget.
_JOINT_BUDGETS: dict[str, tuple[int, int, int, float, float, int]] = {
    "quick": (10**9, 3_000_000, 256, 1.0, 2_000.0, 1_000),
    "default": (10**9, 12_000_000, 256, 2.0, 20_000.0, 30_000),
}
_NOISELESS_BUDGETS: dict[str, tuple[int, int, int, float, float]] = {
    "quick": (1_000_000, 10_000_000, 256, 1.0, 10_000.0),
    "default": (3_000_000, 12_000_000, 256, 1.0, 30_000.0),
}


def _check_fidelity(fidelity: str) -> None:
    if fidelity not in FIDELITIES:
        raise ValueError(f"fidelity must be one of {FIDELITIES}, got {fidelity!r}")


def _bursty_with_finite_llr(channels: tuple[ChannelSpec, ...]) -> bool:
    """Some channel is bursty, and every bursty one has a finite LLR (a noisy low state)."""
    bursty = [ch for ch in channels if ch.kind == "bn"]
    return bool(bursty) and all(math.isfinite(ch.snr_db) for ch in bursty)


def default_joint_config(
    fidelity: str,
    channels: tuple[ChannelSpec, ...] = (ChannelSpec("bsc", p_e=0.0),),
    deltas: tuple[float, ...] = (0.0,),
    guide: str = "binary",
    M: int = 7,
    seed: int = 0,
    real_recipe: str = "paper-ddpg",
    **overrides: Any,
) -> JointConfig:
    """The joint-learning config of a fidelity: "paper" is the paper's algorithm (500K episodes,
    one at a time); "quick" and "default" train in large batches with the settings of
    ``_FAST_DQN`` (see the module and bench/README.md). ``real_recipe`` (a key of
    :data:`REAL_RECIPES`) sets the REAL guide's DDPG options on top; ``overrides`` come last,
    and may not replace ``guide_ddpg`` under another recipe than "paper-ddpg" (it would drop it)."""
    _check_fidelity(fidelity)
    if real_recipe not in REAL_RECIPES:
        raise ValueError(
            f"real_recipe must be one of {', '.join(REAL_RECIPES)}, got {real_recipe!r}"
        )
    if real_recipe != "paper-ddpg" and guide != "real":
        raise ValueError(f"real_recipe={real_recipe!r} needs guide='real', got {guide!r}")
    if real_recipe != "paper-ddpg" and "guide_ddpg" in overrides:
        raise ValueError(
            f"real_recipe={real_recipe!r} sets guide_ddpg: give its fields instead of guide_ddpg"
        )
    base = JointConfig(guide=guide, channels=tuple(channels), deltas=tuple(deltas), M=M, seed=seed)
    recipe = REAL_RECIPES[real_recipe]
    if fidelity == "paper":
        base = replace(base, guide_ddpg=replace(base.guide_ddpg, **recipe))
        return replace(base, **overrides)
    episodes, env_steps, num_envs, ups, lam, delay = _JOINT_BUDGETS[fidelity]
    hamming = M >= 7
    cfg = replace(
        base,
        guide_dqn=_FAST_DQN,
        scout=_FAST_SCOUT,
        scout_init_code=("extended-hamming-hc" if M > 7 else "hamming-hc")
        if hamming
        else "balanced",
        train_scout=not hamming,
        # over AWGN the scaled LLR is y itself; over bursts it keeps the fixed scout's soft
        # decoding at least as good as hard decisions (bench/scout_decoders.py). The LLR is that
        # of BPSK inputs: a REAL guide's other amplitudes would be squashed as bursts.
        scout_input="llr" if guide == "binary" and _bursty_with_finite_llr(channels) else "output",
        lr_final_ratio=0.1,
        scout_init_steps=1000,
        guide_ddpg=DDPGConfig(init_std=None, batch_size=256, **recipe),
        epsilon=EpsilonSchedule(decay_episodes=lam),
        episodes=episodes,
        env_steps=env_steps,
        num_envs=num_envs,
        updates_per_episode=0.0,
        updates_per_step=ups,
        learning_starts=1024,
        scout_delay_episodes=delay,
        # in episodes: about 2,000 / (mean episode length) curve points over the budget
        history_every=max(env_steps // 2_000, 1),
    )
    return replace(cfg, **overrides)


def default_noiseless_config(
    fidelity: str, deltas: tuple[float, ...] = (0.0,), seed: int = 0, **overrides: Any
) -> NoiselessConfig:
    """The noiseless-DQN config of a fidelity (as :func:`default_joint_config`)."""
    _check_fidelity(fidelity)
    base = NoiselessConfig(deltas=tuple(deltas), seed=seed)
    if fidelity == "paper":
        return replace(base, **overrides)
    episodes, env_steps, num_envs, ups, lam = _NOISELESS_BUDGETS[fidelity]
    cfg = replace(
        base,
        dqn=_FAST_DQN,
        lr_final_ratio=0.1,
        epsilon=EpsilonSchedule(decay_episodes=lam),
        episodes=episodes,
        env_steps=env_steps,
        num_envs=num_envs,
        updates_per_episode=0.0,
        updates_per_step=ups,
        learning_starts=1024,
        history_every=max(episodes // 100, 1),
    )
    return replace(cfg, **overrides)


# ------------------------------------------------------------------------------------ helpers
def guide_observation_table(L: int, device: str | torch.device = "cpu") -> Tensor:
    """``[L^4, 2 L^2]``: the env's one-hot guide observation of each pair id
    ``treasure_cell * L^2 + scout_cell`` (``[scout | treasure]``)."""
    L2 = L * L
    q = torch.arange(L2 * L2, device=device)
    table = torch.zeros(L2 * L2, 2 * L2, device=device)
    table[q, q % L2] = 1.0
    table[q, L2 + q // L2] = 1.0
    return table


def _pair_ids(env: GuidedRobotVecEnv) -> Tensor:
    """``[N]`` pair ids of the env's current state."""
    return env.treasure_cell * (env.L * env.L) + env.scout_cell


def _pair_ids_of_obs(obs: Tensor, L: int) -> Tensor:
    """``[N, 2 L^2]`` one-hot observations -> ``[N]`` pair ids."""
    L2 = L * L
    return obs[:, L2:].argmax(dim=1) * L2 + obs[:, :L2].argmax(dim=1)


@dataclass
class History:
    """Training curve: ``episodes[p]`` finished episodes and ``steps[p, k]`` the mean length of
    member ``k``'s training episodes that ended since the previous point (the convergence
    figure's Step and steps columns)."""

    episodes: list[int] = field(default_factory=list)
    steps: list[list[float]] = field(default_factory=list)

    def member(self, k: int) -> History:
        return History(list(self.episodes), [[s[k]] for s in self.steps])

    def as_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """``([P], [P, K])`` arrays."""
        return np.asarray(self.episodes, dtype=np.int64), np.asarray(self.steps, dtype=np.float64)


class _Recorder:
    """Accumulates finished-episode lengths per member on device; syncs only at record points."""

    def __init__(self, K: int, every: int) -> None:
        self.every = every
        self.history = History()
        self.total = torch.zeros(K, dtype=torch.long)
        self._len_sum = torch.zeros(K, dtype=torch.float64)
        self._count = torch.zeros(K, dtype=torch.long)
        self._next = every

    def add(self, episode_length: Tensor) -> Tensor:
        """``episode_length: [K, N]`` (0 where not done) -> ``[K]`` episodes finished now."""
        done = episode_length > 0
        finished = done.sum(dim=1)
        self.total += finished
        self._count += finished
        self._len_sum += episode_length.sum(dim=1).double()
        return finished

    def maybe_record(self, mean_total: float) -> None:
        if mean_total >= self._next:
            steps = (self._len_sum / self._count.clamp_min(1)).tolist()
            self.history.episodes.append(round(mean_total))
            self.history.steps.append(steps)
            self._len_sum.zero_()
            self._count.zero_()
            self._next = (math.floor(mean_total / self.every) + 1) * self.every


def _progress(
    cfg: TrainingSchedule, mean_total: float, elapsed: float, env_steps: int = 0
) -> float:
    """Fraction of the budget used: episodes, env steps or wall time, whichever is furthest."""
    frac = mean_total / cfg.episodes
    if cfg.env_steps is not None:
        frac = max(frac, env_steps / cfg.env_steps)
    if cfg.max_seconds is not None:
        frac = max(frac, elapsed / cfg.max_seconds)
    return min(frac, 1.0)


def _set_lr(optimizers: list[tuple[torch.optim.Optimizer, float]], ratio: float, frac: float):
    """Cosine decay from each optimiser's base lr to ``ratio`` times it."""
    if ratio == 1.0:
        return
    scale = ratio + (1.0 - ratio) * 0.5 * (1.0 + math.cos(math.pi * frac))
    for opt, base in optimizers:
        for g in opt.param_groups:
            g["lr"] = base * scale


def _decode_words(kind: str, words: Tensor) -> Tensor:
    """``[W]`` the message (0..15) that a Hamming kind's decoder gives each BPSK word
    ``words: [W, M]``."""
    from effcomm.codes import Hamming74, extended_hamming_codebook, nearest_codeword

    if kind.startswith("extended"):
        return nearest_codeword((words < 0).long(), extended_hamming_codebook(words.shape[1]))
    return Hamming74().decode_hard_symbols(words[:, :7])


def _message_moves(kind: str, K: int, A: int, gen: torch.Generator) -> Tensor:
    """``[K, 16]`` each member's move for each message: the HC mapping, or a random one."""
    from effcomm.codes import hc_mapping

    if "-hc" in kind:
        return hc_mapping().message_to_move.expand(K, -1).clone()
    return torch.stack([torch.randperm(A, generator=gen) for _ in range(K)])


def _initial_code(kind: bool | str, words: Tensor, K: int, A: int, gen) -> Tensor:
    """``[K, W]`` the move each of the ``W`` words should decode to, per member."""
    W = words.shape[0]
    if kind in _HAMMING_CODES:
        return _message_moves(kind, K, A, gen)[:, _decode_words(kind, words)]
    perm = torch.stack([torch.randperm(W, generator=gen) for _ in range(K)])  # [K, W]
    return perm % A  # balanced: each move W / A times (when A divides W)


def _ml_samples(
    channels: list[Channel], symbols: Tensor, batch: int, gen: torch.Generator
) -> tuple[Tensor, Tensor]:
    """Codewords through each member's channel, and what the channel's ML decoder makes of them.

    Args:
        channels: ``K`` channels (with ``log_likelihood``).
        symbols: ``[16, M]`` the code's BPSK codewords.

    Returns:
        ``y: [K, batch, M]`` channel outputs and ``[K, batch]`` their ML-decoded messages.
    """
    ys, decoded = [], []
    for ch in channels:
        message = torch.randint(0, symbols.shape[0], (batch,), generator=gen)
        ch.reset(generator=gen)
        y = ch(symbols[message], generator=gen)
        ys.append(y)
        decoded.append(ch.log_likelihood(y, symbols).argmax(-1))
    return torch.stack(ys), torch.stack(decoded)


def _scout_view(channels: list[Channel], y: Tensor, scout_input: str) -> Tensor:
    """What the scouts observe of ``y: [K, N, M]``, member ``k`` through ``channels[k]``
    (see ``JointConfig.scout_input``)."""
    if scout_input == "output":
        return y
    return torch.stack([ch.scaled_llr(y[k]) for k, ch in enumerate(channels)])


def _fit_initial_code(
    scout: DQN,
    words: Tensor,
    kind: bool | str,
    steps: int,
    gen: torch.Generator,
    channels: list[Channel] | None = None,
    scout_input: str = "output",
) -> None:
    """Fit ``scout.q`` (and copy it to the target) so that each word of ``words: [W, M]`` is
    greedily decoded to its move of :func:`_initial_code`: Q = 0 for that move, -1 for the
    others. The ``-ml`` kinds add, at every step, 512 codewords sent through each member's
    channel (``channels``), labelled with the move of their maximum-likelihood decoding: a fit at
    the words alone leaves the network's answer to channel outputs far from +-1 (noise bursts)
    to chance."""
    K, A = scout.num_models, scout.num_actions
    if kind in _HAMMING_CODES:
        moves = _message_moves(kind, K, A, gen)  # [K, 16]
        code = moves[:, _decode_words(kind, words)]  # as _initial_code, keeping ``moves``
    else:
        code = _initial_code(kind, words, K, A, gen)
    ml = isinstance(kind, str) and kind.endswith("-ml")
    if ml:
        from effcomm.codes import extended_hamming_codebook

        symbols = 1.0 - 2.0 * extended_hamming_codebook(words.shape[1]).float()  # [16, M]
    W = words.shape[0]
    target = torch.full((K, W, A), -1.0).scatter_(2, code.unsqueeze(-1), 0.0)
    x = words.expand(K, -1, -1)
    opt = torch.optim.Adam(scout.q.parameters(), lr=3e-3)
    for _ in range(steps):
        xs, ts = x, target
        if ml:
            y, message = _ml_samples(channels, symbols, 512, gen)
            y = _scout_view(channels, y, scout_input)
            move = moves.gather(1, message)  # [K, 512]
            t_y = torch.full((K, y.shape[1], A), -1.0).scatter_(2, move.unsqueeze(-1), 0.0)
            xs, ts = torch.cat([x, y], 1), torch.cat([target, t_y], 1)
        loss = (scout.q(xs) - ts).pow(2).mean(dim=(1, 2)).sum()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
    scout.q_target.load_state_dict(scout.q.state_dict())


def _updates_due(credit: float, finished_mean: float, cfg: TrainingSchedule) -> tuple[int, float]:
    credit += cfg.updates_per_step + cfg.updates_per_episode * finished_mean
    n = int(credit)
    return n, credit - n


# ------------------------------------------------------------------------------ trained agents
@dataclass
class TrainedJoint:
    """A trained guide/scout ensemble (``K`` members, one per channel of the config).

    ``trained[k]`` is member ``k`` alone; :meth:`act` (one member) is the greedy chain
    guide -> ``env.transmit`` -> scout, usable with :func:`effcomm.evaluation.episode_lengths`.

    Attributes:
        config: the training config.
        guide: ``"binary"``: the guide's Q network ``[K, N, 2L^2] -> [K, N, 2^M]``; ``"real"``:
            its actor ``[K, N, 2L^2] -> [K, N, M]`` (normalised after).
        scout: the scout's Q network ``[K, N, M] -> [K, N, 16]``.
        history: training curve.
        wall_seconds: training time.
        env_steps: vector steps per member times ``num_envs`` (transitions per member).
        updates: gradient steps per agent.
    """

    config: JointConfig
    guide: EnsembleMLP
    scout: EnsembleMLP
    history: History = field(default_factory=History)
    wall_seconds: float = 0.0
    env_steps: int = 0
    updates: int = 0

    def __post_init__(self) -> None:
        self._obs_table = guide_observation_table(self.config.L)
        self._symbols = message_index_to_symbols(torch.arange(2**self.config.M), self.config.M)
        self._views = [spec.build() for spec in self.config.channels]

    def __len__(self) -> int:
        return self.config.num_models

    def __getitem__(self, k: int) -> TrainedJoint:
        if not 0 <= k < len(self):
            raise IndexError(f"member {k} out of range for {len(self)} members")
        return TrainedJoint(
            self.config.member(k),
            self.guide.member(k),
            self.scout.member(k),
            self.history.member(k),
            self.wall_seconds,
            self.env_steps,
            self.updates,
        )

    def _single(self) -> None:
        if len(self) != 1:
            raise ValueError(f"act() needs one member; index the {len(self)}-member ensemble")

    def make_env(self, num_envs: int, seed: int | None = None) -> GuidedRobotVecEnv:
        """A fresh env of this member's setting (channel, delta, L, M, t_max)."""
        self._single()
        c = self.config
        return GuidedRobotVecEnv(
            num_envs,
            L=c.L,
            delta=c.delta(0),
            t_max=c.t_max,
            M=c.M,
            channel=c.channels[0].build(),
            guide_inputs=c.guide,
            seed=seed,
        )

    @torch.no_grad()
    def message(self, env: GuidedRobotVecEnv) -> Tensor:
        """The greedy guide's messages ``[N, M]`` for the env's current state."""
        self._single()
        obs = self._obs_table.index_select(0, _pair_ids(env).cpu())[None]  # [1, N, 2L^2]
        out = self.guide(obs)[0]
        if self.config.guide == "binary":
            return self._symbols.index_select(0, out.argmax(dim=-1)).to(env.device)
        return power_normalize(out).to(env.device)

    @torch.no_grad()
    def decode(self, y: Tensor) -> Tensor:
        """The greedy scout's moves ``[N]`` for channel outputs ``y: [N, M]`` (seen through its
        front end, ``config.scout_input``)."""
        self._single()
        obs = _scout_view(self._views, y.cpu()[None].float(), self.config.scout_input)
        return self.scout(obs)[0].argmax(dim=-1).to(y.device)

    def act(self, env: GuidedRobotVecEnv) -> Tensor:
        """One greedy step of the chain: ``[N]`` moves (calls ``env.transmit``)."""
        return self.decode(env.transmit(self.message(env)))

    def state(self) -> dict[str, dict[str, Tensor]]:
        """The networks' state dicts (for :func:`effcomm.train.checkpoint.save_run`)."""
        return {"guide": self.guide.state_dict(), "scout": self.scout.state_dict()}


@dataclass
class TrainedNoiseless:
    """The noiseless DQN of separate learning, ``K = len(config.deltas)`` members.

    Attributes:
        config: the training config.
        q: Q network ``[K, N, 2L^2] -> [K, N, 16]``.
        tables: ``[K, L^2, L^2]`` long greedy moves indexed ``[treasure_cell, scout_cell]``
            (the ``policy`` of :class:`~effcomm.baselines.HammingSeparation`).
    """

    config: NoiselessConfig
    q: EnsembleMLP
    tables: Tensor
    history: History = field(default_factory=History)
    wall_seconds: float = 0.0
    env_steps: int = 0
    updates: int = 0

    def table(self, k: int = 0) -> Tensor:
        """``[L^2, L^2]`` policy table of member ``k``."""
        return self.tables[k]


@torch.no_grad()
def _policy_tables(q: EnsembleMLP, L: int) -> Tensor:
    obs = guide_observation_table(L)  # [L^4, 2L^2], row = treasure * L^2 + scout
    moves = q(obs.expand(q.num_models, -1, -1)).argmax(dim=-1)  # [K, L^4]
    return moves.reshape(q.num_models, L * L, L * L)


# ------------------------------------------------------------------------------------ training
def train_joint(
    config: JointConfig,
    progress: Any = None,
    checkpoint: Checkpointer | None = None,
    metrics: MetricsLog | None = None,
) -> TrainedJoint:
    """Train ``K`` guide/scout teams side by side (Algorithms "robot_bsc" / "robot_awgn").

    Args:
        config: see :class:`JointConfig` and the module docstring for the schedule.
        progress: optional ``progress(episodes_done, seconds, snapshot)`` called at each history
            point; ``snapshot()`` returns a copy of the agents trained so far (time spent in the
            callback is not counted as training time).
        checkpoint: saves the whole training state (networks, optimisers, replays, envs and
            their channels, generators) periodically and resumes from it: an interrupted run
            continues bit for bit on CPU (give it a tag that identifies the config).
        metrics: logs, at each history point, the members' mean training-episode length,
            epsilon, updates and training seconds.

    Returns:
        :class:`TrainedJoint` with the online networks.
    """
    c = config
    K, N, L, M = c.num_models, c.num_envs, c.L, c.M
    L2 = L * L
    binary = c.guide == "binary"
    gen = torch.Generator().manual_seed(sub_seed(c.seed, "agents"))
    envs = []
    for k in range(K):
        ch = c.channels[k].build()
        envs.append(
            GuidedRobotVecEnv(
                N, L, c.delta(k), c.t_max, M, ch, c.guide, seed=sub_seed(c.seed, "env", k)
            )
        )
    obs_table = guide_observation_table(L)
    symbols = message_index_to_symbols(torch.arange(2**M), M)  # [2^M, M]
    if binary:
        guide: DQN | DDPG = DQN(2 * L2, 2**M, c.guide_dqn, K, gen)
        gcfg_batch, gcap = c.guide_dqn.batch_size, c.guide_dqn.replay_capacity
        action_field = ((), torch.long)
    else:
        guide = DDPG(2 * L2, M, c.guide_ddpg, K, gen)
        gcfg_batch, gcap = c.guide_ddpg.batch_size, c.guide_ddpg.replay_capacity
        action_field = ((M,), torch.float32)
        ou = OUNoise((K, N, M), c.guide_ddpg.ou_theta, c.guide_ddpg.ou_sigma, generator=gen)
    scout = DQN(M, GuidedRobotVecEnv.num_moves, c.scout, K, gen)
    views = [spec.build() for spec in c.channels]  # the scouts' front ends, not the envs'
    if c.scout_init_code:
        _fit_initial_code(scout, symbols, c.scout_init_code, c.scout_init_steps, gen, views,
                          c.scout_input)  # fmt: skip
    if binary:
        opts = [(guide.optimizer, c.guide_dqn.lr)]
    else:
        opts = [
            (guide.actor_opt, c.guide_ddpg.actor_lr),
            (guide.critic_opt, c.guide_ddpg.critic_lr),
        ]
    opts.append((scout.optimizer, c.scout.lr))
    gbuf = ReplayBuffer(
        gcap,
        {"q": ((), torch.long), "action": action_field, "reward": ((), torch.float32),
         "next_q": ((), torch.long), "done": ((), torch.bool)},
        K,
    )  # fmt: skip
    central = c.scout_target == "guide"
    next_field = {"next_q": ((), torch.long)} if central else {"next_obs": ((M,), torch.float32)}
    sbuf = ReplayBuffer(
        c.scout.replay_capacity,
        {"obs": ((M,), torch.float32), "action": ((), torch.long),
         "reward": ((), torch.float32), **next_field, "done": ((), torch.bool)},
        K,
    )  # fmt: skip

    for env in envs:
        env.reset()
    rec = _Recorder(K, c.history_every)

    def snapshot(seconds: float) -> TrainedJoint:
        net = guide.q if binary else guide.actor
        return TrainedJoint(
            c, copy.deepcopy(net), copy.deepcopy(scout.q), copy.deepcopy(rec.history),
            seconds, steps * N, updates,
        )  # fmt: skip

    pending: tuple[Tensor, Tensor, Tensor, Tensor] | None = None
    guide_rng = {} if binary else {"generator": gen}  # DDPG's candidate words
    credit, updates, steps = 0.0, 0, 0
    start = time.perf_counter()

    def train_state() -> dict[str, Any]:
        return {
            "guide": guide.state_dict(), "scout": scout.state_dict(),
            "optimizers": [o.state_dict() for o, _ in opts],
            "gbuf": capture_state(gbuf), "sbuf": capture_state(sbuf), "rec": capture_state(rec),
            "envs": [capture_state(e) for e in envs], "gen": gen.get_state(),
            "ou": None if binary else capture_state(ou),
            "pending": None if pending is None else list(pending),
            "credit": credit, "updates": updates, "steps": steps,
            "seconds": time.perf_counter() - start,
            "metrics": None if metrics is None else metrics.state(),
        }  # fmt: skip

    saved = None if checkpoint is None else checkpoint.load()
    if saved is not None:
        guide.load_state_dict(saved["guide"])
        scout.load_state_dict(saved["scout"])
        for (opt, _), sd in zip(opts, saved["optimizers"], strict=True):
            opt.load_state_dict(sd)
        for obj, key in ((gbuf, "gbuf"), (sbuf, "sbuf"), (rec, "rec")):
            restore_state(obj, saved[key])
        if not binary:
            restore_state(ou, saved["ou"])
        pending = None if saved["pending"] is None else tuple(saved["pending"])
        credit, updates, steps, seconds = _restore_loop(saved, envs, gen, metrics)
        start -= seconds
    while True:
        q = torch.stack([_pair_ids(e) for e in envs])  # [K, N]
        o1 = obs_table[q]  # [K, N, 2L^2]
        eps = c.epsilon(rec.total)  # [K]
        eps_scout = eps if c.scout_epsilon is None else c.scout_epsilon(rec.total)
        if binary:
            a1 = guide.act(o1, eps, gen)  # [K, N]
            msg = symbols[a1]  # [K, N, M]
        else:
            with torch.no_grad():
                msg = guide.message(o1, ou.sample())
            if c.guide_ddpg.candidates:  # epsilon-greedy over the BPSK words
                flip = torch.rand(K, N, generator=gen) < eps[:, None]
                words = bpsk(torch.randint(0, 2, (K, N, M), generator=gen))
                msg = torch.where(flip[..., None], words, msg)
            a1 = msg
        y = torch.stack([e.transmit(msg[k]) for k, e in enumerate(envs)])  # [K, N, M]
        y = _scout_view(views, y, c.scout_input)
        if pending is not None:
            sbuf.add(obs=pending[0], action=pending[1], reward=pending[2], next_obs=y,
                     done=pending[3])  # fmt: skip
        a2 = scout.act(y, eps_scout, gen)  # [K, N]
        out = [e.step(a2[k]) for k, e in enumerate(envs)]
        reward = torch.stack([o[1] for o in out])
        term = torch.stack([o[2] for o in out])
        next_q = torch.stack([_pair_ids_of_obs(o[4]["final_observation"], L) for o in out])
        ep_len = torch.stack([o[4]["episode_length"] for o in out])  # [K, N]
        gbuf.add(q=q, action=a1, reward=reward, next_q=next_q, done=term)
        if not c.train_scout:
            pass  # a fixed scout never samples its replay
        elif central:  # the scout's transition is complete now: its target needs only s'
            sbuf.add(obs=y, action=a2, reward=reward, next_q=next_q, done=term)
        else:
            pending = (y, a2, reward, term)
        if not binary:
            ou.reset(ep_len > 0)
        steps += 1
        finished = rec.add(ep_len)
        n_up, credit = _updates_due(credit, float(finished.double().mean()), c)
        scout_on = (rec.total >= c.scout_delay_episodes) & c.train_scout  # [K], per member
        frac = _progress(
            c, float(rec.total.double().mean()), time.perf_counter() - start, steps * N
        )
        _set_lr(opts, c.lr_final_ratio, frac)
        if len(gbuf) >= max(c.learning_starts, 1) and (len(sbuf) >= 1 or not c.train_scout):
            for _ in range(n_up):
                b = gbuf.sample(gcfg_batch, gen)
                guide.update(obs_table[b["q"]], b["action"], b["reward"],
                             obs_table[b["next_q"]], b["done"], **guide_rng)  # fmt: skip
                if bool(scout_on.any()):
                    s = sbuf.sample(c.scout.batch_size, gen)
                    active = None if bool(scout_on.all()) else scout_on
                    if central:
                        y_t = guide.td_target(s["reward"], obs_table[s["next_q"]], s["done"],
                                              **guide_rng)  # fmt: skip
                        scout.update(s["obs"], s["action"], s["reward"], None, s["done"],
                                     active, target=y_t)  # fmt: skip
                    else:
                        scout.update(s["obs"], s["action"], s["reward"], s["next_obs"],
                                     s["done"], active)  # fmt: skip
                updates += 1
        mean_total = float(rec.total.double().mean())
        before = len(rec.history.episodes)
        rec.maybe_record(mean_total)
        elapsed = time.perf_counter() - start
        if len(rec.history.episodes) > before:
            # callback time is not training time
            used = _progress(c, mean_total, elapsed, steps * N)
            start += _report(rec, mean_total, eps, updates, elapsed, used, metrics, progress,
                             snapshot)  # fmt: skip
        if checkpoint is not None:
            checkpoint.maybe_save(steps, train_state)
        if _budget_spent(c, rec, steps * N, elapsed):
            break
    return snapshot(time.perf_counter() - start)


def train_noiseless_dqn(
    config: NoiselessConfig,
    progress: Any = None,
    checkpoint: Checkpointer | None = None,
    metrics: MetricsLog | None = None,
) -> TrainedNoiseless:
    """Train the DQN of separate learning on the noiseless MDP, ``K = len(deltas)`` side by side.

    The MDP is ``effcomm/GuidedRobot-v0`` (its vectorised core, a
    :class:`~effcomm.envs.guided_robot.GuidedRobotVecEnv` stepped without a channel). The
    schedule, ``progress``, ``checkpoint`` (bit-for-bit resume on CPU) and ``metrics`` are those
    of :func:`train_joint`.

    Returns:
        :class:`TrainedNoiseless`; ``.tables[k]`` is the ``[L^2, L^2]`` greedy move table to pass
        to :class:`~effcomm.baselines.HammingSeparation`.
    """
    c = config
    K, N, L = len(c.deltas), c.num_envs, c.L
    gen = torch.Generator().manual_seed(sub_seed(c.seed, "agents"))
    envs = [
        GuidedRobotVecEnv(N, L, d, c.t_max, seed=sub_seed(c.seed, "env", k))
        for k, d in enumerate(c.deltas)
    ]
    obs_table = guide_observation_table(L)
    dqn = DQN(2 * L * L, GuidedRobotVecEnv.num_moves, c.dqn, K, gen)
    buf = ReplayBuffer(
        c.dqn.replay_capacity,
        {"q": ((), torch.long), "action": ((), torch.long), "reward": ((), torch.float32),
         "next_q": ((), torch.long), "done": ((), torch.bool)},
        K,
    )  # fmt: skip
    for env in envs:
        env.reset()
    rec = _Recorder(K, c.history_every)
    credit, updates, steps = 0.0, 0, 0

    def snapshot(seconds: float) -> TrainedNoiseless:
        q_net = copy.deepcopy(dqn.q)
        return TrainedNoiseless(
            c, q_net, _policy_tables(q_net, L), copy.deepcopy(rec.history), seconds,
            steps * N, updates,
        )  # fmt: skip

    start = time.perf_counter()

    def train_state() -> dict[str, Any]:
        return {
            "dqn": dqn.state_dict(), "optimizer": dqn.optimizer.state_dict(),
            "buf": capture_state(buf), "rec": capture_state(rec),
            "envs": [capture_state(e) for e in envs], "gen": gen.get_state(),
            "credit": credit, "updates": updates, "steps": steps,
            "seconds": time.perf_counter() - start,
            "metrics": None if metrics is None else metrics.state(),
        }  # fmt: skip

    saved = None if checkpoint is None else checkpoint.load()
    if saved is not None:
        dqn.load_state_dict(saved["dqn"])
        dqn.optimizer.load_state_dict(saved["optimizer"])
        restore_state(buf, saved["buf"])
        restore_state(rec, saved["rec"])
        credit, updates, steps, seconds = _restore_loop(saved, envs, gen, metrics)
        start -= seconds
    while True:
        q = torch.stack([_pair_ids(e) for e in envs])
        eps = c.epsilon(rec.total)  # [K]
        a = dqn.act(obs_table[q], eps, gen)
        out = [e.step(a[k]) for k, e in enumerate(envs)]
        reward = torch.stack([o[1] for o in out])
        term = torch.stack([o[2] for o in out])
        next_q = torch.stack([_pair_ids_of_obs(o[4]["final_observation"], L) for o in out])
        buf.add(q=q, action=a, reward=reward, next_q=next_q, done=term)
        steps += 1
        finished = rec.add(torch.stack([o[4]["episode_length"] for o in out]))
        n_up, credit = _updates_due(credit, float(finished.double().mean()), c)
        _set_lr(
            [(dqn.optimizer, c.dqn.lr)],
            c.lr_final_ratio,
            _progress(c, float(rec.total.double().mean()), time.perf_counter() - start, steps * N),
        )
        if len(buf) >= max(c.learning_starts, 1):
            for _ in range(n_up):
                b = buf.sample(c.dqn.batch_size, gen)
                dqn.update(obs_table[b["q"]], b["action"], b["reward"],
                           obs_table[b["next_q"]], b["done"])  # fmt: skip
                updates += 1
        mean_total = float(rec.total.double().mean())
        before = len(rec.history.episodes)
        rec.maybe_record(mean_total)
        elapsed = time.perf_counter() - start
        if len(rec.history.episodes) > before:
            # callback time is not training time
            used = _progress(c, mean_total, elapsed, steps * N)
            start += _report(rec, mean_total, eps, updates, elapsed, used, metrics, progress,
                             snapshot)  # fmt: skip
        if checkpoint is not None:
            checkpoint.maybe_save(steps, train_state)
        if _budget_spent(c, rec, steps * N, elapsed):
            break
    return snapshot(time.perf_counter() - start)


def _report(
    rec: _Recorder,
    mean_total: float,
    eps: Tensor,
    updates: int,
    elapsed: float,
    used: float,
    metrics: MetricsLog | None,
    progress: Any,
    snapshot: Any,
) -> float:
    """At a new history point: log it to ``metrics`` (``budget_used`` is ``used``, the fraction
    of the training budget spent, read by ``effcomm status``) and call ``progress``. Returns the
    seconds the callback took."""
    if metrics is not None:
        metrics.log(
            round(mean_total),
            mean_steps=float(np.mean(rec.history.steps[-1])),
            epsilon=float(eps.mean()),
            updates=updates,
            train_seconds=elapsed,
            budget_used=used,
        )
    if progress is None:
        return 0.0
    t_cb = time.perf_counter()
    progress(round(mean_total), elapsed, lambda: snapshot(elapsed))
    return time.perf_counter() - t_cb


def _restore_loop(
    saved: dict[str, Any], envs: list[GuidedRobotVecEnv], gen: torch.Generator,
    metrics: MetricsLog | None,
) -> tuple[float, int, int, float]:  # fmt: skip
    """Restore the envs, the generator and the metrics of a checkpoint; returns its
    ``(credit, updates, steps, seconds)``."""
    for env, st in zip(envs, saved["envs"], strict=True):
        restore_state(env, st)
    gen.set_state(saved["gen"])
    if metrics is not None and saved["metrics"] is not None:
        metrics.load_state(saved["metrics"])
    return saved["credit"], saved["updates"], saved["steps"], saved["seconds"]


def _budget_spent(c: TrainingSchedule, rec: _Recorder, env_steps: int,
                  elapsed: float) -> bool:  # fmt: skip
    """Whether every member has its episodes, or the env steps or seconds are spent."""
    if int(rec.total.min()) >= c.episodes:
        return True
    if c.env_steps is not None and env_steps >= c.env_steps:
        return True
    return c.max_seconds is not None and elapsed >= c.max_seconds


# ------------------------------------------------------------------------- config round trip
_NESTED = {
    "scout_epsilon": EpsilonSchedule,
    "guide_dqn": DQNConfig,
    "scout": DQNConfig,
    "dqn": DQNConfig,
    "guide_ddpg": DDPGConfig,
    "epsilon": EpsilonSchedule,
}


def _tuples(v: Any) -> Any:
    return tuple(_tuples(x) for x in v) if isinstance(v, list) else v


#: fields added after results were stored: left out of a config's dict at their default, so
#: that the stored results keep their config hash.
_LATE_FIELDS: tuple[tuple[tuple[str, ...], Any], ...] = (
    (("scout_input",), "output"),
    (("guide_ddpg", "noise_on"), "actor"),
    (("guide_ddpg", "candidates"), 0),
    (("guide_ddpg", "action_layer"), 0),
    (("guide_ddpg", "critic_hidden"), None),
    (("guide_ddpg", "max_target"), False),
)


def config_to_dict(config: JointConfig | NoiselessConfig) -> dict[str, Any]:
    """JSON-ready dict (``inf`` becomes the string "inf")."""
    d = asdict(config)
    d["type"] = type(config).__name__
    for path, default in _LATE_FIELDS:
        *parents, name = path
        node = d
        for key in parents:
            node = node.get(key) or {}
        if name in node and node[name] == default:
            del node[name]
    for ch in d.get("channels", []):
        if math.isinf(ch["snr_db"]):
            ch["snr_db"] = "inf"
    return d


def config_from_dict(d: dict[str, Any]) -> JointConfig | NoiselessConfig:
    """Inverse of :func:`config_to_dict`."""
    d = dict(d)
    cls = {"JointConfig": JointConfig, "NoiselessConfig": NoiselessConfig}[d.pop("type")]
    names = {f.name for f in fields(cls)}
    kw: dict[str, Any] = {}
    for k, v in d.items():
        if k not in names:
            continue
        if k in _NESTED and v is not None:
            sub = {kk: _tuples(vv) for kk, vv in v.items()}
            kw[k] = _NESTED[k](**sub)
        elif k == "channels":
            kw[k] = tuple(ChannelSpec(**{**ch, "snr_db": float(ch["snr_db"])}) for ch in v)
        else:
            kw[k] = _tuples(v)
    return cls(**kw)
