"""Both agents learning with a listening bonus for the scout: the paper's BINARY recipe plus
``w`` times the mutual information between the received word and the scout's move.

`studies/joint_gap.py` found the paper's trained scouts answering the 128 words with 6-10 of the
16 moves at p_e >= 0.15, a collapse no single agent's step undoes. This adds to the scout's DQN
loss (per member, on its minibatch of received words ``y``)

    - w * I(y; move),   I = H(mean_y pi(. | y)) - mean_y H(pi(. | y)),   pi = softmax(Q(y, .) / tau)

the mutual-information form of Eccles et al. (2019)'s positive listening: high when the scout's
move depends on the word and all moves are used. It changes what the scout learns from, so
under the fidelity rule it could only be an opt-in column; this is a study (studies/README.md,
"The learned versions": not a column, its gain did not hold at a second seed).
``--w 0`` trains exactly what BINARY trains (the same numbers as ``studies/joint_default.py``).
``--scout-recipe ctde`` trains the scout on the CTDE recipe's centralised target instead (what
`BINARY (CTDE)` trains with ``--w 0``), the term added to that loss. ``--anneal F`` (2026-12-18)
lowers ``w`` linearly to 0 over the first share ``F`` of the budget (simulated-annealing style:
a full vocabulary early, the return alone late); 0 keeps ``w`` fixed. ``--scout-updates N``
(2026-12-18) gives the scout N steps, each on a fresh minibatch, per guide step: a fast follower
(two time scales), whose decoder is near a best response to the guide's current code, so that
the guide's words are valued after the scout's response (``JointConfig.scout_updates``, which
the opt-in column `BINARY (CTDE, FAST SCOUT, ALTERNATING)` trains with).

    OMP_NUM_THREADS=1 .venv/bin/python studies/scout_mi.py --fidelity default --p-e 0.1,0.2 --w 1
    OMP_NUM_THREADS=1 .venv/bin/python studies/scout_mi.py --fidelity default --p-e 0.1,0.2 \
        --w 1 --anneal 0.5 --scout-recipe ctde
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch
from torch import Tensor

import effcomm.train.guided_robot as gr
from effcomm.agents.nets import soft_update
from effcomm.channels import ChannelSpec
from effcomm.envs.guided_robot import message_index_to_symbols
from effcomm.evaluation import episode_lengths
from effcomm.seeding import sub_seed
from effcomm.train.guided_robot.joint import JointLearners
from effcomm.train.guided_robot.loop import run_training
from effcomm.train.guided_robot.run_folder import save_joint


def mutual_information(q: Tensor, tau: float) -> Tensor:
    """``[K]``: I(y; move) of ``pi = softmax(q / tau)`` over a minibatch, ``q: [K, B, A]``."""
    logp = torch.log_softmax(q / tau, dim=-1)
    p = logp.exp()
    mean = p.mean(dim=1)  # [K, A]
    h_mean = -(mean * mean.clamp_min(1e-12).log()).sum(-1)
    h_each = -(p * logp).sum(-1).mean(-1)
    return h_mean - h_each


class ListeningLearners(JointLearners):
    """JointLearners whose scout loss has the ``- w I(y; move)`` term (module docstring)."""

    def __init__(self, c, gen, w: float = 1.0, tau: float = 1.0, anneal: float = 0.0) -> None:
        super().__init__(c, gen)
        self.w0, self.w, self.tau, self.w_span = w, w, tau, anneal

    def anneal(self, budget_used: float) -> None:
        super().anneal(budget_used)
        if self.w_span > 0.0:
            self.w = self.w0 * max(0.0, 1.0 - budget_used / self.w_span)

    def update_scout(self, s: dict[str, Tensor], active: Tensor | None) -> None:
        if self.w == 0.0:
            return super().update_scout(s, active)
        sc = self.scout
        if self.central:
            y_t = self.guide.td_target(s["reward"], self.obs_table[s["next_q"]], s["done"],
                                       **self.guide_rng)  # fmt: skip
            loss = sc.loss(s["obs"], s["action"], s["reward"], None, s["done"], target=y_t)
        else:
            loss = sc.loss(s["obs"], s["action"], s["reward"], s["next_obs"], s["done"])
        loss = loss - self.w * mutual_information(sc.q(s["obs"]), self.tau)  # [K]
        total = loss.sum() if active is None else (loss * active).sum()
        sc.optimizer.zero_grad(set_to_none=True)
        total.backward()
        sc.optimizer.step(active=active)
        soft_update(sc.q_target, sc.q, sc.config.tau, active)


def member_cells(tj, points: list[float], save: Path | None = None) -> list[str]:
    """Per member of a trained ensemble ``tj`` (p_e ``points``): its greedy mean steps on
    5,000 episodes with the 95% half-width, the episodes at t_max and the scout's moves over
    the 2^M words. With ``save``, member ``k`` is also saved as the run folder
    ``save/row{k}`` (what `studies/joint_gap.py` reads)."""
    M = tj.config.M
    words = message_index_to_symbols(torch.arange(2**M), M).float()
    cells = []
    for k, p in enumerate(points):
        st = episode_lengths(tj[k].make_env(5000, seed=123), tj[k].act)
        if save is not None:
            save_joint(save / f"row{k}", tj[k], {"mean_steps": st.mean.value})
        with torch.no_grad():
            moves = len(np.unique(tj[k].scout(words[None])[0].argmax(-1).numpy()))
        cells.append(f"p_e={p:g}: {st.mean.value:.3f} +- {st.mean.ci95:.3f} "
                     f"({st.truncated} trunc, {moves} moves)")  # fmt: skip
    return cells


def ensemble_parser(description: str) -> argparse.ArgumentParser:
    """The options every two-member BSC screen shares: fidelity, members, seed, scout recipe."""
    ap = argparse.ArgumentParser(description=description)
    ap.add_argument("--fidelity", default="default", choices=("quick", "default", "paper"))
    ap.add_argument("--p-e", default="0.1,0.2", help="comma-separated members")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--scout-recipe", default="learning", choices=("learning", "ctde"))
    ap.add_argument("--save", type=Path, default=None,
                    help="save each trained member as the run folder SAVE/row<k>")  # fmt: skip
    return ap


def bsc_ensemble(args: argparse.Namespace) -> tuple[list[float], gr.JointConfig, torch.Generator]:
    """``(p_e of each member, the fidelity's joint config over BSCs, the agents' generator)``
    from :func:`ensemble_parser`'s options; sets one torch thread."""
    torch.set_num_threads(1)
    points = [float(x) for x in args.p_e.split(",")]
    cfg = gr.default_joint_config(args.fidelity, channels=tuple(ChannelSpec("bsc", p_e=p)
                                  for p in points), seed=args.seed,
                                  scout_recipe=args.scout_recipe)  # fmt: skip
    return points, cfg, torch.Generator().manual_seed(sub_seed(cfg.seed, "agents"))


