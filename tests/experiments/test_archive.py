"""The point folders committed under ``archive/`` are valid points of today's code: each matches
a planned task's config hash and every checksum, so copying ``archive/<figure>_<fidelity>/runs``
into an ``OUT`` makes a sweep there reuse them instead of training them again."""

from __future__ import annotations

from pathlib import Path

import pytest

from effcomm.experiments.registry import REGISTRY
from effcomm.experiments.reproduce import plan_tasks
from effcomm.experiments.store import RESULT_FILE, read_result
from effcomm.experiments.tasks import GRID_T_MAX, task_folder
from effcomm.fidelity import FIDELITIES

ARCHIVE = Path(__file__).resolve().parents[2] / "archive"
SWEEPS = sorted(p for p in ARCHIVE.glob("*_*") if (p / "runs").is_dir())
SEEDS = [0, 1, 2, 3, 4]  # the archive holds seeds 0-2, and 3-4 of one AWGN column


def test_the_archive_holds_sweeps():
    assert SWEEPS, f"no <figure>_<fidelity>/runs folder under {ARCHIVE}"


@pytest.mark.parametrize("sweep", SWEEPS, ids=[p.name for p in SWEEPS])
def test_every_archived_point_is_reused_by_todays_code(sweep):
    figure, fidelity = sweep.name.rsplit("_", 1)
    fig = REGISTRY[figure]
    columns = fig.columns()
    tasks = plan_tasks(fig, columns, SEEDS, FIDELITIES[fidelity], "cpu", sweep)
    planned = {task_folder(t).resolve(): t for t in tasks}
    stored = sorted(p.parent.resolve() for p in (sweep / "runs").rglob(RESULT_FILE))
    assert stored
    for folder in stored:
        assert folder in planned, f"{folder} is no point of {figure} at {fidelity} (seeds {SEEDS})"
        result = read_result(planned[folder])
        assert result is not None, f"{folder}: another config hash (stale): rerun or remove it"
        if planned[folder].csv.problem == "grid":  # mean steps to the treasure
            assert all(1.0 <= est.value <= GRID_T_MAX for est in result.values)


@pytest.mark.parametrize("sweep", SWEEPS, ids=[p.name for p in SWEEPS])
def test_archived_grid_points_re_evaluate_to_their_stored_values(sweep):
    """Loading an archived member and evaluating it as the sweep did (same episodes, same
    seed) gives its stored mean bit for bit: the trained agents and the evaluation path are
    today's code, not only the hash. A one-row task's member is checked; of an ensemble task
    (a member per row, in ``rowN/``), its last row's member, to bound the test's time."""
    from effcomm.evaluation import episode_lengths
    from effcomm.train.guided_robot import load_trained

    figure, fidelity = sweep.name.rsplit("_", 1)
    fig = REGISTRY[figure]
    tasks = plan_tasks(fig, fig.columns(), SEEDS, FIDELITIES[fidelity], "cpu", sweep)
    checked = 0
    for task in tasks:
        result = read_result(task) if (task_folder(task) / RESULT_FILE).exists() else None
        if result is None or task.csv.problem != "grid":
            continue
        folder = task_folder(task)
        if not task.column.split_rows:
            folder = folder / f"row{task.rows[-1]}"
            if not (folder / "config.json").exists():  # a baseline: nothing trained per row
                continue
        row = task.rows[-1]
        run = load_trained(folder)
        env = run.make_env(task.fidelity.eval_episodes, seed=task.rng_seed(row))
        assert episode_lengths(env, run.act).mean.value == result.values[-1].value
        checked += 1
    assert checked > 0
