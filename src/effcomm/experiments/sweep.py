"""Running a sweep of tasks with resume, failure isolation and one progress display.

:func:`run_sweep` first reads every task's point folder (:mod:`effcomm.experiments.store`):
a task whose result exists with the same config hash is not run again; a corrupt result or
checkpoint is reported and the task rerun. The rest go to a backend
(:mod:`effcomm.experiments.backends`); a task that fails is reported with its folder and error
and the others go on. :func:`record_sweep` keeps the planned tasks in ``OUT/sweep.json`` for
``effcomm status``.
"""

from __future__ import annotations

import json
import math
import os
import sys
import threading
import time
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

from effcomm.experiments.backends import BACKENDS, Outcome, run_local, run_ray, task_key
from effcomm.experiments.store import (
    ERROR_FILE,
    RESULT_FILE,
    CorruptPointError,
    read_result,
    task_folder,
    task_hash,
    task_label,
    time_left,
    training_progress,
)
from effcomm.experiments.tasks import Task, TaskResult
from effcomm.io import atomic_write

try:
    import fcntl
except ImportError:  # not POSIX
    fcntl = None

__all__ = ["SWEEP_FILE", "Failure", "SweepRun", "load_sweep", "record_sweep", "run_sweep"]

SWEEP_FILE = "sweep.json"
#: seconds between two reads of the running tasks' training progress by the progress bar.
POLL_S = 10.0
#: when stderr is no terminal (a log file, CI), a plain progress line at most this often.
LOG_EVERY_S = 30.0
#: at most this many running tasks' progress is shown on the bar.
MAX_SHOWN = 3


@dataclass(frozen=True)
class Failure:
    """A task that failed: its label, point folder and one-line error."""

    label: str
    folder: Path
    error: str

    def __str__(self) -> str:
        path = self.folder / ERROR_FILE
        # after a full disk or a folder that cannot be written there is no error.txt to point at
        written = path.is_file() and path.stat().st_size > 0
        where = f"see {path}" if written else f"{path} could not be written"
        return f"FAILED {self.label}: {self.error} ({where})"


@dataclass
class SweepRun:
    """The outcome of :func:`run_sweep`.

    Attributes:
        results: task key -> result, for every task that has one (cached or computed).
        failures: the tasks that failed this time.
        notes: one line per event worth telling (corrupt files found, config changes).
        cached, computed: how many tasks were reused and run.
    """

    results: dict[str, TaskResult] = field(default_factory=dict)
    failures: list[Failure] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    cached: int = 0
    computed: int = 0


