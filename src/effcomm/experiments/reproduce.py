"""``effcomm reproduce``: compute a figure's points, write its CSVs and its PNG."""

from __future__ import annotations

import math
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from multiprocessing import get_context
from pathlib import Path

from tqdm import tqdm

from effcomm.experiments.csvio import CI_SUFFIX, read_table, write_table
from effcomm.experiments.gains import gain_rows, write_gains
from effcomm.experiments.points import (
    EXACT_KINDS,
    Task,
    TaskResult,
    compute_task,
    make_tasks,
    x_value,
)
from effcomm.experiments.registry import FIDELITIES, REGISTRY, ColumnSpec, CsvSpec, FigureSpec

__all__ = [
    "ReproduceResult",
    "UsageError",
    "check_writable",
    "figure_spec",
    "reproduce",
    "select_columns",
]


class UsageError(ValueError):
    """Bad input to ``reproduce``: the CLI prints it as one line and exits with status 2."""


@dataclass
class ReproduceResult:
    """Where the outputs went, and what was left out."""

    csv_paths: list[Path] = field(default_factory=list)
    png_path: Path | None = None
    skipped: list[ColumnSpec] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    gains_path: Path | None = None
    gains: list[list] = field(default_factory=list)


def figure_spec(name: str) -> FigureSpec:
    """The registry entry of ``name``, or :class:`UsageError` listing the valid figures."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise UsageError(f"unknown figure {name!r}; valid figures: {', '.join(REGISTRY)}") from None


def select_columns(fig: FigureSpec, requested: list[str] | None) -> list[ColumnSpec]:
    """The columns to compute: ``requested`` (validated) or every column available now."""
    if fig.needs is not None:
        raise UsageError(f"figure {fig.name!r} needs {fig.needs}, which is not implemented yet")
    known = {c.name: c for c in fig.columns()}
    available = [c.name for c in known.values() if c.available]
    if requested is None:
        if not available:
            needs = sorted({c.needs for c in known.values()})
            raise UsageError(
                f"figure {fig.name!r} has no column available yet: it needs " + "; ".join(needs)
            )
        return [known[n] for n in available]
    chosen = []
    for name in requested:
        if name not in known:
            raise UsageError(
                f"unknown column {name!r} for figure {fig.name!r}; valid columns: "
                + ", ".join(known)
            )
        col = known[name]
        if not col.available:
            raise UsageError(
                f"column {name!r} needs {col.needs}, not implemented yet; available now: "
                + (", ".join(available) or "none")
            )
        chosen.append(col)
    return chosen


def _file_column_order(file: str) -> list[str]:
    """All registry columns of a CSV file, paper's first then ours, across figures sharing it."""
    names: list[str] = []
    specs = [
        c for f in REGISTRY.values() for csv in f.csvs if csv.file == file for c in csv.columns
    ]
    for extra in (False, True):
        names += [c.name for c in specs if c.extra == extra and c.name not in names]
    return names


def _run_tasks(tasks: list[Task], jobs: int, progress: bool, desc: str) -> list[TaskResult]:
    total = sum(len(t.rows) for t in tasks)
    bar = tqdm(total=total, desc=desc, unit="pt", disable=not progress, mininterval=0.5)
    try:
        if jobs <= 1:
            results = []
            for t in tasks:
                results.append(compute_task(t))
                bar.update(len(t.rows))
            return results
        ctx = get_context("spawn")
        with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_init_worker) as ex:
            futures = [ex.submit(compute_task, t) for t in tasks]
            results = []
            for t, fut in zip(tasks, futures, strict=True):
                results.append(fut.result())
                bar.update(len(t.rows))
            return results
    finally:
        bar.close()


def _init_worker() -> None:
    import torch

    torch.set_num_threads(1)


def _merge(path: Path, csv: CsvSpec, xs: list[float], new: dict[str, list[float]]):
    """Keep the columns of an existing CSV at ``path`` (same x values) that were not recomputed."""
    merged: dict[str, list[float]] = {}
    if path.exists():
        try:
            _, old_xs, old = read_table(path)
        except (ValueError, IndexError):
            old_xs, old = [], {}
        if len(old_xs) == len(xs) and all(
            math.isclose(a, b) for a, b in zip(old_xs, xs, strict=True)
        ):
            merged.update(old)
    merged.update(new)
    order = _file_column_order(csv.file)
    names = [n for n in order if n in merged] + [
        n for n in merged if n not in order and not n.endswith(CI_SUFFIX)
    ]
    out = {n: merged[n] for n in names}
    out.update({n + CI_SUFFIX: merged[n + CI_SUFFIX] for n in names if n + CI_SUFFIX in merged})
    return out


