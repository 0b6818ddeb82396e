"""Sweeps at scale: resume after kill -9 and Ctrl-C, corrupt files, seeds, failures, status."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import FIRST_COMPLETED
from pathlib import Path

import pytest

from effcomm.errors import Terminated
from effcomm.experiments import columns
from effcomm.experiments import reproduce as rep
from effcomm.experiments.aggregate import seed_mean_ci, t95
from effcomm.experiments.csvio import read_table
from effcomm.experiments.registry import ColumnSpec, CsvSpec, FigureSpec
from effcomm.experiments.status import format_status, sweep_status
from effcomm.experiments.store import RESULT_FILE, RUNNING_FILE, time_left
from effcomm.experiments.sweep import SWEEP_FILE
from effcomm.experiments.tasks import Task, TaskResult

# Cheap columns (no training): 7 rows each, one task per row.
GRID_COLS = ["OPT (HC)", "OPT (RC)", "LB"]


REAL_MAX = "REAL (MAX TARGET, HAMMING SCOUT)"


def _args(out: Path, *extra: str, cols: list[str] = GRID_COLS) -> list[str]:
    """``effcomm reproduce bsc_grid_world`` of ``cols`` into ``out``: the arguments."""
    return [
        "reproduce",
        "bsc_grid_world",
        "--columns",
        ",".join(cols),
        "--out",
        str(out),
        "--no-progress",
        *extra,
    ]


def _cli(out: Path, *extra: str, cols: list[str] = GRID_COLS) -> list[str]:
    """The same as a command line, for a process to interrupt."""
    return [sys.executable, "-m", "effcomm.cli", *_args(out, "--threads", "1", *extra, cols=cols)]


def _rerun(capsys, out: Path, cols: list[str] = GRID_COLS) -> str:
    """Rerun the interrupted sweep in-process (``effcomm.cli.main``): its stdout, once it exits 0.

    Only the interrupted run needs a process of its own; the rerun would pay torch's import again.
    """
    from effcomm.cli import main

    capsys.readouterr()
    code = main(_args(out, cols=cols))
    captured = capsys.readouterr()
    assert code == 0, captured.err
    return captured.out


def _results(out: Path) -> list[Path]:
    return sorted(out.glob(f"runs/**/{RESULT_FILE}"))


def _stamp(paths: list[Path]) -> dict[Path, tuple[int, int]]:
    return {p: (p.stat().st_ino, p.stat().st_mtime_ns) for p in paths}


def _interrupt_after(
    cmd: list[str], out: Path, finished: int, sig: int, background: bool = False
) -> subprocess.Popen:
    """Start ``cmd`` and send ``sig`` once ``finished`` points have results; ``background``:
    as a shell's background job starts it, with SIGINT ignored."""
    env = {**os.environ, "OMP_NUM_THREADS": "1"}

    def default_sigint() -> None:
        # A shell's background job starts with SIGINT ignored, and the child would inherit
        # that: give it the disposition of a command typed at a terminal (or of a background
        # job's, when asked).
        signal.signal(signal.SIGINT, signal.SIG_IGN if background else signal.SIG_DFL)

    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, preexec_fn=default_sigint)  # fmt: skip
    deadline = time.monotonic() + 120
    while len(_results(out)) < finished:
        assert proc.poll() is None, f"the sweep ended before the interrupt: {proc.stderr.read()}"
        assert time.monotonic() < deadline, "no point finished in time"
        time.sleep(0.01)
    assert proc.poll() is None, "the sweep ended before the interrupt"
    proc.send_signal(sig)
    proc.wait(timeout=60)
    return proc


@pytest.mark.slow
def test_kill_9_then_rerun_matches_an_uninterrupted_run_and_reuses_finished_points(
    tmp_path, capsys
):
    total = 7 * len(GRID_COLS)
    killed, clean = tmp_path / "killed", tmp_path / "clean"
    proc = _interrupt_after(_cli(killed), killed, 3, signal.SIGKILL)
    assert proc.returncode == -signal.SIGKILL
    finished = _results(killed)
    assert 3 <= len(finished) < total
    before = _stamp(finished)

    out = _rerun(capsys, killed)
    assert f"points: {len(finished)} reused, {total - len(finished)} computed, 0 failed" in out
    assert _stamp(finished) == before  # finished points were neither recomputed nor rewritten

    rep.reproduce("bsc_grid_world", clean, columns=GRID_COLS, progress=False)
    name = "Data/bsc_grid_world.csv"
    assert (killed / name).read_bytes() == (clean / name).read_bytes()


