"""Fidelity levels: one :class:`Fidelity` owns every budget of a reproduction.

``quick``, ``default`` and ``paper`` change the budget (episodes, batch, evaluation), never what
learns, what is frozen or what an agent observes (docs/design.md, "The fidelity rule"). Each
trainer reads its own budget from here (:attr:`Fidelity.joint`, :attr:`Fidelity.noiseless`,
:attr:`Fidelity.coding`), and the sweeps read the evaluation budget: no fidelity is defined
anywhere else, and a name becomes a :class:`Fidelity` through :func:`get_fidelity`.

This module imports nothing else of effcomm, so trainers and experiments both read it.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "FIDELITIES",
    "CodingBudget",
    "Fidelity",
    "JointBudget",
    "NoiselessBudget",
    "get_fidelity",
]


@dataclass(frozen=True)
class JointBudget:
    """Training budget of the guided robot's joint learners (BINARY, REAL and the teams of
    mdp_convergence), per ensemble member."""

    #: finished training episodes (the paper: 500K).
    episodes: int
    #: also stop after this many env steps (None: no limit). It binds in large-batch budgets:
    #: a member stuck in 200-step episodes would otherwise hold the whole ensemble back.
    env_steps: int | None
    #: parallel episodes (the paper: 1).
    num_envs: int
    #: gradient steps per finished episode (the paper: 1).
    updates_per_episode: float
    #: gradient steps per vector step (a fixed update-to-data ratio in large batches).
    updates_per_step: float
    #: the epsilon schedule's lambda, in finished episodes (the paper: 1000).
    epsilon_decay_episodes: float
    #: the opt-in ``(SCOUT WARM-UP)`` columns' scout stays frozen until its member has finished
    #: this many episodes (the paper's columns' scout learns from the first).
    scout_delay_episodes: int
    #: False: the paper's networks and optimiser settings, one episode at a time. True: the
    #: settings that train fast in large batches (``effcomm.train.guided_robot.recipes``).
    large_batch: bool


@dataclass(frozen=True)
class NoiselessBudget:
    """Training budget of the noiseless DQN of separate learning (HAMMING (HC/RC))."""

    episodes: int
    env_steps: int | None
    num_envs: int
    updates_per_episode: float
    updates_per_step: float
    epsilon_decay_episodes: float
    large_batch: bool


@dataclass(frozen=True)
class CodingBudget:
    """Training budget of one channel-coding learner (DDPG, REINFORCE, A2C, AE)."""

    #: one-step episodes played in all (the paper: 500K).
    episodes: int
    #: episodes played per step (per gradient update).
    batch_size: int
    #: episodes between points of the convergence history (BLER at ``eval_snr_db``).
    eval_every: int
    #: blocks per convergence point (a fixed count, common random numbers across points).
    eval_blocks: int
    #: as :attr:`JointBudget.large_batch` (``effcomm.train.channel_coding.default_config``).
    large_batch: bool


@dataclass(frozen=True)
class Fidelity:
    """Every budget of one fidelity level.

    Attributes:
        name: "quick", "default" or "paper".
        eval_episodes: grid-world evaluation episodes per point (the paper: 10K).
        bler_max_errors: BLER Monte Carlo stops at this many block errors...
        bler_max_blocks: ...or at this many blocks.
        joint_snr_stride: the joint-learning columns of the grid-world SNR sweeps are trained at
            every this-many-th SNR (the others stay empty in the CSV): ``quick`` trains 2 of the
            9 (0 and 23 dB), which keeps bn_grid_world within 10 minutes.
        joint: the joint learners' training budget.
        noiseless: the noiseless DQN's.
        coding: each channel-coding learner's.
    """

    name: str
    eval_episodes: int
    bler_max_errors: int
    bler_max_blocks: int
    joint_snr_stride: int
    joint: JointBudget
    noiseless: NoiselessBudget
    coding: CodingBudget

    def evaluation(self) -> dict[str, int | str]:
        """The evaluation budget alone (part of every sweep point's cache key)."""
        return {
            "name": self.name,
            "eval_episodes": self.eval_episodes,
            "bler_max_errors": self.bler_max_errors,
            "bler_max_blocks": self.bler_max_blocks,
            "joint_snr_stride": self.joint_snr_stride,
        }


# The env-step budget binds in large batches: at 1 update of 256 per vector step of 256 envs, a
# 14-member bsc_grid_world ensemble takes about 2 ms per member-update on one core
# (bench/README.md), so ``quick`` (3M env steps, ~11.7K updates, with the SNR sweeps' joint
# columns at 2 of their 9 SNRs) keeps every figure within 10 minutes on 2 cores, and ``default``
# (12M, every point) within about an hour. ``default`` takes 2 updates per vector step: at 1 the
# guide is not converged at p_e = 0.2 (4.73 steps against 4.48 at 2).
FIDELITIES: dict[str, Fidelity] = {
    "quick": Fidelity(
        "quick",
        eval_episodes=2_000,
        bler_max_errors=200,
        bler_max_blocks=100_000,
        joint_snr_stride=8,
        joint=JointBudget(10**9, 3_000_000, 256, 0.0, 1.0, 2_000.0, 1_000, True),
        noiseless=NoiselessBudget(1_000_000, 10_000_000, 256, 0.0, 1.0, 10_000.0, True),
        coding=CodingBudget(1_000_000, 2_000, 50_000, 20_000, True),
    ),
    "default": Fidelity(
        "default",
        eval_episodes=10_000,
        bler_max_errors=200,
        bler_max_blocks=10_000_000,
        joint_snr_stride=1,
        joint=JointBudget(10**9, 12_000_000, 256, 0.0, 2.0, 20_000.0, 30_000, True),
        noiseless=NoiselessBudget(3_000_000, 12_000_000, 256, 0.0, 1.0, 30_000.0, True),
        coding=CodingBudget(20_000_000, 4_000, 500_000, 50_000, True),
    ),
    # The paper's: 500K episodes one at a time, one update per episode, lambda = 1000.
    "paper": Fidelity(
        "paper",
        eval_episodes=10_000,
        bler_max_errors=200,
        bler_max_blocks=10_000_000,
        joint_snr_stride=1,
        joint=JointBudget(500_000, None, 1, 1.0, 0.0, 1_000.0, 30_000, False),
        noiseless=NoiselessBudget(500_000, None, 1, 1.0, 0.0, 1_000.0, False),
        coding=CodingBudget(500_000, 1, 5_000, 50_000, False),
    ),
}


def get_fidelity(fidelity: str | Fidelity) -> Fidelity:
    """The :class:`Fidelity` of a name (a :class:`Fidelity` is returned as it is).

    Raises:
        ValueError: naming ``fidelity`` and the levels.
    """
    if isinstance(fidelity, Fidelity):
        return fidelity
    if fidelity not in FIDELITIES:
        raise ValueError(f"fidelity must be one of {tuple(FIDELITIES)}, got {fidelity!r}")
    return FIDELITIES[fidelity]
