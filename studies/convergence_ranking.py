"""Episodes to a BLER level at 5 dB, per seed and across seeds, from a ch_coding_convergence run.

Reads the per-seed point folders of ``effcomm reproduce ch_coding_convergence --seeds N --out
OUT`` (``OUT/runs/conv_ch_code/<column>/<fidelity>-s<seed>/task_result.json``: the BLER history
and the episodes of each of its points) and prints, for each column and level, the episodes to
the first history point at or below the level for every seed, their mean with a t-interval
across seeds (seeds that never get there are counted apart), each seed's fastest of the
``--rank`` columns, and the paired difference of the ``--paired`` two.

    OMP_NUM_THREADS=1 .venv/bin/python studies/convergence_ranking.py OUT --levels 2e-2,1e-2
"""

from __future__ import annotations

import argparse
import json
import math
import re
from pathlib import Path

from effcomm.experiments.aggregate import seed_mean_ci
from effcomm.experiments.report import first_step_below


def load(out: Path) -> dict[str, dict[int, tuple[list[float], list[float]]]]:
    """column folder -> seed -> (episodes of each history point, BLER there)."""
    runs: dict[str, dict[int, tuple[list[float], list[float]]]] = {}
    for res in sorted((out / "runs" / "conv_ch_code").glob("*/*-s*/task_result.json")):
        seed = int(re.search(r"-s(\d+)$", res.parent.name).group(1))
        r = json.loads(res.read_text())["result"]
        bler = [float(v[0]) for v in r["values"]]
        runs.setdefault(res.parent.parent.name, {})[seed] = ([float(x) for x in r["xs"]], bler)
    return runs


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path, help="the --out of the ch_coding_convergence run")
    ap.add_argument("--levels", default="2e-2,1e-2", help="BLER levels, joined by commas")
    ap.add_argument("--rank", default="ddpg,reinforce,a2c",
                    help="column folders among which each seed's fastest is named")  # fmt: skip
    ap.add_argument("--paired", default="a2c,reinforce",
                    help="two column folders: their per-seed difference, A - B, with its "
                    "t-interval")  # fmt: skip
    args = ap.parse_args()
    runs = load(args.out)
    if not runs:
        ap.error(f"{args.out}: no finished conv_ch_code point folder")
    levels = [float(x) for x in args.levels.split(",")]
    seeds = sorted({s for per in runs.values() for s in per})
    for level in levels:
        print(f"\nepisodes (millions) to BLER <= {level:g} at 5 dB")
        print("| column | " + " | ".join(f"seed {s}" for s in seeds) + " | mean +- t95 | never |")
        print("|---" * (len(seeds) + 3) + "|")
        at: dict[str, dict[int, float]] = {}
        for col, per in sorted(runs.items()):
            at[col] = {s: first_step_below(*per[s], level) for s in per}
            got = [v for v in at[col].values() if math.isfinite(v)]
            mean, half = seed_mean_ci(got)
            cells = [f"{at[col][s] / 1e6:.2f}" if s in at[col] else "-" for s in seeds]
            print(f"| {col} | " + " | ".join(cells) + f" | {mean / 1e6:.2f} +- {half / 1e6:.2f} "
                  f"| {len(at[col]) - len(got)} |")  # fmt: skip
        ranked = [c for c in args.rank.split(",") if c in at]
        for s in seeds:
            here = {c: at[c][s] for c in ranked if s in at[c]}
            if here:
                best = min(here.values())
                print(f"seed {s}: fastest of {', '.join(ranked)}: "
                      + ", ".join(c for c, v in here.items() if v == best))  # fmt: skip
        a, b = args.paired.split(",")
        if a in at and b in at:
            diff = [at[a][s] - at[b][s] for s in seeds if s in at[a] and s in at[b]]
            mean, half = seed_mean_ci(diff)
            print(f"{a} - {b}: {mean / 1e6:+.2f} +- {half / 1e6:.2f} M episodes over "
                  f"{sum(math.isfinite(d) for d in diff)} seeds (paired)")  # fmt: skip


if __name__ == "__main__":
    main()