@pytest.mark.slow
@pytest.mark.parametrize(
    ("sig", "background", "status"),
    [(signal.SIGINT, False, 130), (signal.SIGTERM, True, 143)],
    ids=["ctrl-c", "sigterm-background"],
)
def test_an_interrupt_stops_cleanly_and_the_rerun_resumes(
    tmp_path, capsys, sig, background, status
):
    """Ctrl-C, and ``kill PID`` (SIGTERM, a scheduler's preemption) of a sweep started in the
    background, where SIGINT is ignored: one line, no traceback, no worker left computing,
    the shell's status (130 / 143), and the rerun reuses the finished points."""
    out, cols = tmp_path / "o", ["OPT (HC)", "LB"]
    cmd = _cli(out, "--jobs", "2", cols=cols)
    proc = _interrupt_after(cmd, out, 2, sig, background=background)
    assert proc.returncode == status
    err = proc.stderr.read()
    assert "interrupted" in err and "run the same command again to resume" in err
    assert "Traceback" not in err
    n = len(_results(out))
    time.sleep(0.3)
    assert len(_results(out)) == n  # the workers were stopped with the driver
    assert f"points: {n} reused" in _rerun(capsys, out, cols)


@pytest.fixture
def tiny_budget(set_budget):

    tiny = {"episodes": 40_000, "batch_size": 2_000, "eval_every": 20_000, "eval_blocks": 2_000}
    set_budget("quick", coding=tiny)


def test_corrupt_result_and_truncated_checkpoint_are_reported_and_rerun(tmp_path, tiny_budget):
    cols = ["HAMMING", "AE (KNOWN CHANNEL)"]
    first = rep.reproduce("ch_coding_bler", tmp_path, columns=cols, progress=False)
    assert (first.cached, first.computed) == (0, 7)
    csv = tmp_path / "Data" / "ch_coding_awgn.csv"
    reference = csv.read_bytes()
    run = tmp_path / "runs" / "ch_coding_awgn"
    ckpt = run / "ae_known_channel" / "quick-s0" / "checkpoint.pt"
    ckpt.write_bytes(ckpt.read_bytes()[:200])  # truncated checkpoint
    row = run / "hamming" / "quick-s0" / "row2" / RESULT_FILE
    row.write_text(row.read_text()[:-40])  # truncated result

    again = rep.reproduce("ch_coding_bler", tmp_path, columns=cols, progress=False)
    assert (again.cached, again.computed) == (5, 2)
    notes = "\n".join(again.notes)
    assert "checkpoint.pt is truncated or corrupt" in notes and "recomputing" in notes
    assert f"{row} is truncated or corrupt" in notes
    assert csv.read_bytes() == reference


def test_seeds_give_the_mean_and_a_t_interval_across_seeds(tmp_path):
    res = rep.reproduce(
        "ch_coding_bler", tmp_path, columns=["HAMMING", "SP59"], seeds=3, progress=False
    )
    assert res.computed == 6 * 3 + 6  # SP59 is exact: one seed
    _, _, table = read_table(tmp_path / "Data" / "ch_coding_awgn.csv")
    assert "SP59_CI95" not in table
    for row in (0, 5):
        per_seed = []
        for s in range(3):
            path = tmp_path / "runs" / "ch_coding_awgn" / "hamming" / f"quick-s{s}" / f"row{row}"
            per_seed.append(json.loads((path / RESULT_FILE).read_text())["result"]["values"][0][0])
        assert len(set(per_seed)) == 3  # independent seeds
        mean = sum(per_seed) / 3
        sd = math.sqrt(sum((v - mean) ** 2 for v in per_seed) / 2)
        assert table["HAMMING"][row] == pytest.approx(mean, rel=1e-5)
        assert table["HAMMING_CI95"][row] == pytest.approx(t95(3) * sd / math.sqrt(3), rel=1e-5)
    assert t95(3) == pytest.approx(4.302653, rel=1e-6)
    assert seed_mean_ci([1.0, math.nan]) == (1.0, pytest.approx(math.nan, nan_ok=True))


