"""``effcomm reproduce``: compute a figure's points (or every figure's), write CSVs and PNGs.

A reproduction is a sweep of tasks (:mod:`effcomm.experiments.sweep`): each task has a point
folder under ``OUT/runs`` holding its config hash and result, so a rerun skips finished points
and an interrupted sweep resumes. The CSVs are built from the stored results.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from effcomm.checks import check_seed
from effcomm.errors import UsageError
from effcomm.experiments.aggregate import column_values
from effcomm.experiments.backends import BACKENDS, task_key
from effcomm.experiments.columns import make_tasks
from effcomm.experiments.crossings import CrossingRow, crossing_rows, write_crossings
from effcomm.experiments.csvio import CI_SUFFIX, read_table, write_table
from effcomm.experiments.gains import GainRow, gain_rows, write_gains
from effcomm.experiments.registry import EXACT_KINDS, REGISTRY, ColumnSpec, CsvSpec, FigureSpec
from effcomm.experiments.seed_table import seed_rows, seed_table_path, write_seed_table
from effcomm.experiments.sweep import Failure, SweepRun, record_sweep, run_sweep
from effcomm.experiments.tasks import Task, TaskResult, x_value
from effcomm.fidelity import FIDELITIES, Fidelity, get_fidelity

__all__ = [
    "MAX_SEEDS",
    "ReproduceResult",
    "check_options",
    "check_writable",
    "figure_spec",
    "plan_tasks",
    "reproduce",
    "reproduce_all",
    "select_columns",
    "select_csvs",
    "select_rows",
]

#: the most seeds per point ``--seeds`` accepts.
MAX_SEEDS = 1000


@dataclass
class ReproduceResult:
    """Where the outputs went, and what was left out."""

    csv_paths: list[Path] = field(default_factory=list)
    png_path: Path | None = None
    notes: list[str] = field(default_factory=list)
    gains_path: Path | None = None
    gains: list[GainRow] = field(default_factory=list)
    crossings_path: Path | None = None
    crossings: list[CrossingRow] = field(default_factory=list)
    png_paths: list[Path] = field(default_factory=list)
    #: each seed's values beside the CSVs computed over several seeds (``*_seeds.csv``).
    seed_paths: list[Path] = field(default_factory=list)
    failures: list[Failure] = field(default_factory=list)
    #: the notes of :attr:`notes` that the sweep already printed as they happened (as it prints
    #: each failure), so that a command's summary does not repeat them.
    live_notes: list[str] = field(default_factory=list)
    cached: int = 0
    computed: int = 0


def figure_spec(name: str) -> FigureSpec:
    """The registry entry of ``name``, or :class:`UsageError` listing the valid figures."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise UsageError(f"unknown figure {name!r}; valid figures: {', '.join(REGISTRY)}") from None


def select_csvs(fig: FigureSpec, requested: list[str] | None) -> FigureSpec:
    """``fig`` with only the CSV files named in ``requested`` (None: all), else
    :class:`UsageError` naming the valid files."""
    if requested is None:
        return fig
    files = [c.file for c in fig.csvs]
    unknown = [r for r in requested if r not in files]
    if unknown or not requested:
        valid = ", ".join(files) if files else "none (it has no CSV)"
        raise UsageError(f"--csv {','.join(unknown)!r} is not a CSV of {fig.name}; valid: {valid}")
    return dataclasses.replace(fig, csvs=tuple(c for c in fig.csvs if c.file in requested))


def select_columns(fig: FigureSpec, requested: list[str] | None) -> list[ColumnSpec]:
    """The columns to compute: ``requested`` (validated) or every column that is not opt-in."""
    known = {c.name: c for c in fig.columns()}
    if requested is None:
        return [c for c in known.values() if not c.opt_in]
    if not requested:
        raise UsageError(
            f"--columns needs at least one column name; valid columns: {', '.join(known)}"
        )
    chosen = []
    for name in requested:
        if name not in known:
            raise UsageError(
                f"unknown column {name!r} for figure {fig.name!r}; valid columns: "
                + ", ".join(known)
            )
        chosen.append(known[name])
    return chosen


