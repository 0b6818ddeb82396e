"""The cost of one env step of the `paper` schedule (one episode at a time), and a digest of
what it trains, to compare two checkouts of the trainer.

At `paper` each team plays one episode at a time (``num_envs = 1``) with one update per
finished episode, so a vector step moves a single env and its cost is the per-call overhead of
the step path (env, channel, both agents' forward passes, the replays, the loop's
bookkeeping), not arithmetic. This script trains an mdp_convergence team (`paper` config) for
``--steps`` env steps, ``--repeats`` times, and prints the best time per step and a SHA-256 of
the trained weights, the training curve and the update count, so that an optimisation of the
step path can be shown to leave the training bit for bit as it was. Compare checkouts in one
session by alternating them (the machine is noisy):

    for i in 1 2; do for t in /path/to/baseline /work/main; do
      PYTHONPATH=$t/src OMP_NUM_THREADS=1 .venv/bin/python bench/bench_paper_step.py --steps 20000
    done; done
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import time

import torch

from effcomm.channels import ChannelSpec
from effcomm.fidelity import FIDELITIES
from effcomm.train.guided_robot import TrainedJoint, default_joint_config, train_joint

_TEAMS = {"BPSK BSC": ("binary", ChannelSpec("bsc", p_e=0.05)),
          "REAL AWGN": ("real", ChannelSpec("awgn", snr_db=10.0))}  # fmt: skip


def _digest(trained: TrainedJoint) -> str:
    """SHA-256 of the trained networks' weights, the training curve and the update count."""
    h = hashlib.sha256()
    for t in (*trained.guide.state_dict().values(), *trained.scout.state_dict().values()):
        h.update(t.detach().contiguous().numpy().tobytes())
    h.update(repr((trained.history.episodes, trained.history.steps, trained.updates)).encode())
    return h.hexdigest()[:16]


def run(team: str, steps: int) -> tuple[float, str, int]:
    """Train ``team`` for ``steps`` env steps: ``(seconds, digest, updates)``."""
    guide, spec = _TEAMS[team]
    cfg = default_joint_config(FIDELITIES["paper"], channels=(spec,), deltas=(0.0,),
                               guide=guide, M=7, seed=1)  # fmt: skip
    t0 = time.perf_counter()
    trained = train_joint(dataclasses.replace(cfg, env_steps=steps))
    seconds = time.perf_counter() - t0
    return seconds, _digest(trained), trained.updates


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, default=20_000, help="env steps per run (default 20000)")
    p.add_argument("--repeats", type=int, default=3, help="runs per team; the best is kept")
    p.add_argument("--teams", default="BPSK BSC,REAL AWGN", help="comma-separated teams")
    a = p.parse_args()
    if a.steps < 1 or a.repeats < 1:
        p.error("--steps and --repeats must be >= 1")
    torch.set_num_threads(1)
    for team in a.teams.split(","):
        if team not in _TEAMS:
            p.error(f"--teams: {team!r} is not one of {sorted(_TEAMS)}")
        runs = [run(team, a.steps) for _ in range(a.repeats)]
        best = min(r[0] for r in runs)
        digests = "/".join(sorted({r[1] for r in runs}))  # one unless the runs differ
        print(
            f"{team}: {1e3 * best / a.steps:.4f} ms per env step (best of {a.repeats}, "
            f"{a.steps} steps, {runs[0][2]} updates), digest {digests}"
        )


if __name__ == "__main__":
    main()