def test_each_seed_is_written_beside_the_mean_and_a_rerun_keeps_the_other_columns(tmp_path):
    """Data/<csv>_seeds.csv holds the values the mean and interval come from, one row per
    column, seed and x; an exact (single-seed) column and a one-seed run write none."""
    from effcomm.experiments.seed_table import read_seed_table

    seeds_csv = tmp_path / "Data" / "ch_coding_awgn_seeds.csv"
    rep.reproduce("ch_coding_bler", tmp_path, columns=["SP59"], seeds=3, progress=False)
    assert not seeds_csv.exists()
    res = rep.reproduce(
        "ch_coding_bler", tmp_path, columns=["HAMMING", "SP59"], seeds=3, progress=False
    )
    assert res.seed_paths == [seeds_csv]
    x_name, rows = read_seed_table(seeds_csv)
    _, xs, table = read_table(tmp_path / "Data" / "ch_coding_awgn.csv")
    assert x_name == "SNR" and {r.column for r in rows} == {"HAMMING"}
    assert len(rows) == 3 * len(xs)
    for i, x in enumerate(xs):
        mine = sorted((r.seed, r.value) for r in rows if r.x == x)
        assert [s for s, _ in mine] == [0, 1, 2]
        mean, half = seed_mean_ci([v for _, v in mine])
        assert table["HAMMING"][i] == pytest.approx(mean, rel=1e-5)
        assert table["HAMMING_CI95"][i] == pytest.approx(half, rel=1e-4)
    # a later run of another column over seeds 1-2 adds its rows and keeps HAMMING's
    rep.reproduce("ch_coding_bler", tmp_path, columns=["HAMMING (SOFT)"], seed=1, seeds=2,
                  progress=False)  # fmt: skip
    _, again = read_seed_table(seeds_csv)
    assert [r for r in again if r.column == "HAMMING"] == rows
    assert {r.seed for r in again if r.column == "HAMMING (SOFT)"} == {1, 2}


def test_paired_differences_pair_by_seed_and_skip_seeds_one_column_lacks():
    """The paired interval is the t-interval of the per-seed differences: a shift common to
    both columns at a seed (their shared episodes) cancels out of it."""
    from effcomm.experiments.seed_table import SeedRow, paired_differences

    a = [SeedRow(0.1, "A", s, v, 0.01, 0) for s, v in enumerate([3.0, 4.0, 5.0, 9.0])]
    b = [SeedRow(0.1, "B", s, v, 0.01, 0) for s, v in enumerate([2.9, 3.9, 4.9])]
    ((x, (mean, half, n)),) = paired_differences(a + b, "A", "B").items()
    assert (x, n) == (0.1, 3)  # seed 3 has no B
    assert mean == pytest.approx(0.1) and half == pytest.approx(0.0, abs=1e-12)
    assert seed_mean_ci([3.0, 4.0, 5.0])[1] > 2  # unpaired, the seeds' spread dominates


def test_a_failing_point_is_reported_and_the_sweep_goes_on(tmp_path, monkeypatch, capsys):
    from effcomm.cli import main

    real = columns.ROW_FUNCTIONS["LB"]

    def lb_failing_on_row_2(task, row):
        if row == 2:
            raise RuntimeError("boom on row 2")
        return real(task, row)

    monkeypatch.setitem(columns.ROW_FUNCTIONS, "LB", lb_failing_on_row_2)
    code = main(
        [
            "reproduce",
            "bsc_grid_world",
            "--columns",
            "LB,OPT (HC)",
            "--out",
            str(tmp_path),
            "--no-progress",
        ]
    )
    assert code == 1
    err = capsys.readouterr().err
    folder = tmp_path / "runs" / "bsc_grid_world" / "lb" / "quick-s0" / "row2"
    assert (
        f"FAILED bsc_grid_world.csv LB row 2 seed 0: RuntimeError: boom on row 2 "
        f"(see {folder / 'error.txt'})" in err
    )
    assert err.count("FAILED bsc_grid_world.csv") == 1  # as it failed, not again at the end
    assert "1 task(s) failed (the FAILED lines above)" in err
    assert "boom on row 2" in (folder / "error.txt").read_text()
    _, _, table = read_table(tmp_path / "Data" / "bsc_grid_world.csv")
    assert math.isnan(table["LB"][2]) and not any(math.isnan(v) for v in table["OPT (HC)"])

    status = sweep_status(tmp_path)
    assert (status.count("done"), status.count("failed"), status.total) == (13, 1, 14)
    assert "FAILED" in format_status(status) and "boom on row 2" in format_status(status)

    # A point with a live pid in running.json is running; a dead pid is interrupted; a folder
    # without a result is missing.
    (folder / "error.txt").unlink()
    (folder / RUNNING_FILE).write_text(json.dumps({"pid": os.getpid(), "host": os.uname()[1]}))
    assert sweep_status(tmp_path).count("running") == 1
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    ).stdout
    (folder / RUNNING_FILE).write_text(json.dumps({"pid": int(dead), "host": os.uname()[1]}))
    assert sweep_status(tmp_path).count("interrupted") == 1
    (folder / RUNNING_FILE).unlink()
    (tmp_path / "runs" / "bsc_grid_world" / "lb" / "quick-s0" / "row3" / RESULT_FILE).unlink()
    assert sweep_status(tmp_path).count("missing") == 2

    # The fixed rerun computes only the unfinished points.
    monkeypatch.setitem(columns.ROW_FUNCTIONS, "LB", real)
    assert (
        main(
            [
                "reproduce",
                "bsc_grid_world",
                "--columns",
                "LB,OPT (HC)",
                "--out",
                str(tmp_path),
                "--no-progress",
            ]
        )
        == 0
    )
    assert "points: 12 reused, 2 computed, 0 failed" in capsys.readouterr().out
    assert sweep_status(tmp_path).count("done") == 14


