"""A column against its references, row by row, from one figure CSV (one seed or a seed mean):
``COLUMN / REF - 1`` and ``COLUMN - REF`` ± the root-sum-square of the two 95% half-widths
(the ``_CI95`` columns; independent evaluation episodes), with ``*`` where the difference is
beyond that interval.

    python docs/tools/row_gaps.py docs/data/bn_grid_world_p01_default_learning.csv \\
        BINARY "HAMMING (HC)" REAL
"""

from __future__ import annotations

import argparse
import math

from effcomm.experiments.csvio import read_table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv")
    ap.add_argument("column")
    ap.add_argument("refs", nargs="+")
    args = ap.parse_args()
    x_name, xs, cols = read_table(args.csv)
    for name in (args.column, *args.refs):
        if name not in cols:
            ap.error(f"column {name!r} is not in {args.csv}; it has: {sorted(cols)}")
    zero = [0.0] * len(xs)
    a, ha = cols[args.column], cols.get(args.column + "_CI95", zero)
    for ref in args.refs:
        b, hb = cols[ref], cols.get(ref + "_CI95", zero)
        print(f"{args.column} - {ref}")
        for i, x in enumerate(xs):
            diff, half = a[i] - b[i], math.hypot(ha[i], hb[i])
            beyond = "*" if abs(diff) > half else " "
            print(f"  {x_name} = {x:g}: {100 * (a[i] / b[i] - 1):+.1f}%, "
                  f"{diff:+.3f} ± {half:.3f} {beyond}")  # fmt: skip


if __name__ == "__main__":
    main()