class _Progress:
    """One tqdm bar over points (rows of tasks): done (cached included), running, failed, ETA.

    A point can train for an hour, so while tasks run a daemon thread reads, every ``poll_s``
    seconds, how far each has trained (the last row of its ``metrics.csv``,
    :func:`~effcomm.experiments.store.training_progress`) and shows it after ``running``:
    ``running 1 (37%, ~29 min left)``. Tasks that log no budget (baselines) show nothing.

    When stderr is no terminal (``interactive=None`` asks it), there is no bar to redraw: a
    plain line ``desc: 3/42 points, running 2, failed 0`` goes to stderr at most every
    :data:`LOG_EVERY_S` seconds, and once at the end.
    """

    def __init__(
        self,
        total: int,
        done: int,
        enabled: bool,
        desc: str,
        poll_s: float = POLL_S,
        interactive: bool | None = None,
    ) -> None:
        if interactive is None:
            interactive = sys.stderr.isatty()
        self._log = enabled and not interactive  # plain lines instead of a bar
        self._total, self._done, self._desc = total, done, desc
        self._logged_at = -math.inf
        self.bar = tqdm(
            total=total,
            initial=done,
            desc=desc,
            unit="pt",
            disable=not enabled or self._log,
            mininterval=0.5,
            dynamic_ncols=True,
        )
        # id(task) -> rows, folder (a retried task counts once)
        self._running: dict[int, tuple[int, Path]] = {}
        self._trained: dict[int, tuple[float, float]] = {}  # id(task) -> used, seconds
        self._lock = threading.Lock()  # the poller reads what the sweep's thread changes
        self.failed = 0
        self._stop = threading.Event()
        self._poller: threading.Thread | None = None
        if enabled and poll_s > 0:
            self._poller = threading.Thread(target=self._poll_loop, args=(poll_s,), daemon=True)
            self._poller.start()
        self._show()

    @property
    def running(self) -> int:
        with self._lock:
            return sum(rows for rows, _ in self._running.values())

    def postfix(self) -> str:
        """``"running 2 (37%, ~29 min left; 81%, ~4 min left), failed 0"``."""
        with self._lock:
            # in the order the tasks started, so a task keeps its place on the bar
            trained = [self._trained[k] for k in self._running if k in self._trained]
        running = f"running {self.running}"
        if trained:
            shown = [_trained_text(used, s) for used, s in trained[:MAX_SHOWN]]
            more = len(trained) - len(shown)
            running += f" ({'; '.join(shown)}{f'; +{more} more' if more else ''})"
        return f"{running}, failed {self.failed}"

    def _show(self, force: bool = False) -> None:
        if not self._log:
            self.bar.set_postfix_str(self.postfix(), refresh=True)
            return
        now = time.monotonic()
        if force or now - self._logged_at >= LOG_EVERY_S:
            self._logged_at = now
            line = f"{self._desc}: {self._done}/{self._total} points, {self.postfix()}"
            print(line, file=sys.stderr, flush=True)

    def poll(self) -> None:
        """Read each running task's training progress and show it."""
        with self._lock:
            folders = {k: folder for k, (_, folder) in self._running.items()}
        got = {k: training_progress(folder) for k, folder in folders.items()}
        with self._lock:
            for k, value in got.items():
                if value is not None and k in self._running:
                    self._trained[k] = value
        self._show()

    def _poll_loop(self, poll_s: float) -> None:
        while not self._stop.wait(poll_s):
            self.poll()

    def start(self, task: Task) -> None:
        with self._lock:
            self._running[id(task)] = (len(task.rows), task_folder(task))
        self._show()

    def finish(self, task: Task, ok: bool) -> None:
        with self._lock:
            self._running.pop(id(task), None)
            self._trained.pop(id(task), None)
            self.failed += 0 if ok else len(task.rows)
            self._done += len(task.rows)
        self.bar.update(len(task.rows))
        self._show()

    def write(self, line: str) -> None:
        if self.bar.disable:
            print(line, file=sys.stderr)
        else:
            self.bar.write(line, file=sys.stderr)

    def close(self) -> None:
        self._stop.set()
        if self._poller is not None:
            self._poller.join()
        if self._log:
            self._show(force=True)
        self.bar.close()


def _trained_text(used: float, seconds: float) -> str:
    """``"37%, ~29 min left"``: the fraction trained and, once it says something, the time left
    at the rate so far (training only: the evaluation that follows is not counted)."""
    left = time_left(used, seconds)
    return f"{used:.0%}, {left}" if left else f"{used:.0%}"


