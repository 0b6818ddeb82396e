"""Which starts does a trained guided-robot team never leave? Every (treasure, scout) start of
the grid, played ``--repeats`` times greedily on the member's own channel, counted by how
many of its episodes run to t_max.

Issue 21's "no episode at t_max at any point" failed once in 200,000 evaluation episodes of
the alternating column at 15-23 dB (awgn_grid_world, five seeds; seed 1, 18 dB), and tracing
it found one start that the team never leaves (docs/results.md). A sampled evaluation of
10,000 episodes meets each of the 4,032 starts about 2.5 times, so it misses a single stuck
start about 8% of the time; this plays every start, so a team's stuck starts are counted, not
sampled:

    A=archive/awgn_grid_world_default/runs/awgn_grid_world/binary_ctde_fast_scout_alternating
    OMP_NUM_THREADS=1 .venv/bin/python studies/stuck_starts.py $A/default-s{0,1,2,3,4}/row{5,6,7,8}

Printed per team (one row folder, one member): its channel, the starts with at least one
episode at t_max, the starts with every episode at t_max ("stuck"), and the expected share
of a uniform start's episodes at t_max (the mean over starts of each start's share); with
``--trace``, for each stuck start the guide's two best words there and the moves the scout
reads them as.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import torch

from effcomm.envs.guided_robot import MOVES, cell_position, message_index_to_symbols
from effcomm.train.guided_robot.run_folder import load_trained
from effcomm.train.guided_robot.trained import TrainedJoint


@torch.no_grad()
def truncated_share(agent: TrainedJoint, repeats: int, seed: int) -> torch.Tensor:
    """``[L^2, L^2]`` share of ``repeats`` greedy episodes from each (treasure, scout) start
    that reach t_max; NaN where the treasure and the scout share a cell (not a start)."""
    L2 = agent.config.L**2
    treasure, scout = torch.meshgrid(torch.arange(L2), torch.arange(L2), indexing="ij")
    keep = treasure != scout
    t_cells, s_cells = treasure[keep].repeat(repeats), scout[keep].repeat(repeats)
    env = agent.make_env(len(t_cells), seed=seed)
    env.reset()
    env.set_state(s_cells, t_cells)
    finished = torch.zeros(len(t_cells), dtype=torch.bool)
    truncated = torch.zeros(len(t_cells), dtype=torch.bool)
    for _ in range(env.t_max):
        _, _, term, trunc, _ = env.step(agent.act(env))
        done = (term | trunc) & ~finished
        truncated |= trunc & done
        finished |= done
        if bool(finished.all()):
            break
    share = torch.full((L2, L2), float("nan"))
    share[keep] = truncated.float().reshape(repeats, -1).mean(dim=0)
    return share


@torch.no_grad()
def trace(agent: TrainedJoint, treasure: int, scout: int) -> str:
    """Why a start is stuck: the guide's two best words there by its Q values, each with the
    move the scout reads it as without noise."""
    L, M = agent.config.L, agent.config.M
    obs = agent._obs_table.index_select(0, torch.tensor([treasure * L * L + scout]))[None]
    q = agent.guide(obs)[0, 0]  # [2^M]
    moves = agent.decode(message_index_to_symbols(torch.arange(2**M), M).float())  # [2^M]
    top = q.topk(2)
    words = ", ".join(
        f"word {int(w)} (Q {float(v):.4f}) read as move {MOVES[moves[w]].tolist()}"
        for v, w in zip(top.values, top.indices, strict=True)
    )
    t, sc = cell_position(torch.tensor([treasure, scout]), L).tolist()
    return f"treasure {t}, scout {sc}, {len(set(moves.tolist()))} moves read: {words}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path, help="row folders of a joint column's points")
    ap.add_argument("--repeats", type=int, default=10, help="episodes per start (default 10)")
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--trace", action="store_true", help="print why each stuck start is stuck")
    args = ap.parse_args()
    if args.repeats < 1:
        ap.error(f"--repeats must be >= 1, got {args.repeats}")
    print("| team | channel | starts with an episode at t_max | stuck starts | share at t_max |")
    print("|---|---|---:|---:|---:|")
    for run in args.runs:
        t0 = time.perf_counter()
        agent = load_trained(run).agent
        if not isinstance(agent, TrainedJoint):
            ap.error(f"{run} is not a joint team")
        share = truncated_share(agent, args.repeats, args.seed)
        valid = share[~share.isnan()]
        spec = agent.config.channels[0]
        team = "/".join(run.parts[-2:])
        print(
            f"| {team} | {spec.kind} {spec.snr_db if spec.kind != 'bsc' else spec.p_e} "
            f"| {int((valid > 0).sum())} | {int((valid == 1).sum())} "
            f"| {float(valid.mean()):.2e} |  <!-- {time.perf_counter() - t0:.0f} s -->"
        )
        if args.trace:
            for treasure, scout in (share.nan_to_num(0.0) == 1.0).nonzero().tolist():
                print(f"    stuck: {trace(agent, treasure, scout)}")


if __name__ == "__main__":
    main()
