"""Sweep tasks: some rows of one column of one CSV, their results, and their folders.

A :class:`Task` is the unit of work a backend runs (in this process, a worker or a Ray node);
:mod:`effcomm.experiments.columns` computes it, :mod:`effcomm.experiments.store` keeps its
point folder. The grid world's setting (``GRID_L``, ``GRID_T_MAX``) and the channel of each CSV
row (:func:`channel_spec`) are defined here, once.
"""

from __future__ import annotations

import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

from effcomm.channels import Channel, ChannelSpec
from effcomm.channels.burst import chain_with_stationary_high
from effcomm.experiments.registry import ROW_KINDS, ColumnSpec, CsvSpec
from effcomm.fidelity import Fidelity
from effcomm.seeding import joined_seed
from effcomm.stats import Estimate

__all__ = [
    "CHECKPOINT_EVERY_S",
    "GRID_L",
    "GRID_T_MAX",
    "TRAIN_STATE",
    "Task",
    "TaskResult",
    "bler_budget",
    "burst_setting",
    "channel_spec",
    "make_channel",
    "note",
    "run_dir",
    "task_folder",
    "x_value",
]

#: Grid size and episode cap of the reproduction (docs/design.md: inferred, the paper is silent).
GRID_L = 8
GRID_T_MAX = 200
#: the training-state checkpoint of a trained column (removed once its result is saved).
TRAIN_STATE = "train_state.pt"
#: seconds between training-state checkpoints of every trained column (resume after a kill).
CHECKPOINT_EVERY_S = 120.0


@dataclass(frozen=True)
class Task:
    """A unit of work: some rows of one column of one CSV, under ``seed``.

    Row-wise kinds (LB, OPT, HAMMING) get one task per row, so that rows run in parallel; kinds
    that train once for a whole column get one task for all its rows.
    """

    csv: CsvSpec
    column: ColumnSpec
    rows: tuple[int, ...]
    seed: int
    fidelity: Fidelity
    device: str = "cpu"
    #: the output folder; trained models go to ``workdir/runs/...``
    workdir: str = "results"

    @property
    def delta(self) -> float:
        return self.csv.delta if self.column.delta is None else self.column.delta

    def rng_seed(self, row: int) -> int:
        """A seed shared by the columns of one row and setting, so that their comparisons use
        common random numbers (same starts, same channel noise) and results do not depend on the
        order or the process in which tasks run."""
        return joined_seed(self.seed, self.csv.file, row, self.delta, bits=32)


@dataclass
class TaskResult:
    """Per row of the task: the estimate and extra facts (e.g. truncated episodes). ``xs`` is set
    by tasks whose x values are produced, not given (training curves)."""

    values: list[Estimate]
    infos: list[dict] = field(default_factory=list)
    xs: list[float] | None = None


def channel_spec(csv: CsvSpec, index: int) -> ChannelSpec:
    """The channel of row ``index`` of ``csv``, by value."""
    x = csv.points[index]
    if csv.channel == "bsc":
        return ChannelSpec("bsc", p_e=x)
    if csv.channel == "awgn":
        return ChannelSpec("awgn", snr_db=x)
    if csv.channel == "bn":
        if csv.problem == "coding":  # x is the paper's expected SNR
            return ChannelSpec.bn_from_expected_snr(
                x, csv.p_b, p_hh=csv.p_hh, time_scale=csv.time_scale
            )
        p_lh, p_hh = (None, None) if csv.p_hh is None else chain_with_stationary_high(
            csv.p_b, csv.p_hh
        )  # fmt: skip
        # x is the low-noise-state SNR
        return ChannelSpec("bn", snr_db=x, p_b=csv.p_b, p_lh=p_lh, p_hh=p_hh,
                           time_scale=csv.time_scale)  # fmt: skip
    raise ValueError(f"unknown channel {csv.channel!r}")


def burst_setting(csv: CsvSpec) -> dict:
    """The CSV's burst model where it leaves the paper's chain (``{}`` for the paper's, so that
    cache keys written before the option existed stay valid): ``time_scale`` and ``p_hh``."""
    out: dict = {}
    if csv.time_scale != "use":
        out["time_scale"] = csv.time_scale
    if csv.p_hh is not None:
        out["p_hh"] = csv.p_hh
    return out


def bler_budget(task: Task) -> tuple[int, int]:
    """``(max_errors, max_blocks)`` of the task's BLER Monte Carlo: the fidelity's, or for a
    crossing CSV exactly ``bler_max_blocks`` blocks (the errors never stop it)."""
    blocks = task.fidelity.bler_max_blocks
    if task.csv.crossing_bler is not None:
        return blocks, blocks
    return task.fidelity.bler_max_errors, blocks


def make_channel(csv: CsvSpec, index: int) -> Channel:
    """The channel module of row ``index`` of ``csv``."""
    return channel_spec(csv, index).build()


def x_value(csv: CsvSpec, index: int) -> float:
    """The x written in the CSV: p_e, or the SNR as the paper defines it (expected SNR for BN)."""
    if csv.channel == "bn":
        return round(make_channel(csv, index).snr_db, 4)
    return csv.points[index]


def run_dir(task: Task) -> Path:
    """Where a trained column keeps its model: ``OUT/runs/<csv>/<column>/<fidelity>-s<seed>``."""
    slug = re.sub(r"[^A-Za-z0-9]+", "_", task.column.name).strip("_").lower()
    stem = Path(task.csv.file).stem
    return Path(task.workdir) / "runs" / stem / slug / f"{task.fidelity.name}-s{task.seed}"


def task_folder(task: Task) -> Path:
    """The task's point folder: ``run_dir(task)``, or its ``row<i>`` for a one-row task (a row
    kind, or a column of ``split_rows``), which is also where a split column's member is saved.
    """
    base = run_dir(task)
    if task.column.kind in ROW_KINDS or task.column.split_rows:
        return base / f"row{task.rows[0]}"
    return base


def note(line: str) -> None:
    """A one-line note of a sweep task on stderr (``note: ...``)."""
    print(f"note: {line}", file=sys.stderr)
