"""The trainers' revisions guard the sweep cache key.

A point's cache key names its trainer and the trainer's revision, not the trainer's config
(:func:`effcomm.experiments.store.task_config`). So a change to what a trainer computes must
raise its revision, and a change that does not (a new field at a neutral default, a refactor)
must leave it. This test fingerprints every config the registry's columns train, at every
fidelity; when a fingerprint moves, it fails and says what to do:

- the change alters what the trainer computes: raise its revision (``JOINT_REVISION``,
  ``NOISELESS_REVISION`` in ``effcomm.train.guided_robot``, ``REVISION`` in
  ``effcomm.train.channel_coding``), then record the new fingerprints;
- it does not: record the new fingerprints only.

Record them with ``python tests/train/test_revisions.py --update``.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path

from effcomm.experiments import columns, grid_columns
from effcomm.experiments.coding_columns import CODING_KINDS, coding_config
from effcomm.experiments.registry import REGISTRY, SEPARATION_KINDS
from effcomm.experiments.store import task_hash
from effcomm.fidelity import FIDELITIES
from effcomm.runs import config_hash
from effcomm.train import channel_coding as cc
from effcomm.train import guided_robot as gr

RECORD = Path(__file__).with_name("data") / "trainer_revisions.json"


def _configs() -> dict[str, list[dict]]:
    """Every config the registry's trained columns train, by trainer, at every fidelity."""
    out: dict[str, list[dict]] = {}
    for fidelity in FIDELITIES.values():
        for fig in REGISTRY.values():
            for csv in fig.csvs:
                for col in csv.columns:
                    for task in columns.make_tasks(csv, col, 0, fidelity, "cpu"):
                        key = columns.trainer_key(task)
                        if key is None:
                            continue
                        if col.kind in SEPARATION_KINDS:
                            cfg = gr.config_to_dict(grid_columns.noiseless_config(task))
                        elif col.kind in CODING_KINDS:
                            cfg = {"config": dataclasses.asdict(coding_config(task)),
                                   "budget": dataclasses.asdict(fidelity.coding)}  # fmt: skip
                        else:
                            cfg = gr.config_to_dict(grid_columns.joint_config(task))
                        out.setdefault(key["trainer"], []).append(cfg)
    return out


def _revisions() -> dict[str, int]:
    return {
        "guided_robot.joint": gr.JOINT_REVISION,
        "guided_robot.noiseless": gr.NOISELESS_REVISION,
        "channel_coding": cc.REVISION,
    }


def _current() -> dict[str, dict]:
    prints = {k: config_hash({"configs": sorted(config_hash(c) for c in v)})
              for k, v in _configs().items()}  # fmt: skip
    return {k: {"revision": r, "fingerprint": prints[k]} for k, r in _revisions().items()}


def test_every_trainer_has_a_revision_and_a_record():
    record = json.loads(RECORD.read_text())
    assert set(record) == set(_revisions()) == set(_configs())


def test_a_changed_trainer_config_is_recorded_with_its_revision():
    record, now = json.loads(RECORD.read_text()), _current()
    for trainer, cur in now.items():
        old = record[trainer]
        if cur == old:
            continue
        if cur["fingerprint"] != old["fingerprint"] and cur["revision"] == old["revision"]:
            raise AssertionError(
                f"the configs that {trainer} trains changed at revision {cur['revision']}: if "
                "the change alters what it computes, raise its revision; either way record "
                "the new fingerprint: python tests/train/test_revisions.py --update"
            )
        raise AssertionError(
            f"{trainer}: revision {cur['revision']} is not recorded (recorded: "
            f"{old['revision']}): python tests/train/test_revisions.py --update"
        )


def _tasks():
    csv = REGISTRY["bsc_grid_world"].csvs[0]
    cols = {c.name: c for c in csv.columns}
    quick = FIDELITIES["quick"]
    return {n: columns.make_tasks(csv, cols[n], 0, quick, "cpu")[0]
            for n in ("BINARY", "HAMMING (HC)", "OPT (HC)")}  # fmt: skip


def test_a_raised_revision_reruns_only_its_trainers_points(monkeypatch):
    tasks = _tasks()
    before = {n: task_hash(t) for n, t in tasks.items()}
    monkeypatch.setattr(gr, "JOINT_REVISION", gr.JOINT_REVISION + 1)
    after = {n: task_hash(t) for n, t in tasks.items()}
    assert after["BINARY"] != before["BINARY"]
    assert after["HAMMING (HC)"] == before["HAMMING (HC)"]
    assert after["OPT (HC)"] == before["OPT (HC)"]
    monkeypatch.setattr(gr, "NOISELESS_REVISION", gr.NOISELESS_REVISION + 1)
    assert task_hash(tasks["HAMMING (HC)"]) != before["HAMMING (HC)"]


