"""Point folders of a sweep: one per task, holding its config (with a hash) and its result.

A task (:class:`~effcomm.experiments.tasks.Task`) is one row of a column (LB, OPT, HAMMING,
bounds) or all rows of a column that trains one model or one batched ensemble for the whole
column (learned codes, guided-robot agents), or one row of such a column where it trains a
member per row (``ColumnSpec.split_rows``). Its folder is

- ``OUT/runs/<csv stem>/<column>/<fidelity>-s<seed>/`` for a column task: the folder where the
  trainer also keeps its model(s) (:func:`effcomm.experiments.tasks.run_dir`);
- ``OUT/runs/<csv stem>/<column>/<fidelity>-s<seed>/row<i>/`` for a row task (for a split
  column, the folder of its member too).

Files: ``task.json`` (the config and its hash), ``running.json`` (pid, host and start time while
it runs), ``error.txt`` (the traceback of a crash) and ``task_result.json``, written atomically
and last. The result holds the point's estimates (value, 95% half-width, sample size), infos and
x values, its config hash, a SHA-256 of that payload, and a SHA-256 of every other file in the
folder at completion (checkpoints included), so a truncated or corrupt result or checkpoint is
detected on the next run and the point recomputed.
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import json
import math
import os
import socket
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from effcomm.experiments.columns import trainer_key
from effcomm.experiments.grid_columns import noiseless_folder
from effcomm.experiments.registry import SEPARATION_KINDS
from effcomm.experiments.tasks import TRAIN_STATE, Task, TaskResult, burst_setting, task_folder
from effcomm.io import atomic_write
from effcomm.runs import RESULT, MetricsLog, RunError, config_hash, is_finished, load_run
from effcomm.stats import Estimate

__all__ = [
    "ERROR_FILE",
    "RESULT_FILE",
    "RUNNING_FILE",
    "STALE_AFTER_S",
    "TASK_FILE",
    "CorruptPointError",
    "PointState",
    "check_shared_runs",
    "clear_markers",
    "corrupt_shared_runs",
    "decode_result",
    "encode_result",
    "mark_running",
    "point_state",
    "read_folder",
    "read_result",
    "shared_run_folders",
    "task_config",
    "task_folder",
    "task_hash",
    "task_label",
    "time_left",
    "training_progress",
    "write_error",
    "write_result",
    "write_task",
]

TASK_FILE = "task.json"
RESULT_FILE = "task_result.json"
RUNNING_FILE = "running.json"
ERROR_FILE = "error.txt"
#: files of a point folder that are not part of its finished content (not in the manifest).
_MARKERS = frozenset({RESULT_FILE, RUNNING_FILE, ERROR_FILE})


class CorruptPointError(ValueError):
    """A result file (or a file it vouches for) that cannot be trusted."""


def task_config(task: Task) -> dict[str, Any]:
    """What determines a task's result (JSON-ready), its cache key: the CSV's setting, the
    column, rows, seed, the fidelity's evaluation budget, the trainer and its revision
    (:func:`effcomm.experiments.columns.trainer_key`) and the device.

    Not the trainer's config, nor the library version: a trainer's revision is raised by the
    change that alters what it computes (tests/train/test_revisions.py guards it), so points
    stay valid across unrelated changes. Not the figure or the output folder either, so
    figures sharing a CSV (awgn_grid_world, bw_affec) share its points."""
    csv, col = task.csv, task.column
    return {
        "csv": {
            "file": csv.file,
            "x": csv.x,
            "problem": csv.problem,
            "channel": csv.channel,
            "points": list(csv.points),
            "delta": csv.delta,
            "M": csv.M,
            "p_b": csv.p_b,
            **burst_setting(csv),
            # absent for the other CSVs, so that their cache keys stay those written before it
            **({} if csv.crossing_bler is None else {"crossing_bler": csv.crossing_bler}),
        },
        "column": {"name": col.name, "kind": col.kind, "mapping": col.mapping, "delta": col.delta},
        "rows": list(task.rows),
        "seed": task.seed,
        "fidelity": task.fidelity.evaluation(),
        "trainer": trainer_key(task),
        "device": task.device,
    }


def task_hash(task: Task) -> str:
    """:func:`effcomm.runs.config_hash` of :func:`task_config`."""
    return config_hash(task_config(task))


def task_label(task: Task) -> str:
    """``"<csv> <column> row 3 seed 0"`` (or ``rows 0-6``) for messages."""
    rows = task.rows
    where = f"row {rows[0]}" if len(rows) == 1 else f"rows {rows[0]}-{rows[-1]}"
    return f"{task.csv.file} {task.column.name} {where} seed {task.seed}"


def _dump(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, allow_nan=True)


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def encode_result(result: TaskResult) -> dict[str, Any]:
    """A :class:`TaskResult` as JSON-ready data (floats round-trip exactly)."""
    return {
        "values": [[float(e.value), float(e.ci95), int(e.n)] for e in result.values],
        "infos": [dict(i) for i in result.infos],
        "xs": None if result.xs is None else [float(x) for x in result.xs],
    }


def decode_result(data: dict[str, Any]) -> TaskResult:
    """Inverse of :func:`encode_result`."""
    values = [Estimate(float(v), float(c), int(n)) for v, c, n in data["values"]]
    xs = None if data["xs"] is None else [float(x) for x in data["xs"]]
    return TaskResult(values, [dict(i) for i in data["infos"]], xs)


def _unvouched(name: str, rel: str) -> bool:
    """Files the result does not vouch for: hidden and temporary files, set-aside corrupt
    checkpoints, pictures redrawn by other commands, TensorBoard event files."""
    return name.startswith(".") or name.endswith((".corrupt", ".png")) or rel.split("/")[0] == "tb"


def _manifest(folder: Path) -> dict[str, str]:
    """SHA-256 of every file under ``folder`` but the markers, by relative path."""
    out = {}
    for p in sorted(folder.rglob("*")):
        rel = p.relative_to(folder).as_posix()
        if p.is_file() and rel not in _MARKERS and not _unvouched(p.name, rel):
            out[rel] = _sha256(p.read_bytes())
    return out


def write_task(task: Task, folder: Path | None = None) -> Path:
    """Write ``task.json`` (config and hash) into the task's folder; returns the folder."""
    folder = task_folder(task) if folder is None else folder
    cfg = task_config(task)
    text = json.dumps({**cfg, "config_hash": config_hash(cfg)}, indent=2) + "\n"
    atomic_write(folder / TASK_FILE, lambda tmp: tmp.write_text(text))
    return folder


