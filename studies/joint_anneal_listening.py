"""Both agents learning by annealed softmax, the scout kept listening by an annealed I(y; move).

The learned anneal (`studies/joint_boltzmann.py`, and with the all-move critic
`studies/joint_anneal_critic.py`) ends with 5-9 of the 16 moves, where the exact anneal keeps
all 16 and ends at good codes. The listening term of `studies/scout_mi.py` (``- w I(y; move)``
in the scout's loss, ``w`` falling to 0 over the first share ``--w-anneal`` of the budget) kept
all 16 moves on the CTDE scout. This script puts the two together: both DQNs act by
``softmax(Q / T)``, ``T`` from ``--t0`` to ``--t1`` over the first share ``--anneal`` of the
budget, with expected-SARSA targets, and the CTDE scout's loss carries the annealed listening
term. It changes how both agents explore and what the scout learns from, so it could only be an
opt-in column; this is a study. Greedy evaluation on 5,000 episodes, as the other screens.

    OMP_NUM_THREADS=1 .venv/bin/python studies/joint_anneal_listening.py --fidelity default
"""

from __future__ import annotations

from studies.joint_boltzmann import (
    BoltzmannLearners,
    add_temperature_options,
    check_temperature_options,
)
from studies.scout_mi import ListeningLearners, bsc_ensemble, ensemble_parser, member_cells

from effcomm.train.guided_robot.loop import run_training


class AnnealedListeningLearners(BoltzmannLearners, ListeningLearners):
    """Boltzmann acting and targets over the listening scout (the MRO runs both initialisers;
    the listening weight is set after them)."""

    def __init__(self, c, gen, t0, t1, span, soft, w: float, tau: float, w_span: float) -> None:
        super().__init__(c, gen, t0, t1, span, soft)
        self.w0, self.w, self.tau, self.w_span = w, w, tau, w_span


def main() -> None:
    ap = ensemble_parser(__doc__.splitlines()[0])
    ap.set_defaults(scout_recipe="ctde")
    add_temperature_options(ap)
    ap.add_argument("--w", type=float, default=1.0, help="first weight of the listening term")
    ap.add_argument("--tau", type=float, default=1.0, help="the term's softmax temperature")
    ap.add_argument("--w-anneal", type=float, default=0.5, help="share of the budget to w = 0")
    args = ap.parse_args()
    check_temperature_options(args)
    if not 0 < args.w_anneal <= 1:
        raise SystemExit(f"--w-anneal must be in (0, 1], got {args.w_anneal}")
    points, cfg, gen = bsc_ensemble(args)
    learners = AnnealedListeningLearners(
        cfg, gen, args.t0, args.t1, args.anneal, True, args.w, args.tau, args.w_anneal
    )
    tj = run_training(cfg, learners, gen)
    cells = member_cells(tj, points, args.save)
    print(f"annealed listening T {args.t0:g}->{args.t1:g} over {args.anneal:g}, w {args.w:g} "
          f"to 0 over {args.w_anneal:g}, {args.fidelity} seed {args.seed} "
          f"{tj.wall_seconds:.0f}s {tj.updates} updates | " + " | ".join(cells))  # fmt: skip


if __name__ == "__main__":
    main()
