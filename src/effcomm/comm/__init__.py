"""The general framework: noisy communication for any PettingZoo game, and learning on it.

- :func:`with_noisy_comm` / :func:`with_noisy_comm_aec`: wrap a PettingZoo env so that each
  agent's action gains a message and each observation gains what the channel delivers (paper,
  Section "Problem Formulation"), over a topology of links (:mod:`effcomm.comm.topology`).
- :mod:`effcomm.comm.train`: independent learners with an action head and a message head.
- :func:`load_run`: a finished run folder of ``effcomm train`` back as learners and env.
"""

from effcomm.comm.run import LoadedRun, load_run
from effcomm.comm.topology import Topology, resolve_topology
from effcomm.comm.wrapper import NoisyCommParallelEnv, with_noisy_comm, with_noisy_comm_aec

__all__ = [
    "LoadedRun",
    "NoisyCommParallelEnv",
    "Topology",
    "load_run",
    "resolve_topology",
    "with_noisy_comm",
    "with_noisy_comm_aec",
]
