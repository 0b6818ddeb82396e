"""Environments: vectorised torch cores, PettingZoo modules and a gymnasium registration.

- :class:`GuidedRobotVecEnv`, :class:`ChannelCodingVecEnv`: N parallel episodes in torch, the
  training path.
- ``guided_robot_v0``, ``channel_coding_v0``: PettingZoo AEC/parallel envs built on the cores
  with one env (``from effcomm.envs import guided_robot_v0``; not imported here, so importing
  ``effcomm.envs`` does not import PettingZoo).
- ``gymnasium.make("effcomm/GuidedRobot-v0")``: the noiseless single-agent MDP, registered when
  this package is imported.
"""

from effcomm.envs.channel_coding import ChannelCodingVecEnv
from effcomm.envs.guided_robot import (
    MOVES,
    NEIGHBOURS,
    GuidedRobotVecEnv,
    cell_index,
    cell_position,
    message_index_to_symbols,
)
from effcomm.envs.guided_robot_gym import GuidedRobotGymEnv
from effcomm.envs.registration import GUIDED_ROBOT_ID, register_envs

register_envs()

__all__ = [
    "GUIDED_ROBOT_ID",
    "MOVES",
    "NEIGHBOURS",
    "ChannelCodingVecEnv",
    "GuidedRobotGymEnv",
    "GuidedRobotVecEnv",
    "cell_index",
    "cell_position",
    "message_index_to_symbols",
    "register_envs",
]
