"""How many of the 16 moves a randomly initialised scout network decodes the 128 BPSK words to,
under PyTorch's default init and other random inits, and the best any guide can do for that
random code (exact, value iteration on the 8x8 grid, BSC; a BSC's outputs are again the 128
words, so the words are all a scout ever sees).

For each init and each of ``--seeds`` networks (the scout's 7-64-64-16 DQN) it prints the
number of distinct greedy moves over the 128 words, the entropy (bits) of the move histogram,
and WORD(p): the best guide's expected steps for that fixed decoding at p_e = 0, 0.1, 0.2
(``word_optimal_policy``; LB = 2.375 at p_e = 0). Mean, min and max over the seeds.

    .venv/bin/python studies/scout_coverage.py --seeds 20
"""

from __future__ import annotations

import argparse
import math

import numpy as np
import torch

from effcomm.agents.nets import EnsembleMLP
from effcomm.baselines.grid_optimal import next_cell_table, word_optimal_policy
from effcomm.envs.guided_robot import message_index_to_symbols
from effcomm.envs.moves import MOVE_LIST

L, M, A = 8, 7, 16


def reinit(net: EnsembleMLP, kind: str, gen: torch.Generator) -> None:
    """Re-draw ``net``'s weights in place by ``kind`` (every kind is random)."""
    ws, bs = net.weights, net.biases
    n = len(ws)
    with torch.no_grad():
        if kind == "default":  # PyTorch's nn.Linear default (what EnsembleMLP(init_std=None) does)
            return
        if kind.startswith("out"):  # "outX": default init, last layer's weights scaled by X
            ws[n - 1].mul_(float(kind[3:]))
            return
        if kind == "zerobias":  # default init, zero biases everywhere
            for b in bs:
                b.zero_()
            return
        if kind == "zerooutbias":
            bs[n - 1].zero_()
            return
        if kind.startswith("ortho"):  # orthogonal weights (gain sqrt 2 hidden, g last), zero b;
            # "orthoB<s>": hidden biases N(0, s^2) instead of 0
            spec, _, bstd = kind[5:].partition("B")
            g_out = float(spec or 1.0)
            for i, w in enumerate(ws):
                for k in range(w.shape[0]):
                    t = torch.empty(w.shape[2], w.shape[1])
                    gain = g_out if i == n - 1 else math.sqrt(2.0)
                    torch.nn.init.orthogonal_(t, gain=gain, generator=gen)
                    w[k].copy_(t.T)
            for i, b in enumerate(bs):
                b.zero_()
                if bstd and i < n - 1:
                    b.normal_(0.0, float(bstd), generator=gen)
            return
        if kind.startswith("he"):  # "heX": N(0, 2/fan_in) weights, last layer x X, zero biases
            scale = float(kind[2:] or 1.0)
            for i, w in enumerate(ws):
                std = math.sqrt(2.0 / w.shape[1]) * (scale if i == n - 1 else 1.0)
                w.normal_(0.0, std, generator=gen)
            for b in bs:
                b.zero_()
            return
        if kind == "paper":  # N(0, 0.01^2), zero biases
            for w in ws:
                w.normal_(0.0, 0.01, generator=gen)
            for b in bs:
                b.zero_()
            return
    raise SystemExit(f"unknown init {kind!r}")


def word_confusion(p: float, moves_of_word: np.ndarray, symbols: np.ndarray) -> np.ndarray:
    flips = (symbols[:, None, :] != symbols[None, :, :]).sum(-1)
    channel = p**flips * (1.0 - p) ** (M - flips)  # [sent, received]
    return channel @ np.eye(A)[moves_of_word]


def reachable_steps(moves_used: np.ndarray) -> tuple[float, float]:
    """The best guide at p_e = 0 for a scout with only these moves: (share of the start pairs
    whose treasure is unreachable, mean shortest path over the reachable ones); BFS."""
    C = L * L
    nxt = next_cell_table(L, np.array(MOVE_LIST)[moves_used])  # [C, m]
    dist = np.full((C, C), np.inf)  # [treasure, scout]
    for g in range(C):
        dist[g, g] = 0.0
        frontier, d = [g], 0
        # reverse BFS: cells from which one move reaches a cell at distance d
        while frontier:
            d += 1
            hit = np.isin(nxt, frontier).any(1) & ~np.isfinite(dist[g])
            frontier = list(np.flatnonzero(hit))
            dist[g, frontier] = d
    off = ~np.eye(C, dtype=bool)
    reach = np.isfinite(dist) & off
    return float(1 - reach.sum() / off.sum()), float(dist[reach].mean())


def mean_steps(steps: np.ndarray) -> float:
    C = steps.shape[0]
    return float(steps.sum() / (C * (C - 1)))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument(
        "--inits", default="paper,default,zerooutbias,zerobias,out3,out10,ortho,ortho3,he,he3"
    )
    ap.add_argument("--p-e", default="0,0.1,0.2", help="'' for coverage only")
    args = ap.parse_args()
    sym = message_index_to_symbols(torch.arange(2**M), M)  # [128, 7] +-1
    sym_np = sym.numpy()
    ps = [float(x) for x in args.p_e.split(",") if x]
    print("| init | moves used (mean, min-max) | entropy (bits) | all pairs reachable | "
          "unreachable pairs | p_e = 0 best guide (reachable pairs; LB 2.375) | "
          + " | ".join(f"WORD p_e={p:g} (mean, min-max)" for p in ps) + " |")  # fmt: skip
    print("|---|---|---|---|---|---|" + "---|" * len(ps))
    for kind in args.inits.split(","):
        used, ent, vals, unreach, lb0 = [], [], [], [], []
        for s in range(args.seeds):
            gen = torch.Generator().manual_seed(1000 + s)
            net = EnsembleMLP(1, M, A, (64, 64), None, gen)
            reinit(net, kind, gen)
            with torch.no_grad():
                moves = net(sym[None])[0].argmax(-1).numpy()
            counts = np.bincount(moves, minlength=A)
            used.append(int((counts > 0).sum()))
            f = counts[counts > 0] / counts.sum()
            ent.append(float(-(f * np.log2(f)).sum()))
            u, s0 = reachable_steps(np.flatnonzero(counts))
            unreach.append(u)
            lb0.append(s0)
            if u > 0:
                continue  # WORD is infinite
            vals.append([
                mean_steps(word_optimal_policy(L, 0.0, word_confusion(p, moves, sym_np)).steps)
                for p in ps
            ])  # fmt: skip
        v = np.array(vals).reshape(-1, max(len(ps), 1))
        cells = [f"{v[:, j].mean():.2f} ({v[:, j].min():.2f}-{v[:, j].max():.2f})"
                 if len(v) else "-" for j in range(len(ps))]  # fmt: skip
        ok = sum(u == 0 for u in unreach)
        print(f"| {kind} | {np.mean(used):.1f} ({min(used)}-{max(used)}) | {np.mean(ent):.2f} | "
              f"{ok} of {args.seeds} | {100 * np.mean(unreach):.1f}% | {np.mean(lb0):.3f} | "
              + " | ".join(cells) + " |", flush=True)  # fmt: skip


if __name__ == "__main__":
    main()
