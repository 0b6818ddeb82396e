"""Where sweep tasks run: in this process, in local worker processes, or as Ray tasks.

Every backend runs :func:`execute` (or :func:`execute_remote`) on each task and hands each
:class:`Outcome` to the driver's ``on_done`` callback as soon as it arrives, so the driver can
count it and, for remote outcomes, write the files it carries.

- ``local``: ``jobs = 1`` runs in this process; ``jobs > 1`` uses a ``spawn`` process pool, each
  worker with one torch thread. Workers write their point folders directly.
- ``ray``: each task is a Ray task asking for one CPU (and one GPU when the device is CUDA). It
  runs in a temporary folder on its node and returns its folder's files as bytes, which the
  driver writes, so the nodes need no shared filesystem.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import tempfile
import time
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, replace
from multiprocessing import get_context
from pathlib import Path

from effcomm.errors import deferred_interrupts
from effcomm.experiments.columns import compute_task
from effcomm.experiments.store import (
    RESULT_FILE,
    RUNNING_FILE,
    CorruptPointError,
    check_shared_runs,
    clear_markers,
    mark_running,
    read_result,
    task_folder,
    task_label,
    write_error,
    write_result,
    write_task,
)
from effcomm.experiments.task_lock import claim_task
from effcomm.experiments.tasks import Task, TaskResult
from effcomm.io import atomic_write

__all__ = [
    "BACKENDS",
    "Outcome",
    "execute",
    "execute_remote",
    "run_local",
    "run_ray",
    "task_key",
    "write_outcome_files",
]

BACKENDS = ("local", "ray")


@dataclass
class Outcome:
    """What running one task gave.

    Attributes:
        result: the task's result, None when it failed.
        error: ``"ExcType: message"`` of a failure.
        seconds: wall time of the task.
        files: remote backends only: the files the task wrote, by path relative to the output
            folder (its point folder and any shared folder such as ``runs/noiseless_dqn``).
    """

    result: TaskResult | None
    error: str | None = None
    seconds: float = 0.0
    files: dict[str, bytes] | None = None
    #: the result was computed by another process on the same output folder while this one
    #: waited for the task's lock, and read back (:mod:`effcomm.experiments.task_lock`).
    reused: bool = False


def task_key(task: Task) -> str:
    """The task's point folder relative to its output folder (the key of ``sweep.json``)."""
    return task_folder(task).relative_to(Path(task.workdir)).as_posix()


def execute(task: Task) -> Outcome:
    """Run ``task`` and record it in its point folder: ``task.json`` and ``running.json`` first,
    then ``task_result.json`` (last, atomically), or ``error.txt`` when it raises.

    The task runs under its folder's lock (:func:`~effcomm.experiments.task_lock.claim_task`):
    when another process on the same output folder holds it, this one waits, and reuses the
    result that process wrote (``Outcome.reused``) or, if it wrote none, computes it.

    Exceptions become a failed :class:`Outcome`; ``KeyboardInterrupt`` propagates (the folder
    keeps ``running.json`` and counts as interrupted).
    """
    t0 = time.perf_counter()
    folder = task_folder(task)

    def waiting() -> None:
        print(f"note: {task_label(task)}: another run is computing it; waiting for its result",
              file=sys.stderr)  # fmt: skip

    try:
        with claim_task(folder, on_wait=waiting):
            try:
                done = read_result(task)
            except CorruptPointError:
                done = None
            if done is not None:
                return Outcome(done, None, time.perf_counter() - t0, reused=True)
            return _compute(task, folder, t0)
    except Exception as e:
        return _failed(folder, e, t0)


def _compute(task: Task, folder: Path, t0: float) -> Outcome:
    import torch

    # One torch thread for every task, whichever backend, --jobs or --threads runs it: the
    # thread count changes the order of floating-point sums, so the same seed would otherwise
    # train to other numbers (and small batched nets are fastest on one thread anyway).
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        return _compute_here(task, folder, t0)
    finally:
        torch.set_num_threads(threads)


def _compute_here(task: Task, folder: Path, t0: float) -> Outcome:
    try:
        write_task(task, folder)
        mark_running(folder)
        for note in check_shared_runs(task):
            print(f"note: {note}", file=sys.stderr)
        result = compute_task(task)
        write_result(task, result, folder)
        clear_markers(folder)
    except Exception as e:
        return _failed(folder, e, t0)
    return Outcome(result, None, time.perf_counter() - t0)