def select_rows(fig: FigureSpec, xs: list[float] | None) -> dict[str, set[int]] | None:
    """The rows of each CSV of ``fig`` whose x value (p_e or SNR, as in the CSV) is in ``xs``
    (None: every row, returned as None), else :class:`UsageError` naming the valid values.

    Every value must be an x of at least one CSV; a CSV of training curves has no fixed rows.
    """
    if xs is None:
        return None
    if not xs:
        raise UsageError("--rows needs at least one x value")
    curves = [c.file for c in fig.csvs if not c.points]
    if curves:
        raise UsageError(f"--rows: {', '.join(curves)} has no fixed x values (training curves)")
    grid = {c.file: [x_value(c, i) for i in range(len(c.points))] for c in fig.csvs}
    chosen: dict[str, set[int]] = {file: set() for file in grid}
    for x in xs:
        hits = [
            (file, i)
            for file, values in grid.items()
            for i, v in enumerate(values)
            if math.isclose(v, x, rel_tol=1e-9, abs_tol=1e-6)
        ]
        if not hits:
            valid = "; ".join(
                f"{file}: " + ", ".join(f"{v:g}" for v in values) for file, values in grid.items()
            )
            raise UsageError(f"--rows: {x:g} is not an x value of {fig.name}; valid: {valid}")
        for file, i in hits:
            chosen[file].add(i)
    return chosen


def _covers(task: Task, rows: dict[str, set[int]] | None) -> bool:
    """Whether ``task`` computes one of the chosen rows (a task covering several rows, such as
    a column trained once, runs whole: its point is the same as in a full run)."""
    return rows is None or bool(rows.get(task.csv.file, set()) & set(task.rows))


def _file_column_order(file: str) -> list[str]:
    """All registry columns of a CSV file, paper's first then ours, across figures sharing it."""
    names: list[str] = []
    specs = [
        c for f in REGISTRY.values() for csv in f.csvs if csv.file == file for c in csv.columns
    ]
    for extra in (False, True):
        names += [c.name for c in specs if c.extra == extra and c.name not in names]
    return names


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


def plan_tasks(
    fig: FigureSpec,
    columns: list[ColumnSpec],
    seeds: list[int],
    fidelity: Fidelity,
    device: str,
    out: Path,
) -> list[Task]:
    """The tasks of ``columns`` of ``fig``, for every seed (exact columns: the first seed only,
    their value does not depend on it)."""
    names = {c.name for c in columns}
    return [
        task
        for csv in fig.csvs
        for col in csv.columns
        if col.name in names
        for s in (seeds[:1] if col.kind in EXACT_KINDS else seeds)
        for task in make_tasks(csv, col, s, fidelity, device, str(out))
    ]


