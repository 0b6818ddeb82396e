"""Learners of the joint channel coding and modulation game (paper, Section "Joint Channel Coding
and Modulation"): one module per method, plus the shared transmitter and receiver networks.

Replay and exploration noise are the package's own (:mod:`effcomm.agents.replay`,
:mod:`effcomm.agents.noise`)."""

from effcomm.agents.coding.autoencoder import AEConfig, AELearner
from effcomm.agents.coding.base import CodingConfig, CodingLearner
from effcomm.agents.coding.ddpg import CodingDDPGConfig, DDPGLearner
from effcomm.agents.coding.networks import Receiver, Transmitter
from effcomm.agents.coding.reinforce import (
    SCHEDULES,
    A2CConfig,
    MessageBaseline,
    ReinforceConfig,
    ReinforceLearner,
    gaussian_log_prob,
)

__all__ = [
    "SCHEDULES",
    "A2CConfig",
    "AEConfig",
    "AELearner",
    "CodingConfig",
    "CodingDDPGConfig",
    "CodingLearner",
    "DDPGLearner",
    "MessageBaseline",
    "Receiver",
    "ReinforceConfig",
    "ReinforceLearner",
    "Transmitter",
    "gaussian_log_prob",
]
