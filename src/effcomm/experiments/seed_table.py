"""Each seed's value of every point: ``Data/<name>_seeds.csv`` beside a figure's CSV whose
columns a run computed over several seeds (``--seeds N``).

The figure's CSV holds the mean over the seeds and the t-interval across them; this file holds
what they were computed from, so that a reader can check them, see the spread, or pair two
columns seed by seed (the same seed gives common random numbers to a column and its baselines).
Long format, one row per column, seed and x, sorted in that order::

    PE,COLUMN,SEED,VALUE,VALUE_CI95,TRUNCATED
    0.1,HAMMING (HC),0,2.8387,0.0279,0

``VALUE_CI95`` is the seed's own 95% half-width (Monte Carlo over its evaluation episodes; NaN
for exact columns), ``TRUNCATED`` its greedy episodes at t_max (0 where the task counts none).
A rerun replaces the rows of the (column, seed) pairs it computed and keeps the others.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Iterable
from pathlib import Path
from typing import NamedTuple

from effcomm.experiments.aggregate import seed_mean_ci
from effcomm.experiments.tasks import Task, TaskResult
from effcomm.io import atomic_write

__all__ = ["SEEDS_SUFFIX", "SeedRow", "paired_differences", "read_seed_table", "seed_rows",
           "seed_table_path", "write_seed_table"]  # fmt: skip

SEEDS_SUFFIX = "_seeds.csv"
_FIELDS = ("COLUMN", "SEED", "VALUE", "VALUE_CI95", "TRUNCATED")


class SeedRow(NamedTuple):
    """One seed's estimate at one point of one column."""

    x: float
    column: str
    seed: int
    value: float
    ci95: float
    truncated: int


def seed_table_path(csv_path: Path) -> Path:
    """``Data/bsc_grid_world.csv`` -> ``Data/bsc_grid_world_seeds.csv``."""
    return csv_path.with_name(csv_path.stem + SEEDS_SUFFIX)


def seed_rows(seeded: Iterable[tuple[Task, TaskResult | None]], xs: list[float]) -> list[SeedRow]:
    """The rows of every finished task of ``seeded`` (tasks of one CSV with a fixed x grid
    ``xs``; a failed task, result ``None``, has none)."""
    rows = []
    for task, res in seeded:
        if res is None:
            continue
        infos = res.infos or [{}] * len(task.rows)
        for row, est, info in zip(task.rows, res.values, infos, strict=True):
            rows.append(SeedRow(xs[row], task.column.name, task.seed, float(est.value),
                                float(est.ci95), int(info.get("truncated", 0))))  # fmt: skip
    return rows


def read_seed_table(path: Path) -> tuple[str, list[SeedRow]]:
    """``(x column name, rows)`` of a file written by :func:`write_seed_table`.

    Raises:
        ValueError: the file's header is not a seed table's.
    """
    with Path(path).open(newline="") as f:
        reader = csv.reader(f)
        header = next(reader, [])
        if tuple(header[1:]) != _FIELDS:
            raise ValueError(f"{path} is not a seed table (header {header!r})")
        rows = [SeedRow(float(r[0]), r[1], int(r[2]), float(r[3]), float(r[4]), int(r[5]))
                for r in reader]  # fmt: skip
    return header[0], rows


def write_seed_table(path: Path, x_name: str, rows: list[SeedRow]) -> Path:
    """Merge ``rows`` into ``path`` (atomically): they replace the old rows of their (column,
    seed) pairs; an unreadable old file is replaced whole."""
    path = Path(path)
    new = {(r.column, r.seed) for r in rows}
    kept: list[SeedRow] = []
    if path.exists():
        try:
            old_x, old = read_seed_table(path)
        except (OSError, ValueError, IndexError):
            old_x, old = x_name, []
        if old_x == x_name:
            kept = [r for r in old if (r.column, r.seed) not in new]
    order = sorted(kept + rows, key=lambda r: (r.column, r.seed, r.x))

    def fmt(v: float) -> str:
        return "nan" if math.isnan(v) else f"{v:.6g}"

    def write(tmp: Path) -> None:
        with tmp.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow((x_name, *_FIELDS))
            for r in order:
                w.writerow((f"{r.x:g}", r.column, r.seed, fmt(r.value), fmt(r.ci95), r.truncated))

    return atomic_write(path, write)


def paired_differences(
    rows: list[SeedRow], a: str, b: str
) -> dict[float, tuple[float, float, int]]:
    """``x -> (mean, half-width, seeds)`` of ``a - b`` paired by seed: at each x, the mean over
    the seeds that both columns have of their difference, and the t-distribution 95% half-width
    across those seeds (NaN with fewer than 2). Paired, the two columns' common random numbers
    (a seed's evaluation episodes are the same for every column) cancel out of the interval."""
    value = {(r.column, r.seed, r.x): r.value for r in rows}
    out = {}
    for x in sorted({r.x for r in rows if r.column == a}):
        d = [value[(a, s, x)] - value[(b, s, x)]
             for s in sorted({r.seed for r in rows if r.column == a and r.x == x})
             if (b, s, x) in value]  # fmt: skip
        if d:
            out[x] = (*seed_mean_ci(d), len(d))
    return out
