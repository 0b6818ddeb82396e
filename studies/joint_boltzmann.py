"""Both agents learning with annealed Boltzmann policies: the learned analogue of the annealed
logit dynamics of `studies/joint_anneal_exact.py`.

That study found, on the exact model, that when guide and scout each play a softmax of their
exact values at a temperature lowered slowly from 3 to 0.003, a random start ends at a code
with all 16 moves, below OPT (HC) at p_e = 0.2, where exact descent from random starts ends
above it. Here both DQNs of the paper's BINARY recipe (both learn from the team reward, random
scout, raw channel output) act by ``softmax(Q / T)`` instead of epsilon-greedy, with ``T``
falling geometrically from ``--t0`` to ``--t1`` over the first share ``--anneal`` of the budget
(then held); with ``--soft-targets`` both bootstrap from the expected value of the next state
under that softmax (expected SARSA: the values of the softmax policies, as the logit dynamics
use) instead of the max. ``--scout-recipe ctde`` trains the scout on the centralised target of
`BINARY (CTDE)`. It changes how both agents explore (and with soft targets what they learn), so
under the fidelity rule it could only be an opt-in column; this is a study. Greedy evaluation on
5,000 episodes, as the other studies.

    OMP_NUM_THREADS=1 .venv/bin/python studies/joint_boltzmann.py --fidelity default --p-e 0.1,0.2
"""

from __future__ import annotations

import argparse

import torch
from studies.scout_mi import bsc_ensemble, ensemble_parser, member_cells
from torch import Tensor

from effcomm.agents.dqn import DQN
from effcomm.train.guided_robot.joint import JointLearners
from effcomm.train.guided_robot.loop import run_training


def boltzmann(q: Tensor, temperature: float, generator: torch.Generator) -> Tensor:
    """``[K, N]`` actions drawn from ``softmax(q / T)``, ``q: [K, N, A]``."""
    K, N, A = q.shape
    p = torch.softmax(q / temperature, dim=-1).reshape(K * N, A)
    return torch.multinomial(p, 1, generator=generator).reshape(K, N)


class BoltzmannLearners(JointLearners):
    """JointLearners whose DQNs act (and, with ``soft``, bootstrap) by ``softmax(Q / T)``."""

    def __init__(self, c, gen, t0: float, t1: float, span: float, soft: bool) -> None:
        super().__init__(c, gen)
        self.t0, self.t1, self.span, self.T = t0, t1, span, t0
        for net in (self.guide, self.scout):
            net.act = self._act(net)
            if soft:
                net.td_target = self._soft_target(net)

    def anneal(self, budget_used: float) -> None:
        super().anneal(budget_used)
        frac = min(budget_used / self.span, 1.0)
        self.T = self.t0 * (self.t1 / self.t0) ** frac

    def _act(self, net: DQN):
        def act(obs: Tensor, epsilon=0.0, generator=None) -> Tensor:
            with torch.no_grad():
                return boltzmann(net.q(obs), self.T, self.gen)

        return act

    def _soft_target(self, net: DQN):
        def td_target(reward: Tensor, next_obs: Tensor, done: Tensor, **_: object) -> Tensor:
            with torch.no_grad():
                q_next = net.q_target(next_obs)  # [K, B, A]
                v = (torch.softmax(q_next / self.T, -1) * q_next).sum(-1)
                return reward + net.config.gamma * v * (~done.bool())

        return td_target


def add_temperature_options(ap: argparse.ArgumentParser) -> None:
    """``--t0``, ``--t1``, ``--anneal``: the softmax temperature's schedule (the annealed
    studies share it; :func:`check_temperature_options` checks it after parsing)."""
    ap.add_argument("--t0", type=float, default=3.0, help="first temperature (Q units: steps)")
    ap.add_argument("--t1", type=float, default=0.01, help="last temperature")
    ap.add_argument("--anneal", type=float, default=0.8, help="share of the budget to reach t1")


def check_temperature_options(args: argparse.Namespace) -> None:
    if not (args.t0 >= args.t1 > 0 and 0 < args.anneal <= 1):
        raise SystemExit("need --t0 >= --t1 > 0 and --anneal in (0, 1]")


def main() -> None:
    ap = ensemble_parser(__doc__.splitlines()[0])
    add_temperature_options(ap)
    ap.add_argument("--soft-targets", action="store_true", help="expected-SARSA targets")
    args = ap.parse_args()
    check_temperature_options(args)
    points, cfg, gen = bsc_ensemble(args)
    learners = BoltzmannLearners(cfg, gen, args.t0, args.t1, args.anneal, args.soft_targets)
    tj = run_training(cfg, learners, gen)
    cells = member_cells(tj, points, args.save)
    soft = "soft" if args.soft_targets else "max"
    print(f"boltzmann T {args.t0:g}->{args.t1:g} over {args.anneal:g}, {soft} targets, "
          f"{args.scout_recipe} {args.fidelity} seed {args.seed} {tj.wall_seconds:.0f}s "
          f"{tj.updates} updates, final T {learners.T:.3g} | " + " | ".join(cells))  # fmt: skip


if __name__ == "__main__":
    main()
