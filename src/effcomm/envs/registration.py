"""Gymnasium registration of the effcomm environments.

``register_envs()`` is called on ``import effcomm.envs``. It is idempotent.

``import effcomm`` imports this module, so ``gymnasium.make("effcomm/GuidedRobot-v0")`` works
after it; without it, ``gymnasium.make("effcomm.envs:effcomm/GuidedRobot-v0")`` imports the module
itself. (gymnasium >= 1.0 has no plugin entry points.)
"""

from __future__ import annotations

# From the submodule, not the package: gymnasium 0.29 calls plugins while `gymnasium` itself is
# still being imported.
from gymnasium.envs.registration import register, registry

__all__ = ["GUIDED_ROBOT_ID", "register_envs"]

GUIDED_ROBOT_ID = "effcomm/GuidedRobot-v0"


def register_envs() -> None:
    """Register ``effcomm/GuidedRobot-v0`` (once; later calls do nothing)."""
    if GUIDED_ROBOT_ID in registry:
        return
    register(
        id=GUIDED_ROBOT_ID,
        entry_point="effcomm.envs.guided_robot_gym:GuidedRobotGymEnv",
        kwargs={"L": 8, "delta": 0.0, "t_max": 200},
        # The env truncates at its own t_max, so no TimeLimit wrapper on top.
        max_episode_steps=None,
    )
