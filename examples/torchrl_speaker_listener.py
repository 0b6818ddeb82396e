"""Speaker-listener over a BSC: TorchRL's IPPO and MAPPO against effcomm's independent learners.

The game, link, channel uses and evaluation of ``speaker_listener_noise.py`` (K = 4 targets,
max_cycles = 4, ``speaker_0 -> listener_0``, M = 3 bits per step, greedy evaluation episodes,
accuracy ``(return - 1/4) / 3`` on informed steps), trained three ways at each p_e:

- ``dqn``: effcomm's independent learners (``train_independent``, 2,000 episodes, 16 env copies,
  epsilon decay over 600 episodes: the settings of docs/framework_results.md's table);
- ``ippo`` / ``mappo``: TorchRL's PPO through ``PettingZooWrapper``
  (:func:`effcomm.comm.torchrl_ppo.train_ppo`), ``--frames`` env steps (default 8,000: the
  2,000 episodes of 4 steps that DQN gets);

against the best 4-word code of 3 bits with maximum-likelihood decoding (exact). Needs the
``torchrl`` extra.

Run: ``OMP_NUM_THREADS=1 .venv/bin/python examples/torchrl_speaker_listener.py --out
results/examples`` (about 13 minutes on a loaded 2-core machine). Writes (atomically)
``torchrl_speaker_listener.csv``: one row per learner, p_e and seed with the accuracy, its 95%
half-width over the greedy episodes, the best code's, the budget and the wall time. With
``--seeds N`` (seeds ``--seed`` .. ``--seed + N - 1``) it also prints, per learner and p_e, the
mean accuracy over the seeds with its t-interval across seeds (``--name`` names the CSV);
``--summarize CSV [CSV ...]`` prints the same from CSVs already written, training nothing.
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import torch
from speaker_listener_noise import GAME, LINK, M, T, accuracy, best_code_bsc  # beside this file

from effcomm.channels import BSC
from effcomm.comm.torchrl_ppo import PPOConfig, train_ppo
from effcomm.comm.train import TrainConfig, train_independent
from effcomm.experiments.aggregate import seed_mean_ci
from effcomm.io import atomic_write


def summarize(files: list[str]) -> None:
    """Mean accuracy over the seeds of ``files`` per learner and p_e, with its t-interval."""
    groups: dict[tuple[str, str], list[tuple[int, float]]] = {}
    for name in files:
        with open(name, newline="") as f:
            for r in csv.DictReader(f):
                groups.setdefault((r["algo"], r["p_e"]), []).append(
                    (int(r["seed"]), float(r["accuracy"]))
                )
    for (algo, p_e), rows in sorted(groups.items(), key=lambda kv: (float(kv[0][1]), kv[0][0])):
        mean, half = seed_mean_ci([a for _, a in rows])
        seeds = ", ".join(f"{a:.3f}" for _, a in sorted(rows))
        print(f"{algo:>5} p_e={p_e:<5}: {mean:.3f} +- {half:.3f} over {len(rows)} seeds ({seeds})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/examples", help="output folder")
    parser.add_argument("--pe", default="0.05,0.1,0.2,0.3", help="crossover probabilities")
    parser.add_argument("--algos", default="dqn,ippo,mappo", help="learners, joined by commas")
    parser.add_argument("--frames", type=int, default=8000, help="env steps of ippo / mappo")
    parser.add_argument("--episodes", type=int, default=2000, help="training episodes of dqn")
    parser.add_argument("--eval-episodes", type=int, default=2000, help="greedy episodes")
    parser.add_argument("--seed", type=int, default=0, help="first seed")
    parser.add_argument("--seeds", type=int, default=1, help="seeds per learner and p_e")
    parser.add_argument("--name", default="torchrl_speaker_listener", help="CSV file name")
    parser.add_argument("--summarize", nargs="+", metavar="CSV",
                        help="train nothing: print the mean accuracy over the seeds of these "
                        "CSVs (written by this script) per learner and p_e")  # fmt: skip
    args = parser.parse_args()
    if args.summarize:
        summarize(args.summarize)
        return
    torch.set_num_threads(1)
    algos = [a.strip() for a in args.algos.split(",") if a.strip()]
    unknown = set(algos) - {"dqn", "ippo", "mappo"}
    if unknown:
        parser.error(f"--algos: unknown {sorted(unknown)}; choose among dqn, ippo, mappo")
    if args.seeds < 1:
        parser.error(f"--seeds must be >= 1, got {args.seeds}")
    rows = []
    for p_e in (float(x) for x in args.pe.split(",")):
        ref = best_code_bsc(p_e)
        for algo in algos:
            for seed in range(args.seed, args.seed + args.seeds):
                t0 = time.perf_counter()
                if algo == "dqn":
                    cfg = TrainConfig(episodes=args.episodes, eval_episodes=args.eval_episodes,
                                      eps_decay_episodes=600, seed=seed)  # fmt: skip
                    r = train_independent(GAME, BSC(p_e), "dqn", M=M, topology=LINK, config=cfg)
                    budget = f"{args.episodes} episodes ({args.episodes * T} env steps)"
                else:
                    pcfg = PPOConfig(frames=args.frames, eval_episodes=args.eval_episodes,
                                     seed=seed)  # fmt: skip
                    r = train_ppo(GAME, BSC(p_e), algo, M=M, topology=LINK, config=pcfg)
                    budget = f"{r.frames} env steps ({r.frames // T} episodes)"
                wall = time.perf_counter() - t0
                acc, ci = accuracy(r.eval_return.value), r.eval_return.ci95 / (T - 1)
                rows.append((algo, p_e, seed, acc, ci, ref, budget, wall))
                print(f"{algo:>5} p_e={p_e:<5} seed {seed}: accuracy {acc:.3f} +- {ci:.3f} "
                      f"(best code + ML {ref:.3f}), {budget}, {wall:.0f} s",
                      flush=True)  # fmt: skip
            if args.seeds > 1:
                mean, half = seed_mean_ci([r[3] for r in rows[-args.seeds :]])
                print(f"{algo:>5} p_e={p_e:<5}: mean over {args.seeds} seeds {mean:.3f} +- "
                      f"{half:.3f} (t-interval across seeds)", flush=True)  # fmt: skip

    out = Path(args.out) / f"{args.name}.csv"

    def write(tmp: Path) -> None:
        with tmp.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["algo", "p_e", "seed", "accuracy", "accuracy_CI95", "best_code_ml",
                        "budget", "wall_s"])  # fmt: skip
            w.writerows((a, p, sd, f"{x:.4f}", f"{c:.4f}", f"{b:.4f}", bud, f"{s:.1f}")
                        for a, p, sd, x, c, b, bud, s in rows)  # fmt: skip

    atomic_write(out, write)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
