"""Computing one registry point: a (CSV, column, x) cell and its 95% half-width."""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import torch

from effcomm.baselines import hamming_bler, lower_bound, optimal_separation
from effcomm.channels import AWGN, BSC, BurstNoise, Channel
from effcomm.codes import hc_mapping, rc_mapping
from effcomm.evaluation import episode_lengths
from effcomm.experiments.registry import ColumnSpec, CsvSpec, Fidelity
from effcomm.stats import Estimate

__all__ = [
    "BN_SIGMA_B",
    "GRID_L",
    "GRID_T_MAX",
    "Point",
    "compute_point",
    "make_channel",
    "x_value",
]

#: Grid size and episode cap of the reproduction (DESIGN.md: inferred, the paper is silent).
GRID_L = 8
GRID_T_MAX = 200
BN_SIGMA_B = 2.0


@dataclass(frozen=True)
class Point:
    """One cell of a figure CSV: ``csv.points[index]`` of ``column``, under ``seed``."""

    csv: CsvSpec
    column: ColumnSpec
    index: int
    seed: int
    fidelity: Fidelity
    device: str = "cpu"

    @property
    def delta(self) -> float:
        return self.csv.delta if self.column.delta is None else self.column.delta

    def rng_seed(self) -> int:
        """A seed shared by the columns of one row and setting, so that their comparisons use
        common random numbers (same starts, same channel noise) and results do not depend on the
        order or the process in which points run."""
        key = f"{self.seed}|{self.csv.file}|{self.index}|{self.delta}"
        return zlib.crc32(key.encode())


def make_channel(csv: CsvSpec, index: int) -> Channel:
    """The channel of row ``index`` of ``csv``."""
    x = csv.points[index]
    if csv.channel == "bsc":
        return BSC(x)
    if csv.channel == "awgn":
        return AWGN(x)
    if csv.channel == "bn":
        if csv.problem == "coding":  # x is the paper's expected SNR
            return BurstNoise.from_expected_snr(x, csv.p_b, BN_SIGMA_B)
        return BurstNoise(x, csv.p_b, BN_SIGMA_B)  # x is the low-noise-state SNR
    raise ValueError(f"unknown channel {csv.channel!r}")


def x_value(csv: CsvSpec, index: int) -> float:
    """The x written in the CSV: p_e, or the SNR as the paper defines it (expected SNR for BN)."""
    if csv.channel == "bn":
        return round(make_channel(csv, index).snr_db, 4)
    return csv.points[index]


def compute_point(point: Point) -> tuple[Estimate, dict]:
    """Compute one point. Returns the estimate and extra facts (e.g. truncated episodes)."""
    col, csv = point.column, point.csv
    if not col.available:
        raise RuntimeError(f"column {col.name!r} needs {col.needs}")
    device = torch.device(point.device)
    seed = point.rng_seed()
    if col.kind == "LB":
        return Estimate(lower_bound(GRID_L, point.delta), 0.0, 0), {}
    if col.kind == "OPT":
        from effcomm.envs import GuidedRobotVecEnv

        mapping = hc_mapping() if col.mapping == "HC" else rc_mapping(point.seed)
        env = GuidedRobotVecEnv(
            point.fidelity.eval_episodes,
            L=GRID_L,
            delta=point.delta,
            t_max=GRID_T_MAX,
            M=csv.M,
            channel=make_channel(csv, point.index),
            guide_inputs="binary",
            device=device,
            seed=seed,
        )
        stats = episode_lengths(env, optimal_separation(GRID_L, point.delta, mapping, device))
        return stats.mean, {"truncated": stats.truncated}
    if col.kind in ("HAMMING", "HAMMING_SOFT"):
        gen = torch.Generator(device=device).manual_seed(seed)
        est = hamming_bler(
            make_channel(csv, point.index),
            soft=col.kind == "HAMMING_SOFT",
            max_errors=point.fidelity.bler_max_errors,
            max_blocks=point.fidelity.bler_max_blocks,
            generator=gen,
            device=device,
        )
        return est, {"blocks": est.n}
    raise RuntimeError(f"no computation for column kind {col.kind!r}")
