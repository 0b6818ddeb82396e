"""Greedy evaluation of a joint-learning run still in training, from its checkpoint: the online
networks of a BINARY-guide column's ``train_state.pt`` (plain, or of an alternating column,
whose checkpoint wraps the phase under way), each member on 10,000 greedy episodes of its own
setting, as the sweep would evaluate it at the end. An interim look, not the column's result:
the team goes on learning (and, under alternation, through its phases) after the checkpoint.

The member settings are rebuilt from the registry (figure, CSV, column, seed, fidelity), so they
are exactly what the run trains:

    OMP_NUM_THREADS=1 .venv/bin/python studies/checkpoint_eval.py \\
        OUT/runs/awgn_grid_world/binary_ctde_fast_scout_alternating/default-s0/train_state.pt \\
        --figure awgn_grid_world --csv awgn_grid_world.csv \\
        --column "BINARY (CTDE, FAST SCOUT, ALTERNATING)"

``--phase-start`` evaluates, from a checkpoint taken inside a phase, the team that phase started
from: inside phase 1, the team at the end of its main training.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from effcomm.agents.nets import EnsembleMLP
from effcomm.evaluation import episode_lengths
from effcomm.experiments import columns, grid_columns
from effcomm.experiments.registry import REGISTRY
from effcomm.fidelity import get_fidelity
from effcomm.runs import load_checkpoint_file
from effcomm.train.guided_robot.run_folder import _ensemble_from_state
from effcomm.train.guided_robot.trained import TrainedJoint


def load_checkpoint_nets(
    path: Path, phase_start: bool = False
) -> tuple[EnsembleMLP, EnsembleMLP, str]:
    """``(guide Q, scout Q, where)`` of a checkpoint; ``where`` names the alternation phase of
    an alternating run's (0: the main training; between two phases, the team the next one
    starts from). With ``phase_start``, the team the phase under way started from (an
    alternating run's checkpoint after its main training)."""
    state = load_checkpoint_file(path)["state"]
    where, nets = "training", []
    if phase_start and not ("run" in state and int(state["phase"]) > 0):
        raise SystemExit(f"{path}: --phase-start needs an alternating run's checkpoint in a phase")
    if "run" in state and (state["run"] is None or phase_start):  # the team the phase starts from
        where = f"start of phase {state['phase']}"
        sds = dict(state["start"]["team"])
    else:
        if "run" in state:  # train_alternating's checkpoint: the phase under way and its loop
            where, state = f"phase {state['phase']}", state["run"]
        where += f", {int(state['steps'])} vector steps"
        sds = {name: {k[2:]: v for k, v in state["learners"][name].items() if k.startswith("q.")}
               for name in ("guide", "scout")}  # fmt: skip
    for name in ("guide", "scout"):
        if "weights.0" not in sds[name]:
            raise SystemExit(f"{path}: the {name} is not a DQN (a REAL guide's run?)")
        nets.append(_ensemble_from_state(sds[name]))
    return nets[0], nets[1], where


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint", type=Path)
    ap.add_argument("--figure", required=True)
    ap.add_argument("--csv", required=True, help="the figure's CSV file the column is in")
    ap.add_argument("--column", required=True)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--fidelity", default="default")
    ap.add_argument("--episodes", type=int, default=10_000)
    ap.add_argument("--phase-start", action="store_true",
                    help="evaluate the team the phase under way started from")  # fmt: skip
    a = ap.parse_args()
    if a.figure not in REGISTRY:
        ap.error(f"--figure must be one of {sorted(REGISTRY)}, got {a.figure!r}")
    specs = [c for c in REGISTRY[a.figure].csvs if c.file == a.csv]
    if not specs:
        ap.error(f"--csv: {a.figure} has no {a.csv!r}")
    col = [c for c in specs[0].columns if c.name == a.column]
    if not col:
        ap.error(f"--column: {a.csv} has no {a.column!r}")
    if a.episodes < 1:
        ap.error(f"--episodes must be >= 1, got {a.episodes}")
    torch.set_num_threads(1)
    tasks = columns.make_tasks(specs[0], col[0], a.seed, get_fidelity(a.fidelity), "cpu")
    cfg = grid_columns.joint_config(tasks[0])
    guide, scout, where = load_checkpoint_nets(a.checkpoint, a.phase_start)
    if guide.num_models != cfg.num_models:
        raise SystemExit(f"{a.checkpoint}: {guide.num_models} members, the column has "
                         f"{cfg.num_models} (another column's run?)")  # fmt: skip
    team = TrainedJoint(cfg, guide, scout)
    print(f"{a.checkpoint}: {where}")
    for k, row in enumerate(tasks[0].rows):
        st = episode_lengths(team[k].make_env(a.episodes, seed=123), team[k].act)
        print(
            f"{specs[0].x} = {specs[0].points[row]:g}: {st.mean.value:.3f} +- "
            f"{st.mean.ci95:.3f} ({st.truncated} of {a.episodes} at t_max)",
            flush=True,
        )


if __name__ == "__main__":
    main()
