"""Add one seed's values from a figure CSV of a single-seed run to a seed table
(``Data/<name>_seeds.csv``, :mod:`effcomm.experiments.seed_table`), so that a seed computed in
an earlier run, whose point folders are gone, can be paired with seeds computed later.

A single-seed run's CSV holds that seed's own value and 95% half-width per point, which is
what a seed table keeps; the rows of ``--seed`` for the named columns replace any the table has.
A figure CSV does not carry the episodes at t_max, so ``TRUNCATED`` is written as 0: use it for
columns that have none (channel coding, or grid-world points checked to have none).

    python docs/tools/add_seed.py docs/data/ch_coding_bn01_per_snr_5x_default.csv \\
        --seed 0 --into OUT/Data/ch_coding_bn01_seeds.csv HAMMING "A2C (PER SNR, 5X EPISODES)"
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from effcomm.experiments.csvio import read_table
from effcomm.experiments.seed_table import SeedRow, read_seed_table, write_seed_table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv", help="a figure CSV written by a run with one seed")
    ap.add_argument("columns", nargs="+")
    ap.add_argument("--seed", type=int, required=True, help="the seed that run computed")
    ap.add_argument("--into", required=True, help="the seed table to add the rows to")
    ap.add_argument("--x", type=float, action="append",
                    help="only these x values (repeatable; default: every row)")  # fmt: skip
    args = ap.parse_args()
    if args.seed < 0:
        ap.error(f"--seed must be >= 0, got {args.seed}")
    x_name, xs, cols = read_table(Path(args.csv))
    into = Path(args.into)
    if into.exists() and read_seed_table(into)[0] != x_name:
        ap.error(f"{into} has another x column than {args.csv}'s {x_name!r}")
    rows = []
    for name in args.columns:
        if name not in cols:
            ap.error(f"column {name!r} is not in {args.csv}")
        ci = cols.get(f"{name}_CI95", [math.nan] * len(xs))
        for x, v, h in zip(xs, cols[name], ci, strict=True):
            if args.x is None or any(math.isclose(x, w) for w in args.x):
                rows.append(SeedRow(float(x), name, args.seed, float(v), float(h), 0))
    print(write_seed_table(into, x_name, rows))


if __name__ == "__main__":
    main()
