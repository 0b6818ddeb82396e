"""Paired differences between a column and its references, seed by seed, from a seed table
(``Data/<name>_seeds.csv``, :mod:`effcomm.experiments.seed_table`): the mean of ``COLUMN - REF``
over the seeds ± the t-distribution 95% half-width across them, and each seed's relative
difference, at every x.

    python docs/tools/paired_seeds.py \\
        docs/data/bsc_grid_world_default_alternating_3seeds_seeds.csv \\
        "BINARY (CTDE, FAST SCOUT, ALTERNATING)" "HAMMING (HC)" "HAMMING (RC)" "OPT (HC)"
"""

from __future__ import annotations

import argparse

from effcomm.experiments.seed_table import paired_differences, read_seed_table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("seeds_csv")
    ap.add_argument("column")
    ap.add_argument("refs", nargs="+")
    ap.add_argument("--digits", type=int, default=3, help="decimals of the differences (default 3)")
    args = ap.parse_args()
    if not 0 <= args.digits <= 10:
        ap.error(f"--digits must be in 0..10, got {args.digits}")
    d = args.digits
    x_name, rows = read_seed_table(args.seeds_csv)
    columns = {r.column for r in rows}
    for name in (args.column, *args.refs):
        if name not in columns:
            ap.error(f"column {name!r} is not in {args.seeds_csv}; it has: {sorted(columns)}")
    value = {(r.column, r.seed, r.x): r.value for r in rows}
    for ref in args.refs:
        print(f"{args.column} - {ref}")
        for x, (mean, half, n) in paired_differences(rows, args.column, ref).items():
            rel = [value[(args.column, s, x)] / value[(ref, s, x)] - 1
                   for s in sorted({r.seed for r in rows if r.column == args.column and r.x == x})
                   if (ref, s, x) in value]  # fmt: skip
            print(f"  {x_name} = {x:g}: {mean:+.{d}f} ± {half:.{d}f} ({n} seeds); per seed "
                  + " / ".join(f"{100 * r:+.1f}%" for r in rel))  # fmt: skip


if __name__ == "__main__":
    main()