def test_reproduce_all_shares_the_points_of_figures_with_one_csv(tmp_path, monkeypatch):
    lb = ColumnSpec("LB", "LB", "LB")
    csv_a = CsvSpec("a.csv", "PE", "grid", "bsc", (0.0, 0.1), (lb,))
    csv_b = CsvSpec("a.csv", "PE", "grid", "bsc", (0.0, 0.1), (lb,), panel="again")
    figs = {
        "one": FigureSpec("one", "one", (csv_a,)),
        "two": FigureSpec("two", "two", (csv_b,)),
    }
    monkeypatch.setattr(rep, "REGISTRY", figs)
    res = rep.reproduce_all(tmp_path, progress=False)
    assert res.computed == 2  # the two figures share a.csv's points
    assert sorted(p.name for p in res.png_paths) == ["one.png", "two.png"]
    assert len(json.loads((tmp_path / SWEEP_FILE).read_text())["tasks"]) == 2


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--seeds", "0"], "--seeds must be an integer in 1..1000, got 0"),
        (["--backend", "mpi"], "--backend must be one of local, ray, got 'mpi'"),
        (["--address", "auto"], "--address needs --backend ray"),
    ],
)
def test_bad_sweep_options_exit_2_with_one_line(args, expected, tmp_path, capsys):
    from effcomm.cli import main

    out = tmp_path / "o"
    assert main(["reproduce", "bsc_grid_world", "--out", str(out), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expected in err[0]
    assert not out.exists()


def test_all_rejects_columns_and_status_needs_a_sweep(tmp_path, capsys):
    from effcomm.cli import main

    assert main(["reproduce", "all", "--columns", "LB", "--out", str(tmp_path / "o")]) == 2
    assert "--columns cannot be used with `reproduce all`" in capsys.readouterr().err
    assert main(["status", str(tmp_path)]) == 2
    assert f"{tmp_path} has no readable sweep.json" in capsys.readouterr().err
    assert main(["report", str(tmp_path / "nope")]) == 2
    assert "is not a folder" in capsys.readouterr().err


def test_a_corrupt_shared_noiseless_dqn_is_set_to_train_again(tmp_path):
    import torch

    from effcomm.experiments.registry import REGISTRY
    from effcomm.experiments.store import check_shared_runs, shared_run_folders
    from effcomm.fidelity import FIDELITIES
    from effcomm.runs import is_finished, save_run

    csv = REGISTRY["bsc_grid_world"].csvs[0]
    col = next(c for c in csv.columns if c.name == "HAMMING (HC)")
    (task,) = columns.make_tasks(csv, col, 0, FIDELITIES["quick"], "cpu", str(tmp_path))
    (folder,) = shared_run_folders(task)
    assert folder == tmp_path / "runs" / "noiseless_dqn" / "quick-s0-delta0"
    save_run(folder, {"kind": "separation"}, {"p": torch.zeros(3)}, {"ok": True})
    assert check_shared_runs(task) == [] and is_finished(folder)
    ckpt = folder / "checkpoint.pt"
    ckpt.write_bytes(ckpt.read_bytes()[:50])
    (note,) = check_shared_runs(task)
    assert "corrupt" in note and "trained again" in note and not is_finished(folder)


def _kill_worker_on_row_2(task):
    """Runs in a worker: dies like a segfault on row 2, computes the other rows."""
    from effcomm.experiments.backends import execute, mark_running, task_folder

    if task.rows == (2,):
        task_folder(task).mkdir(parents=True, exist_ok=True)
        mark_running(task_folder(task))
        os._exit(3)
    return execute(task)


@pytest.mark.slow
def test_a_dying_worker_fails_only_its_own_task(tmp_path):
    from effcomm.experiments.backends import run_local
    from effcomm.experiments.registry import REGISTRY
    from effcomm.fidelity import FIDELITIES

    csv = REGISTRY["bsc_grid_world"].csvs[0]
    col = next(c for c in csv.columns if c.name == "LB")
    tasks = columns.make_tasks(csv, col, 0, FIDELITIES["quick"], "cpu", str(tmp_path))[1:4]
    outcomes = {}
    run_local(
        tasks,
        2,
        lambda t: None,
        lambda t, o: outcomes.setdefault(t.rows[0], o),
        fn=_kill_worker_on_row_2,
    )
    assert sorted(outcomes) == [1, 2, 3]
    assert [r for r, o in outcomes.items() if o.result is None] == [2]
    assert "worker running this task failed" in outcomes[2].error
    assert (
        "BrokenProcessPool"
        in (tmp_path / "runs/bsc_grid_world/lb/quick-s0/row2/error.txt").read_text()
    )


def _sleep_in_worker(task):
    """Runs in a worker: a task that outlives the test unless its worker is stopped."""
    time.sleep(120)


@pytest.mark.parametrize(
    ("sig", "error"), [(signal.SIGINT, KeyboardInterrupt), (signal.SIGTERM, Terminated)]
)
def test_a_signal_while_the_driver_waits_stops_the_workers_after_wait_returns(
    monkeypatch, sig, error, python_signal_handlers
):
    """A Ctrl-C or SIGTERM that lands inside ``concurrent.futures.wait`` could leave a future's
    lock held, and the interpreter's exit then hung joining the pool's manager thread: the
    driver must raise it after ``wait`` returns, stop the workers, and leave no child."""
    import multiprocessing

    from effcomm.experiments import backends

    real_wait, calls, workers = backends.wait, [], set()

    def wait_then_signal(fs, timeout=None, return_when=FIRST_COMPLETED):
        if not calls:
            workers.update(set(multiprocessing.active_children()) - before)
            os.kill(os.getpid(), sig)
        calls.append("in")
        result = real_wait(fs, timeout=timeout, return_when=return_when)
        calls.append("out")
        return result

    monkeypatch.setattr(backends, "wait", wait_then_signal)
    before = set(multiprocessing.active_children())
    with pytest.raises(error):
        backends.run_local([0, 1, 2], 2, lambda t: None, lambda t, o: None, fn=_sleep_in_worker)
    assert calls[:2] == ["in", "out"]  # not raised inside wait()
    assert len(workers) == 2
    deadline = time.monotonic() + 10  # the pool's own thread may still be reaping them
    while any(p.exitcode is None for p in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert [p.exitcode for p in workers] == [-signal.SIGTERM] * len(workers)  # stopped, not done


def test_a_signal_during_the_pools_last_shutdown_is_raised_after_it(
    monkeypatch, python_signal_handlers
):
    """The driver's last check comes after the pool has shut down, when the executor holds no
    processes any more: stopping it then must not fail and hide the interrupt."""
    from concurrent.futures import ProcessPoolExecutor

    from effcomm.experiments import backends

    real_shutdown = ProcessPoolExecutor.shutdown

    def shutdown_then_signal(self, wait=True, *, cancel_futures=False):
        real_shutdown(self, wait=wait, cancel_futures=cancel_futures)
        if wait:
            os.kill(os.getpid(), signal.SIGINT)

    monkeypatch.setattr(ProcessPoolExecutor, "shutdown", shutdown_then_signal)
    done = []
    with pytest.raises(KeyboardInterrupt):
        backends.run_local([1, 2], 2, lambda t: None, lambda t, o: done.append(o), fn=abs)
    assert sorted(done) == [1, 2]  # both finished before the interrupt


def test_backend_ray_without_ray_installed_is_a_usage_error(tmp_path, monkeypatch, capsys):
    import importlib.util

    from effcomm.cli import main

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda n, *a: None if n == "ray" else real(n))
    assert main(["reproduce", "bsc_grid_world", "--backend", "ray", "--out", str(tmp_path)]) == 2
    assert 'needs the ray package: pip install "effcomm[ray]"' in capsys.readouterr().err


def test_a_full_disk_mid_run_is_a_clear_error_and_finished_points_are_kept(
    tmp_path, monkeypatch, capsys
):
    import errno

    from effcomm.cli import main

    def full(path, *args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(rep, "write_table", full)
    args = [
        "reproduce",
        "bsc_grid_world",
        "--columns",
        "LB",
        "--out",
        str(tmp_path),
        "--no-progress",
    ]
    assert main(args) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "No space left on device" in err[0] and "bsc_grid_world.csv" in err[0]
    assert len(_results(tmp_path)) == 7
    monkeypatch.undo()
    assert main(args) == 0
    assert "points: 7 reused, 0 computed" in capsys.readouterr().out


def test_column_values_average_seeds_by_x_and_skip_failed_tasks():
    from effcomm.fidelity import FIDELITIES
    from effcomm.stats import Estimate

    col = ColumnSpec("A2C", "A2C", "A2C")
    csv = CsvSpec("conv.csv", "Step", "coding", "awgn", (), (col,))
    fid = FIDELITIES["quick"]
    tasks = [Task(csv, col, (0,), s, fid) for s in range(3)]

    def res(xs, vs):
        return TaskResult([Estimate(v, math.nan, 0) for v in vs], [{}] * len(vs), xs)

    seeded = [
        (tasks[0], res([0, 10], [0.9, 0.5])),
        (tasks[1], res([0, 10, 20], [0.8, 0.3, 0.1])),
        (tasks[2], None),
    ]
    xs = [0.0, 10.0, 20.0]
    values, notes = column_values_of(seeded, xs)
    assert values["A2C"] == pytest.approx([0.85, 0.4, 0.1])
    sd = 0.1 / math.sqrt(2)  # of 0.9 and 0.8
    assert values["A2C_CI95"][0] == pytest.approx(t95(2) * sd / math.sqrt(2))
    assert math.isnan(values["A2C_CI95"][2]) and notes == []  # one seed at x = 20


def column_values_of(seeded, xs):
    from effcomm.experiments.aggregate import column_values

    return column_values(seeded, xs, {x: i for i, x in enumerate(xs)})


def test_every_task_of_the_registry_has_a_hash():
    """Each column kind (opt-in and convergence columns included) resolves its trainer."""
    from effcomm.experiments.registry import JOINT_KINDS, REGISTRY
    from effcomm.experiments.store import task_hash
    from effcomm.fidelity import FIDELITIES
    from effcomm.train.guided_robot import REAL_RECIPES
    from effcomm.train.guided_robot.recipes import SCOUT_RECIPES

    assert {k.real_recipe for k in JOINT_KINDS.values()} <= set(REAL_RECIPES)
    assert {k.scout_recipe for k in JOINT_KINDS.values()} == set(SCOUT_RECIPES)
    hashes = {
        task_hash(t)
        for fig in REGISTRY.values()
        for csv in fig.csvs
        for col in csv.columns
        for name in ("quick", "default")
        for t in columns.make_tasks(csv, col, 0, FIDELITIES[name], "cpu")
    }
    assert len(hashes) > 200


def test_a_split_column_is_a_task_per_row_in_its_own_folder():
    """``split_rows``: one task per (strided) row, each with its row's folder; refused for a
    column that is not joint learning."""
    from dataclasses import replace

    from effcomm.experiments.registry import REGISTRY
    from effcomm.experiments.store import task_folder, task_hash
    from effcomm.fidelity import FIDELITIES

    csv = REGISTRY["awgn_grid_world"].csvs[0]
    cols = {c.name: c for c in csv.columns}
    for name, rows in (("quick", (0, 8)), ("default", tuple(range(len(csv.points))))):
        tasks = columns.make_tasks(csv, cols[REAL_MAX], 0, FIDELITIES[name], "cpu")
        assert tuple(r for t in tasks for r in t.rows) == rows
        assert all(len(t.rows) == 1 for t in tasks)
        assert (
            len({task_folder(t) for t in tasks}) == len({task_hash(t) for t in tasks}) == len(rows)
        )
        assert [task_folder(t).name for t in tasks] == [f"row{r}" for r in rows]
    (real,) = columns.make_tasks(csv, cols["REAL"], 0, FIDELITIES["default"], "cpu")
    assert real.rows == tuple(range(len(csv.points)))  # the paper's columns: one ensemble
    with pytest.raises(RuntimeError, match="split_rows needs a joint-learning kind"):
        columns.make_tasks(csv, replace(cols["OPT (HC)"], split_rows=True), 0,
                          FIDELITIES["quick"], "cpu")  # fmt: skip


def test_status_shows_how_far_a_trained_point_has_trained(tmp_path):
    """A running or interrupted point's detail gives the last ``budget_used`` of its
    ``metrics.csv`` and, when interrupted, whether it will resume from a checkpoint."""
    from effcomm.experiments.store import point_state
    from effcomm.runs import MetricsLog

    folder = tmp_path / "point"
    folder.mkdir()
    log = MetricsLog(folder, tensorboard=False)
    log.log(100, train_seconds=10.0, budget_used=0.05)
    log.log(200, train_seconds=1234.4, budget_used=0.372)
    (folder / RUNNING_FILE).write_text(json.dumps({"pid": os.getpid(), "host": os.uname()[1]}))
    state = point_state(folder, "hash")
    assert state.state == "running"
    # and the time left at its rate so far: 1,234.4 s * (1 - 0.372) / 0.372 = 34.7 min
    assert state.detail.endswith(", 37% of its training budget (1,234 s, ~35 min left)")
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    ).stdout
    (folder / RUNNING_FILE).write_text(json.dumps({"pid": int(dead), "host": os.uname()[1]}))
    (folder / "train_state.pt").write_bytes(b"")
    state = point_state(folder, "hash")
    assert state.state == "interrupted"
    assert state.detail == (
        "started but did not finish, 37% of its training budget (1,234 s); "
        "resumes from train_state.pt"
    )
    (folder / "metrics.csv").write_text("step,train_seconds\n200,5.0\n")  # no budget_used
    detail = point_state(folder, "hash").detail
    assert detail == "started but did not finish; resumes from train_state.pt"
    # a grid-world trainer's metrics: its latest training episodes' mean length too
    (folder / "metrics.csv").write_text(
        "step,mean_steps,train_seconds,budget_used\n100,65.2,10.0,0.1\n200,6.0486,20.0,0.26\n"
    )
    assert point_state(folder, "hash").detail == (
        "started but did not finish, 26% of its training budget (20 s), training episodes "
        "6.05 steps; resumes from train_state.pt"
    )


def test_the_progress_bar_shows_how_far_running_points_have_trained(tmp_path, monkeypatch):
    """While tasks run, :class:`_Progress` shows each one's last ``budget_used`` of its
    ``metrics.csv`` and the time left at its rate so far; a task with no budget row shows
    nothing, and a finished task drops out. ``poll`` is what the bar's thread calls."""
    from types import SimpleNamespace

    from effcomm.experiments import sweep
    from effcomm.runs import MetricsLog

    folders = {name: tmp_path / name for name in ("a", "b", "c")}
    for f in folders.values():
        f.mkdir()
    monkeypatch.setattr(sweep, "task_folder", lambda t: folders[t.name])
    a, b, c = (SimpleNamespace(name=n, rows=(0,)) for n in "abc")
    MetricsLog(folders["a"], tensorboard=False).log(1, train_seconds=600.0, budget_used=0.25)
    MetricsLog(folders["b"], tensorboard=False).log(1, train_seconds=10.0, budget_used=0.01)
    bar = sweep._Progress(total=3, done=0, enabled=False, desc="t", poll_s=0)
    for t in (a, b, c):
        bar.start(t)
    assert bar.postfix() == "running 3, failed 0"  # nothing read yet
    bar.poll()
    # a: 600 s for 25% -> 1800 s left; b: too young for a rate; c: no metrics.csv
    assert bar.postfix() == "running 3 (25%, ~30 min left; 1%), failed 0"
    monkeypatch.setattr(sweep, "MAX_SHOWN", 1)
    assert bar.postfix() == "running 3 (25%, ~30 min left; +1 more), failed 0"
    bar.finish(a, ok=True)
    bar.finish(c, ok=False)
    assert bar.postfix() == "running 1 (1%), failed 1"
    assert sweep._trained_text(0.5, 20.0) == "50%, ~20 s left"
    assert sweep._trained_text(1.0, 20.0) == "100%"
    # a `paper` point: 1% of its episodes in 524 s (below MIN_USED_FOR_ETA), then 4% in 2,000 s
    assert time_left(0.01, 524.0) == ""
    assert time_left(0.04, 2000.0) == "~13.3 h left"  # 2,000 * 0.96 / 0.04 = 48,000 s
    assert time_left(0.5, 3000.0) == "~50 min left"
    bar.close()


def test_the_progress_bar_thread_polls_and_stops_on_close(tmp_path, monkeypatch):
    """With the bar enabled the poller runs in a daemon thread and ``close`` joins it."""
    import threading
    from types import SimpleNamespace

    from effcomm.experiments import sweep

    polled = threading.Event()
    monkeypatch.setattr(sweep._Progress, "poll", lambda self: polled.set())
    monkeypatch.setattr(sweep, "task_folder", lambda t: tmp_path)
    bar = sweep._Progress(total=1, done=0, enabled=True, desc="t", poll_s=0.01)
    bar.start(SimpleNamespace(rows=(0,)))
    assert polled.wait(5.0)
    bar.close()
    assert bar._poller is not None and not bar._poller.is_alive()


def test_without_a_terminal_progress_is_a_few_plain_lines(tmp_path, monkeypatch, capsys):
    """Into a log (stderr no terminal) the bar prints no redraws: one plain line at the start,
    at most one per ``LOG_EVERY_S`` while tasks finish, and one at the end."""
    from types import SimpleNamespace

    from effcomm.experiments import sweep

    monkeypatch.setattr(sweep, "task_folder", lambda t: tmp_path)
    tasks = [SimpleNamespace(rows=(i,)) for i in range(50)]
    bar = sweep._Progress(total=50, done=0, enabled=True, desc="fig", poll_s=0, interactive=False)
    for t in tasks:
        bar.start(t)
        bar.finish(t, ok=t.rows[0] != 7)
    bar.close()
    lines = capsys.readouterr().err.splitlines()
    assert lines == [
        "fig: 0/50 points, running 0, failed 0",
        "fig: 50/50 points, running 0, failed 1",
    ]
    assert "\r" not in "".join(lines)
    monkeypatch.setattr(sweep, "LOG_EVERY_S", 0.0)  # a line whenever something changes
    bar = sweep._Progress(total=2, done=1, enabled=True, desc="fig", poll_s=0, interactive=False)
    bar.start(tasks[0])
    bar.finish(tasks[0], ok=True)
    bar.close()
    assert capsys.readouterr().err.splitlines()[-2:] == [
        "fig: 2/2 points, running 0, failed 0",
        "fig: 2/2 points, running 0, failed 0",
    ]


def test_a_failure_without_its_error_file_says_so(tmp_path):
    """After a full disk the error.txt a FAILED line would point at may not exist."""
    from effcomm.experiments.sweep import Failure

    fail = Failure("bsc_grid_world.csv LB row 2 seed 0", tmp_path, "OSError: No space left")
    assert str(fail).endswith(f"({tmp_path / 'error.txt'} could not be written)")
    (tmp_path / "error.txt").write_text("Traceback ...\n")
    assert str(fail).endswith(f"(see {tmp_path / 'error.txt'})")


def test_a_point_whose_error_could_not_be_written_shows_as_failed_not_missing(
    tmp_path, monkeypatch
):
    """A full disk when the traceback is written: the folder keeps an empty error.txt and no
    running.json, so ``status`` calls it failed (and says why there is no traceback)."""
    import errno

    from effcomm.experiments import store
    from effcomm.experiments.sweep import Failure

    def full(path, write):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    store.mark_running(tmp_path)
    monkeypatch.setattr(store, "atomic_write", full)
    with pytest.raises(OSError, match="No space left"):
        store.write_error(tmp_path, RuntimeError("boom"))
    state = store.point_state(tmp_path, "abc")
    assert (state.state, state.detail) == ("failed", store._UNWRITTEN_ERROR)
    assert not (tmp_path / store.RUNNING_FILE).exists()
    fail = Failure("bsc_grid_world.csv LB row 2 seed 0", tmp_path, "RuntimeError: boom")
    assert str(fail).endswith(f"({tmp_path / 'error.txt'} could not be written)")


def test_status_shows_a_corrupt_shared_noiseless_dqn(tmp_path):
    """A truncated checkpoint of the shared noiseless DQN is seen by ``status`` even though
    every point that used it is done (issue 24)."""
    import torch

    from effcomm.experiments.status import SweepStatus, format_status
    from effcomm.experiments.store import corrupt_shared_runs
    from effcomm.runs import save_run

    folder = tmp_path / "runs" / "noiseless_dqn" / "quick-s0-delta0"
    save_run(folder, {"kind": "noiseless"}, {"w": torch.zeros(3)}, {"mean_steps": 2.4})
    assert corrupt_shared_runs(tmp_path) == []
    ckpt = folder / "checkpoint.pt"
    ckpt.write_bytes(ckpt.read_bytes()[:20])
    (line,) = corrupt_shared_runs(tmp_path)
    assert line.startswith("runs/noiseless_dqn/quick-s0-delta0: ")
    text = format_status(SweepStatus(tmp_path, corrupt_shared=[line]))
    assert f"CORRUPT SHARED {line} (the HAMMING (HC/RC) points" in text
