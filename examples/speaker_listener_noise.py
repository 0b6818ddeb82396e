"""Speaker-listener over noisy channels: how learned communication degrades with noise.

A speaker knows which of K = 4 targets is the right one and sends M = 3 channel uses per step; a
listener names the target from what it hears (``effcomm.envs.speaker_listener_v0``, max_cycles =
4: a blind first guess, then three informed ones). Both are independent learners trained by
``effcomm.comm.train.train_independent`` over

- a BSC (binary messages, DQN over the 2^3 words) for p_e in 0 .. 0.3,
- an AWGN channel with binary messages (DQN) and with real, power-normalised ones (DDPG),

and compared with a clean channel (noiseless) and with no channel at all (the agents cannot
talk; the listener can only guess). The y axis is the listener's accuracy on informed steps,
``(return - 1/K) / (max_cycles - 1)``; for reference, the best 4-word code of 3 symbols with
maximum-likelihood decoding (exact for the BSC, Monte Carlo for AWGN).

Run: ``.venv/bin/python examples/speaker_listener_noise.py [--out results/examples]``
(about 1.5 minutes on one CPU core). Writes ``speaker_listener_noise.csv`` and ``.png``.
"""

from __future__ import annotations

import argparse
import csv
import functools
import itertools
import math
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import torch

from effcomm.channels import AWGN, BSC, Noiseless, bpsk
from effcomm.comm.train import TrainConfig, train_independent
from effcomm.envs import speaker_listener_v0

K, T, M = 4, 4, 3
LINK = [("speaker_0", "listener_0")]
GAME = functools.partial(speaker_listener_v0.parallel_env, num_targets=K, max_cycles=T)
PE = [0.0, 0.05, 0.1, 0.2, 0.3]
SNR = [-6.0, -3.0, 0.0, 3.0, 6.0]


def accuracy(ret: float) -> float:
    """Listener accuracy on the informed steps of an episode of return ``ret``."""
    return (ret - 1.0 / K) / (T - 1)


def best_code_bsc(p_e: float) -> float:
    """Exact ML success probability of the best K-word code in {0,1}^M over BSC(p_e)."""
    words = list(itertools.product((0, 1), repeat=M))
    best = 0.0
    for code in itertools.combinations(words, K):
        total = 0.0
        for y in words:
            total += max(
                p_e ** sum(a != b for a, b in zip(c, y, strict=True))
                * (1 - p_e) ** sum(a == b for a, b in zip(c, y, strict=True))
                for c in code
            )
        best = max(best, total / K)
    return best


def best_code_awgn(snr_db: float, real: bool, n: int = 40_000) -> float:
    """Monte-Carlo ML (nearest-codeword) success of the best K-word code over AWGN(snr_db):
    BPSK words of {-1, +1}^M, or (``real``) the regular simplex scaled to ``||c||^2 = M``."""
    gen = torch.Generator().manual_seed(0)
    if real:  # K = 4 points in R^3: the regular tetrahedron, the best 4-point spherical code
        codes = [
            torch.tensor([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], dtype=torch.float)
        ]
    else:
        words = bpsk(torch.tensor(list(itertools.product((0, 1), repeat=M))))
        codes = [words[list(c)] for c in itertools.combinations(range(2**M), K)]
    sigma = math.sqrt(10 ** (-snr_db / 10))
    best = 0.0
    for code in codes:
        sent = torch.randint(0, K, (n,), generator=gen)
        y = code[sent] + sigma * torch.randn(n, M, generator=gen)
        decided = torch.cdist(y, code).argmin(dim=1)
        best = max(best, (decided == sent).double().mean().item())
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/examples", help="output folder")
    parser.add_argument("--episodes", type=int, default=2000, help="training episodes per run")
    parser.add_argument(
        "--eval-episodes", type=int, default=2000, help="greedy evaluation episodes"
    )
    parser.add_argument("--mc", type=int, default=40_000, help="Monte-Carlo messages per code")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    torch.set_num_threads(1)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cfg = TrainConfig(
        episodes=args.episodes,
        eval_episodes=args.eval_episodes,
        eps_decay_episodes=600,
        seed=args.seed,
    )
    rows = []
    t0 = time.perf_counter()

    def run(series: str, x: float, channel, algo: str, reference: float) -> None:
        r = train_independent(GAME, channel, algo, M=M, topology=LINK, config=cfg)
        acc, ci = accuracy(r.eval_return.value), r.eval_return.ci95 / (T - 1)
        rows.append((series, x, acc, ci, reference))
        print(f"{series:>12} x={x:5}: accuracy {acc:.3f} +- {ci:.3f} (best code {reference:.3f})"
              f" [{r.wall_s:.1f} s]")  # fmt: skip

    run("no channel", math.nan, None, "dqn", 1.0 / K)
    run("clean dqn", math.nan, Noiseless(), "dqn", 1.0)
    run("clean ddpg", math.nan, Noiseless(), "ddpg", 1.0)
    for p in PE:
        run("BSC dqn", p, BSC(p), "dqn", best_code_bsc(p))
    for s in SNR:
        run("AWGN dqn", s, AWGN(s), "dqn", best_code_awgn(s, real=False, n=args.mc))
        run("AWGN ddpg", s, AWGN(s), "ddpg", best_code_awgn(s, real=True, n=args.mc))
    wall = time.perf_counter() - t0

    with (out / "speaker_listener_noise.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["series", "x", "accuracy", "accuracy_CI95", "best_code_ml"])
        w.writerows((s, x, f"{a:.4f}", f"{c:.4f}", f"{b:.4f}") for s, x, a, c, b in rows)

    ref = {s: a for s, x, a, _, _ in rows if math.isnan(x)}
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    panels = [(axes[0], ["BSC dqn"], "crossover probability p_e"),
              (axes[1], ["AWGN dqn", "AWGN ddpg"], "SNR (dB)")]  # fmt: skip
    for ax, series, xlabel in panels:
        for s in series:
            pts = [(x, a, c, b) for ss, x, a, c, b in rows if ss == s]
            xs = [p[0] for p in pts]
            ax.errorbar(xs, [p[1] for p in pts], yerr=[p[2] for p in pts], marker="o",
                        capsize=3, label=f"learned, {s.split()[1].upper()}")  # fmt: skip
            kind = "binary code" if s.endswith("dqn") else "real code (tetrahedron)"
            ax.plot(xs, [p[3] for p in pts], ls=":", label=f"best {kind} + ML")
        ax.axhline(ref["clean dqn"], color="g", ls="--", label="clean channel (DQN)")
        ax.axhline(ref["no channel"], color="r", ls="--", label="no channel")
        ax.set_xlabel(xlabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0].set_ylabel("listener accuracy on informed steps")
    fig.suptitle(f"Speaker-listener, K = {K} targets, M = {M} channel uses, "
                 f"{args.episodes} training episodes")  # fmt: skip
    fig.tight_layout()
    fig.savefig(out / "speaker_listener_noise.png", dpi=120)
    print(f"wrote {out / 'speaker_listener_noise.csv'} and .png in {wall:.0f} s")


if __name__ == "__main__":
    main()
