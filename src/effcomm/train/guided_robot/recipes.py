"""The guided robot's training recipes: a fidelity's budget made into a trainer config.

A budget (:class:`effcomm.fidelity.JointBudget`, :class:`~effcomm.fidelity.NoiselessBudget`)
says how long to train and in what batches; ``large_batch`` budgets also take the network and
optimiser settings that train fast in large batches (``_FAST_DQN``, measured in
studies/README.md). The paper's N(0, 0.01^2) initialisation and 64-64 layers stay the `paper`
default.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

from effcomm.agents.ddpg import DDPGConfig
from effcomm.agents.dqn import DQNConfig
from effcomm.agents.exploration import EpsilonSchedule
from effcomm.channels.spec import ChannelSpec
from effcomm.fidelity import Fidelity, JointBudget, NoiselessBudget, get_fidelity
from effcomm.train.guided_robot.config import JointConfig, NoiselessConfig

__all__ = ["REAL_RECIPES", "SCOUT_RECIPES", "default_joint_config", "default_noiseless_config"]

_FAST_DQN = DQNConfig(init_std=None, batch_size=256, double_q=True)

#: The scout recipes of the joint columns (``default_joint_config(scout_recipe=...)``):
#:
#: - "learning": the paper's. Both agents learn from the team reward from the first episode to
#:   the last, the scout from a random network (no code fitted in), on the raw channel output.
#:   In large batches the scout's random network is orthogonal with zero biases
#:   (``scout_init="orthogonal"``; the `paper` fidelity keeps the paper's N(0, 0.01^2)): measured
#:   at the `default` budget (studies/README.md, "Both agents learning: recipes"), PyTorch's
#:   default init deadlocks at p_e = 0.2 (60.4 steps, 985 of 5,000 episodes at t_max; 4.697 at
#:   p_e = 0.1) and the orthogonal one does not (6.330 / 3.626 with the warm-up below, none at
#:   t_max; 6.594 / 3.821 without it, none at t_max: studies/README.md, "The scout warm-up").
#: - "warm-up": the opt-in ``(SCOUT WARM-UP)`` columns, beyond the paper: "learning", except that
#:   the scout's network stays frozen until its member has finished the fidelity's
#:   ``scout_delay_episodes`` (1K / 30K / 30K at quick / default / paper) while the guide learns
#:   to use the scout's initial decoding; the paper's joint columns ran this way at `quick` and
#:   `default` until 2026-12-17 (docs/design.md).
#: - "hamming": the opt-in ``(HAMMING SCOUT)`` columns, beyond the paper. The scout is fitted to
#:   syndrome decoding of Hamming(7,4) with the HC mapping (nearest-codeword decoding of the
#:   (10,4,4) extension at M = 10) and frozen, and over bursty noise it reads each use's LLR, so
#:   only the guide learns: its best response to a hand-designed receiver that knows the
#:   channel's statistics (studies/README.md, "Joint-learning variants at the `default`
#:   budget": 2.893 / 4.481 steps at p_e = 0.1 / 0.2, level with separation).
#: - "ctde": the opt-in ``(CTDE)`` columns, beyond the paper: "learning", except that the scout
#:   is trained centrally (``scout_target="guide"``: it regresses on the guide's target value
#:   of the next full state, which it never sees when it acts). Measured at the `default`
#:   budget with the 30K-episode warm-up (studies/README.md, "The opt-in CTDE recipe with
#:   today's trainer"): 3.139 / 5.082 steps at p_e = 0.1 / 0.2, against 3.626 / 6.330 of
#:   "warm-up" (seed 0); without the warm-up, as the columns train, 3.148 / 5.324, 3.133 /
#:   4.927 and 3.139 / 5.065 at seeds 0, 1 and 2 (studies/README.md, "The learned versions"
#:   and "What selects the code").
SCOUT_RECIPES = ("learning", "warm-up", "hamming", "ctde")
#: the recipes whose scout waits for the fidelity's ``scout_delay_episodes``: "warm-up", and
#: "hamming", whose scout never learns (the delay changes nothing there and keeps the config,
#: so the cache keys, of its archived points).
_DELAYED = ("warm-up", "hamming")

#: The REAL guide's recipes over the fidelity's DDPG (``default_joint_config(real_recipe=...)``):
#: "paper-ddpg", the paper's networks and targets; "max-target", a 256-256 critic bootstrapped
#: from the best of 16 candidate BPSK words (studies/README.md, "REAL guide variants": level with
#: BINARY at the ``default`` budget in one-member, one-seed runs where "paper-ddpg" is 13-42%
#: worse in awgn_grid_world, at 13-15x BINARY's training time).
REAL_RECIPES: dict[str, dict[str, Any]] = {
    "paper-ddpg": {},
    "max-target": {"candidates": 16, "max_target": True, "critic_hidden": (256, 256)},
}


def _schedule(budget: JointBudget | NoiselessBudget) -> dict[str, Any]:
    """The :class:`~effcomm.train.guided_robot.config.TrainingSchedule` fields a budget sets."""
    return {
        "episodes": budget.episodes,
        "env_steps": budget.env_steps,
        "num_envs": budget.num_envs,
        "updates_per_episode": budget.updates_per_episode,
        "updates_per_step": budget.updates_per_step,
        "epsilon": EpsilonSchedule(decay_episodes=budget.epsilon_decay_episodes),
    }


def _bursty_with_finite_llr(channels: tuple[ChannelSpec, ...]) -> bool:
    """Some channel is bursty, and every bursty one has a finite LLR (a noisy low state)."""
    bursty = [ch for ch in channels if ch.kind == "bn"]
    return bool(bursty) and all(math.isfinite(ch.snr_db) for ch in bursty)


def _hamming_scout(channels: tuple[ChannelSpec, ...], guide: str, M: int) -> dict[str, Any]:
    """The fields of the "hamming" scout recipe (:data:`SCOUT_RECIPES`)."""
    return {
        "scout_init_code": "extended-hamming-hc" if M > 7 else "hamming-hc",
        "scout_init_steps": 1000,
        "train_scout": False,
        # over AWGN the scaled LLR is y itself; over bursts it keeps the fixed scout's soft
        # decoding at least as good as hard decisions (studies/scout_decoders.py). The LLR is
        # that of BPSK inputs: a REAL guide's other amplitudes would be squashed as bursts.
        "scout_input": "llr"
        if guide == "binary" and _bursty_with_finite_llr(channels)
        else "output",
    }


def default_joint_config(
    fidelity: str | Fidelity,
    channels: tuple[ChannelSpec, ...] = (ChannelSpec("bsc", p_e=0.0),),
    deltas: tuple[float, ...] = (0.0,),
    guide: str = "binary",
    M: int = 7,
    seed: int = 0,
    real_recipe: str = "paper-ddpg",
    scout_recipe: str = "learning",
    **overrides: Any,
) -> JointConfig:
    """The joint-learning config of a fidelity (its :attr:`~effcomm.fidelity.Fidelity.joint`
    budget): "paper" is the paper's algorithm (500K episodes, one at a time); "quick" and
    "default" train in large batches. ``scout_recipe`` (one of :data:`SCOUT_RECIPES`) is the
    scout's recipe: "learning", the paper's, at every fidelity; "warm-up", the opt-in scout
    that waits for the fidelity's ``scout_delay_episodes``; "hamming", the opt-in fixed Hamming
    decoder; "ctde", the opt-in centrally trained scout. ``real_recipe`` (a key of
    :data:`REAL_RECIPES`) sets the REAL guide's DDPG options on top; ``overrides`` come last,
    and may not replace ``guide_ddpg`` under another recipe than "paper-ddpg" (it would drop
    it)."""
    budget = get_fidelity(fidelity).joint
    if scout_recipe not in SCOUT_RECIPES:
        raise ValueError(
            f"scout_recipe must be one of {', '.join(SCOUT_RECIPES)}, got {scout_recipe!r}"
        )
    if scout_recipe == "hamming" and M < 7:
        raise ValueError(f"scout_recipe='hamming' decodes Hamming(7,4): M must be >= 7, got {M}")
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
    base = JointConfig(
        guide=guide,
        channels=tuple(channels),
        deltas=tuple(deltas),
        M=M,
        seed=seed,
        scout_delay_episodes=budget.scout_delay_episodes if scout_recipe in _DELAYED else 0,
        **_schedule(budget),
    )
    hamming = _hamming_scout(base.channels, guide, M) if scout_recipe == "hamming" else {}
    if scout_recipe == "ctde":
        base = replace(base, scout_target="guide")
    recipe = REAL_RECIPES[real_recipe]
    if not budget.large_batch:
        base = replace(base, guide_ddpg=replace(base.guide_ddpg, **recipe), **hamming)
        return replace(base, **overrides)
    cfg = replace(
        base,
        # the learning scout's random network: orthogonal, zero biases (PyTorch's default init
        # lets the output biases pick a few moves for every word, and the team deadlocks)
        scout_init="network" if hamming else "orthogonal",
        guide_dqn=_FAST_DQN,
        # the frozen Hamming scout's rate is never used; it keeps the value its archived points
        # were trained with
        scout=replace(_FAST_DQN, lr=1e-4) if hamming else _FAST_DQN,
        lr_final_ratio=0.1,
        guide_ddpg=DDPGConfig(init_std=None, batch_size=256, **recipe),
        learning_starts=1024,
        # in episodes: about 2,000 / (mean episode length) curve points over the budget
        history_every=max(budget.env_steps // 2_000, 1),
        **hamming,
    )
    return replace(cfg, **overrides)


def default_noiseless_config(
    fidelity: str | Fidelity, deltas: tuple[float, ...] = (0.0,), seed: int = 0, **overrides: Any
) -> NoiselessConfig:
    """The noiseless-DQN config of a fidelity (its
    :attr:`~effcomm.fidelity.Fidelity.noiseless` budget, as :func:`default_joint_config`)."""
    budget = get_fidelity(fidelity).noiseless
    base = NoiselessConfig(deltas=tuple(deltas), seed=seed, **_schedule(budget))
    if not budget.large_batch:
        return replace(base, **overrides)
    cfg = replace(
        base,
        dqn=_FAST_DQN,
        lr_final_ratio=0.1,
        learning_starts=1024,
        history_every=max(budget.episodes // 100, 1),
    )
    return replace(cfg, **overrides)
