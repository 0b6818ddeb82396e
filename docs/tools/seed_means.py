"""A figure CSV (mean over the seeds ± the t-interval across them) from a seed table
(``Data/<name>_seeds.csv``, :mod:`effcomm.experiments.seed_table`), as ``effcomm reproduce
--seeds N`` writes it when every seed's point folders are in one OUT: for seeds computed in
different runs and joined with ``docs/tools/add_seed.py``.

Each column's value at an x is the mean of its seeds' values there, and its ``_CI95`` the
95% t-half-width across them (:func:`effcomm.experiments.aggregate.seed_mean_ci`; NaN with one
seed). An exact column (no seed has a half-width of its own, e.g. LB) does not depend on the
seed: a run computes it once, so it may have any number of seeds, which must agree, and it gets
no ``_CI95``, as in a run's CSV. ``--seeds`` names how many seeds every other (column, x) must
have: a missing one is an error, so that a CSV never mixes means over different seeds
unnoticed.

    python docs/tools/seed_means.py docs/data/awgn_grid_world_noisy_default_3seeds_seeds.csv \\
        docs/data/awgn_grid_world_noisy_default_3seeds.csv --seeds 3
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from effcomm.experiments.aggregate import seed_mean_ci
from effcomm.experiments.csvio import write_table
from effcomm.experiments.seed_table import read_seed_table


def seed_means(seeds_csv: Path, seeds: int) -> tuple[str, list[float], dict[str, list[float]]]:
    """``(x column, xs, {column: means, column_CI95: half-widths})`` of a seed table, columns in
    their first appearance's order; ``ValueError`` where a (column, x) lacks ``seeds`` seeds (an
    exact column: where it has none, or its seeds differ)."""
    x_name, rows = read_seed_table(seeds_csv)
    xs = sorted({r.x for r in rows})
    names = list(dict.fromkeys(r.column for r in rows))
    cols: dict[str, list[float]] = {}
    for name in names:
        mine = [r for r in rows if r.column == name]
        exact = all(math.isnan(r.ci95) for r in mine)
        means, halves = [], []
        for x in xs:
            values = [r.value for r in mine if r.x == x]
            if exact and values and len(set(values)) == 1:
                values = values[:1]
            elif exact:
                raise ValueError(f"{seeds_csv}: the exact column {name!r} differs across seeds "
                                 f"at {x_name} = {x:g}: {values}")  # fmt: skip
            elif len(values) != seeds:
                raise ValueError(
                    f"{seeds_csv}: column {name!r} has {len(values)} seeds at {x_name} = {x:g}, "
                    f"--seeds says {seeds}"
                )
            m, h = seed_mean_ci(values)
            means.append(m)
            halves.append(h)
        cols[name] = means
        if not exact:
            cols[f"{name}_CI95"] = halves
    return x_name, xs, cols


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("seeds_csv", type=Path)
    ap.add_argument("out_csv", type=Path)
    ap.add_argument("--seeds", type=int, required=True, help="seeds every point must have (>= 1)")
    args = ap.parse_args()
    if args.seeds < 1:
        ap.error(f"--seeds must be >= 1, got {args.seeds}")
    try:
        x_name, xs, cols = seed_means(args.seeds_csv, args.seeds)
    except (OSError, ValueError) as e:
        ap.error(str(e))
    write_table(args.out_csv, x_name, xs, cols)
    n = sum(not c.endswith("_CI95") for c in cols)
    print(f"wrote {args.out_csv}: {n} columns x {len(xs)} rows, {args.seeds} seeds")


if __name__ == "__main__":
    main()
