"""One plotting function for every registry figure: the paper's axes and legends, with 95%
intervals drawn as bands."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from effcomm.experiments.crossings import crossing_rows
from effcomm.experiments.csvio import CI_SUFFIX
from effcomm.experiments.registry import SEPARATION_KINDS, ColumnSpec, CsvSpec, FigureSpec
from effcomm.io import atomic_write

__all__ = ["plot_figure"]

_STYLE = {  # kind -> (colour, linestyle, marker)
    "BINARY": ("tab:blue", "-", "o"),
    "REAL": ("tab:red", "-", "s"),
    "BINARY_HS": ("tab:blue", "-.", "o"),  # a recipe column: its paper column's colour
    "REAL_HS": ("tab:red", "-.", "s"),
    "BINARY_WU": ("tab:blue", ":", "o"),
    "REAL_WU": ("tab:red", ":", "s"),
    "REAL_MAX": ("tab:purple", "-.", "P"),
    "BINARY_CTDE": ("tab:brown", "-", "v"),  # beyond the paper: a scout trained centrally
    "BINARY_CTDE_CURR": ("tab:brown", ":", "v"),
    "BINARY_CTDE_FAST_ALT": ("tab:pink", "-", "*"),
    "REAL_CTDE_FAST_ALT": ("tab:olive", "-", "*"),
    "HAMMING_DQN": (None, "--", "^"),
    "HAMMING_SOFT_DQN": (None, "-.", "v"),
    "OPT": (None, ":", "D"),
    "LB": ("dimgray", "-", "x"),
    "HAMMING": ("black", "-", "o"),
    "HAMMING_SOFT": ("black", "--", "o"),
    "BEST_CODE_ML": ("tab:olive", ":", "*"),  # the best code found: a reference, not a scheme
    "DDPG": ("tab:gray", "-", "v"),
    "REINFORCE": ("tab:cyan", "-", "^"),
    "A2C": ("tab:purple", "-", "s"),
    "REINFORCE_ALT": ("tab:cyan", ":", "^"),
    "A2C_ALT": ("tab:purple", ":", "s"),
    "REINFORCE_SNR": ("tab:cyan", "--", "^"),
    "A2C_SNR": ("tab:purple", "--", "s"),
    "AE_SNR": ("tab:brown", "--", "P"),
    "A2C_AT": ("tab:purple", "--", "D"),
    "A2C_AT_LONG": ("tab:purple", "-.", "*"),
    "A2C_SNR_LONG": ("tab:purple", "-.", "*"),
    "AE": ("tab:brown", "-", "P"),
    "SP59": ("tab:red", "--", None),
    "NORMAL_APPROX": ("tab:gray", "-.", None),
}
_BOUNDS = frozenset({"SP59", "NORMAL_APPROX"})
_BASELINE_KINDS = frozenset({"OPT", "LB", *SEPARATION_KINDS})  # the grid world's, for the y axis
_MAPPING_COLOUR = {"HC": "tab:green", "RC": "tab:orange"}
_XLABEL = {"PE": "$p_e$", "SNR": "SNR (dB)", "Step": "Episode"}


def _panels(fig: FigureSpec) -> list[tuple[str, CsvSpec, list[ColumnSpec]]]:
    """(title, csv, columns) per axes. A CSV whose columns carry two deltas gets two panels."""
    panels = []
    for csv in fig.csvs:
        deltas = sorted({c.delta for c in csv.columns if c.delta is not None})
        if not deltas:
            panels.append((csv.panel, csv, list(csv.columns)))
            continue
        base = [c for c in csv.columns if c.delta is None]
        panels.append((f"$\\delta={csv.delta:g}$", csv, base))
        for d in deltas:
            panels.append((f"$\\delta={d:g}$", csv, [c for c in csv.columns if c.delta == d]))
    return panels


def _clip_grid_axis(ax, csv: CsvSpec, cols: list[ColumnSpec], table: dict) -> None:
    """Keep the baselines readable: a team stuck at t_max (~200 steps) would squash them. The
    axis stops at 3x the largest baseline value; points above it are marked on the top edge."""
    if csv.x == "Step":
        return
    base = [v for c in cols if c.kind in _BASELINE_KINDS and c.name in table
            for v in table[c.name] if not math.isnan(v)]  # fmt: skip
    if not base:
        return
    top = 3.0 * max(base)
    clipped = False
    for line in list(ax.get_lines()):
        above = [x for x, y in zip(line.get_xdata(), line.get_ydata(), strict=True) if y > top]
        if above:
            clipped = True
            ax.plot(above, [top] * len(above), linestyle="none", marker="^", ms=7,
                    color=line.get_color())  # fmt: skip
    if clipped:
        ax.set_ylim(0, top * 1.02)
        ax.text(0.01, 0.99, f"^: above {top:.0f} steps (see the CSV)", transform=ax.transAxes,
                fontsize=6, va="top")  # fmt: skip


def _crossings(csv: CsvSpec, xs: list[float], table: dict) -> dict[str, float]:
    """Column -> the SNR at the CSV's target BLER, for a crossing CSV's legend ({} otherwise)."""
    if csv.crossing_bler is None:
        return {}
    return {r.COLUMN: r.SNR_DB for r in crossing_rows(csv.file, xs, table, csv.crossing_bler)}


def plot_figure(fig: FigureSpec, tables: dict, path: Path) -> Path:
    """Draw ``fig`` from ``tables[file] = (x_name, xs, {column: values})`` and save it atomically.

    Columns absent from a table (not computed yet) are left out of the plot, and so is a panel
    none of whose columns was computed (e.g. delta = 0.05 when only delta = 0 columns were run).
    """
    every = _panels(fig)
    panels = [p for p in every if any(c.name in tables[p[1].file][2] for c in p[2])] or every
    n = len(panels)
    ncols = 2 if n >= 2 else 1
    nrows = math.ceil(n / ncols)
    # Grid-world panels share the y axis so that the delta = 0 and 0.05 panels compare by eye.
    sharey = all(csv.problem == "grid" for csv in fig.csvs)
    figure, axes = plt.subplots(
        nrows, ncols, figsize=(6.0 * ncols, 4.2 * nrows), squeeze=False, sharey=sharey
    )
    for ax, (title, csv, cols) in zip(axes.flat, panels, strict=False):
        x_name, xs, table = tables[csv.file]
        crossed = _crossings(csv, xs, table)
        for col in cols:
            if col.name not in table:
                continue
            colour, ls, marker = _STYLE.get(col.kind, (None, "-", "."))
            if x_name == "Step":  # training curves: lines only, as in the paper
                marker = None
            colour = colour or _MAPPING_COLOUR.get(col.mapping or "")
            # Rows not computed (NaN, e.g. trained columns at `quick` on every other SNR) are
            # left out, so the line joins the computed points.
            keep = [i for i, y in enumerate(table[col.name]) if not math.isnan(y)]
            px = [xs[i] for i in keep]
            ys = [table[col.name][i] for i in keep]
            label = col.label
            if math.isfinite(crossed.get(col.name, math.nan)):
                label += f" ({crossed[col.name]:.3f} dB)"
            ax.plot(px, ys, color=colour, linestyle=ls, marker=marker, markersize=4, label=label)
            ci = table.get(col.name + CI_SUFFIX)
            if ci is not None:
                ci = [0.0 if math.isnan(ci[i]) else ci[i] for i in keep]
                lo = [y - c for y, c in zip(ys, ci, strict=True)]
                hi = [y + c for y, c in zip(ys, ci, strict=True)]
                if csv.problem == "coding":
                    lo = [max(v, 1e-12) for v in lo]
                ax.fill_between(px, lo, hi, color=colour, alpha=0.15, linewidth=0)
        ax.set_xlabel(_XLABEL.get(x_name, x_name))
        if csv.problem == "coding":
            ax.set_yscale("log")
            ax.set_ylabel("BLER")
            # Bounds far below every scheme (BN: taken at the low-state SNR) would squash the
            # curves; let them run off the axes below a third of the lowest scheme's BLER.
            schemes = [v for c in cols if c.kind not in _BOUNDS and c.name in table
                       for v in table[c.name] if v > 0]  # fmt: skip
            if csv.crossing_bler is not None:  # curves within a few % of each other: zoom in
                ax.axhline(csv.crossing_bler, color="dimgray", linewidth=0.8, linestyle=":")
                if schemes:
                    ax.set_ylim(min(schemes) / 1.05, max(schemes) * 1.05)
            elif schemes:
                ax.set_ylim(bottom=min(schemes) / 3)
        else:
            ax.set_ylabel("Average number of steps")
            _clip_grid_axis(ax, csv, cols, table)
        if title:
            ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=6, loc="best", framealpha=0.7)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    # wrapped to the figure's width: one 6-inch panel holds about 80 characters at 10 pt
    figure.suptitle(textwrap.fill(fig.caption, width=80 * ncols), fontsize=10)
    figure.tight_layout()

    def write(tmp: Path) -> None:
        figure.savefig(tmp, dpi=120, format="png")

    try:
        atomic_write(path, write)
    finally:
        plt.close(figure)
    return path
