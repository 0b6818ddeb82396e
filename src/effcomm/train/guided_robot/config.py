"""The guided robot's training configs, and their JSON round trip.

:class:`TrainingSchedule` holds what the joint and the noiseless trainers share (grid, budget,
schedule); :class:`JointConfig` adds the joint learners (paper, Algorithms "robot_bsc" and
"robot_awgn"), :class:`NoiselessConfig` the DQN of separate learning. The defaults are the
paper's; the fidelities' configs are built by :mod:`effcomm.train.guided_robot.recipes`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

from effcomm.agents.ddpg import DDPGConfig
from effcomm.agents.dqn import DQNConfig
from effcomm.agents.exploration import EpsilonSchedule
from effcomm.channels.spec import ChannelSpec
from effcomm.checks import check_int
from effcomm.codes.initial_codes import HAMMING_CODES, INITIAL_CODES

__all__ = [
    "GRID_CHANNEL_KINDS",
    "JointConfig",
    "NoiselessConfig",
    "TrainingSchedule",
    "config_from_dict",
    "config_to_dict",
]

#: the channels of a guided-robot link (point to point, one message a step).
GRID_CHANNEL_KINDS = ("noiseless", "bsc", "awgn", "bn")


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
    #: studies/README.md for why this breaks the co-adaptation deadlock).
    scout_delay_episodes: int = 0
    #: False: the scout keeps its initial code for the whole training and only the guide learns
    #: (to act, and to choose its channel inputs for that receiver and the channel).
    train_scout: bool = True
    #: None: the scout starts from its random network (the paper). True / ``"balanced"``:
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
    scout_init_code: bool | str | None = None
    scout_init_steps: int = 300
    #: the scout network's random initialisation: ``"network"``, its DQN config's
    #: (``scout.init_std``); ``"orthogonal"``, orthogonal weights and zero biases
    #: (:func:`effcomm.agents.nets.orthogonal_init_`), whose greedy decoder of a fresh network
    #: uses more of the 16 moves (studies/README.md, "Both agents learning"). Either is random;
    #: a ``scout_init_code`` is fitted into the network drawn.
    scout_init: str = "network"
    #: what the scout observes: ``"output"``, the channel output ``y`` (the paper); ``"llr"``,
    #: each use's LLR scaled so that ``+-1`` map to ``+-1`` (:meth:`Channel.scaled_llr`: ``y``
    #: itself over AWGN, BSC and the noiseless channel, a burst's large outputs squashed over
    #: bursty noise), a fixed front end of a receiver that knows its channel's statistics.
    scout_input: str = "output"
    #: a noise curriculum (0: none, the paper): over the first ``noise_curriculum`` fraction of
    #: the budget each member's training channel ramps linearly from noiseless to its own (BSC:
    #: ``p_e``; AWGN: the noise variance), then stays there. It changes the channel the agents
    #: learn on, so it is an opt-in column's recipe (``BINARY (CTDE, NOISE CURRICULUM)``), never
    #: the paper's.
    noise_curriculum: float = 0.0
    #: the scout's gradient steps per update of the guide, each on its own minibatch (1: the
    #: paper). More makes the scout a fast follower that keeps up with the guide's code
    #: (studies/README.md, "What selects the code"); an opt-in column's recipe.
    scout_updates: int = 1
    #: alternating best responses after the budget (0: none, the paper): a guide phase, then
    #: this many rounds of a scout phase and a guide phase (:mod:`.alternation`). In a guide
    #: phase the scout is frozen and greedy and the guide learns for
    #: ``alternation_guide_share`` of the budget; in a scout phase the guide is frozen and
    #: greedy and the scout learns, on the frozen guide's value (CTDE), for
    #: ``alternation_scout_share``; the learning agent's epsilon is ``alternation_epsilon``.
    #: A REAL guide learns with its OU noise in its phases and sends its actor's message
    #: without noise when frozen.
    #: It changes what is frozen, so it is an opt-in column's recipe, never the paper's.
    alternation_rounds: int = 0
    alternation_guide_share: float = 0.2
    alternation_scout_share: float = 0.1
    alternation_epsilon: float = 0.05

    def __post_init__(self) -> None:
        super().__post_init__()
        check_int("scout_delay_episodes", self.scout_delay_episodes, 0)
        check_int("scout_updates", self.scout_updates, 1)
        check_int("alternation_rounds", self.alternation_rounds, 0)
        for name in ("alternation_guide_share", "alternation_scout_share"):
            if not 0.0 < getattr(self, name) <= 1.0:
                raise ValueError(f"{name} must be in (0, 1], got {getattr(self, name)!r}")
        if not 0.0 <= self.alternation_epsilon <= 1.0:
            raise ValueError(
                f"alternation_epsilon must be in [0, 1], got {self.alternation_epsilon!r}"
            )
        if self.alternation_rounds and not self.train_scout:
            raise ValueError("alternation_rounds > 0 needs train_scout=True, got train_scout=False")
        if not 0.0 <= self.noise_curriculum <= 1.0:
            raise ValueError(f"noise_curriculum must be in [0, 1], got {self.noise_curriculum!r}")
        if self.noise_curriculum > 0 and any(c.kind not in ("bsc", "awgn") for c in self.channels):
            raise ValueError(
                "noise_curriculum ramps a 'bsc' channel's p_e or an 'awgn' channel's noise "
                f"variance: channels must be 'bsc' or 'awgn', got "
                f"{sorted({c.kind for c in self.channels})}"
            )
        check_int("scout_init_steps", self.scout_init_steps, 0)
        if self.scout_init_code is False:  # the older spelling of None, as stored in run folders
            object.__setattr__(self, "scout_init_code", None)
        if self.guide not in ("binary", "real"):
            raise ValueError(f"guide must be 'binary' or 'real', got {self.guide!r}")
        if self.scout_init not in ("network", "orthogonal"):
            raise ValueError(
                f"scout_init must be 'network' or 'orthogonal', got {self.scout_init!r}"
            )
        if self.scout_target not in ("own", "guide"):
            raise ValueError(f"scout_target must be 'own' or 'guide', got {self.scout_target!r}")
        if self.scout_init_code not in INITIAL_CODES:
            raise ValueError(
                "scout_init_code must be None, True/'balanced' or one of "
                f"{', '.join(map(repr, HAMMING_CODES))}, got {self.scout_init_code!r}"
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
        if self.scout_init_code in HAMMING_CODES and self.M < 7:
            raise ValueError(
                f"scout_init_code={self.scout_init_code!r} needs M >= 7, got M = {self.M}"
            )
        if len(self.channels) < 1:
            raise ValueError("channels must name at least one channel")
        if any(c.kind not in GRID_CHANNEL_KINDS for c in self.channels):
            raise ValueError(
                f"channels must be of the kinds {GRID_CHANNEL_KINDS}, got "
                f"{[c.kind for c in self.channels]}"
            )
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


# ------------------------------------------------------------------------- config round trip
_NESTED = {
    "scout_epsilon": EpsilonSchedule,
    "guide_dqn": DQNConfig,
    "scout": DQNConfig,
    "dqn": DQNConfig,
    "guide_ddpg": DDPGConfig,
    "epsilon": EpsilonSchedule,
}


#: JointConfig fields added after JOINT_REVISION 3, left out of the dict at their (neutral)
#: default: the dict's hash tags a run's checkpoint, so runs in progress resume across the change.
_LATER_FIELDS = (
    "scout_updates",
    "alternation_rounds",
    "alternation_guide_share",
    "alternation_scout_share",
    "alternation_epsilon",
)


def _tuples(v: Any) -> Any:
    return tuple(_tuples(x) for x in v) if isinstance(v, list) else v


def config_to_dict(config: JointConfig | NoiselessConfig) -> dict[str, Any]:
    """JSON-ready dict: every field (but those of ``_LATER_FIELDS`` at their default),
    ``"type"``, and each channel by :meth:`~effcomm.channels.ChannelSpec.to_dict`."""
    d = asdict(config)
    if isinstance(config, JointConfig):
        defaults = {f.name: f.default for f in fields(JointConfig)}
        for name in _LATER_FIELDS:
            if d[name] == defaults[name]:
                del d[name]
    d["type"] = type(config).__name__
    if isinstance(config, JointConfig):
        d["channels"] = [ch.to_dict() for ch in config.channels]
    return d


def config_from_dict(d: dict[str, Any]) -> JointConfig | NoiselessConfig:
    """Inverse of :func:`config_to_dict` (a field missing from an older dict takes its
    default; one unknown to this version is ignored)."""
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
            kw[k] = tuple(ChannelSpec.from_dict(ch) for ch in v)
        else:
            kw[k] = _tuples(v)
    return cls(**kw)
