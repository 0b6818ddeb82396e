"""Re-key archived point folders after a change of the cache key's *format* (not of a trainer).

A point's cache key (``effcomm.experiments.store.task_config``) names the trainer and its
revision; it used to hold the trainer's whole config and the library version. When the key's
format changes, an archived point is still the same computation, and this script proves it
before writing the new key:

1. the folder's result and every file it vouches for match their stored checksums (the old
   key's own check);
2. the trained member's ``config.json`` is, field for field, the config today's code trains for
   that task (``grid_columns.joint_config``), so nothing about the training changed;
3. only then ``task.json`` and ``task_result.json`` are rewritten with the new key (the result's
   values are copied, not recomputed).

A change that alters what a trainer computes for a point must raise its revision, and its
archived points must be retrained (archive/README.md). A raised revision whose change leaves an
archived point's own config as it was (the change moved other columns' recipes) re-keys it here:
step 2 is the proof.

A renamed column (``--rename OLD=NEW``, the column names) moves its folders to the new name's
slug first; its seed must not move with the name (``ColumnSpec.seed_name``), or step 2 fails.

    python archive/rekey.py archive/awgn_grid_world_default
    python archive/rekey.py archive/awgn_grid_world_default \
        --rename "BINARY=BINARY (HAMMING SCOUT)" \
        --rename "REAL (MAX TARGET)=REAL (MAX TARGET, HAMMING SCOUT)"
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

from effcomm.experiments.grid_columns import joint_config
from effcomm.experiments.registry import REGISTRY
from effcomm.experiments.reproduce import plan_tasks
from effcomm.experiments.store import (
    RESULT_FILE,
    TASK_FILE,
    read_folder,
    write_result,
    write_task,
)
from effcomm.experiments.tasks import task_folder
from effcomm.fidelity import FIDELITIES
from effcomm.train.guided_robot import config_from_dict


def _slug(name: str) -> str:
    """A column's folder name (as ``effcomm.experiments.tasks.run_dir``)."""
    return re.sub(r"[^A-Za-z0-9]+", "_", name).strip("_").lower()


def _renamed(folder: Path, runs: Path, renames: dict[str, str]) -> Path:
    """``folder`` (under ``runs/<csv>/<column>/``) with its column slug renamed."""
    rel = folder.relative_to(runs)
    column = renames.get(rel.parts[1], rel.parts[1])
    return runs.joinpath(rel.parts[0], column, *rel.parts[2:])


def rekey(sweep: Path, renames: dict[str, str] | None = None) -> int:
    """Re-key every point of ``sweep`` (``archive/<figure>_<fidelity>``), renaming the column
    folders of ``renames`` (old column name -> new) first; returns the number of points."""
    slugs = {_slug(old): _slug(new) for old, new in (renames or {}).items()}
    figure, fidelity = sweep.name.rsplit("_", 1)
    fig = REGISTRY[figure]
    tasks = plan_tasks(fig, fig.columns(), [0, 1, 2], FIDELITIES[fidelity], "cpu", sweep)
    planned = {task_folder(t).resolve(): t for t in tasks}
    runs = (sweep / "runs").resolve()
    count = 0
    for result_file in sorted(runs.rglob(RESULT_FILE)):
        old = result_file.parent.resolve()
        folder = _renamed(old, runs, slugs)
        if folder not in planned:
            raise SystemExit(f"{old}: no point of today's plan lives at {folder}")
        task = planned[folder]
        old_hash = json.loads((old / TASK_FILE).read_text())["config_hash"]
        result = read_folder(old, old_hash, len(task.rows))  # checksums, or CorruptPointError
        if result is None:
            raise SystemExit(f"{old}: its result does not match its own task.json")
        want = joint_config(task)
        for k, row in enumerate(task.rows):
            run = old if task.column.split_rows else old / f"row{row}"
            stored = config_from_dict(json.loads((run / "config.json").read_text())["train"])
            if stored != want.member(k):
                raise SystemExit(f"{run}: trained with another config than today's")
        if folder != old:
            folder.parent.mkdir(parents=True, exist_ok=True)
            old.rename(folder)
        write_task(task, folder)
        write_result(task, result, folder)
        count += 1
        print(f"re-keyed {folder.relative_to(Path.cwd())}")
    for empty in sorted(runs.rglob("*"), reverse=True):  # the renamed columns' old folders
        if empty.is_dir() and not any(empty.iterdir()):
            empty.rmdir()
    return count


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweeps", nargs="+", type=Path)
    ap.add_argument("--rename", action="append", default=[], metavar="OLD=NEW")
    args = ap.parse_args()
    renames = dict(r.split("=", 1) for r in args.rename)
    for sweep in args.sweeps:
        print(f"{sweep}: {rekey(sweep, renames)} points re-keyed")
