"""Both agents learning, the scout taught by a centralised critic over all its moves.

The CTDE recipe (`BINARY (CTDE)`) regresses the scout's ``Q(y, a2)`` for the move it tried
onto the sampled centralised target ``r + gamma max_w Q_guide^-(s', w)``. The exact study
(studies/README.md, "Annealing selects a good code") found the learned scout failing where the
exact dynamics succeed because it "only learns from the words it receives and the moves it
tries". Here a critic ``Q_c(s, a2)`` over the true state ``s`` (treasure and scout, what the
guide sees: training only) learns that same target from the tried moves, and the scout regresses
onto the critic's values of **all** 16 moves in the state that produced its word:

    Q_c(s, a2)  <-  r + gamma max_w Q_guide^-(s', w)                       (TD, tried move)
    Q(y, a)     <-  Q_c^-(s, a)   for every move a                          (all-action)

so ``Q(y, a)`` tends to ``E[Q_c(s, a) | y]`` under the team's occupancy and the greedy scout to
the Bayes decision of its word: a decoder near the best response to the guide's current code,
learned from the team reward alone (the critic never sees the environment's model). Execution
is decentralised as before: the scout acts on the received word only. It changes what the
scout learns from, so under the fidelity rule it could only be an opt-in column.

    OMP_NUM_THREADS=1 .venv/bin/python studies/scout_critic.py --fidelity quick --p-e 0.1,0.2 \
        [--blend 0.5]
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import torch
from studies.scout_mi import bsc_ensemble, ensemble_parser, member_cells
from torch import Tensor

from effcomm.agents.dqn import DQN
from effcomm.agents.nets import soft_update
from effcomm.agents.replay import ReplayBuffer
from effcomm.envs.guided_robot import GuidedRobotVecEnv
from effcomm.train.guided_robot.joint import JointLearners
from effcomm.train.guided_robot.loop import run_training
from effcomm.train.guided_robot.observations import pair_ids


class _StateTagged:
    """The scout's replay, each added transition tagged with the state id ``q`` that the
    learners set before the step (the base class adds without it)."""

    def __init__(self, buf: Any, owner: CriticLearners) -> None:
        self.buf, self.owner = buf, owner

    def add(self, **fields: Tensor) -> None:
        self.buf.add(**fields, q=self.owner.step_state)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.buf, name)

    def __len__(self) -> int:
        return len(self.buf)


class CriticLearners(JointLearners):
    """JointLearners (CTDE target) whose scout regresses onto a centralised critic's values of
    every move (module docstring). ``blend`` in [0, 1] mixes in the sampled CTDE loss of the tried
    move (0: all-action only)."""

    def __init__(self, c, gen, blend: float = 0.0) -> None:
        super().__init__(c, gen)
        if not self.central:
            raise SystemExit("the critic recipe needs --scout-recipe ctde (the centralised target)")
        M, K = c.M, c.num_models
        self.sbuf = _StateTagged(
            ReplayBuffer(
                c.scout.replay_capacity,
                {"obs": ((M,), torch.float32), "action": ((), torch.long),
                 "reward": ((), torch.float32), "next_q": ((), torch.long),
                 "done": ((), torch.bool), "q": ((), torch.long)},
                K,
            ),
            self,
        )  # fmt: skip
        moves = GuidedRobotVecEnv.num_moves
        self.critic = DQN(2 * c.L * c.L, moves, c.scout, K, gen)
        self.blend = blend
        self.step_state: Tensor | None = None

    def optimizers(self) -> list[tuple[torch.optim.Optimizer, float]]:
        return [*super().optimizers(), (self.critic.optimizer, self.c.scout.lr)]

    def step(self, eps: Tensor, episodes: Tensor) -> Tensor:
        self.step_state = torch.stack([pair_ids(e) for e in self.envs])  # [K, N], as the base
        return super().step(eps, episodes)

    def update_scout(self, s: dict[str, Tensor], active: Tensor | None) -> None:
        table = self.obs_table
        y_t = self.guide.td_target(s["reward"], table[s["next_q"]], s["done"])  # [K, B]
        o_s = table[s["q"]]  # [K, B, 2L^2]
        self.critic.update(o_s, s["action"], s["reward"], None, s["done"], active, target=y_t)
        with torch.no_grad():
            q_c = self.critic.q_target(o_s)  # [K, B, A]
        sc = self.scout
        q = sc.q(s["obs"])  # [K, B, A]
        loss = 0.5 * (q_c - q).pow(2).mean(dim=(1, 2))  # [K]
        if self.blend > 0.0:
            tried = q.gather(-1, s["action"].long()[..., None]).squeeze(-1)
            loss = (1 - self.blend) * loss + self.blend * 0.5 * (y_t - tried).pow(2).mean(dim=1)
        total = loss.sum() if active is None else (loss * active).sum()
        sc.optimizer.zero_grad(set_to_none=True)
        total.backward()
        sc.optimizer.step(active=active)
        soft_update(sc.q_target, sc.q, sc.config.tau, active)


def main() -> None:
    ap = ensemble_parser(__doc__.splitlines()[0])
    ap.set_defaults(scout_recipe="ctde")
    ap.add_argument("--blend", type=float, default=0.0, help="weight of the sampled CTDE loss")
    ap.add_argument("--scout-updates", type=int, default=1, help="scout steps per guide step")
    args = ap.parse_args()
    if not 0.0 <= args.blend <= 1.0:
        raise SystemExit(f"--blend must be in [0, 1], got {args.blend}")
    if args.scout_updates < 1:
        raise SystemExit(f"--scout-updates must be >= 1, got {args.scout_updates}")
    points, cfg, gen = bsc_ensemble(args)
    cfg = replace(cfg, scout_updates=args.scout_updates)
    learners = CriticLearners(cfg, gen, args.blend)
    tj = run_training(cfg, learners, gen)
    cells = member_cells(tj, points, args.save)
    print(f"critic blend {args.blend} scout-updates {args.scout_updates} {args.fidelity} "
          f"seed {args.seed} {tj.wall_seconds:.0f}s {tj.updates} updates | "
          + " | ".join(cells))  # fmt: skip


if __name__ == "__main__":
    main()