def main() -> None:
    ap = ensemble_parser(__doc__.splitlines()[0])
    ap.add_argument("--w", type=float, default=1.0, help="weight of the listening term")
    ap.add_argument("--tau", type=float, default=1.0, help="softmax temperature of Q")
    ap.add_argument(
        "--anneal",
        type=float,
        default=0.0,
        help="share of the budget over which w falls linearly to 0 (0: fixed)",
    )
    ap.add_argument("--scout-updates", type=int, default=1, help="scout steps per guide step")
    args = ap.parse_args()
    if args.scout_updates < 1:
        raise SystemExit(f"--scout-updates must be >= 1, got {args.scout_updates}")
    if not 0.0 <= args.anneal <= 1.0:
        raise SystemExit(f"--anneal must be in [0, 1], got {args.anneal}")
    points, cfg, gen = bsc_ensemble(args)
    cfg = replace(cfg, scout_updates=args.scout_updates)
    learners = ListeningLearners(cfg, gen, args.w, args.tau, args.anneal)
    tj = run_training(cfg, learners, gen)
    cells = member_cells(tj, points, args.save)
    print(f"w {args.w} tau {args.tau} anneal {args.anneal} {args.scout_recipe} "
          f"scout-updates {args.scout_updates} {args.fidelity} "
          f"seed {args.seed} {tj.wall_seconds:.0f}s "
          f"{tj.updates} updates | " + " | ".join(cells))  # fmt: skip


if __name__ == "__main__":
    main()