def _failed(folder: Path, e: Exception, t0: float) -> Outcome:
    try:
        error = write_error(folder, e)
    except OSError:  # e.g. the disk is full: report what we can
        error = f"{type(e).__name__}: {e}"
    return Outcome(None, error, time.perf_counter() - t0)


def execute_remote(task: Task, threads: int = 1) -> Outcome:
    """:func:`execute` in a temporary output folder; the outcome carries the files written."""
    import torch

    torch.set_num_threads(threads)
    with tempfile.TemporaryDirectory(prefix="effcomm-task-") as tmp:
        out = execute(replace(task, workdir=tmp))
        root = Path(tmp)
        files = {
            p.relative_to(root).as_posix(): p.read_bytes()
            for p in sorted(root.rglob("*"))
            if p.is_file() and p.name != RUNNING_FILE and not p.name.startswith(".")
        }
    out.files = files
    return out


def write_outcome_files(task: Task, files: dict[str, bytes]) -> None:
    """Write a remote outcome's files under ``task.workdir``: the point folder's files (its
    result last), and files of shared folders only where the driver has none yet."""
    root = Path(task.workdir)
    own = task_key(task) + "/"
    last = None
    for rel, data in files.items():
        path = root / rel
        if not rel.startswith(own) and path.exists():
            continue  # a shared model the driver already has (e.g. runs/noiseless_dqn)
        if rel == own + RESULT_FILE:
            last = (path, data)
            continue
        atomic_write(path, lambda tmp, data=data: tmp.write_bytes(data))
    (root / own / RUNNING_FILE).unlink(missing_ok=True)
    if last is not None:
        atomic_write(last[0], lambda tmp: tmp.write_bytes(last[1]))


_POLL_S = 0.25  # how long a Ctrl-C may wait for the sweep's driver to notice it

OnStart = Callable[[Task], None]
OnDone = Callable[[Task, Outcome], None]


def _init_worker() -> None:
    import torch

    torch.set_num_threads(1)
    # The driver handles Ctrl-C (it stops the workers): a worker must not die half-way on it.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def run_local(
    tasks: Iterable[Task],
    jobs: int,
    on_start: OnStart,
    on_done: OnDone,
    fn: Callable[[Task], Outcome] = execute,
) -> None:
    """Run ``fn(task)`` (default :func:`execute`) for each task, in this process (``jobs = 1``)
    or in ``jobs`` worker processes.

    A task that raises is a failed outcome and the others go on. A worker that dies (killed by
    the OS, a crash in native code) breaks the pool: the tasks not started yet go to a fresh
    pool, and those that were running (found by their ``running.json``) are retried one by one,
    each alone, so only the task that kills its worker again fails. On ``KeyboardInterrupt`` the
    workers are stopped and the interrupt propagates.
    """
    tasks = list(tasks)
    if jobs <= 1:
        for t in tasks:
            on_start(t)
            on_done(t, fn(t))
        return
    remaining, suspects = tasks, []
    while remaining:
        before = len(remaining)
        remaining, broke = _run_pool(remaining, jobs, on_start, on_done, fn, isolated=False)
        suspects += broke
        if len(remaining) == before:  # the pool broke before running anything: give up
            for t in remaining:
                on_done(t, _died(t, RuntimeError("the worker pool broke before this task ran")))
            remaining = []
    for t in suspects:  # alone in a pool of its own: a second death is its own
        _run_pool([t], 1, on_start, on_done, fn, isolated=True)