def test_the_key_holds_the_revision_not_the_config(monkeypatch):
    """A config change leaves the key alone (the fingerprint test above catches it instead),
    so a refactor or a new neutral field does not orphan archived points."""
    from effcomm.train.guided_robot import recipes

    tasks = _tasks()
    before = task_hash(tasks["BINARY"])
    fast = dataclasses.replace(recipes._FAST_DQN, lr=3e-4)
    monkeypatch.setattr(recipes, "_FAST_DQN", fast)
    assert grid_columns.joint_config(tasks["BINARY"]).guide_dqn.lr == 3e-4
    assert task_hash(tasks["BINARY"]) == before


def test_the_ctde_columns_vary_only_the_scout_s_target_and_the_training_channel():
    """BINARY (CTDE) is BINARY with a centrally trained scout, BINARY (CTDE, NOISE
    CURRICULUM) adds the curriculum over half the budget, and BINARY (CTDE, FAST SCOUT,
    ALTERNATING) four scout steps per guide step and four rounds of alternating phases: the
    same seed, nothing else."""
    csv = REGISTRY["bsc_grid_world"].csvs[0]
    cols = {c.name: c for c in csv.columns}
    quick = FIDELITIES["quick"]
    cfg = {n: grid_columns.joint_config(columns.make_tasks(csv, cols[n], 0, quick, "cpu")[0])
           for n in ("BINARY", "BINARY (CTDE)", "BINARY (CTDE, NOISE CURRICULUM)",
                     "BINARY (CTDE, FAST SCOUT, ALTERNATING)", "BINARY_NOISY",
                     "BINARY_NOISY (CTDE)")}  # fmt: skip
    paper = cfg["BINARY"]
    assert (paper.scout_target, paper.noise_curriculum) == ("own", 0.0)
    assert cfg["BINARY (CTDE)"] == dataclasses.replace(paper, scout_target="guide")
    assert cfg["BINARY (CTDE, NOISE CURRICULUM)"] == dataclasses.replace(
        paper, scout_target="guide", noise_curriculum=0.5
    )
    assert cfg["BINARY (CTDE, FAST SCOUT, ALTERNATING)"] == dataclasses.replace(
        paper, scout_target="guide", scout_updates=4, alternation_rounds=4
    )
    assert (paper.scout_updates, paper.alternation_rounds) == (1, 0)
    assert cfg["BINARY_NOISY (CTDE)"] == dataclasses.replace(cfg["BINARY_NOISY"],
                                                             scout_target="guide")  # fmt: skip
    assert all(cols[n].opt_in for n in cfg if "CTDE" in n)


def test_the_paper_s_joint_columns_never_freeze_the_scout_and_the_warm_up_columns_do():
    """The fidelity rule: at every fidelity the paper's BINARY / REAL train the scout from the
    first episode (``scout_delay_episodes == 0``); BINARY (SCOUT WARM-UP) and REAL (SCOUT
    WARM-UP) are those columns with the fidelity's delay, the same seed, nothing else."""
    for fig, paper_names in (("bsc_grid_world", ("BINARY", "BINARY_NOISY")),
                             ("awgn_grid_world", ("BINARY", "REAL"))):  # fmt: skip
        for fidelity in FIDELITIES.values():
            for csv in REGISTRY[fig].csvs:
                cols = {c.name: c for c in csv.columns}
                for name in paper_names:
                    if name not in cols:
                        continue
                    paper, warm = (
                        grid_columns.joint_config(columns.make_tasks(csv, cols[n], 0, fidelity,
                                                                     "cpu")[0])
                        for n in (name, f"{name} (SCOUT WARM-UP)")
                    )  # fmt: skip
                    assert paper.scout_delay_episodes == 0 and paper.train_scout, (csv.file, name)
                    delay = fidelity.joint.scout_delay_episodes
                    assert delay > 0
                    assert warm == dataclasses.replace(paper, scout_delay_episodes=delay)
                    assert cols[f"{name} (SCOUT WARM-UP)"].opt_in
    # every column of a paper kind, in every figure, trains its scout from the start
    paper_kinds = {"BINARY", "REAL"}
    for fig in REGISTRY.values():
        for csv in fig.csvs:
            for col in csv.columns:
                if col.kind in paper_kinds:
                    task = columns.make_tasks(csv, col, 0, FIDELITIES["default"], "cpu")[0]
                    assert grid_columns.joint_config(task).scout_delay_episodes == 0, col.name


if __name__ == "__main__" and sys.argv[1:] == ["--update"]:
    RECORD.write_text(json.dumps(_current(), indent=2, sort_keys=True) + "\n")
    print(f"wrote {RECORD}")
