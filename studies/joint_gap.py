"""Where the learned joint team loses: the exact value of a trained BINARY team, of each agent's
best response to the other, and of a joint descent from it (BSC, delta = 0, L = 8, M = 7).

A trained team of ``effcomm reproduce bsc_grid_world`` (a BINARY point folder: a guide that maps
each (treasure, scout) state to one of the 128 words, and a scout that maps each received word
to one of the 16 moves) is read into the tables of :mod:`effcomm.baselines.joint_opt` and
valued exactly (no Monte Carlo; no t_max):

    learned        the trained guide and scout together (checks the tables: it must match the
                   run's own greedy evaluation within its interval)
    guide BR       the guide's exact best response to the trained scout's decoder
    scout impr.    the trained guide kept, the scout's decoder improved word by word until no
                   change helps (joint_opt's coordinate descent: a local best response)
    descent        joint_opt.joint_descent from the trained pair (guide responses, scout
                   improvements and joint moves until none helps): the local optimum the
                   learned team sits in the basin of, with the moves its decoder uses
    moves used     distinct moves of the trained scout's decoder over the 128 words
    alternating    (``--alternate``) joint_opt.joint_descent from the trained pair without joint
                   moves: the guide's exact best response and the scout's improvement in turn
                   until neither changes (coordinate descent; seconds)

So "learned - guide BR" is what the guide leaves on the table for its partner, "learned - scout
impr." what the scout does, and "descent" says whether the pair is near a good joint design.

    OMP_NUM_THREADS=1 .venv/bin/python studies/joint_gap.py RUN [RUN ...] [--descent] [--alternate]
        [--p-e P]

``--p-e`` values each pair (and starts the descents from it) at crossover probability P
instead of the p_e it was trained at: does a code learned at one noise level make a better
start at another? (The greedy (MC) column stays the run's own, at its own p_e.)

RUN: ``OUT/runs/bsc_grid_world/binary/default-s0/row2`` (p_e = 0.1), and so on.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

from effcomm.baselines.joint_opt import _Model, evaluate_joint, joint_descent
from effcomm.envs.guided_robot import message_index_to_symbols
from effcomm.train.guided_robot.run_folder import load_trained
from effcomm.train.guided_robot.trained import TrainedJoint, policy_tables


def tables(run: Path) -> tuple[np.ndarray, np.ndarray, float, float]:
    """``(policy [C, C] words, decoder [2^M] moves, p_e, the run's greedy mean steps)``."""
    loaded = load_trained(run)
    agent = loaded.agent
    if not isinstance(agent, TrainedJoint) or agent.config.guide != "binary":
        raise SystemExit(f"{run}: not a BINARY joint run")
    c = agent.config
    spec = c.channels[0]
    if spec.kind != "bsc" or c.delta(0) != 0.0 or c.scout_input != "output":
        raise SystemExit(f"{run}: this study takes BSC runs with delta = 0 and raw outputs")
    with torch.no_grad():
        policy = policy_tables(agent.guide, c.L)[0].numpy()  # [C, C], (treasure, scout)
        words = message_index_to_symbols(torch.arange(2**c.M), c.M).float()  # [W, M]
        decoder = agent.scout(words[None])[0].argmax(dim=-1).numpy()  # [W]
    return policy, decoder, float(spec.p_e), float(loaded.result["mean_steps"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--descent", action="store_true", help="also the joint descent (minutes)")
    ap.add_argument("--alternate", action="store_true",
                    help="also alternating best responses, no joint moves")  # fmt: skip
    ap.add_argument("--p-e", type=float, default=None,
                    help="value the pairs at this crossover probability")  # fmt: skip
    args = ap.parse_args()
    if args.p_e is not None and not 0.0 <= args.p_e < 0.5:
        ap.error(f"--p-e must be in [0, 0.5), got {args.p_e}")
    torch.set_num_threads(1)
    alt_head = " alternating (moves) |" if args.alternate else ""
    print("| run | p_e | greedy (MC) | learned | guide BR | scout impr. | descent | moves used |"
          + alt_head)  # fmt: skip
    print("|---|---:|---:|---:|---:|---:|---:|---:|" + ("---:|" if args.alternate else ""))
    for run in args.runs:
        t0 = time.perf_counter()
        policy, decoder, p_e, mc = tables(run)
        p_e = p_e if args.p_e is None else args.p_e
        model = _Model(p_e, 0.0, 8, 7)
        learned = model.mean(evaluate_joint(policy, decoder, p_e))
        guide_br = joint_descent(decoder, p_e, max_rounds=1, joint_moves=False,
                                 scout_steps=False).mean_steps  # fmt: skip
        V = model.values(policy, decoder)
        scout = (
            model.mean(model.scout_improvement(policy, decoder, V)[1]) if V is not None else np.inf
        )
        desc = "-"
        if args.descent:
            sol = joint_descent(decoder, p_e, policy=policy)
            desc = f"{sol.mean_steps:.3f} ({len(np.unique(sol.decoder))} moves)"
        alt = ""
        if args.alternate:
            sol = joint_descent(decoder, p_e, policy=policy, joint_moves=False)
            alt = f" {sol.mean_steps:.3f} ({len(np.unique(sol.decoder))}) |"
        name = "/".join(run.parts[-3:])
        print(f"| {name} | {p_e:g} | {mc:.3f} | {learned:.3f} | {guide_br:.3f} | {scout:.3f} | "
              f"{desc} | {len(np.unique(decoder))} |{alt} ({time.perf_counter() - t0:.0f} s)",
              flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
