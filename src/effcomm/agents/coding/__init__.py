"""Learners of the joint channel coding and modulation game (paper, Section "Joint Channel Coding
and Modulation"): one module per method, plus the shared networks, replay and noise."""

from effcomm.agents.coding.autoencoder import AEConfig, AELearner
from effcomm.agents.coding.base import CodingConfig, CodingLearner
from effcomm.agents.coding.ddpg import DDPGConfig, DDPGLearner
from effcomm.agents.coding.networks import Receiver, Transmitter
from effcomm.agents.coding.noise import GaussianNoise, OUNoise, make_noise
from effcomm.agents.coding.reinforce import (
    A2CConfig,
    MessageBaseline,
    ReinforceConfig,
    ReinforceLearner,
    gaussian_log_prob,
)
from effcomm.agents.coding.replay import ReplayBuffer

__all__ = [
    "A2CConfig",
    "AEConfig",
    "AELearner",
    "CodingConfig",
    "CodingLearner",
    "DDPGConfig",
    "DDPGLearner",
    "GaussianNoise",
    "MessageBaseline",
    "OUNoise",
    "Receiver",
    "ReinforceConfig",
    "ReinforceLearner",
    "ReplayBuffer",
    "Transmitter",
    "gaussian_log_prob",
    "make_noise",
]
