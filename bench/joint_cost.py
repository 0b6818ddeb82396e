"""The training cost of the grid world's joint columns relative to the paper's BINARY, measured
side by side (one CPU thread).

Each column's registry config at ``default`` (every member of its ensemble, its seed 0), with
its env-step budget cut to ``--scale`` of the full one, is trained ``--repeats`` times, the
columns taking turns so that the machine's load falls on all of them alike. Every schedule of
the recipe (epsilon, learning rates, the alternating phases' shares) is a fraction of the
budget, so a cut run does the same work per env step as the full one: up to fixed costs (the
ensembles' construction, the replay's first fill; bench/README.md measures how much they weigh
at 0.1%), the ratio of the wall times is the ratio of the full columns' training times.
Printed per column: the median wall time of the cut run and its ratio to the first column's
(BINARY's by default); for an alternating column also the same recipe without its phases
(``alternation_rounds = 0``: the main training only) and, with ``--scout-updates N``, with N
scout steps per guide step in its main training (the phases keep one).

    OMP_NUM_THREADS=1 .venv/bin/python bench/joint_cost.py                 # 6-8 minutes
    OMP_NUM_THREADS=1 .venv/bin/python bench/joint_cost.py --scale 0.002 --repeats 1  # smoke
    OMP_NUM_THREADS=1 .venv/bin/python bench/joint_cost.py --figure bsc_grid_world \
        --csv bsc_grid_world.csv --column BINARY --column "BINARY (CTDE, FAST SCOUT, ALTERNATING)"
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time

import torch

from effcomm.experiments import columns, grid_columns
from effcomm.experiments.registry import JOINT_KINDS, REGISTRY
from effcomm.fidelity import FIDELITIES
from effcomm.train import guided_robot as gr

#: the paper's column first: every ratio is against it.
DEFAULT_COLUMNS = ("BINARY", "BINARY (CTDE, FAST SCOUT, ALTERNATING)")


def column_config(figure: str, csv: str, column: str) -> gr.JointConfig:
    """The registry's ``default`` config of a joint column (seed 0, every member)."""
    spec = next((c for c in REGISTRY[figure].csvs if c.file == csv), None)
    if spec is None:
        raise ValueError(f"--csv: {figure} has no {csv!r}")
    col = next((c for c in spec.columns if c.name == column), None)
    if col is None or col.kind not in JOINT_KINDS:
        raise ValueError(f"--column: no joint column {column!r} in {csv}")
    (task,) = columns.make_tasks(spec, col, 0, FIDELITIES["default"], "cpu")
    return grid_columns.joint_config(task)


def cut(cfg: gr.JointConfig, scale: float) -> gr.JointConfig:
    """``cfg`` with its env-step budget times ``scale`` (at least one vector step)."""
    if cfg.env_steps is None:
        raise ValueError("the config has no env-step budget")
    return dataclasses.replace(cfg, env_steps=max(cfg.num_envs, round(cfg.env_steps * scale)))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--figure", default="awgn_grid_world", choices=sorted(REGISTRY))
    p.add_argument("--csv", default="awgn_grid_world.csv")
    p.add_argument("--column", action="append", dest="columns",
                   help="a joint column (repeat the option); the first is the reference "
                        f"(default: {' and '.join(DEFAULT_COLUMNS)})")  # fmt: skip
    p.add_argument("--scale", type=float, default=0.01, help="fraction of the budget, (0, 1]")
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--scout-updates", type=int, default=None,
                   help="also the alternating columns with N scout steps per step")  # fmt: skip
    a = p.parse_args()
    if not 0.0 < a.scale <= 1.0:
        p.error(f"--scale must be in (0, 1], got {a.scale}")
    if a.repeats < 1:
        p.error(f"--repeats must be >= 1, got {a.repeats}")
    if a.scout_updates is not None and a.scout_updates < 1:
        p.error(f"--scout-updates must be >= 1, got {a.scout_updates}")
    torch.set_num_threads(1)
    runs: dict[str, gr.JointConfig] = {}
    for name in a.columns or DEFAULT_COLUMNS:
        try:
            cfg = column_config(a.figure, a.csv, name)
            runs[name] = cut(cfg, a.scale)
        except ValueError as e:
            p.error(str(e))
        if cfg.alternation_rounds > 0:
            runs[f"{name} without its phases"] = cut(
                dataclasses.replace(cfg, alternation_rounds=0), a.scale
            )
            if a.scout_updates is not None:
                n = a.scout_updates
                runs[f"{name}, {n} scout step{'s' * (n > 1)} per guide step"] = cut(
                    dataclasses.replace(cfg, scout_updates=a.scout_updates), a.scale
                )
    times: dict[str, list[float]] = {name: [] for name in runs}
    for r in range(a.repeats):
        for name, cfg in runs.items():
            t0 = time.perf_counter()
            gr.train_joint(cfg)
            times[name].append(time.perf_counter() - t0)
            print(f"  repeat {r + 1}: {name}: {times[name][-1]:.1f} s", flush=True)
    ref = next(iter(runs))
    base = statistics.median(times[ref])
    k = len(runs[ref].channels)
    print(f"{a.figure} / {a.csv}, default cut to {a.scale:g} of its budget "
          f"({runs[ref].env_steps} env steps per member, {k} members), "
          f"median of {a.repeats}:")  # fmt: skip
    print("| column | wall (s) | / " + ref + " |")
    print("|---|---:|---:|")
    for name, ts in times.items():
        med = statistics.median(ts)
        print(f"| {name} | {med:.1f} | {med / base:.2f} |")


if __name__ == "__main__":
    main()
