"""Training the guided-robot agents (paper, Section "Guided Robot with Point-to-Point
Communications"): joint learning (BINARY, REAL) and the noiseless DQN of the separate-learning
baselines.

Modules, in the order the data flows:

- :mod:`.config`: the configs (:class:`JointConfig`, :class:`NoiselessConfig`) and their JSON
  round trip;
- :mod:`.recipes`: a fidelity's budget made into a config (:func:`default_joint_config`);
- :mod:`.observations`: what the agents observe, as the trainers store it;
- :mod:`.loop`: the training loop both trainers share (schedule, updates, checkpoints);
- :mod:`.joint` and :mod:`.noiseless`: the two trainers' agents;
- :mod:`.alternation`: the phases of alternating best responses after a joint team's training
  (``JointConfig.alternation_rounds``, an opt-in column's recipe);
- :mod:`.trained`: the trained agents (:class:`TrainedJoint`, :class:`TrainedNoiseless`);
- :mod:`.run_folder`: a trained run on disk (save, load, evaluate, play).
"""

from effcomm.train.guided_robot.config import (
    JointConfig,
    NoiselessConfig,
    TrainingSchedule,
    config_from_dict,
    config_to_dict,
)
from effcomm.train.guided_robot.joint import train_joint
from effcomm.train.guided_robot.loop import History
from effcomm.train.guided_robot.noiseless import train_noiseless_dqn
from effcomm.train.guided_robot.observations import guide_observation_table
from effcomm.train.guided_robot.recipes import (
    REAL_RECIPES,
    SCOUT_RECIPES,
    default_joint_config,
    default_noiseless_config,
)
from effcomm.train.guided_robot.run_folder import (
    LoadedRun,
    evaluate_run,
    load_trained,
    play_run,
    save_joint,
    save_separation,
)
from effcomm.train.guided_robot.trained import TrainedJoint, TrainedNoiseless

#: Raise a trainer's revision in the change that alters what it computes (its numbers), and
#: only then: the revision, not the config, is part of a sweep point's cache key, so archived
#: points stay valid across unrelated changes (tests/train/test_revisions.py guards it).
#: 2 (2026-12-17): the paper's joint columns train the scout (issue 21), and at `paper` each
#: member updates once per its own episode and stops at its own budget, with a real freeze
#: (:class:`effcomm.agents.optim.EnsembleAdam`) of the members not updating.
#: 3 (2026-12-17): the paper's joint columns' scout learns from the first episode at every
#: fidelity; the warm-up in which it waited (30K episodes at `default`) is the opt-in
#: ``(SCOUT WARM-UP)`` columns' (the fidelity rule: it changed what is frozen).
JOINT_REVISION = 3
NOISELESS_REVISION = 2

__all__ = [
    "JOINT_REVISION",
    "NOISELESS_REVISION",
    "REAL_RECIPES",
    "SCOUT_RECIPES",
    "History",
    "JointConfig",
    "LoadedRun",
    "NoiselessConfig",
    "TrainedJoint",
    "TrainedNoiseless",
    "TrainingSchedule",
    "config_from_dict",
    "config_to_dict",
    "default_joint_config",
    "default_noiseless_config",
    "evaluate_run",
    "guide_observation_table",
    "load_trained",
    "play_run",
    "save_joint",
    "save_separation",
    "train_joint",
    "train_noiseless_dqn",
]
