"""From task results to CSV columns: one seed as measured, several seeds as their mean with a
t-distribution 95% interval across seeds."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import stats as sps

from effcomm.experiments.csvio import CI_SUFFIX
from effcomm.experiments.registry import EXACT_KINDS
from effcomm.experiments.tasks import Task, TaskResult

__all__ = ["column_values", "seed_mean_ci", "t95"]


def t95(n: int) -> float:
    """The two-sided 95% quantile of Student's t with ``n - 1`` degrees of freedom, ``n >= 2``."""
    if n < 2:
        raise ValueError(f"n must be >= 2 samples, got {n}")
    return float(sps.t.ppf(0.975, n - 1))


def seed_mean_ci(values: Sequence[float]) -> tuple[float, float]:
    """Mean of the finite ``values`` and the half-width ``t95(n) s / sqrt(n)`` of its 95% CI
    (NaN with fewer than 2 finite values; NaN mean with none)."""
    x = np.asarray([v for v in values if math.isfinite(v)], dtype=np.float64)
    if x.size == 0:
        return math.nan, math.nan
    mean = float(x.mean())
    if x.size < 2:
        return mean, math.nan
    return mean, t95(x.size) * float(x.std(ddof=1)) / math.sqrt(x.size)


def column_values(
    seeded: list[tuple[Task, TaskResult | None]], xs: list[float], index: dict[float, int]
) -> tuple[dict[str, list[float]], list[str]]:
    """One column's values (and ``_CI95``) over ``xs`` from its tasks of every seed.

    Args:
        seeded: ``(task, result or None if it failed)`` for each task of the column, all seeds.
        xs: the CSV's x values; ``index`` maps an x to its row (results with their own x
            values, training curves, are placed by x).

    Returns:
        ``({column: values, column_CI95: half-widths}, notes)``. With one seed the half-width is
        the run's own (none for exact columns); with several, the mean across seeds and the
        t-interval across seeds.
    """
    name = seeded[0][0].column.name
    exact = seeded[0][0].column.kind in EXACT_KINDS
    seeds = sorted({t.seed for t, _ in seeded})
    per_row: list[dict[int, tuple[float, float]]] = [{} for _ in xs]  # row -> seed -> (v, ci)
    notes: list[str] = []
    for task, res in seeded:
        if res is None:
            continue
        rows = task.rows if res.xs is None else [index[x] for x in res.xs]
        infos = res.infos or [{}] * len(rows)
        for row, est, info in zip(rows, res.values, infos, strict=True):
            per_row[row][task.seed] = (est.value, est.ci95)
            if info.get("truncated"):
                seed = f" seed {task.seed}" if len(seeds) > 1 else ""
                notes.append(
                    f"{task.csv.file} {name} {task.csv.x}={xs[row]:g}{seed}: "
                    f"{info['truncated']} episodes hit t_max"
                )
    values = [math.nan] * len(xs)
    cis = [math.nan] * len(xs)
    for row, got in enumerate(per_row):
        if not got:
            continue
        if len(seeds) == 1 or exact:
            values[row], cis[row] = next(iter(got.values()))
        else:
            values[row], cis[row] = seed_mean_ci([v for v, _ in got.values()])
    out = {name: values}
    if not exact and any(not math.isnan(c) for c in cis):
        out[name + CI_SUFFIX] = cis
    return out, notes
