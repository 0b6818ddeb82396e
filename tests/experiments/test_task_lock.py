"""One process computes a task; a second one on the same output folder waits and reuses it."""

from __future__ import annotations

import subprocess
import sys
import threading
import time

import pytest

from effcomm.experiments import backends, columns
from effcomm.experiments.registry import REGISTRY
from effcomm.experiments.task_lock import TASK_LOCK, claim_task
from effcomm.fidelity import FIDELITIES
from effcomm.stats import Estimate

pytest.importorskip("fcntl")


def _task(tmp_path):
    csv = REGISTRY["bsc_grid_world"].csvs[0]
    col = next(c for c in csv.columns if c.name == "OPT (HC)")
    return columns.make_tasks(csv, col, 0, FIDELITIES["quick"], "cpu", str(tmp_path))[0]


def test_a_second_process_on_the_task_waits_and_reuses_its_result(tmp_path, monkeypatch):
    task, calls, started = _task(tmp_path), [], threading.Event()

    def slow(t):
        calls.append(t)
        started.set()
        time.sleep(1.0)  # the second caller arrives while this one holds the lock
        return backends.TaskResult([Estimate(3.0, 0.1, 100)], [{}])

    monkeypatch.setattr(backends, "compute_task", slow)
    outcomes = []
    first = threading.Thread(target=lambda: outcomes.append(backends.execute(task)))
    first.start()
    assert started.wait(30)
    second = backends.execute(task)  # blocks on the lock, then finds the result
    first.join()
    assert len(calls) == 1
    assert second.reused and not outcomes[0].reused
    assert second.result.values[0].value == outcomes[0].result.values[0].value == 3.0


def test_a_killed_holder_leaves_no_stale_lock(tmp_path):
    """``kill -9`` of the process computing a task: the kernel drops its flock, so the next
    run takes the lock without waiting."""
    folder = tmp_path / "point"
    folder.mkdir()
    code = (f"import fcntl, time; f = open({str(folder / TASK_LOCK)!r}, 'a'); "
            "fcntl.flock(f, fcntl.LOCK_EX); print('locked', flush=True); "
            "time.sleep(60)")  # fmt: skip
    holder = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        waited = []
        t = threading.Thread(target=lambda: _hold(folder, waited))
        t.start()
        t.join(0.5)
        assert waited == [True] and t.is_alive()  # blocked behind the live holder
        holder.kill()
        holder.wait(10)
        t.join(10)
        assert not t.is_alive()
    finally:
        holder.kill()
    waited.clear()
    _hold(folder, waited)
    assert waited == []  # taken at once


def _hold(folder, waited: list) -> None:
    with claim_task(folder, on_wait=lambda: waited.append(True)):
        pass


def test_a_task_computes_with_one_torch_thread_and_restores_the_process_s(tmp_path, monkeypatch):
    """One thread per task whatever the process has, so the same seed trains to the same
    numbers under any --jobs, --threads or --backend."""
    import torch

    seen = []

    def record(t):
        seen.append(torch.get_num_threads())
        return backends.TaskResult([Estimate(3.0, 0.1, 100)], [{}])

    monkeypatch.setattr(backends, "compute_task", record)
    threads = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        assert backends.execute(_task(tmp_path)).result is not None
        assert seen == [1] and torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(threads)