def write_result(task: Task, result: TaskResult, folder: Path | None = None) -> Path:
    """Write ``task_result.json`` atomically (after everything else in the folder)."""
    folder = task_folder(task) if folder is None else folder
    payload = encode_result(result)
    blob = {
        "config_hash": task_hash(task),
        "result": payload,
        "result_sha256": _sha256(_dump(payload).encode()),
        "files": _manifest(folder),
        "finished": time.time(),
    }
    text = json.dumps(blob, indent=1, allow_nan=True) + "\n"
    return atomic_write(folder / RESULT_FILE, lambda tmp: tmp.write_text(text))


def read_result(task: Task, folder: Path | None = None) -> TaskResult | None:
    """The stored result of ``task``; None if there is none or it has another config hash.

    Raises:
        CorruptPointError: the result file is truncated or altered, or a file it vouches for
            (e.g. a checkpoint) is missing or changed.
    """
    folder = task_folder(task) if folder is None else folder
    return read_folder(folder, task_hash(task), len(task.rows))


def read_folder(folder: Path, expected_hash: str, rows: int | None = None) -> TaskResult | None:
    """:func:`read_result` by folder and config hash (``rows``: the expected value count of a
    result without x values of its own)."""
    path = folder / RESULT_FILE
    try:
        text = path.read_text()
    except FileNotFoundError:
        return None
    except (OSError, UnicodeDecodeError) as e:
        raise CorruptPointError(f"{path} is unreadable ({e})") from None
    try:
        blob = json.loads(text)
        payload = blob["result"]
        if _sha256(_dump(payload).encode()) != blob["result_sha256"]:
            raise CorruptPointError(f"{path}: checksum mismatch")
        result = decode_result(payload)
        files = dict(blob["files"])
        stored_hash = blob["config_hash"]
    except CorruptPointError:
        raise
    except (ValueError, KeyError, TypeError) as e:
        raise CorruptPointError(f"{path} is truncated or corrupt ({type(e).__name__})") from None
    if stored_hash != expected_hash:
        return None
    if rows is not None and result.xs is None and len(result.values) != rows:
        raise CorruptPointError(f"{path} has {len(result.values)} values for {rows} rows")
    for rel, digest in files.items():
        f = folder / rel
        try:
            ok = _sha256(f.read_bytes()) == digest
        except OSError:
            raise CorruptPointError(f"{f} is missing") from None
        if not ok:
            raise CorruptPointError(f"{f} is truncated or corrupt (checksum mismatch)")
    return result


