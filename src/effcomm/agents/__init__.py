"""Learning agents: the paper's networks and the algorithms built on them."""

from effcomm.agents.nets import PAPER_HIDDEN, PAPER_INIT_STD, mlp

__all__ = ["PAPER_HIDDEN", "PAPER_INIT_STD", "mlp"]