def run_sweep(
    tasks: list[Task],
    *,
    backend: str = "local",
    jobs: int = 1,
    address: str | None = None,
    progress: bool = True,
    desc: str = "sweep",
    on_note: Callable[[str], None] | None = None,
    compute: Callable[[Task], bool] | None = None,
) -> SweepRun:
    """Run the tasks that have no valid result yet; return every task's result.

    Args:
        tasks: distinct tasks (by point folder).
        backend: ``"local"`` or ``"ray"``.
        jobs: worker processes of the local backend, at most one per task to run (a note
            says so when they are more than the CPU cores).
        address: Ray cluster address (``backend="ray"``).
        progress: show the progress bar.
        on_note: where notes and failures are printed as they happen (default: stderr, above
            the bar).
        compute: which tasks may run (default: all); the others are only read back where
            they have a valid result (``reproduce --rows``).

    Raises:
        ValueError: unknown backend.
    """
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    run = SweepRun()
    todo: list[Task] = []
    for t in tasks:
        key = task_key(t)
        runs = compute is None or compute(t)
        then = "recomputing" if runs else "left out (not computed in this run)"
        try:
            res = read_result(t)
        except CorruptPointError as e:
            run.notes.append(f"{e}: {then} {task_label(t)}")
            res = None
        else:
            if res is None and (task_folder(t) / RESULT_FILE).exists():
                run.notes.append(f"{task_label(t)}: the config changed, {then}")
        if res is not None:
            run.results[key] = res
            run.cached += 1
        elif runs:
            todo.append(t)
    done = sum(len(t.rows) for t in tasks if task_key(t) in run.results)
    bar = _Progress(done + sum(len(t.rows) for t in todo), done, progress, desc)
    say = on_note or bar.write
    for note in run.notes:
        say(f"note: {note}")

    def on_done(task: Task, out: Outcome) -> None:
        if out.result is not None:
            run.results[task_key(task)] = out.result
            if out.reused:  # another run on this OUT computed it while we waited
                run.cached += 1
            else:
                run.computed += 1
        else:
            fail = Failure(task_label(task), task_folder(task), out.error or "unknown error")
            run.failures.append(fail)
            say(str(fail))
        bar.finish(task, out.result is not None)

    if backend == "local":
        jobs = min(jobs, max(1, len(todo)))  # a worker per task at most
        cores = _cores()
        if jobs > cores:
            say(f"note: --jobs {jobs} is more workers than the {cores} CPU cores; they share them")
    try:
        if backend == "ray":
            run_ray(todo, bar.start, on_done, address=address)
        else:
            run_local(todo, jobs, bar.start, on_done)
    finally:
        bar.close()
    return run


def _cores() -> int:
    """The CPU cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def record_sweep(out: Path, tasks: list[Task], command: list[str] | None = None) -> Path:
    """Add ``tasks`` to ``OUT/sweep.json`` (atomically): key -> label and config hash, and
    ``command`` to its list of commands.

    Tasks of earlier sweeps into the same folder are kept (a later plan of the same point
    replaces its entry), so ``effcomm status`` covers every figure reproduced into ``out``.
    """
    path = Path(out) / SWEEP_FILE
    with _locked(Path(out)):  # two sweeps into one folder must not lose each other's tasks
        return _record(path, out, tasks, command)


@contextmanager
def _locked(out: Path):
    """An exclusive ``flock`` on ``OUT/.sweep.lock`` (where ``fcntl`` exists)."""
    out.mkdir(parents=True, exist_ok=True)
    with (out / ".sweep.lock").open("a") as f:
        if fcntl is not None:
            fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            if fcntl is not None:
                fcntl.flock(f, fcntl.LOCK_UN)


def _record(path: Path, out: Path, tasks: list[Task], command: list[str] | None) -> Path:
    data = load_sweep(out)
    entries = data.get("tasks", {})
    for t in tasks:
        entries[task_key(t)] = {
            "label": task_label(t),
            "config_hash": task_hash(t),
            "rows": len(t.rows),
        }
    commands = list(data.get("commands", []))
    if command is not None and command not in commands:
        commands.append(command)
    blob: dict[str, Any] = {"updated": time.time(), "commands": commands, "tasks": entries}
    text = json.dumps(blob, indent=1) + "\n"
    return atomic_write(path, lambda tmp: tmp.write_text(text))


def load_sweep(out: Path) -> dict[str, Any]:
    """The content of ``OUT/sweep.json`` (empty if none; a corrupt one is treated as none)."""
    try:
        data = json.loads((Path(out) / SWEEP_FILE).read_text())
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) and isinstance(data.get("tasks"), dict) else {}
