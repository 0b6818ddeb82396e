"""effcomm: joint learning and communication for multi-agent RL over noisy channels."""

__version__ = "0.1.0"
