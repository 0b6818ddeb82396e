"""Joint learning through a known channel (DIAL, Foerster et al. 2016), the grid-world analogue
of AE (KNOWN CHANNEL): beyond the paper, which never differentiates through the channel.

The guide's network maps its observation to ``M`` logits ``z``. Acting, it sends the BPSK word
``sign(z)`` through the real channel (the env's); learning, its message is DIAL's discretise /
regularise unit ``x = tanh((z + sigma eps) / 2)`` (``eps ~ N(0, 1)``), sent through the same
noise realisation the acting step met (BSC: the stored sign flips ``y = x * s``; AWGN: the stored
noise ``y = x + n``), so the scout's TD error ``Q(y, a) - (r + gamma max Q^-(y', .))`` has a
gradient with respect to the guide's weights: one loss trains both. The scout acts on ``y``
alone (decentralised execution); evaluation is greedy, ``sign(z)`` through the env's channel.

    OMP_NUM_THREADS=1 PYTHONPATH=src:. .venv/bin/python studies/joint_dial.py --budget default \
        --p-e 0.1,0.2
"""

from __future__ import annotations

import argparse
import copy
import math
import time

import torch
from torch import Tensor

from effcomm.agents.nets import EnsembleMLP, orthogonal_init_, soft_update
from effcomm.agents.optim import EnsembleAdam
from effcomm.channels import ChannelSpec
from effcomm.envs.guided_robot import GuidedRobotVecEnv
from effcomm.evaluation import episode_lengths
from effcomm.fidelity import FIDELITIES
from effcomm.train.guided_robot.observations import (
    guide_observation_table,
    pair_ids,
    pair_ids_of_obs,
)

MOVES = GuidedRobotVecEnv.num_moves


