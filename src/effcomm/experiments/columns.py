"""Computing registry columns: the tasks of a column, and the function that computes each.

A column's ``kind`` (:class:`~effcomm.experiments.registry.ColumnSpec`) picks its module:
:mod:`.baseline_columns` (row by row, no training), :mod:`.coding_columns` (learned codes) and
:mod:`.grid_columns` (trained guided-robot agents). Every value comes with its 95% half-width.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from effcomm.experiments import baseline_columns, coding_columns, grid_columns
from effcomm.experiments.registry import JOINT_KINDS, ROW_KINDS, ColumnSpec, CsvSpec
from effcomm.experiments.tasks import Task, TaskResult
from effcomm.fidelity import Fidelity
from effcomm.stats import Estimate

__all__ = ["ROW_FUNCTIONS", "compute_task", "make_tasks", "trainer_key"]

RowFn = Callable[[Task, int], tuple[Estimate, dict]]

#: row kind -> its computation of one row.
ROW_FUNCTIONS: dict[str, RowFn] = {
    "LB": baseline_columns.lb,
    "OPT": baseline_columns.opt,
    "HAMMING": baseline_columns.hamming,
    "HAMMING_SOFT": baseline_columns.hamming,
    "BEST_CODE_ML": baseline_columns.best_code,
    "SP59": baseline_columns.bound,
    "NORMAL_APPROX": baseline_columns.bound,
}


def make_tasks(
    csv: CsvSpec,
    column: ColumnSpec,
    seed: int,
    fidelity: Fidelity,
    device: str,
    workdir: str = "results",
) -> list[Task]:
    """The tasks that compute ``column`` of ``csv``."""
    per_snr = column.kind in coding_columns.PER_SNR_KINDS
    if column.split_rows != per_snr and column.kind not in JOINT_KINDS:
        raise RuntimeError(
            f"column {column.name!r}: split_rows needs a joint-learning kind or a (PER SNR) "
            "coding kind, and a (PER SNR) kind needs split_rows"
        )
    if per_snr and not csv.points:
        raise RuntimeError(f"column {column.name!r}: a (PER SNR) kind needs a CSV with SNR rows")
    rows = tuple(range(len(csv.points)))
    if column.kind in JOINT_KINDS and csv.x == "SNR":
        rows = rows[:: fidelity.joint_snr_stride]
    if column.kind in ROW_KINDS or column.split_rows:
        return [Task(csv, column, (i,), seed, fidelity, device, workdir) for i in rows]
    if column.kind in coding_columns.CODING_KINDS or column.kind in grid_columns.GRID_KINDS:
        return [Task(csv, column, rows or (0,), seed, fidelity, device, workdir)]
    raise RuntimeError(f"no computation for column kind {column.kind!r}")


def trainer_key(task: Task) -> dict[str, Any] | None:
    """The trainer behind a task, as its cache key holds it (``{"trainer", "revision"}``), or
    None for a column that trains nothing."""
    if task.column.kind in grid_columns.GRID_KINDS:
        return grid_columns.trainer_key(task)
    if task.column.kind in coding_columns.CODING_KINDS:
        return coding_columns.trainer_key(task)
    return None


def compute_task(task: Task) -> TaskResult:
    """Run one task (in this process or a worker)."""
    kind = task.column.kind
    if kind in grid_columns.GRID_KINDS:
        return grid_columns.grid_column(task)
    if kind in coding_columns.CODING_KINDS:
        return coding_columns.learned_code(task)
    pairs = [ROW_FUNCTIONS[kind](task, i) for i in task.rows]
    return TaskResult([p[0] for p in pairs], [p[1] for p in pairs])
