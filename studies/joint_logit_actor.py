"""Both agents learning by damped logit dynamics: slow softmax actors over fast Q critics.

On the exact model (`studies/joint_anneal_exact.py`) both agents moving a share 0.3 of the way
towards the softmax of their exact costs at a slowly falling temperature end, from random
starts, within 1-2% of OPT (HC) at p_e = 0.1 and below it at 0.2, where epsilon-greedy dynamics
end 2-9% above it; and the same dynamics with the scout's share at 0.9-1 (no damping) fail.
The learned anneal (`studies/joint_boltzmann.py`) acted by ``softmax(Q / T)`` directly, the
undamped form, and collapsed to 3-5 moves. This script adds the damping: each agent has an
actor network (the critics' architecture, its own Adam) that acts by sampling its softmax and
learns, at a smaller rate ``--actor-lr``, towards ``softmax(Q / T)`` of its DQN on the states of
a fresh minibatch (cross-entropy, i.e. KL(softmax(Q/T) || actor) up to a constant), one step
per update; the DQNs learn as the paper's BINARY recipe does (the scout on the CTDE target with
``--scout-recipe ctde``, the default here), bootstrapping from the expected value under the
actors (expected SARSA), and ``T`` falls geometrically from ``--t0`` to ``--t1`` over the first
share ``--anneal`` of the budget. So the critics track the actors' values and the actors track
the critics' softmax slowly, in step over every state of the minibatch: the exact dynamics'
structure with sampled values. It changes how both agents act and learn, so under the fidelity
rule it could only be an opt-in column; this is a study. The trained team is evaluated greedily
on its actors (argmax of the logits), 5,000 episodes, as the other screens.

    OMP_NUM_THREADS=1 .venv/bin/python studies/joint_logit_actor.py --fidelity default --p-e 0.1,0.2
"""

from __future__ import annotations

import copy

import torch
from studies.joint_boltzmann import (
    add_temperature_options,
    boltzmann,
    check_temperature_options,
)
from studies.scout_mi import bsc_ensemble, ensemble_parser, member_cells
from torch import Tensor

from effcomm.agents.nets import EnsembleMLP
from effcomm.agents.optim import EnsembleAdam
from effcomm.train.guided_robot.joint import JointLearners
from effcomm.train.guided_robot.loop import run_training
from effcomm.train.guided_robot.trained import TrainedJoint


def _actor_like(critic: EnsembleMLP, gen: torch.Generator, scale: float) -> EnsembleMLP:
    """A fresh network of ``critic``'s shape (PyTorch's default init) with its output layer
    multiplied by ``scale``: 0 is a uniform softmax in every state, larger values random
    softmax policies as the exact anneal's starts."""
    actor = EnsembleMLP(critic.num_models, critic.in_dim, critic.out_dim, critic.hidden, None,
                        gen)  # fmt: skip
    with torch.no_grad():
        actor.weights[-1].mul_(scale)
        actor.biases[-1].mul_(scale)
    return actor


def actor_step(actor: EnsembleMLP, opt: EnsembleAdam, obs: Tensor, q: Tensor, T: float,
               active: Tensor | None) -> Tensor:  # fmt: skip
    """One step of ``actor`` towards ``softmax(q / T)`` on ``obs: [K, B, d]`` (``q: [K, B, A]``,
    detached): cross-entropy per member ``[K]``, returned detached."""
    target = torch.softmax(q / T, dim=-1)
    loss = -(target * torch.log_softmax(actor(obs), dim=-1)).sum(-1).mean(-1)  # [K]
    total = loss.sum() if active is None else (loss * active).sum()
    opt.zero_grad(set_to_none=True)
    total.backward()
    opt.step(active=active)
    return loss.detach()


