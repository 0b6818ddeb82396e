"""Reading and writing figure CSVs: x column first, values, then ``<COLUMN>_CI95``."""

from __future__ import annotations

import csv
import math
from pathlib import Path

from effcomm.io import atomic_write

__all__ = ["CI_SUFFIX", "Table", "read_table", "write_table"]

CI_SUFFIX = "_CI95"

#: ``(x column name, x values, {column: values})``
Table = tuple[str, list[float], dict[str, list[float]]]


def _fmt(v: float) -> str:
    return "nan" if math.isnan(v) else f"{v:.6g}"


def _fmt_x(x: float) -> str:
    """x values: integers (episode counts) in full, others with 6 significant digits."""
    return str(int(x)) if float(x).is_integer() else f"{x:.6g}"


def write_table(path: Path, x_name: str, xs: list[float], columns: dict[str, list[float]]) -> None:
    """Write atomically. ``columns`` is in output order; CI columns are moved after the values."""
    values = [c for c in columns if not c.endswith(CI_SUFFIX)]
    cis = [c for c in columns if c.endswith(CI_SUFFIX)]
    order = values + cis

    def write(tmp: Path) -> None:
        with tmp.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow([x_name, *order])
            for i, x in enumerate(xs):
                w.writerow([_fmt_x(x), *(_fmt(columns[c][i]) for c in order)])

    atomic_write(path, write)


def read_table(path: Path) -> Table:
    """Read a CSV written by :func:`write_table`."""
    with Path(path).open(newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ValueError(f"{path} is empty")
    header, body = rows[0], rows[1:]
    xs = [float(r[0]) for r in body]
    cols = {name: [float(r[j + 1]) for r in body] for j, name in enumerate(header[1:])}
    return header[0], xs, cols