class Dial:
    """``K`` guide/scout teams trained end to end through their channels' noise."""

    def __init__(self, specs: list[ChannelSpec], args, gen: torch.Generator) -> None:
        self.specs, self.a, self.gen = specs, args, gen
        K, L, M, N = len(specs), args.L, args.M, args.num_envs
        self.K, self.M = K, M
        self.envs = [GuidedRobotVecEnv(N, L, args.delta, 200, M, s.build(), "binary",
                                       seed=1000 + k) for k, s in enumerate(specs)]  # fmt: skip
        self.table = guide_observation_table(L)
        self.guide = EnsembleMLP(K, 2 * L * L, M, (64, 64), None, gen)
        self.scout = EnsembleMLP(K, M, MOVES, (64, 64), None, gen)
        orthogonal_init_(self.scout, gen)
        if getattr(args, "guide_ortho", True):  # PyTorch's init gives 3 distinct words
            orthogonal_init_(self.guide, gen)
        self.guide_t = copy.deepcopy(self.guide).requires_grad_(False)
        self.scout_t = copy.deepcopy(self.scout).requires_grad_(False)
        params = [*self.guide.parameters(), *self.scout.parameters()]
        self.opt = EnsembleAdam(params, K, lr=args.lr)
        cap = args.replay
        self.buf = {"q": torch.zeros(K, cap, dtype=torch.long),
                    "noise": torch.zeros(K, cap, M), "a": torch.zeros(K, cap, dtype=torch.long),
                    "r": torch.zeros(K, cap), "nq": torch.zeros(K, cap, dtype=torch.long),
                    "done": torch.zeros(K, cap, dtype=torch.bool)}  # fmt: skip
        self.pos, self.size, self.cap = 0, 0, cap
        for e in self.envs:
            e.reset()

    # the channel's noise realisation, and the same noise applied to any (soft) message
    def noise_of(self, k: int, x: Tensor, y: Tensor) -> Tensor:
        return y * x if self.specs[k].kind == "bsc" else y - x

    def apply(self, x: Tensor, noise: Tensor) -> Tensor:
        """``x, noise: [K, B, M]`` -> what the scouts receive."""
        bsc = torch.tensor([s.kind == "bsc" for s in self.specs])[:, None, None]
        return torch.where(bsc, x * noise, x + noise)

    def fresh_noise(self, shape: tuple[int, ...]) -> Tensor:
        out = []
        for s in self.specs:
            if s.kind == "bsc":
                out.append(torch.where(torch.rand(shape, generator=self.gen) < s.p_e, -1.0, 1.0))
            else:
                var = 10 ** (-s.snr_db / 10)
                out.append(math.sqrt(var) * torch.randn(shape, generator=self.gen))
        return torch.stack(out)

    @torch.no_grad()
    def step(self, eps: Tensor) -> Tensor:
        K, N = self.K, self.a.num_envs
        q = torch.stack([pair_ids(e) for e in self.envs])  # [K, N]
        x = torch.where(self.guide(self.table[q]) >= 0, 1.0, -1.0)  # [K, N, M]
        y = torch.stack([e.transmit(x[k]) for k, e in enumerate(self.envs)])
        noise = torch.stack([self.noise_of(k, x[k], y[k]) for k in range(K)])
        greedy = self.scout(y).argmax(-1)
        rand = torch.randint(0, MOVES, (K, N), generator=self.gen)
        explore = torch.rand(K, N, generator=self.gen) < eps[:, None]
        a = torch.where(explore, rand, greedy)
        out = [e.step(a[k]) for k, e in enumerate(self.envs)]
        r = torch.stack([o[1] for o in out])
        term = torch.stack([o[2] for o in out])
        nq = torch.stack([pair_ids_of_obs(o[4]["final_observation"], self.a.L) for o in out])
        idx = (self.pos + torch.arange(N)) % self.cap
        for name, v in (("q", q), ("noise", noise), ("a", a), ("r", r), ("nq", nq),
                        ("done", term)):  # fmt: skip
            self.buf[name][:, idx] = v
        self.pos = (self.pos + N) % self.cap
        self.size = min(self.size + N, self.cap)
        return torch.stack([o[4]["episode_length"] for o in out])

    def update(self) -> None:
        B, g = self.a.batch, self.a.gamma
        i = torch.randint(0, self.size, (self.K, B), generator=self.gen)
        b = {n: v.gather(1, i[..., None].expand(-1, -1, *v.shape[2:]) if v.dim() == 3 else i)
             for n, v in self.buf.items()}  # fmt: skip
        z = self.guide(self.table[b["q"]])  # [K, B, M]
        x = torch.tanh((z + self.a.sigma * torch.randn(z.shape, generator=self.gen)) / 2)
        qa = self.scout(self.apply(x, b["noise"])).gather(-1, b["a"][..., None]).squeeze(-1)
        with torch.no_grad():
            xn = torch.where(self.guide_t(self.table[b["nq"]]) >= 0, 1.0, -1.0)
            yn = self.apply(xn, self.fresh_noise(xn.shape[1:]))
            an = self.scout(yn).argmax(-1, keepdim=True)  # double DQN
            vn = self.scout_t(yn).gather(-1, an).squeeze(-1)
            target = b["r"] + g * vn * (~b["done"])
        loss = 0.5 * (target - qa).pow(2).mean(1).sum()
        if self.a.spread > 0:  # against the collapse of every state's word onto one
            xc = x - x.mean(1, keepdim=True)
            cov = xc.transpose(1, 2) @ xc / x.shape[1]  # [K, M, M]
            eye = torch.eye(self.M)
            loss = loss + self.a.spread * ((x.mean(1).pow(2).sum(-1)
                                            + (cov - eye * cov.diagonal(0, 1, 2)[..., None]
                                               ).pow(2).sum((1, 2))
                                            + (1 - cov.diagonal(0, 1, 2)).clamp(min=0).sum(-1)
                                            ).sum())  # fmt: skip
        self.opt.zero_grad(set_to_none=True)
        loss.backward()
        self.opt.step()
        soft_update(self.guide_t, self.guide, 0.005)
        soft_update(self.scout_t, self.scout, 0.005)

    def act(self, k: int):
        def act(env: GuidedRobotVecEnv) -> Tensor:
            with torch.no_grad():
                z = self.guide.member(k)(self.table[pair_ids(env)][None])[0]
                y = env.transmit(torch.where(z >= 0, 1.0, -1.0))
                return self.scout.member(k)(y[None])[0].argmax(-1)

        return act


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", default="quick", choices=("quick", "default"))
    ap.add_argument("--p-e", default="0.1,0.2")
    ap.add_argument("--snr", default="", help="AWGN members instead (dB, comma-separated)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sigma", type=float, default=2.0, help="DRU noise std")
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument(
        "--spread",
        type=float,
        default=0.0,
        help="weight of the words' balance / decorrelation / variance penalty",
    )
    ap.add_argument("--eval", type=int, default=5000)
    ap.add_argument("--steps", type=int, default=0, help="vector steps (0: the budget's)")
    ap.add_argument("--guide-init", default="orthogonal", choices=("orthogonal", "default"))
    args = ap.parse_args()
    torch.set_num_threads(1)
    fid = FIDELITIES[args.budget].joint
    args.L, args.M, args.delta, args.num_envs, args.gamma = 8, 7, 0.0, fid.num_envs, 0.99
    args.batch, args.replay = 256, 100_000
    args.guide_ortho = args.guide_init == "orthogonal"
    specs = ([ChannelSpec("awgn", snr_db=float(s)) for s in args.snr.split(",")] if args.snr
             else [ChannelSpec("bsc", p_e=float(p)) for p in args.p_e.split(",")])  # fmt: skip
    gen = torch.Generator().manual_seed(args.seed)
    torch.manual_seed(args.seed)  # env-independent draws all use gen; this is a backstop
    team = Dial(specs, args, gen)
    steps = args.steps or fid.env_steps // args.num_envs
    ups = fid.updates_per_step
    decay = fid.epsilon_decay_episodes
    episodes = torch.zeros(len(specs))
    t0, credit = time.perf_counter(), 0.0
    for t in range(steps):
        eps = 0.05 + 0.85 * torch.exp(-episodes / decay)
        ep_len = team.step(eps)
        episodes += (ep_len > 0).sum(1).float()
        frac = t / steps
        for gr in team.opt.param_groups:
            gr["lr"] = args.lr * (0.1 + 0.9 * 0.5 * (1 + math.cos(math.pi * frac)))
        if team.size >= 1024:
            credit += ups
            while credit >= 1:
                team.update()
                credit -= 1
        if t % max(steps // 10, 1) == 0:
            print(f"  step {t}/{steps} episodes {episodes.tolist()} "
                  f"{time.perf_counter() - t0:.0f}s", flush=True)  # fmt: skip
    wall = time.perf_counter() - t0
    cells = []
    for k, s in enumerate(specs):
        env = GuidedRobotVecEnv(args.eval, 8, 0.0, 200, 7, s.build(), "binary", seed=123)
        st = episode_lengths(env, team.act(k))
        what = f"snr={s.snr_db:g}" if s.kind == "awgn" else f"p_e={s.p_e:g}"
        cells.append(f"{what}: {st.mean.value:.3f} +- {st.mean.ci95:.3f} ({st.truncated} trunc)")
    print(f"dial sigma={args.sigma} {args.budget} seed {args.seed} {wall:.0f}s | "
          + " | ".join(cells))  # fmt: skip


if __name__ == "__main__":
    main()