def _run_pool(
    tasks: list[Task], jobs: int, on_start: OnStart, on_done: OnDone, fn, isolated: bool
) -> tuple[list[Task], list[Task]]:
    """One process pool over ``tasks``. When a worker dies the pool breaks: returns the tasks
    it had not started and those it was running (suspects, unless ``isolated``, when they fail).
    """
    with deferred_interrupts() as interrupts:
        ctx = get_context("spawn")
        ex = ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_init_worker)
        opened = time.time()
        unstarted: list[Task] = []
        suspects: list[Task] = []
        try:
            pending = {ex.submit(fn, t): t for t in tasks}
            for t in tasks[:jobs]:
                on_start(t)
            started = min(jobs, len(tasks))
            while pending:
                # Polls, so that a Ctrl-C or SIGTERM is raised here and not inside wait().
                done, _ = wait(pending, timeout=_POLL_S, return_when=FIRST_COMPLETED)
                interrupts.check()
                for fut in done:
                    t = pending.pop(fut)
                    try:
                        out = fut.result()
                    except BrokenProcessPool as e:
                        if not _started_since(t, opened):
                            unstarted.append(t)  # never ran: not its fault
                            continue
                        if not isolated:
                            suspects.append(t)  # the one that died, or a worker killed with it
                            continue
                        out = _died(t, e)
                    except Exception as e:  # e.g. a result that could not be sent back
                        out = _died(t, e)
                    on_done(t, out)
                    if started < len(tasks):
                        on_start(tasks[started])
                        started += 1
            ex.shutdown(wait=True)
            interrupts.check()
        except BaseException:
            _stop(ex)
            raise
    return unstarted, suspects


def _started_since(task: Task, since: float) -> bool:
    """Whether ``task`` wrote its ``running.json`` at or after ``since`` (it was running)."""
    try:
        info = json.loads((task_folder(task) / RUNNING_FILE).read_text())
        return float(info["started"]) >= since
    except (OSError, ValueError, KeyError, TypeError):
        return False


def _died(task: Task, exc: BaseException) -> Outcome:
    folder = task_folder(task)
    err = RuntimeError(f"the worker running this task failed ({type(exc).__name__}: {exc})")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        return Outcome(None, write_error(folder, err))
    except OSError:
        return Outcome(None, f"{type(err).__name__}: {err}")


def _stop(ex: ProcessPoolExecutor) -> None:
    """Cancel queued tasks and terminate the workers (Ctrl-C: finished points are on disk)."""
    procs = list((getattr(ex, "_processes", None) or {}).values())  # None once shut down
    ex.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(timeout=5)


def _ray_resources(task: Task) -> dict[str, float]:
    return {"num_cpus": 1, "num_gpus": 1 if task.device.startswith("cuda") else 0}


def run_ray(
    tasks: Iterable[Task],
    on_start: OnStart,
    on_done: OnDone,
    address: str | None = None,
) -> None:
    """Run ``tasks`` as Ray tasks; outcomes (with their files) travel back to this driver.

    Uses the running Ray instance if ``ray.init`` was called, else connects to ``address``
    (e.g. ``"auto"`` or ``"ray://head:10001"``), else starts a local instance; an instance started
    here is shut down at the end.

    Raises:
        ImportError: ``ray`` is not installed (``pip install "effcomm[ray]"``).
    """
    import ray

    started_here = not ray.is_initialized()
    if started_here:
        ray.init(
            address=address,
            include_dashboard=False,
            logging_level="ERROR",
            runtime_env={"env_vars": {"OMP_NUM_THREADS": "1"}},
        )
    refs: dict = {}
    try:
        # Tasks are idempotent (each runs in a fresh temporary folder): retry a lost worker or node.
        remote = ray.remote(max_retries=2)(execute_remote)
        for t in tasks:
            ref = remote.options(**_ray_resources(t)).remote(t)
            refs[ref] = t
            _mark_submitted(t)
            on_start(t)
        while refs:
            # A timeout, so that Python handles Ctrl-C while tasks run.
            ready, _ = ray.wait(list(refs), num_returns=1, timeout=0.5)
            for ref in ready:
                t = refs.pop(ref)
                try:
                    out = ray.get(ref)
                except Exception as e:  # the task's worker or node died
                    out = _died(t, e)
                else:
                    if out.files:
                        write_outcome_files(t, out.files)
                on_done(t, out)
    except BaseException:
        for ref in refs:
            ray.cancel(ref, force=True)
        raise
    finally:
        if started_here:
            ray.shutdown()


def _mark_submitted(task: Task) -> None:
    """The driver's ``running.json`` for a submitted Ray task (queued or running remotely)."""
    folder = task_folder(task)
    folder.mkdir(parents=True, exist_ok=True)
    write_task(task, folder)
    mark_running(folder, os.getpid())
