"""Both agents learning by annealed softmax, the scout taught by a centralised all-move critic.

The exact joint anneal (`studies/joint_anneal_exact.py`: both agents play a softmax of their
exact values at a falling temperature) ends at good codes from random starts, 2.908-2.938 steps
at p_e = 0.1 and 4.345-4.363 at 0.2, where coordinate best responses end about 5% above OPT
(HC) (studies/README.md, "A code designed at higher noise"). Its learned version
(`studies/joint_boltzmann.py`) collapsed to 3-5 moves, and the difference named then was that
the exact dynamics move the scout's answer to every word by its exact value under the current
occupancy, while the learned scout only learns the moves it tries. `studies/scout_critic.py`
gives the scout exactly that: a centralised critic ``Q_c(s, a2)`` (training only) and a scout
regressed onto the critic's values of all 16 moves in the state behind its word, so that
``Q(y, a) -> E[Q_c(s, a) | y]``, the exact dynamics' score. This script puts the two together:
both DQNs act by ``softmax(Q / T)``, ``T`` falling geometrically from ``--t0`` to ``--t1`` over
the first share ``--anneal`` of the budget, with expected-SARSA targets under that softmax
(``--max-targets``: the max), and the scout learns from the all-move critic. It changes how both
agents explore and what the scout learns from, so it could only be an opt-in column; this is a
study. Greedy evaluation on 5,000 episodes, as the other screens.

    OMP_NUM_THREADS=1 .venv/bin/python studies/joint_anneal_critic.py --fidelity default
"""

from __future__ import annotations

from dataclasses import replace

from studies.joint_boltzmann import (
    BoltzmannLearners,
    add_temperature_options,
    check_temperature_options,
)
from studies.scout_critic import CriticLearners
from studies.scout_mi import bsc_ensemble, ensemble_parser, member_cells

from effcomm.train.guided_robot.loop import run_training


class AnnealedCriticLearners(BoltzmannLearners, CriticLearners):
    """Boltzmann acting and targets (:class:`BoltzmannLearners`) over the all-move critic's
    scout (:class:`CriticLearners`, blend 0); the MRO runs both initialisers."""


def main() -> None:
    ap = ensemble_parser(__doc__.splitlines()[0])
    ap.set_defaults(scout_recipe="ctde")
    add_temperature_options(ap)
    ap.add_argument("--max-targets", action="store_true", help="max targets, not expected SARSA")
    ap.add_argument("--scout-updates", type=int, default=1, help="scout steps per guide step")
    args = ap.parse_args()
    check_temperature_options(args)
    if args.scout_updates < 1:
        raise SystemExit(f"--scout-updates must be >= 1, got {args.scout_updates}")
    points, cfg, gen = bsc_ensemble(args)
    cfg = replace(cfg, scout_updates=args.scout_updates)
    soft = not args.max_targets
    learners = AnnealedCriticLearners(cfg, gen, args.t0, args.t1, args.anneal, soft)
    tj = run_training(cfg, learners, gen)
    cells = member_cells(tj, points, args.save)
    print(f"annealed critic T {args.t0:g}->{args.t1:g} over {args.anneal:g}, "
          f"{'soft' if soft else 'max'} targets, scout-updates {args.scout_updates} "
          f"{args.fidelity} seed {args.seed} {tj.wall_seconds:.0f}s {tj.updates} updates, "
          f"final T {learners.T:.3g} | " + " | ".join(cells))  # fmt: skip


if __name__ == "__main__":
    main()
