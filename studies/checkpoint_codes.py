"""What a BINARY guided-robot team plays at a training checkpoint (``train_state.pt``): how
many words the guide uses over the L^4 states, how many moves the scout answers the 2^M
noiseless words with, the spread of the scout's Q values, and the pair's exact expected steps
and the guide's exact best response to the scout (`effcomm.baselines.joint_opt`, BSC, delta =
0). It reads a run still in progress, e.g. the `paper` mdp_convergence team:

    OMP_NUM_THREADS=1 .venv/bin/python studies/checkpoint_codes.py \\
        OUT/runs/conv_mdp/bpsk_bsc/paper-s0/train_state.pt --p-e 0.05
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import torch

from effcomm.agents.nets import EnsembleMLP
from effcomm.baselines.joint_opt import _Model, evaluate_joint, joint_descent
from effcomm.envs.guided_robot import message_index_to_symbols
from effcomm.runs import load_checkpoint_file
from effcomm.train.guided_robot.run_folder import _ensemble_from_state
from effcomm.train.guided_robot.trained import policy_tables


def load_nets(path: Path) -> tuple[EnsembleMLP, EnsembleMLP, int, int]:
    """``(guide Q, scout Q, episodes, updates)`` of a checkpoint (gzip'd ``torch.save``)."""
    state = load_checkpoint_file(path)
    learners = state["state"]["learners"]
    nets = []
    for name in ("guide", "scout"):
        q = {k[2:]: v for k, v in learners[name].items() if k.startswith("q.")}
        if "weights.0" not in q:
            raise SystemExit(f"{path}: the {name} is not a DQN (a REAL guide's run?)")
        nets.append(_ensemble_from_state(q))
    return nets[0], nets[1], int(state["step"]), int(state["state"]["updates"])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path, help="a run folder's train_state.pt")
    ap.add_argument("--p-e", type=float, required=True, help="the team's BSC crossover")
    args = ap.parse_args()
    if not 0.0 <= args.p_e < 0.5:
        ap.error(f"--p-e must be in [0, 0.5), got {args.p_e}")
    torch.set_num_threads(1)
    guide, scout, steps, updates = load_nets(args.checkpoint)
    L, M = math.isqrt(guide.in_dim // 2), scout.in_dim
    with torch.no_grad():
        policy = policy_tables(guide, L)  # [K, L^2, L^2] words
        words = message_index_to_symbols(torch.arange(2**M), M).float()  # [W, M]
        q = scout(words.expand(scout.num_models, -1, -1))  # [K, W, moves]
    print(f"{args.checkpoint}: {steps} env steps, {updates} updates")
    model = _Model(args.p_e, 0.0, L, M)
    for k in range(guide.num_models):
        decoder = q[k].argmax(dim=-1).numpy()
        spread = float((q[k].max(dim=-1).values - q[k].min(dim=-1).values).mean())
        pair = model.mean(evaluate_joint(policy[k].numpy(), decoder, args.p_e))
        try:
            sol = joint_descent(decoder, args.p_e, max_rounds=1, joint_moves=False,
                                scout_steps=False)  # fmt: skip
            br = f"{sol.mean_steps:.3f}"
        except RuntimeError:  # value iteration diverges: some states never reach the treasure
            br = "not computable (some states never reach the treasure)"
        print(f"member {k}: the guide uses {len(policy[k].unique())} of {2**M} words over "
              f"{L**4} states; the scout answers with {len(np.unique(decoder))} moves "
              f"{np.bincount(decoder, minlength=q.shape[-1]).tolist()}; scout Q "
              f"{float(q[k].min()):.2f} to {float(q[k].max()):.2f}, {spread:.3f} between a "
              f"word's best and worst move on average; the pair, exact: {pair:.3f} steps; "
              f"the guide's exact best response: {br}")  # fmt: skip


if __name__ == "__main__":
    main()
