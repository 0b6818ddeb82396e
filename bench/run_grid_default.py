"""Default-fidelity grid-world experiments: bsc_grid_world (and awgn_grid_world with --figure).

Trains the noiseless DQN of separate learning once per delta, and every learned point of the
figure as one batched ensemble (7 p_e x 2 deltas = 14 teams for BSC), then evaluates every column
with 10K greedy episodes on common seeds and writes CSVs (and run directories) under OUT.

    .venv/bin/python bench/run_grid_default.py --out /tmp/grid_results --joint-minutes 30
    .venv/bin/python bench/run_grid_default.py --figure awgn --joint-minutes 30
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path

import torch

from effcomm.baselines import HammingSeparation, lower_bound, optimal_separation
from effcomm.codes import hc_mapping, rc_mapping
from effcomm.envs.guided_robot import GuidedRobotVecEnv
from effcomm.evaluation import episode_lengths
from effcomm.seeding import sub_seed
from effcomm.train.checkpoint import save_joint, save_separation
from effcomm.train.guided_robot import (
    ChannelSpec,
    default_joint_config,
    default_noiseless_config,
    train_joint,
    train_noiseless_dqn,
)

PE = (0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3)
SNR = (0.0, 3.0, 6.0, 9.0, 12.0, 15.0, 18.0, 21.0, 23.0)
DELTAS = (0.0, 0.05)


def _eval(env: GuidedRobotVecEnv, act) -> tuple[float, float, int]:
    s = episode_lengths(env, act)
    return s.mean.value, s.mean.ci95, s.truncated


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--figure", choices=("bsc", "awgn"), default="bsc")
    ap.add_argument("--out", default="/tmp/grid_results")
    ap.add_argument("--episodes", type=int, default=10_000, help="evaluation episodes")
    ap.add_argument("--joint-minutes", type=float, default=30.0)
    ap.add_argument("--fidelity", default="default")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--part", choices=("all", "separation"), default="all",
        help="separation: only the noiseless DQN, HAMMING, OPT and LB columns",
    )  # fmt: skip
    args = ap.parse_args()
    torch.set_num_threads(1)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    log = open(out / f"{args.figure}_log.txt", "a")  # noqa: SIM115

    def say(msg: str) -> None:
        line = f"[{time.perf_counter() - t0:7.1f}s] {msg}"
        print(line, flush=True)
        log.write(line + "\n")
        log.flush()

    # ---- separate learning: the noiseless DQN, once per delta
    ncfg = default_noiseless_config(args.fidelity, deltas=DELTAS, seed=args.seed)
    noiseless = train_noiseless_dqn(ncfg)
    say(f"noiseless DQN: {noiseless.updates} updates, {noiseless.wall_seconds:.0f}s")
    tables = {d: noiseless.table(k) for k, d in enumerate(DELTAS)}
    for d in DELTAS:
        env = GuidedRobotVecEnv(args.episodes, 8, d, seed=sub_seed(args.seed, "lb", d))
        tab = tables[d]
        m, ci, tr = _eval(env, lambda e, tab=tab: tab[e.treasure_cell, e.scout_cell])
        say(
            f"noiseless DQN delta={d}: {m:.4f} +- {ci:.4f} (trunc {tr}), LB {lower_bound(8, d):.4f}"
        )

    # ---- joint learning: every point of the figure in one ensemble
    if args.figure == "bsc":
        points = PE
        specs = [ChannelSpec("bsc", p_e=p) for p in points]
        guides = ("binary",)
    else:
        points = SNR
        specs = [ChannelSpec("awgn", snr_db=s) for s in points]
        guides = ("binary", "real")
    members = [
        (g, d, p, s) for g in guides for d in DELTAS for p, s in zip(points, specs, strict=True)
    ]
    trained = {}
    if args.part == "separation":
        guides = ()
    for g in guides:
        mem = [(d, p, s) for gg, d, p, s in members if gg == g]
        cfg = default_joint_config(
            args.fidelity,
            tuple(s for _, _, s in mem),
            deltas=tuple(d for d, _, _ in mem),
            guide=g,
            seed=args.seed,
            max_seconds=args.joint_minutes * 60 / len(guides),
        )
        say(f"joint {g}: {len(mem)} members, budget {cfg.episodes} episodes / "
            f"{cfg.max_seconds:.0f}s")  # fmt: skip
        tj = train_joint(cfg, progress=lambda e, s, *_: say(f"  {e} episodes, {s:.0f}s"))
        say(f"joint {g}: {tj.updates} updates, {tj.env_steps} env steps per member, "
            f"{tj.wall_seconds:.0f}s")  # fmt: skip
        eps, steps = tj.history.as_arrays()
        with open(out / f"{args.figure}_{g}_history.csv", "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["Step", *[f"{g}_d{d}_{p}" for d, p, _ in mem]])
            for i in range(len(eps)):
                w.writerow([int(eps[i]), *[f"{v:.4f}" for v in steps[i]]])
        for k, (d, p, _) in enumerate(mem):
            trained[(g, d, p)] = tj[k]

    # ---- evaluation, common random numbers per (delta, point)
    rows = []
    x = "PE" if args.figure == "bsc" else "SNR"
    for d in DELTAS:
        for p, spec in zip(points, specs, strict=True):
            seed = sub_seed(args.seed, "eval", args.figure, d, p)
            row = {x: p, "delta": d}

            def env(spec=spec, d=d, seed=seed, inputs="binary"):
                return GuidedRobotVecEnv(
                    args.episodes, 8, d, channel=spec.build(), guide_inputs=inputs, seed=seed
                )

            for g in guides:
                tm = trained[(g, d, p)]
                col = g.upper()
                row[col], row[col + "_CI95"], row[col + "_TRUNC"] = _eval(env(inputs=g), tm.act)
                save_joint(out / "runs" / f"{args.figure}_{g}_d{d}_{p}", tm,
                           {"mean_steps": row[col], "ci95": row[col + "_CI95"]})  # fmt: skip
            for name, mp in (("HC", hc_mapping()), ("RC", rc_mapping(0))):
                sep = HammingSeparation(tables[d], mp)
                v = _eval(env(), sep)
                row[f"HAMMING ({name})"], row[f"HAMMING ({name})_CI95"] = v[0], v[1]
                opt = optimal_separation(8, d, mp)
                v = _eval(env(), opt)
                row[f"OPT ({name})"], row[f"OPT ({name})_CI95"] = v[0], v[1]
                save_separation(out / "runs" / f"{args.figure}_hamming_{name}_d{d}_{p}",
                                tables[d], name, spec, d,
                                {"mean_steps": row[f"HAMMING ({name})"]})  # fmt: skip
            row["LB"] = lower_bound(8, d)
            rows.append(row)
            say(json.dumps({k: (round(v, 4) if isinstance(v, float) else v)
                            for k, v in row.items() if not k.endswith("CI95")}))  # fmt: skip
    keys = list(rows[0])
    suffix = "" if args.part == "all" else "_separation"
    with open(out / f"{args.figure}_grid_world_default{suffix}.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
    say(f"done in {time.perf_counter() - t0:.0f}s -> {out}")


if __name__ == "__main__":
    main()
