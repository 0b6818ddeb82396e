"""Redraw the figures of docs/figures from the CSVs of docs/data (no training, no Monte Carlo).

The figures were drawn by ``effcomm reproduce`` when their CSVs were written; this draws them
again with today's registry (its legends and styles) from the same numbers, for example after a
column was renamed. Each figure names its registry figure and, per registry CSV, the file of
docs/data that holds it.

    MPLBACKEND=Agg python docs/tools/redraw_figures.py
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from effcomm.experiments.csvio import read_table
from effcomm.experiments.plots import plot_figure
from effcomm.experiments.registry import REGISTRY

DOCS = Path(__file__).resolve().parents[1]

#: docs/figures/<png> -> (registry figure, {registry CSV file: docs/data file})
FIGURES = {
    "bsc_grid_world_default.png": ("bsc_grid_world", {
        "bsc_grid_world.csv": "bsc_grid_world_default.csv"}),
    "bsc_grid_world_default_learning.png": ("bsc_grid_world", {
        "bsc_grid_world.csv": "bsc_grid_world_default_learning.csv"}),
    "bsc_grid_world_default_3seeds.png": ("bsc_grid_world", {
        "bsc_grid_world.csv": "bsc_grid_world_default_3seeds.csv"}),
    "bsc_grid_world_default_alternating.png": ("bsc_grid_world", {
        "bsc_grid_world.csv": "bsc_grid_world_default_alternating.csv"}),
    "bsc_grid_world_default_alternating_3seeds.png": ("bsc_grid_world", {
        "bsc_grid_world.csv": "bsc_grid_world_default_alternating_3seeds.csv"}),
    "awgn_grid_world_default.png": ("awgn_grid_world", {
        "awgn_grid_world.csv": "awgn_grid_world_default.csv"}),
    "awgn_grid_world_default_3seeds.png": ("awgn_grid_world", {
        "awgn_grid_world.csv": "awgn_grid_world_default_3seeds.csv"}),
    "awgn_grid_world_default_learning.png": ("awgn_grid_world", {
        "awgn_grid_world.csv": "awgn_grid_world_default_learning.csv"}),
    "awgn_grid_world_default_alternating.png": ("awgn_grid_world", {
        "awgn_grid_world.csv": "awgn_grid_world_default_alternating.csv",
        "awgn_grid_world_noisy.csv": "awgn_grid_world_noisy_default_alternating.csv"}),
    "awgn_grid_world_default_alternating_3seeds.png": ("awgn_grid_world", {
        "awgn_grid_world.csv": "awgn_grid_world_default_alternating_3seeds.csv",
        "awgn_grid_world_noisy.csv": "awgn_grid_world_noisy_default_alternating_3seeds.csv"}),
    "awgn_grid_world_default_alternating_5seeds.png": ("awgn_grid_world", {
        "awgn_grid_world.csv": "awgn_grid_world_default_alternating_5seeds.csv"}),
    "awgn_grid_world_both_default.png": ("awgn_grid_world", {
        "awgn_grid_world.csv": "awgn_grid_world_default.csv",
        "awgn_grid_world_noisy.csv": "awgn_grid_world_noisy_default.csv"}),
    "awgn_grid_world_both_default_3seeds.png": ("awgn_grid_world", {
        "awgn_grid_world.csv": "awgn_grid_world_default_3seeds.csv",
        "awgn_grid_world_noisy.csv": "awgn_grid_world_noisy_default_3seeds.csv"}),
    "awgn_grid_world_max_target_default.png": ("awgn_grid_world", {
        "awgn_grid_world.csv": "awgn_grid_world_max_target_default.csv",
        "awgn_grid_world_noisy.csv": "awgn_grid_world_noisy_max_target_default.csv"}),
    "bn_grid_world_p01_default.png": ("bn_grid_world", {
        "bn_grid_world_p01.csv": "bn_grid_world_p01_default.csv",
        "bn_grid_world_noisy_p01.csv": "bn_grid_world_noisy_p01_default.csv"}),
    "bn_grid_world_p02_default.png": ("bn_grid_world", {
        "bn_grid_world_p02.csv": "bn_grid_world_p02_default.csv",
        "bn_grid_world_noisy_p02.csv": "bn_grid_world_noisy_p02_default.csv"}),
    "bn_grid_world_p01_default_learning.png": ("bn_grid_world", {
        "bn_grid_world_p01.csv": "bn_grid_world_p01_default_learning.csv",
        "bn_grid_world_noisy_p01.csv": "bn_grid_world_noisy_p01_default_learning.csv"}),
    "bn_grid_world_p01_default_alternating.png": ("bn_grid_world", {
        "bn_grid_world_p01.csv": "bn_grid_world_p01_default_alternating.csv"}),
    "bn_grid_world_p02_default_learning.png": ("bn_grid_world", {
        "bn_grid_world_p02.csv": "bn_grid_world_p02_default_learning.csv",
        "bn_grid_world_noisy_p02.csv": "bn_grid_world_noisy_p02_default_learning.csv"}),
    "bw_affec_default.png": ("bw_affec", {
        "awgn_grid_world.csv": "awgn_grid_world_default.csv",
        "awgn_grid_world_m10.csv": "awgn_grid_world_m10_default.csv"}),
    "bw_affec_default_learning.png": ("bw_affec", {
        "awgn_grid_world.csv": "awgn_grid_world_default_learning.csv",
        "awgn_grid_world_m10.csv": "awgn_grid_world_m10_default_learning.csv"}),
    "ch_coding_bler_bn_per_snr_default.png": ("ch_coding_bler_bn", {
        "ch_coding_bn01.csv": "ch_coding_bn01_per_snr_default.csv",
        "ch_coding_bn02.csv": "ch_coding_bn02_per_snr_default.csv"}),
    "ch_coding_bler_bn_per_snr_5x_default.png": ("ch_coding_bler_bn", {
        "ch_coding_bn01.csv": "ch_coding_bn01_per_snr_5x_default.csv",
        "ch_coding_bn02.csv": "ch_coding_bn02_per_snr_5x_default.csv"}),
    "ch_coding_bler_bn_paper.png": ("ch_coding_bler_bn", {
        "ch_coding_bn01.csv": "ch_coding_bn01_paper.csv",
        "ch_coding_bn02.csv": "ch_coding_bn02_paper.csv"}),
    "ch_coding_bler_paper.png": ("ch_coding_bler", {
        "ch_coding_awgn.csv": "ch_coding_awgn_paper.csv"}),
    "ch_coding_convergence_paper.png": ("ch_coding_convergence", {
        "conv_ch_code.csv": "conv_ch_code_paper.csv"}),
    "ch_coding_crossing_default.png": ("ch_coding_crossing", {
        "ch_coding_crossing.csv": "ch_coding_crossing_default.csv"}),
    "ch_coding_bler_bn_time_scales_default.png": ("ch_coding_bler_bn_time_scales", {
        f"ch_coding_bn{p}{scale}.csv": f"ch_coding_bn{p}{scale or '_per_use'}_default.csv"
        for scale in ("", "_per_message", "_gilbert_elliott") for p in ("01", "02")}),
}  # fmt: skip


def redraw(png: str) -> Path:
    """Draw ``docs/figures/<png>`` from its docs/data CSVs."""
    name, files = FIGURES[png]
    fig = REGISTRY[name]
    fig = replace(fig, csvs=tuple(c for c in fig.csvs if c.file in files))
    tables = {csv: read_table(DOCS / "data" / data) for csv, data in files.items()}
    return plot_figure(fig, tables, DOCS / "figures" / png)


if __name__ == "__main__":
    for png in FIGURES:
        print(redraw(png).relative_to(DOCS.parent))
