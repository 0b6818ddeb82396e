"""effcomm: joint learning and communication for multi-agent RL over noisy channels."""

__version__ = "0.1.0"

# Registers the Gymnasium env "effcomm/GuidedRobot-v0" on `import effcomm`.
import effcomm.envs  # noqa: F401
