"""Three agents on a multiple-access channel: what learned signals do about interference.

Two speakers each know one of K = 2 targets; one listener must name both
(``effcomm.envs.speaker_listener_v0`` with ``num_speakers=2``, max_cycles = 4). Each speaker
sends M = 2 BPSK symbols per step. Over the multiple-access channel
(:class:`effcomm.channels.MultipleAccessAWGN`) the listener hears only the *sum* of the two
signals plus noise, ``y = m_0 + m_1 + n``; the reference is the same SNR without interference,
two orthogonal AWGN links (the listener hears ``m_0 + n_0`` and ``m_1 + n_1`` apart).

Interference decides what a code can do: with ``d_i = c_i(0) - c_i(1)`` the difference between
speaker ``i``'s two codewords, two target pairs collide at the listener exactly when
``d_0 = +-d_1``. Speakers that used the same code (or a single channel use) would lose a quarter
of the target pairs (accuracy <= 0.75 even without noise). The script trains independent DQN
learners, then prints each speaker's learned codebook, whether the signatures collide, the
minimum distance of the four superposed points, and the ML-decoding accuracy of the learned
code against the best code for this channel.

Run: ``.venv/bin/python examples/mac_interference.py [--out results/examples]`` (about 1.5
minutes on one CPU core). Writes ``mac_interference.csv`` and ``mac_interference.png``.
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

from effcomm.channels import AWGN, MultipleAccessAWGN, bpsk
from effcomm.comm.train import TrainConfig, train_independent
from effcomm.envs import speaker_listener_v0

K, T, M = 2, 4, 2
SPEAKERS = ["speaker_0", "speaker_1"]
LINKS = [(s, "listener_0") for s in SPEAKERS]
GAME = functools.partial(
    speaker_listener_v0.parallel_env, num_speakers=2, num_targets=K, max_cycles=T
)
SNR = [0.0, 5.0, 10.0]
WORDS = bpsk(torch.tensor(list(itertools.product((0, 1), repeat=M))))  # [4, M]


def accuracy(ret: float) -> float:
    """Per-target accuracy on the informed steps (a blind step scores 1/K)."""
    return (ret - 1.0 / K) / (T - 1)


def superposed(c0: torch.Tensor, c1: torch.Tensor) -> torch.Tensor:
    """``[K, M]`` codebooks -> ``[K*K, M]`` received points, row ``a * K + b``."""
    return (c0[:, None, :] + c1[None, :, :]).reshape(K * K, M)


def ml_accuracy(c0: torch.Tensor, c1: torch.Tensor, snr_db: float, n: int = 40_000) -> float:
    """Monte-Carlo per-target accuracy of ML (nearest point) decoding of the sum over the MAC;
    ties between coinciding points are broken by lowest index."""
    gen = torch.Generator().manual_seed(1)
    pts = superposed(c0, c1)
    sent = torch.randint(0, K * K, (n,), generator=gen)
    y = pts[sent] + math.sqrt(10 ** (-snr_db / 10)) * torch.randn(n, M, generator=gen)
    dec = torch.cdist(y, pts).argmin(dim=1)
    right = (dec // K == sent // K).double() + (dec % K == sent % K).double()
    return right.mean().item() / 2


def best_mac_code(snr_db: float, n: int = 10_000) -> float:
    """The best per-target ML accuracy over all pairs of 2-word BPSK codebooks."""
    books = [WORDS[list(p)] for p in itertools.permutations(range(len(WORDS)), K)]
    return max(ml_accuracy(a, b, snr_db, n) for a in books for b in books)


def codebook(result, speaker: str) -> torch.Tensor:
    """The greedy codeword of each target: ``[K, M]`` +-1."""
    learner = result.learners[speaker]
    _, message = learner.act(torch.eye(K), 0.0)
    return learner.symbols(message)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/examples", help="output folder")
    parser.add_argument("--episodes", type=int, default=4000, help="training episodes per run")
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
    t0 = time.perf_counter()
    rows, books = [], {}
    for snr in SNR:
        for name, channel in (("MAC", MultipleAccessAWGN(snr)), ("orthogonal", AWGN(snr))):
            r = train_independent(GAME, channel, "dqn", M=M, topology=LINKS, config=cfg)
            acc, ci = accuracy(r.eval_return.value), r.eval_return.ci95 / (T - 1)
            c0, c1 = codebook(r, SPEAKERS[0]), codebook(r, SPEAKERS[1])
            d0, d1 = c0[0] - c0[1], c1[0] - c1[1]
            pts = superposed(c0, c1)
            if name == "MAC":  # the superposition only matters where the signals add up
                collide: bool | str = bool(torch.equal(d0, d1) or torch.equal(d0, -d1))
                dmin, dot = torch.pdist(pts).min().item(), float(d0 @ d1)
                ml, best = ml_accuracy(c0, c1, snr, args.mc), best_mac_code(snr, args.mc // 4)
            else:
                collide, dmin, dot, ml, best = "", math.nan, math.nan, math.nan, math.nan
            rows.append((name, snr, acc, ci, ml, best, collide, dmin, dot))
            books[(name, snr)] = (c0, c1)
            print(
                f"{name:>10} SNR {snr:4.1f} dB: accuracy {acc:.3f} +- {ci:.3f} [{r.wall_s:.1f} s]"
            )
            print(f"{'':12}codebooks  speaker_0 {c0.int().tolist()}  speaker_1 {c1.int().tolist()}")
            if name == "MAC":
                print(f"{'':12}signatures d0 = {d0.int().tolist()}, d1 = {d1.int().tolist()}, "
                      f"d0.d1 = {float(d0 @ d1):+.0f}, collide: {collide}; superposed points "
                      f"{pts.int().tolist()}, min distance {dmin:.2f}")  # fmt: skip
                print(
                    f"{'':12}ML decoding of the learned code {ml:.3f}, of the best code {best:.3f}"
                )
    wall = time.perf_counter() - t0

    with (out / "mac_interference.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["channel", "snr_db", "accuracy", "accuracy_CI95", "ml_learned_code",
                    "ml_best_code", "collide", "min_distance", "d0_dot_d1"])  # fmt: skip
        for row in rows:
            w.writerow([row[0], row[1], *(f"{v:.4f}" for v in row[2:6]), *row[6:]])

    fig, axes = plt.subplots(1, 1 + len(SNR), figsize=(4 * (1 + len(SNR)), 4))
    ax = axes[0]
    for name, style in (("MAC", "o-"), ("orthogonal", "s-")):
        pts = [r for r in rows if r[0] == name]
        ax.errorbar([r[1] for r in pts], [r[2] for r in pts], yerr=[r[3] for r in pts],
                    fmt=style, capsize=3, label=f"learned, {name}")  # fmt: skip
    mac = [r for r in rows if r[0] == "MAC"]
    ax.plot([r[1] for r in mac], [r[4] for r in mac], "bx:", label="learned MAC code + ML")
    ax.plot([r[1] for r in mac], [r[5] for r in mac], "k:", label="best MAC code + ML")
    ax.axhline(0.75, color="r", ls="--", label="colliding codes, no noise")
    ax.axhline(0.5, color="gray", ls="--", label="no channel")
    ax.set_xlabel("SNR per user (dB)")
    ax.set_ylabel("per-target accuracy on informed steps")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    for bx, snr in zip(axes[1:], SNR, strict=True):
        c0, c1 = books[("MAC", snr)]
        for k, p in enumerate(superposed(c0, c1).tolist()):
            bx.plot(*p, "o", ms=10)
            bx.annotate(f"({k // K}, {k % K})", p, textcoords="offset points", xytext=(6, 6))
        bx.set_title(f"listener hears m0 + m1, learned at {snr:.0f} dB", fontsize=9)
        bx.set_xlabel("channel use 1")
        bx.set_ylabel("channel use 2")
        bx.set_xlim(-3, 3)
        bx.set_ylim(-3, 3)
        bx.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(out / "mac_interference.png", dpi=120)
    print(f"wrote {out / 'mac_interference.csv'} and .png in {wall:.0f} s")


if __name__ == "__main__":
    main()