def reproduce(
    figure: str,
    out: str | Path,
    fidelity: str = "quick",
    columns: list[str] | None = None,
    seed: int = 0,
    jobs: int = 1,
    device: str = "cpu",
    progress: bool = True,
) -> ReproduceResult:
    """Reproduce one figure of the registry into ``out/Data`` and ``out/figures``.

    Args:
        figure: the paper's figure label without ``fig:`` (see :data:`REGISTRY`).
        out: output folder.
        fidelity: "quick", "default" or "paper" (see :data:`FIDELITIES`).
        columns: the columns to compute; default: all that are available now.
        seed: base seed; the same seed gives the same CSV on CPU, whatever ``jobs``.
        jobs: worker processes.
        device: "cpu" or "cuda".

    Raises:
        UsageError: unknown figure, column or fidelity, or a column not available yet.
    """
    fig = figure_spec(figure)
    if fidelity not in FIDELITIES:
        raise UsageError(f"unknown fidelity {fidelity!r}; valid: {', '.join(FIDELITIES)}")
    if jobs < 1:
        raise UsageError(f"--jobs must be >= 1, got {jobs}")
    chosen = select_columns(fig, columns)
    chosen_names = {c.name for c in chosen}
    fid = FIDELITIES[fidelity]
    out = Path(out)
    result = ReproduceResult()
    result.skipped = [c for c in fig.columns() if c.name not in chosen_names and not c.available]

    tasks = [
        task
        for csv in fig.csvs
        for col in csv.columns
        if col.name in chosen_names
        for task in make_tasks(csv, col, seed, fid, device, str(out))
    ]
    results = _run_tasks(tasks, jobs, progress, desc=figure)
    tables = {}
    for csv in fig.csvs:
        mine = [(t, r) for t, r in zip(tasks, results, strict=True) if t.csv is csv]
        if csv.points:
            xs = [x_value(csv, i) for i in range(len(csv.points))]
        else:  # training curves: the tasks give the x values (episodes)
            xs = sorted({x for _, r in mine for x in (r.xs or [])})
        index = {x: i for i, x in enumerate(xs)}
        new: dict[str, list[float]] = {}
        for task, res in mine:
            col = task.column.name
            rows = task.rows if res.xs is None else [index[x] for x in res.xs]
            infos = res.infos or [{}] * len(rows)
            for row, est, info in zip(rows, res.values, infos, strict=True):
                new.setdefault(col, [math.nan] * len(xs))[row] = est.value
                if task.column.kind not in EXACT_KINDS and not math.isnan(est.ci95):
                    new.setdefault(col + CI_SUFFIX, [math.nan] * len(xs))[row] = est.ci95
                if info.get("truncated"):
                    result.notes.append(
                        f"{csv.file} {col} {csv.x}={xs[row]:g}: "
                        f"{info['truncated']} episodes hit t_max"
                    )
        path = out / "Data" / csv.file
        table = _merge(path, csv, xs, new)
        write_table(path, csv.x, xs, table)
        tables[csv.file] = (csv.x, xs, table)
        result.csv_paths.append(path)

    gains = [
        row
        for csv in fig.csvs
        if csv.problem == "coding" and csv.points
        for row in gain_rows(csv.file, *tables[csv.file][1:])
    ]
    if gains:
        result.gains_path = write_gains(out / "Data", gains)
        result.gains = gains

    from effcomm.experiments.plots import plot_figure

    result.png_path = plot_figure(fig, tables, out / "figures" / f"{fig.name}.png")
    return result


def check_writable(out: str | Path) -> Path:
    """Create ``out`` and check that files can be written in it, else :class:`UsageError`."""
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / f".effcomm-write-test-{os.getpid()}"
        probe.write_text("")
        probe.unlink()
    except OSError as e:
        raise UsageError(f"--out {str(out)!r} is not a writable directory ({e.strerror})") from None
    return out
