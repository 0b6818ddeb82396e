"""A (CTDE, FAST SCOUT, ALTERNATING) column's recipe on a few of its SNRs only: a screen.

The registry's config of an awgn_grid_world column (its budget, its recipe, its seed), with
the ensemble cut to the members at ``--snr`` (the column trains one member per SNR of the
figure, so a two-member screen costs about 2/9 of the column), checkpointed in ``--out`` (a
rerun resumes), then 10,000 greedy episodes per member (seed 123):

    OMP_NUM_THREADS=1 .venv/bin/python studies/alternating_members.py \\
        --column "REAL (CTDE, FAST SCOUT, ALTERNATING)" --snr 0,3 --out DIR

``--scout-updates N`` screens the recipe with N scout steps per guide step in its main training
instead of the column's 4 (1: the plain CTDE scout, then the same phases).
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import torch

from effcomm.channels import ChannelSpec
from effcomm.evaluation import episode_lengths
from effcomm.experiments import columns, grid_columns
from effcomm.experiments.registry import JOINT_KINDS, REGISTRY
from effcomm.fidelity import FIDELITIES
from effcomm.runs import Checkpointer, MetricsLog, config_hash
from effcomm.train import guided_robot as gr


def config(column: str, snrs: list[float], fidelity: str, csv: str) -> gr.JointConfig:
    """The column's config with its members cut to ``snrs`` (each an SNR of the CSV)."""
    spec = next(c for c in REGISTRY["awgn_grid_world"].csvs if c.file == csv)
    col = next((c for c in spec.columns if c.name == column), None)
    if col is None or col.kind not in JOINT_KINDS:
        raise SystemExit(f"alternating_members.py: no learned column {column!r} in {csv}")
    (task,) = columns.make_tasks(spec, col, 0, FIDELITIES[fidelity], "cpu")
    cfg = grid_columns.joint_config(task)
    by_snr = {c.snr_db: c for c in cfg.channels}
    missing = [s for s in snrs if s not in by_snr]
    if missing:
        raise SystemExit(f"alternating_members.py: --snr {missing} not in {sorted(by_snr)}")
    chans: tuple[ChannelSpec, ...] = tuple(by_snr[s] for s in snrs)
    return dataclasses.replace(cfg, channels=chans)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--column", default="REAL (CTDE, FAST SCOUT, ALTERNATING)")
    p.add_argument("--csv", default="awgn_grid_world.csv")
    p.add_argument("--snr", default="0,3", help="comma-separated SNRs (dB) of the CSV")
    p.add_argument("--fidelity", default="default", choices=("quick", "default"))
    p.add_argument("--out", type=Path, required=True, help="checkpoint and metrics folder")
    p.add_argument("--scout-updates", type=int, default=None,
                   help="scout steps per guide step (default: the column's 4)")  # fmt: skip
    a = p.parse_args()
    if a.scout_updates is not None and a.scout_updates < 1:
        p.error(f"--scout-updates must be >= 1, got {a.scout_updates}")
    torch.set_num_threads(1)
    snrs = [float(s) for s in a.snr.split(",")]
    cfg = config(a.column, snrs, a.fidelity, a.csv)
    if a.scout_updates is not None:
        cfg = dataclasses.replace(cfg, scout_updates=a.scout_updates)
    a.out.mkdir(parents=True, exist_ok=True)
    tag = config_hash(gr.config_to_dict(cfg))
    ck = Checkpointer(a.out / "train_state.pt", every_s=120, tag=tag)
    metrics = MetricsLog(a.out)
    try:
        tj = gr.train_joint(cfg, checkpoint=ck, metrics=metrics)
    finally:
        metrics.close()
    n = cfg.scout_updates
    what = "" if a.scout_updates is None else f", {n} scout step{'s' * (n > 1)} per guide step"
    print(f"{a.column}{what}, {a.csv}, {a.fidelity}: {tj.wall_seconds:.0f} s of training "
          f"(this piece), {tj.env_steps} env steps per member")  # fmt: skip
    for k, snr in enumerate(snrs):
        st = episode_lengths(tj[k].make_env(10_000, seed=123), tj[k].act)
        print(f"  {snr:g} dB: {st.mean.value:.3f} ± {st.mean.ci95:.3f} ({st.truncated} at t_max)")


if __name__ == "__main__":
    main()