class LogitActorLearners(JointLearners):
    """JointLearners (binary guide) whose agents act by slow softmax actors (module docstring)."""

    def __init__(self, c, gen, t0: float, t1: float, span: float, actor_lr: float,
                 init_scale: float = 1.0) -> None:  # fmt: skip
        super().__init__(c, gen)
        if not self.binary:
            raise ValueError("the logit actors need the binary guide")
        self.t0, self.t1, self.span, self.T = t0, t1, span, t0
        K = c.num_models
        self.g_actor = _actor_like(self.guide.q, gen, init_scale)
        self.s_actor = _actor_like(self.scout.q, gen, init_scale)
        self.g_opt = EnsembleAdam(self.g_actor.parameters(), K, lr=actor_lr)
        self.s_opt = EnsembleAdam(self.s_actor.parameters(), K, lr=actor_lr)
        self.guide.act = self._act(self.g_actor)
        self.scout.act = self._act(self.s_actor)
        self.guide.td_target = self._expected_target
        self.updates, self.trace_every = 0, 0

    def anneal(self, budget_used: float) -> None:
        super().anneal(budget_used)
        self.T = self.t0 * (self.t1 / self.t0) ** min(budget_used / self.span, 1.0)

    def _act(self, actor: EnsembleMLP):
        def act(obs: Tensor, epsilon=0.0, generator=None) -> Tensor:
            with torch.no_grad():  # a draw from the actor's softmax: [K, N]
                return boltzmann(actor(obs), 1.0, self.gen)

        return act

    def _expected_target(self, reward: Tensor, next_obs: Tensor, done: Tensor,
                         **_: object) -> Tensor:  # fmt: skip
        """``r + gamma sum_w actor(w | s') Q^-(s', w)``: ``[K, B]``."""
        with torch.no_grad():
            q_next = self.guide.q_target(next_obs)
            v = (torch.softmax(self.g_actor(next_obs), -1) * q_next).sum(-1)
            return reward + self.guide.config.gamma * v * (~done.bool())

    def trace(self) -> str:
        """Member 0's actors now: the scout's mean entropy over the 2^M words (nats; ln 16 =
        2.77 is uniform) and how many moves its argmax uses; the guide's mean entropy over
        every 8th of the L^4 states (ln 128 = 4.85) and how many words its argmax uses; the
        guide critic's mean Q and its mean spread (max - min over the words) there."""
        M = self.c.M
        with torch.no_grad():
            y = self.symbols.float()[None].expand(self.c.num_models, -1, -1)  # [K, 2^M, M]
            ps = torch.softmax(self.s_actor(y), -1)[0]
            o = self.obs_table[::8][None].expand(self.c.num_models, -1, -1)
            pg = torch.softmax(self.g_actor(o), -1)[0]
            qg = self.guide.q(o)[0]
        h = lambda p: float(-(p * p.clamp_min(1e-12).log()).sum(-1).mean())  # noqa: E731
        moves, words = len(ps.argmax(-1).unique()), len(pg.argmax(-1).unique())
        spread = float((qg.amax(-1) - qg.amin(-1)).mean())
        return (f"T {self.T:.3f} scout H {h(ps):.2f} ({moves} of 16 moves over {2**M} words) "
                f"guide H {h(pg):.2f} ({words} words) Q {float(qg.mean()):.2f} "
                f"spread {spread:.2f}")  # fmt: skip

    def update(self, episodes: Tensor, active: Tensor | None = None) -> None:
        super().update(episodes, active)
        self.updates += 1
        if self.trace_every and self.updates % self.trace_every == 0:
            print(f"update {self.updates}: {self.trace()}", flush=True)
        b = self.gbuf.sample(self.guide_batch, self.gen)
        obs = self.obs_table[b["q"]]
        with torch.no_grad():
            q = self.guide.q(obs)
        actor_step(self.g_actor, self.g_opt, obs, q, self.T, active)
        if not self.c.train_scout:
            return
        s = self.sbuf.sample(self.c.scout.batch_size, self.gen)
        with torch.no_grad():
            q = self.scout.q(s["obs"])
        actor_step(self.s_actor, self.s_opt, s["obs"], q, self.T, active)

    def snapshot(self, history, seconds, env_steps, updates) -> TrainedJoint:
        return TrainedJoint(self.c, copy.deepcopy(self.g_actor), copy.deepcopy(self.s_actor),
                            history, seconds, env_steps, updates)  # fmt: skip


def main() -> None:
    ap = ensemble_parser(__doc__.splitlines()[0])
    ap.set_defaults(scout_recipe="ctde")
    add_temperature_options(ap)
    ap.add_argument("--actor-lr", type=float, default=1e-3, help="the actors' Adam rate")
    ap.add_argument(
        "--init-scale",
        type=float,
        default=1.0,
        help="the actors' output layer times this at init (0: uniform policies)",
    )
    ap.add_argument("--trace", type=int, default=0, metavar="N",
                    help="print member 0's actors every N updates (0: never)")  # fmt: skip
    args = ap.parse_args()
    check_temperature_options(args)
    if args.trace < 0:
        raise SystemExit(f"--trace must be >= 0, got {args.trace}")
    if not args.actor_lr > 0:
        raise SystemExit(f"--actor-lr must be > 0, got {args.actor_lr}")
    points, cfg, gen = bsc_ensemble(args)
    learners = LogitActorLearners(cfg, gen, args.t0, args.t1, args.anneal, args.actor_lr,
                                  args.init_scale)  # fmt: skip
    learners.trace_every = args.trace
    tj = run_training(cfg, learners, gen)
    cells = member_cells(tj, points, args.save)
    print(f"logit actors T {args.t0:g}->{args.t1:g} over {args.anneal:g}, actor lr "
          f"{args.actor_lr:g}, init x{args.init_scale:g}, {args.scout_recipe} {args.fidelity} "
          f"seed {args.seed} {tj.wall_seconds:.0f}s {tj.updates} updates, "
          f"final T {learners.T:.3g} | " + " | ".join(cells))  # fmt: skip


if __name__ == "__main__":
    main()