@dataclass(frozen=True)
class PointState:
    """What a point folder says: ``"done"``, ``"running"``, ``"failed"``, ``"corrupt"``,
    ``"stale"`` (another config), ``"interrupted"`` (started, not finished, not running) or
    ``"missing"``; ``detail`` explains it."""

    state: str
    detail: str = ""


#: a running.json from another host counts as running while younger than this (seconds).
STALE_AFTER_S = 900.0


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


#: a failed point's detail when its ``error.txt`` is empty (:func:`write_error`).
_UNWRITTEN_ERROR = "its error could not be written (a full disk?); run it again to see it"


def point_state(folder: Path, expected_hash: str) -> PointState:
    """Classify a point folder without changing it."""
    try:
        if read_folder(folder, expected_hash) is not None:
            return PointState("done")
        if (folder / RESULT_FILE).exists():
            return PointState("stale", "its result has another config hash")
    except CorruptPointError as e:
        return PointState("corrupt", str(e))
    running = folder / RUNNING_FILE
    if running.exists():
        try:
            info = json.loads(running.read_text())
            alive = (
                _pid_alive(int(info["pid"]))
                if info.get("host") == socket.gethostname()
                else time.time() - running.stat().st_mtime < STALE_AFTER_S
            )
        except (OSError, ValueError, KeyError, TypeError):
            alive = False
        if alive:
            where = f"pid {info.get('pid')} on {info.get('host')}"
            return PointState("running", where + _training_progress(folder, running=True))
    if (folder / ERROR_FILE).exists():
        lines = (folder / ERROR_FILE).read_text(errors="replace").strip().splitlines()
        return PointState("failed", lines[-1] if lines else _UNWRITTEN_ERROR)
    if running.exists():
        resumes = "; resumes from train_state.pt" if (folder / TRAIN_STATE).exists() else ""
        detail = "started but did not finish" + _training_progress(folder) + resumes
        return PointState("interrupted", detail)
    return PointState("missing")


def _last_metrics_row(folder: Path) -> dict[str, str] | None:
    """The last row of the folder's ``metrics.csv``, ``None`` where it has none."""
    try:
        with (folder / MetricsLog.FILE).open(newline="") as f:
            return list(csv.DictReader(f))[-1]
    except (OSError, IndexError, csv.Error):
        return None


def _finite(row: dict[str, str] | None, key: str) -> float | None:
    """``row[key]`` as a finite float, ``None`` where it is missing or not one."""
    if row is None:
        return None
    try:
        value = float(row[key])
    except (KeyError, TypeError, ValueError):  # TypeError: a short row's None
        return None
    return value if math.isfinite(value) else None


def _progress(row: dict[str, str] | None) -> tuple[float, float] | None:
    used, seconds = _finite(row, "budget_used"), _finite(row, "train_seconds")
    return None if used is None or seconds is None else (used, seconds)


def training_progress(folder: Path) -> tuple[float, float] | None:
    """``(budget_used, train_seconds)`` from the last row of the folder's ``metrics.csv``: the
    fraction of its training budget spent (0 to 1) and the seconds trained so far; ``None``
    where the folder has no such row (not started, or a task that trains nothing)."""
    return _progress(_last_metrics_row(folder))


#: below this fraction trained the rate is too young to give a time left.
MIN_USED_FOR_ETA = 0.02


