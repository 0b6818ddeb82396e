"""The point folders committed under ``archive/`` are valid points of today's code: each matches
a planned task's config hash and every checksum, so copying ``archive/<figure>_<fidelity>/runs``
into an ``OUT`` makes a sweep there reuse them instead of training them again."""

from __future__ import annotations

from pathlib import Path

import pytest

from effcomm.experiments.points import GRID_T_MAX, task_folder
from effcomm.experiments.registry import FIDELITIES, REGISTRY
from effcomm.experiments.reproduce import plan_tasks
from effcomm.experiments.store import RESULT_FILE, read_result

ARCHIVE = Path(__file__).resolve().parents[1] / "archive"
SWEEPS = sorted(p for p in ARCHIVE.glob("*_*") if (p / "runs").is_dir())


def test_the_archive_holds_sweeps():
    assert SWEEPS, f"no <figure>_<fidelity>/runs folder under {ARCHIVE}"


@pytest.mark.parametrize("sweep", SWEEPS, ids=[p.name for p in SWEEPS])
def test_every_archived_point_is_reused_by_todays_code(sweep):
    figure, fidelity = sweep.name.rsplit("_", 1)
    fig = REGISTRY[figure]
    columns = [c for c in fig.columns() if c.available]
    tasks = plan_tasks(fig, columns, [0, 1, 2], FIDELITIES[fidelity], "cpu", sweep)
    planned = {task_folder(t).resolve(): t for t in tasks}
    stored = sorted(p.parent.resolve() for p in (sweep / "runs").rglob(RESULT_FILE))
    assert stored
    for folder in stored:
        assert folder in planned, f"{folder} is no point of {figure} at {fidelity} (seeds 0-2)"
        result = read_result(planned[folder])
        assert result is not None, f"{folder}: another config hash (stale): rerun or remove it"
        if planned[folder].csv.problem == "grid":  # mean steps to the treasure
            assert all(1.0 <= est.value <= GRID_T_MAX for est in result.values)
