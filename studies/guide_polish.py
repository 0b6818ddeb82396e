"""A trained joint team polished by learned alternating best responses: the guide trained on
with its scout frozen and greedy, then (``--rounds``) the scout with its guide frozen and greedy.

`studies/joint_gap.py` found the learned guides leaving 3-8% to their exact best response to
the learned decoder (CTDE and fast-scout teams, p_e = 0.1 / 0.2). Part of it may be that the
guide learns its values beside a scout that still explores (epsilon-greedy) and still changes.
This loads a saved BINARY point (`studies/scout_mi.py --save DIR` writes them), freezes the
scout, makes it greedy, and trains the guide alone for ``--share`` of the fidelity's env-step
budget from its trained weights (a fresh replay and Adam state; its epsilon held at
``--epsilon``). What it measures is how much of the best-response gap a polish phase at the end
of joint training would take back; such a phase changes what is frozen, so under the fidelity
rule it could only be an opt-in column. Each polished point is saved as ``OUT/<name>``, and
the team after phase ``i`` as ``OUT/<name>-phase<i>``, for `studies/joint_gap.py`.
``--rounds R`` adds R rounds after that guide phase, each a scout phase of ``--scout-share``
of the budget (the guide frozen and greedy, the scout on the CTDE target of the frozen guide,
its epsilon ``--epsilon``) and a guide phase; ``--start scout`` leaves the first guide phase
out, to go on from a polished team. It is the learned form of the exact alternation
(`joint_opt.joint_descent` without joint moves) that ends 0-3% above HAMMING (HC) at p_e = 0.2
from the learned fast-scout teams (studies/README.md, "From a learned team to a better one").
Its phases are those of the opt-in column `BINARY (CTDE, FAST SCOUT, ALTERNATING)`
(`JointConfig.alternation_rounds`), which runs them inside its checkpointed training.

    OMP_NUM_THREADS=1 .venv/bin/python studies/guide_polish.py RUN [RUN ...] --out OUT [--share 0.2]
    OMP_NUM_THREADS=1 .venv/bin/python studies/guide_polish.py RUN --out OUT --rounds 2 \
        --scout-share 0.1
    # R more rounds from a polished team OUT/<name>-phase<i> (a guide phase last):
    OMP_NUM_THREADS=1 .venv/bin/python studies/guide_polish.py OUT/<name>-phase<i> --out OUT2 \
        --rounds R --start scout
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import torch

from effcomm.evaluation import episode_lengths
from effcomm.train.guided_robot.alternation import phase_config
from effcomm.train.guided_robot.joint import phase_learners
from effcomm.train.guided_robot.loop import run_training
from effcomm.train.guided_robot.run_folder import load_trained, save_joint
from effcomm.train.guided_robot.trained import TrainedJoint


def phase(agent: TrainedJoint, learn: str, share: float, epsilon: float, tag: str,
          updates_per_step: float | None = None) -> TrainedJoint:  # fmt: skip
    """``agent`` trained on for ``share`` of its env-step budget, only its guide (``learn =
    "guide"``: the scout frozen and greedy) or only its scout (``"scout"``: the guide frozen and
    greedy, the scout on the CTDE target); a fresh replay and Adam state; ``updates_per_step``
    (None: the team's) sets the update-to-data ratio. The phase of the opt-in column's trainer
    (:mod:`effcomm.train.guided_robot.alternation`), seeded by ``tag``."""
    c = agent.config
    if c.env_steps is None:
        raise SystemExit("the team's config has no env-step budget to take a share of")
    cfg = replace(phase_config(replace(c, alternation_epsilon=epsilon), learn, share),
                  updates_per_step=updates_per_step or c.updates_per_step)  # fmt: skip
    learners, gen = phase_learners(cfg, learn, agent.state(), int(tag))
    return replace(run_training(cfg, learners, gen), config=c)  # the next share from c's budget


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--share", type=float, default=0.2, help="share of the env-step budget")
    ap.add_argument("--epsilon", type=float, default=0.05, help="the learning agent's epsilon")
    ap.add_argument("--rounds", type=int, default=0,
                    help="then this many rounds of a guide phase and a scout phase")  # fmt: skip
    ap.add_argument("--scout-share", type=float, default=0.1, help="share of a scout phase")
    ap.add_argument("--start", choices=("guide", "scout"), default="guide",
                    help="scout: no first guide phase (to go on from a polished team)")  # fmt: skip
    ap.add_argument("--updates-per-step", type=float, default=None,
                    help="gradient steps per vector step (default: the team's)")  # fmt: skip
    args = ap.parse_args()
    for name in ("share", "scout_share"):
        if not 0.0 < getattr(args, name) <= 1.0:
            raise SystemExit(
                f"--{name.replace('_', '-')} must be in (0, 1], got {getattr(args, name)}"
            )
    if not 0.0 <= args.epsilon <= 1.0:
        raise SystemExit(f"--epsilon must be in [0, 1], got {args.epsilon}")
    if args.rounds < (1 if args.start == "scout" else 0):
        raise SystemExit(f"--rounds must be >= {int(args.start == 'scout')} with --start "
                         f"{args.start}, got {args.rounds}")  # fmt: skip
    torch.set_num_threads(1)
    for run in args.runs:
        t0 = time.perf_counter()
        loaded = load_trained(run)
        team = loaded.agent
        if not isinstance(team, TrainedJoint) or team.config.guide != "binary":
            raise SystemExit(f"{run}: not a BINARY joint run")
        name = "_".join(run.parts[-2:])
        cells = [f"before {float(loaded.result['mean_steps']):.3f}"]
        rounds = [("scout", args.scout_share), ("guide", args.share)] * args.rounds
        plan = rounds if args.start == "scout" else [("guide", args.share), *rounds]
        for i, (learn, share) in enumerate(plan):
            team = phase(team, learn, share, args.epsilon, f"{i}", args.updates_per_step)
            st = episode_lengths(team.make_env(5000, seed=123), team.act)
            cells.append(
                f"{learn} {st.mean.value:.3f} +- {st.mean.ci95:.3f} ({st.truncated} trunc)"
            )
            # every phase kept, so that an interrupted run still has its rounds
            save_joint(args.out / f"{name}-phase{i}", team, {"mean_steps": st.mean.value})
            print(f"{name} phase {i}: {cells[-1]} {time.perf_counter() - t0:.0f}s", flush=True)
        save_joint(args.out / name, team, {"mean_steps": st.mean.value})
        p_e = team.config.channels[0].p_e
        print(f"{name} p_e={p_e:g} share {args.share} scout-share {args.scout_share} "
              f"updates-per-step {args.updates_per_step or team.config.updates_per_step} "
              f"eps {args.epsilon}: " + " | ".join(cells)
              + f" {time.perf_counter() - t0:.0f}s", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