def time_left(used: float, seconds: float) -> str:
    """``"~29 min left"``: the training time left at the rate so far (``seconds`` for the
    fraction ``used`` of the budget), ``""`` below :data:`MIN_USED_FOR_ETA` or once done. A
    budget in episodes whose episodes get shorter is reached sooner than this says."""
    if not MIN_USED_FOR_ETA <= used < 1:
        return ""
    left = seconds * (1 - used) / used
    if left < 60:
        return f"~{left:.0f} s left"
    return f"~{left / 60:.0f} min left" if left < 7200 else f"~{left / 3600:.1f} h left"


def _training_progress(folder: Path, running: bool = False) -> str:
    """``", 37% of its training budget (1,234 s)"`` (:func:`training_progress`), with the time
    left at its rate so far inside the brackets when ``running`` (:func:`time_left`) and
    ``", training episodes 6.05 steps"`` after it where the trainer logs ``mean_steps`` (a
    grid-world trainer's mean length of its latest training episodes), else ``""``."""
    row = _last_metrics_row(folder)
    got = _progress(row)
    if got is None:
        return ""
    used, seconds = got
    left = time_left(used, seconds) if running else ""
    steps = _finite(row, "mean_steps")
    mean = "" if steps is None else f", training episodes {steps:.3g} steps"
    return (
        f", {used:.0%} of its training budget ({seconds:,.0f} s{', ' + left if left else ''}){mean}"
    )


def mark_running(folder: Path, pid: int | None = None) -> None:
    """Write ``running.json`` (pid, host, start time) and drop an old ``error.txt``."""
    info = {
        "pid": os.getpid() if pid is None else pid,
        "host": socket.gethostname(),
        "started": time.time(),
    }
    (folder / ERROR_FILE).unlink(missing_ok=True)
    atomic_write(folder / RUNNING_FILE, lambda tmp: tmp.write_text(json.dumps(info) + "\n"))


def write_error(folder: Path, exc: BaseException) -> str:
    """Write ``error.txt`` with the traceback of ``exc``; returns its last line.

    Raises:
        OSError: the traceback could not be written (e.g. a full disk). The folder is still
            marked failed where the file system allows it: an empty ``error.txt`` (it needs no
            data block) and no ``running.json``.
    """
    text = "".join(traceback.format_exception(exc))
    try:
        atomic_write(folder / ERROR_FILE, lambda tmp: tmp.write_text(text))
    except OSError:
        with contextlib.suppress(OSError):
            (folder / ERROR_FILE).touch()
            (folder / RUNNING_FILE).unlink(missing_ok=True)
        raise
    (folder / RUNNING_FILE).unlink(missing_ok=True)
    return f"{type(exc).__name__}: {exc}"


def shared_run_folders(task: Task) -> list[Path]:
    """Run folders outside the task's own that it reuses: the noiseless DQN of HAMMING (HC/RC)
    (:func:`effcomm.experiments.grid_columns.noiseless_folder`)."""
    return [noiseless_folder(task)] if task.column.kind in SEPARATION_KINDS else []


def check_shared_runs(task: Task) -> list[str]:
    """Make a corrupt shared run folder train again: a finished one whose files do not load has
    its ``result.json`` moved aside. Returns one note per folder repaired."""
    notes = []
    for folder in shared_run_folders(task):
        if not is_finished(folder):
            continue
        try:
            load_run(folder)
        except RunError as e:
            os.replace(folder / RESULT, folder / (RESULT + ".corrupt"))
            notes.append(f"{e}: it will be trained again")
    return notes


def corrupt_shared_runs(out: Path) -> list[str]:
    """One line per finished shared run folder of ``out`` (the noiseless DQNs of
    ``runs/noiseless_dqn/``) whose files do not load, e.g. a truncated ``checkpoint.pt``: the
    points that use it are done, but their next run trains it again
    (:func:`check_shared_runs`)."""
    lines = []
    for result in sorted((Path(out) / "runs" / "noiseless_dqn").glob(f"*/{RESULT}")):
        try:
            load_run(result.parent)
        except RunError as e:
            lines.append(f"{result.parent.relative_to(out).as_posix()}: {e}")
    return lines


def clear_markers(folder: Path) -> None:
    """Remove ``running.json`` and ``error.txt`` (after a result was written)."""
    for name in (RUNNING_FILE, ERROR_FILE):
        (folder / name).unlink(missing_ok=True)
