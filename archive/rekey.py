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

A change that alters what a trainer computes must raise its revision instead, and its archived
points must be retrained (archive/README.md).

    python archive/rekey.py archive/awgn_grid_world_default
"""

from __future__ import annotations

import json
import sys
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


def rekey(sweep: Path) -> int:
    figure, fidelity = sweep.name.rsplit("_", 1)
    fig = REGISTRY[figure]
    tasks = plan_tasks(fig, fig.columns(), [0, 1, 2], FIDELITIES[fidelity], "cpu", sweep)
    planned = {task_folder(t).resolve(): t for t in tasks}
    count = 0
    for result_file in sorted((sweep / "runs").rglob(RESULT_FILE)):
        folder = result_file.parent.resolve()
        task = planned[folder]
        old_hash = json.loads((folder / TASK_FILE).read_text())["config_hash"]
        result = read_folder(folder, old_hash, len(task.rows))  # checksums, or CorruptPointError
        if result is None:
            raise SystemExit(f"{folder}: its result does not match its own task.json")
        want = joint_config(task)
        for k, row in enumerate(task.rows):
            run = folder if task.column.split_rows else folder / f"row{row}"
            stored = config_from_dict(json.loads((run / "config.json").read_text())["train"])
            if stored != want.member(k):
                raise SystemExit(f"{run}: trained with another config than today's")
        write_task(task, folder)
        write_result(task, result, folder)
        count += 1
        print(f"re-keyed {folder.relative_to(Path.cwd())}")
    return count


if __name__ == "__main__":
    for arg in sys.argv[1:]:
        print(f"{arg}: {rekey(Path(arg))} points re-keyed")
