"""Join the columns of two figure CSVs of the same grid into one, when the runs share baselines.

Two runs of one figure with the same seed and fidelity compute the same baseline points (the
same tasks, the same evaluation episodes), so a column trained in one run can be drawn and
tabled beside those of the other. This writes ``out``: every column of ``base``, then
``columns`` (each with its ``_CI95``) from ``other``; the x grids must be equal, and every
column the two CSVs share must be equal value for value (else it exits 2: the runs are not
comparable).

    python docs/tools/join_columns.py OUT/Data/awgn_grid_world.csv \\
        docs/data/awgn_grid_world_default_learning.csv BINARY REAL --out JOINED.csv
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from effcomm.experiments.csvio import CI_SUFFIX, read_table, write_table


def join(base: Path, other: Path, columns: list[str]) -> tuple[str, list[float], dict]:
    """``(x name, xs, columns)`` of ``base`` with ``columns`` of ``other`` added; ValueError
    where the grids differ, a column is missing or already in ``base``, or a shared column
    differs."""
    x_name, xs, cols = read_table(base)
    x_other, xs_other, cols_other = read_table(other)
    if (x_name, xs) != (x_other, xs_other):
        raise ValueError(f"{base} and {other} have different x grids")
    for name in sorted(set(cols) & set(cols_other)):
        if cols[name] != cols_other[name]:
            raise ValueError(f"column {name!r} differs between {base} and {other}")
    out = dict(cols)
    for name in columns:
        if name not in cols_other:
            raise ValueError(f"column {name!r} is not in {other}")
        if name in cols:
            raise ValueError(f"column {name!r} is in both CSVs already")
        out[name] = cols_other[name]
        if name + CI_SUFFIX in cols_other:
            out[name + CI_SUFFIX] = cols_other[name + CI_SUFFIX]
    return x_name, xs, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("base", help="the figure CSV whose columns all go into --out")
    ap.add_argument("other", help="the figure CSV to take COLUMNS from")
    ap.add_argument("columns", nargs="+", help="columns of OTHER to add")
    ap.add_argument("--out", required=True, help="the joined CSV to write")
    a = ap.parse_args()
    try:
        x_name, xs, cols = join(Path(a.base), Path(a.other), a.columns)
    except ValueError as e:
        print(f"join_columns.py: error: {e}", file=sys.stderr)
        raise SystemExit(2) from None
    write_table(Path(a.out), x_name, xs, cols)
    print(a.out)


if __name__ == "__main__":
    main()
