"""Schedules of joint learning with both agents learning from a random scout: alternating best
response, per-agent exploration restarts, noise curricula, other random scout inits. A
:class:`JointLearners` subclass driven by ``run_training``; evaluated as joint_variants.py.

A variant is ``+``-joined parts; the parts of joint_variants.py (base, ctde, seps, slow, decay,
ups2, ...) set the config, and these set the schedule (the budget is in vector steps of
``num_envs`` episodes, so a fraction of it is the same share of env steps for every member):

    abrN      alternating best response: N equal phases over the budget, the first guide-only;
              in a phase one agent learns while the other is frozen AND greedy (epsilon 0)
    abrN@F    the same over the first fraction F of the budget, then both learn (the rest)
    flush     at each phase start, empty the replay of the agent that starts learning
    pepsX     at each phase start the learning agent's epsilon restarts at X and decays
              (lambda = the config's epsilon decay) to its floor
    currF     noise curriculum: each member's p_e ramps linearly from 0 to its target over the
              first fraction F of the budget (changes the training channel: opt-in)
    si<init>  re-draw the scout's random network by scout_coverage.reinit (e.g. siout3,
              siortho3, sihe3); still a random init
    srepN     scout replay capacity N thousand transitions
    sepsX     scout epsilon constant X (joint_variants' seps is X = 0.05)
    slrX / glrX   scout / guide learning rate
    delayN    scout_delay_episodes = N thousand
    plX       positive listening (Eccles et al. 2019; changes the scout's objective: opt-in):
              the scout's loss adds X * (-) the L1 distance between softmax(Q(y)) and the batch
              mean of softmax(Q) over the scout's minibatch (its policy must depend on y)

    PYTHONPATH=src:. .venv/bin/python studies/joint_schedules.py base+abr5 --budget quick \
        --p-e 0.1,0.2
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import torch
from studies.joint_variants import variant_overrides
from studies.scout_coverage import reinit
from torch import Tensor

import effcomm.train.guided_robot as gr
from effcomm.agents.exploration import EpsilonSchedule
from effcomm.channels import ChannelSpec
from effcomm.evaluation import episode_lengths
from effcomm.fidelity import FIDELITIES
from effcomm.seeding import sub_seed
from effcomm.train.guided_robot.joint import JointLearners
from effcomm.train.guided_robot.loop import run_training
from effcomm.train.guided_robot.observations import pair_ids, pair_ids_of_obs, scout_view
from effcomm.train.guided_robot.trained import TrainedJoint

SCHEDULE_PREFIXES = ("abr", "flush", "peps", "curr", "si", "pl")


class ScheduledLearners(JointLearners):
    """JointLearners with phases (who learns, who is greedy), a p_e curriculum and a scout
    re-init. ``total_steps``: vector steps in the budget."""

    def __init__(self, c, gen, total_steps: int, opts: dict) -> None:
        super().__init__(c, gen)
        self.total, self.o, self.vstep = total_steps, opts, 0
        self.targets = [ch.p_e for ch in c.channels]
        if opts.get("scout_init"):
            reinit(self.scout.q, opts["scout_init"], gen)
            self.scout.q_target.load_state_dict(self.scout.q.state_dict())
        self.phase, self.phase_start_eps = -1, None
        self.used = torch.zeros(16, dtype=torch.long)

    # ------------------------------------------------------------------ schedule
    def who(self) -> str:
        """'guide', 'scout' or 'both' learn at the current vector step."""
        n = self.o.get("abr_phases", 0)
        if n == 0:
            return "both"
        span = self.o.get("abr_span", 1.0) * self.total
        if self.vstep >= span:
            return "both"
        ph = min(int(self.vstep * n / span), n - 1)
        return "guide" if ph % 2 == 0 else "scout"

    def _phase_index(self) -> int:
        n = self.o.get("abr_phases", 0)
        if n == 0:
            return 0
        span = self.o.get("abr_span", 1.0) * self.total
        return n if self.vstep >= span else min(int(self.vstep * n / span), n - 1)

    def _eps(self, base: Tensor, episodes: Tensor, learner: bool) -> Tensor:
        if not learner:
            return torch.zeros_like(base)
        x = self.o.get("phase_eps")
        if x is None or self.phase_start_eps is None or self.phase == 0:
            return base
        sched: EpsilonSchedule = self.c.epsilon
        decay = torch.exp(-(episodes - self.phase_start_eps).double() / sched.decay_episodes)
        return torch.maximum(base, (sched.eps_end + (x - sched.eps_end) * decay).float())

    def step(self, eps: Tensor, episodes: Tensor) -> Tensor:
        c = self.c
        ph = self._phase_index()
        if ph != self.phase:
            self.phase, self.phase_start_eps = ph, episodes.clone()
            w = self.who()
            if self.o.get("flush") and ph > 0:
                for buf, on in ((self.gbuf, w in ("guide", "both")),
                                (self.sbuf, w in ("scout", "both"))):  # fmt: skip
                    if on and w != "both":
                        buf._pos, buf._size = 0, 0
                if w == "scout":
                    self.pending = None
            print(f"  step {self.vstep}: phase {ph} ({w} learns) episodes "
                  f"{episodes.tolist()}", flush=True)  # fmt: skip
        F = self.o.get("curriculum")
        if F:
            frac = min(1.0, self.vstep / (F * self.total))
            for k, e in enumerate(self.envs):
                e.channel.p_e = self.targets[k] * frac
        self.vstep += 1
        w = self.who()
        eps_scout = eps if c.scout_epsilon is None else c.scout_epsilon(episodes)
        eps_g = self._eps(eps, episodes, w in ("guide", "both"))
        eps_s = self._eps(eps_scout, episodes, w in ("scout", "both"))
        q = torch.stack([pair_ids(e) for e in self.envs])  # [K, N]
        a1, msg = self._guide_act(self.obs_table[q], eps_g)
        y = torch.stack([e.transmit(msg[k]) for k, e in enumerate(self.envs)])
        y = scout_view(self.views, y, c.scout_input)
        if self.pending is not None:
            p = self.pending
            self.sbuf.add(obs=p[0], action=p[1], reward=p[2], next_obs=y, done=p[3])
        a2 = self.scout.act(y, eps_s, self.gen)
        out = [e.step(a2[k]) for k, e in enumerate(self.envs)]
        reward = torch.stack([o[1] for o in out])
        term = torch.stack([o[2] for o in out])
        next_q = torch.stack([pair_ids_of_obs(o[4]["final_observation"], c.L) for o in out])
        ep_len = torch.stack([o[4]["episode_length"] for o in out])
        self.gbuf.add(q=q, action=a1, reward=reward, next_q=next_q, done=term)
        if not c.train_scout:
            pass
        elif self.central:
            self.sbuf.add(obs=y, action=a2, reward=reward, next_q=next_q, done=term)
        else:
            self.pending = (y, a2, reward, term)
        return ep_len

    def update(self, episodes: Tensor) -> None:
        c, gen, table = self.c, self.gen, self.obs_table
        w = self.who()
        if w in ("guide", "both") and len(self.gbuf) >= self.guide_batch:
            b = self.gbuf.sample(self.guide_batch, gen)
            self.guide.update(table[b["q"]], b["action"], b["reward"], table[b["next_q"]],
                              b["done"], **self.guide_rng)  # fmt: skip
        if w == "guide" or not c.train_scout or len(self.sbuf) < c.scout.batch_size:
            return
        scout_on = episodes >= c.scout_delay_episodes
        if w == "both" and not bool(scout_on.any()):
            return
        active = None if (w == "scout" or bool(scout_on.all())) else scout_on
        s = self.sbuf.sample(c.scout.batch_size, gen)
        target = None
        if self.central:
            target = self.guide.td_target(s["reward"], table[s["next_q"]], s["done"],
                                          **self.guide_rng)  # fmt: skip
        lam = self.o.get("pos_listen", 0.0)
        if not lam:
            self.scout.update(s["obs"], s["action"], s["reward"], s.get("next_obs"), s["done"],
                              active, target=target)  # fmt: skip
            return
        sc = self.scout
        loss = sc.loss(s["obs"], s["action"], s["reward"], s.get("next_obs"), s["done"], target)
        pi = torch.softmax(sc.q(s["obs"]), dim=-1)  # [K, B, A]
        pl = (pi - pi.mean(dim=1, keepdim=True)).abs().sum(-1).mean(-1)  # [K]
        loss = loss - lam * pl
        total = loss.sum() if active is None else (loss * active).sum()
        sc.optimizer.zero_grad(set_to_none=True)
        total.backward()
        sc.optimizer.step()
        from effcomm.agents.nets import soft_update

        soft_update(sc.q_target, sc.q, sc.config.tau)


def split_variant(variant: str) -> tuple[str, dict]:
    """(joint_variants part string, schedule options)."""
    cfg_parts, opts, over = [], {}, {}
    for part in variant.split("+"):
        if part.startswith("abr"):
            spec = part[3:]
            n, _, span = spec.partition("@")
            opts["abr_phases"] = int(n)
            if span:
                opts["abr_span"] = float(span)
        elif part == "flush":
            opts["flush"] = True
        elif part.startswith("peps"):
            opts["phase_eps"] = float(part[4:])
        elif part.startswith("curr"):
            opts["curriculum"] = float(part[4:])
        elif part.startswith("si"):
            opts["scout_init"] = part[2:]
        elif part.startswith("pl"):
            opts["pos_listen"] = float(part[2:])
        elif part.startswith("srep"):
            over["srep"] = int(part[4:]) * 1000
        elif part.startswith("seps") and part != "seps":
            over["scout_epsilon"] = EpsilonSchedule(eps_0=float(part[4:]), eps_end=float(part[4:]))
        elif part.startswith("slr"):
            over["slr"] = float(part[3:])
        elif part.startswith("glr"):
            over["glr"] = float(part[3:])
        elif part.startswith("delay"):
            over["scout_delay_episodes"] = int(float(part[5:]) * 1000)
        else:
            cfg_parts.append(part)
    opts["over"] = over
    return "+".join(cfg_parts) or "base", opts


def build(variant: str, budget: str, channels, seed: int, seconds: float = 300.0):
    base_variant, opts = split_variant(variant)
    over = variant_overrides(base_variant)
    extra = dict(opts.pop("over"))
    cfg = gr.default_joint_config("quick", channels=channels, seed=seed, **over)
    if "srep" in extra:
        cfg = replace(cfg, scout=replace(cfg.scout, replay_capacity=extra.pop("srep")))
    if "slr" in extra:
        cfg = replace(cfg, scout=replace(cfg.scout, lr=extra.pop("slr")))
    if "glr" in extra:
        cfg = replace(cfg, guide_dqn=replace(cfg.guide_dqn, lr=extra.pop("glr")))
    cfg = replace(cfg, **extra)
    if budget == "seconds":
        cfg = replace(cfg, max_seconds=seconds, episodes=10**9, env_steps=None)
        total = 10**9
    else:
        steps = FIDELITIES[budget].joint.env_steps
        cfg = replace(cfg, episodes=10**9, env_steps=steps, history_every=max(steps // 2_000, 1))
        total = steps // cfg.num_envs
    return cfg, total, opts


def train(cfg, total: int, opts: dict) -> tuple[TrainedJoint, ScheduledLearners]:
    gen = torch.Generator().manual_seed(sub_seed(cfg.seed, "agents"))
    learners = ScheduledLearners(cfg, gen, total, opts)
    return run_training(cfg, learners, gen), learners


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("variant")
    ap.add_argument("--budget", choices=("seconds", "quick", "default"), default="quick")
    ap.add_argument("--seconds", type=float, default=300.0)
    ap.add_argument("--p-e", default="0.1,0.2")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    torch.set_num_threads(1)
    points = tuple(float(x) for x in args.p_e.split(","))
    channels = tuple(ChannelSpec("bsc", p_e=p) for p in points)
    cfg, total, opts = build(args.variant, args.budget, channels, args.seed, args.seconds)
    t0 = time.perf_counter()
    tj, _ = train(cfg, total, opts)
    cells = []
    for k, p in enumerate(points):
        member = tj[k]
        st = episode_lengths(member.make_env(5000, seed=123), member.act)
        with torch.no_grad():
            sym = member._symbols
            used = int(member.scout(sym[None])[0].argmax(-1).unique().numel())
        cells.append(f"p_e={p:g}: {st.mean.value:.3f} +- {st.mean.ci95:.3f} "
                     f"({st.truncated} trunc, {used} moves)")  # fmt: skip
    print(f"{args.variant} seed {args.seed} {tj.wall_seconds:.0f}s ({args.budget}) "
          f"{tj.updates} updates | " + " | ".join(cells)
          + f" | total {time.perf_counter() - t0:.0f}s", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