def check_options(
    fidelity: str, jobs: int, seeds: int, backend: str, address, seed: int = 0
) -> None:
    """:class:`UsageError` naming the first bad option and its valid range (``seed``: the base
    seed, so that ``seed .. seed + seeds - 1`` are all valid seeds, see
    :func:`effcomm.checks.check_seed`)."""
    if fidelity not in FIDELITIES:
        raise UsageError(f"unknown fidelity {fidelity!r}; valid: {', '.join(FIDELITIES)}")
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise UsageError(f"--jobs must be >= 1, got {jobs}")
    if isinstance(seeds, bool) or not isinstance(seeds, int) or not 1 <= seeds <= MAX_SEEDS:
        raise UsageError(f"--seeds must be an integer in 1..{MAX_SEEDS}, got {seeds}")
    try:
        check_seed("--seed", seed, seeds)
    except ValueError as e:
        raise UsageError(str(e)) from None
    if backend not in BACKENDS:
        raise UsageError(f"--backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    if address is not None and backend != "ray":
        raise UsageError("--address needs --backend ray")
    if backend == "ray":
        import importlib.util

        if importlib.util.find_spec("ray") is None:
            raise UsageError(
                '--backend ray needs the ray package: pip install "effcomm[ray]" (ray>=2.9)'
            )


def _write_figure(
    fig: FigureSpec, tasks: list[Task], sweep: SweepRun, out: Path, result: ReproduceResult
) -> None:
    """Write the figure's CSVs (mean over seeds), gains or crossings and PNG from the sweep's
    results."""
    tables = {}
    for csv in fig.csvs:
        mine = [(t, sweep.results.get(task_key(t))) for t in tasks if t.csv is csv]
        if csv.points:
            xs = [x_value(csv, i) for i in range(len(csv.points))]
        else:  # training curves: the tasks give the x values (episodes)
            xs = sorted({x for _, r in mine if r is not None for x in (r.xs or [])})
        index = {x: i for i, x in enumerate(xs)}
        new: dict[str, list[float]] = {}
        for col in csv.columns:
            seeded = [(t, r) for t, r in mine if t.column.name == col.name]
            if seeded:
                values, notes = column_values(seeded, xs, index)
                new.update(values)
                result.notes += notes
        path = out / "Data" / csv.file
        table = _merge(path, csv, xs, new)
        write_table(path, csv.x, xs, table)
        tables[csv.file] = (csv.x, xs, table)
        if path not in result.csv_paths:
            result.csv_paths.append(path)
        _write_seeds(csv, mine, xs, path, result)

    gains = [
        row
        for csv in fig.csvs
        if csv.problem == "coding" and csv.points and csv.crossing_bler is None
        for row in gain_rows(csv.file, *tables[csv.file][1:])
    ]
    if gains:
        result.gains_path = write_gains(out / "Data", gains)
        result.gains += gains
    crossings = [
        row
        for csv in fig.csvs
        if csv.crossing_bler is not None
        for row in crossing_rows(csv.file, *tables[csv.file][1:], csv.crossing_bler)
    ]
    if crossings:
        result.crossings_path = write_crossings(out / "Data", crossings)
        result.crossings += crossings

    from effcomm.experiments.plots import plot_figure

    result.png_path = plot_figure(fig, tables, out / "figures" / f"{fig.name}.png")
    result.png_paths.append(result.png_path)


def _write_seeds(
    csv: CsvSpec, mine: list[tuple[Task, TaskResult | None]], xs: list[float], path: Path,
    result: ReproduceResult,
) -> None:  # fmt: skip
    """Each seed's values (:mod:`effcomm.experiments.seed_table`) of the columns of ``csv``
    that this run computed over several seeds; nothing for training curves or single seeds."""
    seeds: dict[str, set[int]] = {}
    for t, _ in mine:
        seeds.setdefault(t.column.name, set()).add(t.seed)
    multi = [(t, r) for t, r in mine if len(seeds[t.column.name]) > 1]
    if not csv.points or not multi:
        return
    seeds_path = write_seed_table(seed_table_path(path), csv.x, seed_rows(multi, xs))
    if seeds_path not in result.seed_paths:
        result.seed_paths.append(seeds_path)


def _dedupe(tasks: list[Task]) -> list[Task]:
    seen: dict[str, Task] = {}
    for t in tasks:
        seen.setdefault(task_key(t), t)
    return list(seen.values())


def _reproduce(
    plan: list[tuple[FigureSpec, list[ColumnSpec]]],
    out: str | Path,
    fidelity: str,
    seed: int,
    seeds: int,
    jobs: int,
    device: str,
    progress: bool,
    backend: str,
    address: str | None,
    command: list[str] | None,
    desc: str,
    result: ReproduceResult,
    rows: dict[str, set[int]] | None = None,
) -> ReproduceResult:
    check_options(fidelity, jobs, seeds, backend, address, seed)
    fid = get_fidelity(fidelity)
    out = Path(out)
    seed_list = list(range(seed, seed + seeds))
    per_figure = [(fig, plan_tasks(fig, cols, seed_list, fid, device, out)) for fig, cols in plan]
    tasks = _dedupe([t for _, ts in per_figure for t in ts])
    now = [t for t in tasks if _covers(t, rows)]
    if rows is not None and not now:
        result.notes.append("no task of the chosen columns computes a row of --rows")
    record_sweep(out, now, command)
    sweep = run_sweep(
        tasks, backend=backend, jobs=jobs, address=address, progress=progress, desc=desc,
        compute=None if rows is None else lambda t: _covers(t, rows),
    )  # fmt: skip
    result.notes += sweep.notes
    result.live_notes += sweep.notes
    result.failures = sweep.failures
    result.cached, result.computed = sweep.cached, sweep.computed
    for fig, ts in per_figure:
        _write_figure(fig, ts, sweep, out, result)
    return result


def reproduce(
    figure: str,
    out: str | Path,
    fidelity: str = "quick",
    columns: list[str] | None = None,
    seed: int = 0,
    jobs: int = 1,
    device: str = "cpu",
    progress: bool = True,
    seeds: int = 1,
    backend: str = "local",
    address: str | None = None,
    command: list[str] | None = None,
    csvs: list[str] | None = None,
    rows: list[float] | None = None,
) -> ReproduceResult:
    """Reproduce one figure of the registry into ``out/Data`` and ``out/figures``.

    Every task keeps its point folder under ``out/runs`` (:mod:`effcomm.experiments.store`);
    a rerun reuses the finished ones, so an interrupted sweep resumes where it stopped.

    Args:
        figure: the paper's figure label without ``fig:`` (see :data:`REGISTRY`).
        out: output folder.
        fidelity: "quick", "default" or "paper" (see :data:`FIDELITIES`).
        columns: the columns to compute; default: all except the opt-in ones
            (``ColumnSpec.opt_in``), which run only when named.
        seed: base seed; the same seed gives the same CSV on CPU, whatever ``jobs``.
        jobs: worker processes of the local backend.
        device: "cpu" or "cuda".
        seeds: seeds per point (``seed .. seed + seeds - 1``); with more than one, the CSV holds
            their mean and ``_CI95`` the t-distribution 95% half-width across seeds.
        backend: "local" or "ray" (see :mod:`effcomm.experiments.backends`).
        address: the Ray cluster to connect to (default: a local Ray instance).
        command: the command line, recorded in ``out/sweep.json``.
        csvs: only these CSV files (panels) of the figure, e.g. ``["awgn_grid_world.csv"]``;
            default: all. Their points are the same as in a full run, which reuses them.
        rows: compute only the rows with these x values (p_e or SNR in dB, as in the CSV),
            e.g. ``[6, 9]``; the CSV's other rows hold the points already finished in ``out``
            (NaN where there are none). A task covering several rows (a column trained once
            for all of them) runs whole. Default: every row.

    Returns:
        A :class:`ReproduceResult`; ``failures`` lists the tasks that failed (their CSV cells
        are NaN), the other points are written.

    Raises:
        UsageError: unknown figure, column, fidelity or backend.
    """
    fig = select_csvs(figure_spec(figure), csvs)
    check_options(fidelity, jobs, seeds, backend, address, seed)
    if fig.drawer is not None and rows is not None:
        raise UsageError(f"--rows cannot be used with `reproduce {figure}` (it has no CSV)")
    if fig.drawer is not None:
        return _draw(fig, out, fidelity, seed, device, columns, ReproduceResult())
    chosen = select_columns(fig, columns)
    result = ReproduceResult()
    if columns is None:
        _note_opt_in(fig, result)
    picked = select_rows(fig, rows)
    return _reproduce(
        [(fig, chosen)], out, fidelity, seed, seeds, jobs, device, progress, backend, address,
        command, figure, result, picked,
    )  # fmt: skip


def _note_opt_in(fig: FigureSpec, result: ReproduceResult) -> None:
    """Say which opt-in columns a default selection leaves out."""
    names = [c.name for c in fig.columns() if c.opt_in]
    if names:
        result.notes.append(
            f"{fig.name}: opt-in columns not computed (name them in --columns): "
            + ", ".join(dict.fromkeys(names))
        )


def reproduce_all(
    out: str | Path,
    fidelity: str = "quick",
    seed: int = 0,
    jobs: int = 1,
    device: str = "cpu",
    progress: bool = True,
    seeds: int = 1,
    backend: str = "local",
    address: str | None = None,
    command: list[str] | None = None,
) -> ReproduceResult:
    """Every figure of the registry with every column but the opt-in ones, as one sweep (the
    opt-in figures, ``FigureSpec.opt_in``, are left out).

    Points shared by figures (``awgn_grid_world.csv`` of ``awgn_grid_world`` and ``bw_affec``)
    are computed once. Arguments as :func:`reproduce`.
    """
    plan = []
    result = ReproduceResult()
    for fig in REGISTRY.values():
        if fig.opt_in:
            result.notes.append(f"{fig.name}: an opt-in figure, not computed (name it)")
            continue
        if fig.drawer is not None:
            continue  # drawn after the sweep, from the runs of the figure it draws from
        _note_opt_in(fig, result)
        plan.append((fig, [c for c in fig.columns() if not c.opt_in]))
    result = _reproduce(
        plan, out, fidelity, seed, seeds, jobs, device, progress, backend, address, command,
        "all", result,
    )  # fmt: skip
    for fig in REGISTRY.values():  # after the sweep: they reuse its runs
        if fig.drawer is not None and not fig.opt_in:
            drawn = _draw(fig, out, fidelity, seed, device, None, ReproduceResult())
            result.notes += drawn.notes
            result.png_paths += drawn.png_paths
    return result


def _draw(
    fig: FigureSpec, out, fidelity: str, seed: int, device: str, columns, result: ReproduceResult
) -> ReproduceResult:
    """A figure with no CSV (``FigureSpec.drawer``), e.g. bsc_vis."""
    import importlib

    if columns:
        raise UsageError(f"figure {fig.name!r} has no columns; drop --columns")
    if fidelity not in FIDELITIES:
        raise UsageError(f"unknown fidelity {fidelity!r}; valid: {', '.join(FIDELITIES)}")
    module, name = fig.drawer.split(":")
    drawn = getattr(importlib.import_module(module), name)(out, fidelity, seed, device)
    result.png_path = drawn.png_path
    result.png_paths.append(drawn.png_path)
    result.notes += drawn.notes
    return result


def check_writable(out: str | Path) -> Path:
    """Create ``out`` and check that files can be written in it, else :class:`UsageError`."""
    if not str(out).strip():
        raise UsageError("--out must name a folder, got ''")
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / f".effcomm-write-test-{os.getpid()}"
        probe.write_text("")
        probe.unlink()
    except OSError as e:
        raise UsageError(f"--out {str(out)!r} is not a writable directory ({e.strerror})") from None
    return out
