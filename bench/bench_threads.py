"""A figure's tasks computed with one torch thread, as every `effcomm reproduce` task is, against
torch's default thread count: each arm in a fresh process, the arms alternating; prints each
run's wall seconds, the ratio of the medians, and whether the two arms computed the same numbers.

    .venv/bin/python bench/bench_threads.py --figure ch_coding_bler --columns A2C --repeats 2

Run it without ``OMP_NUM_THREADS`` in the environment: the default arm's child drops it anyway
(torch then starts one thread per core), and the one-thread arm sets it to 1.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def child(figure: str, columns: list[str], fidelity: str, threads: int) -> None:
    """Compute the tasks in this process with ``threads`` torch threads (0: torch's default);
    print one JSON line: seconds, threads, values."""
    import torch

    from effcomm.experiments.columns import compute_task
    from effcomm.experiments.registry import REGISTRY
    from effcomm.experiments.reproduce import plan_tasks
    from effcomm.fidelity import get_fidelity

    if threads:
        torch.set_num_threads(threads)
    fig = REGISTRY[figure]
    cols = [c for csv in fig.csvs for c in csv.columns if c.name in columns]
    if not cols:
        raise SystemExit(f"no column of {figure} is named in {columns}")
    with tempfile.TemporaryDirectory(prefix="bench-threads-") as out:
        tasks = plan_tasks(fig, cols, [0], get_fidelity(fidelity), "cpu", Path(out))
        t0 = time.perf_counter()
        values = [compute_task(t).values for t in tasks]
        seconds = time.perf_counter() - t0
    print(json.dumps({"seconds": seconds, "threads": torch.get_num_threads(), "values": values}))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--figure", default="ch_coding_bler")
    ap.add_argument("--columns", default="A2C", help="comma-separated column names")
    ap.add_argument("--fidelity", default="quick")
    ap.add_argument("--repeats", type=int, default=2, help="runs of each arm, alternating")
    ap.add_argument("--child-threads", type=int, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    columns = [c.strip() for c in args.columns.split(",") if c.strip()]
    if args.child_threads is not None:
        child(args.figure, columns, args.fidelity, args.child_threads)
        return
    if args.repeats < 1:
        raise SystemExit(f"--repeats must be >= 1, got {args.repeats}")
    base = {k: v for k, v in os.environ.items() if k != "OMP_NUM_THREADS"}
    base["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src"), base.get("PYTHONPATH", "")])
    arms = {"one thread": ("1", 1), "torch's default": (None, 0)}
    runs: dict[str, list[dict]] = {a: [] for a in arms}
    load = os.getloadavg()[0]
    for k in range(args.repeats):
        for arm, (omp, threads) in arms.items():
            env = dict(base) if omp is None else {**base, "OMP_NUM_THREADS": omp}
            cmd = [sys.executable, __file__, "--figure", args.figure, "--columns", args.columns,
                   "--fidelity", args.fidelity, "--child-threads", str(threads)]  # fmt: skip
            proc = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
            r = json.loads(proc.stdout.strip().splitlines()[-1])
            runs[arm].append(r)
            print(f"run {k + 1} {arm} ({r['threads']} threads): {r['seconds']:.1f} s", flush=True)
    one = statistics.median(r["seconds"] for r in runs["one thread"])
    default = statistics.median(r["seconds"] for r in runs["torch's default"])
    same = runs["one thread"][0]["values"] == runs["torch's default"][0]["values"]
    print(f"{args.figure} {columns} at {args.fidelity}, {os.cpu_count()} cores, load average "
          f"{load:.1f} at the start")  # fmt: skip
    print(f"median: one thread {one:.1f} s, torch's default {default:.1f} s: the default takes "
          f"{default / one:.2f}x as long; same numbers: {same}")  # fmt: skip


if __name__ == "__main__":
    main()
