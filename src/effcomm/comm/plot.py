"""Learning curves of ``effcomm train`` runs, with 95% intervals across seeds.

Runs whose settings differ only in ``seed`` are one curve. Each run's ``metrics.csv`` column
(``return`` by default) is averaged over windows of ``window`` episodes; a curve is the mean
over the group's seeds of those window means, and its band the 95% t-interval of that mean
across seeds (``t_{0.975, n-1} s / sqrt(n)``). A group of one seed has no seed spread: its band
is the normal 95% interval of the window mean within the run, and the legend says so.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from effcomm.io import atomic_write
from effcomm.runs import RunError

__all__ = ["Curve", "learning_curves", "plot_runs", "read_metrics"]

#: settings that do not make two runs different curves.
_NOT_SETTINGS = {"seed", "config_hash", "eval_episodes"}


def read_metrics(run_dir: str | Path) -> dict[str, np.ndarray]:
    """A run folder's ``metrics.csv`` as column -> ``[rows]`` float64.

    Raises:
        RunError: when the folder or its metrics.csv is missing or unreadable.
    """
    path = Path(run_dir) / "metrics.csv"
    try:
        with path.open(newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError:
        raise RunError(f"{run_dir} has no metrics.csv (is it an `effcomm train` run?)") from None
    if not rows:
        raise RunError(f"{path} has no rows yet")
    try:
        return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}
    except (TypeError, ValueError) as e:
        raise RunError(f"{path} is corrupt ({e})") from None


def _settings(run_dir: Path) -> dict[str, Any]:
    try:
        config = json.loads((run_dir / "config.json").read_text())
    except (OSError, ValueError):
        return {"run": str(run_dir)}  # no config: a curve of its own
    return {k: v for k, v in config.items() if k not in _NOT_SETTINGS}


@dataclass
class Curve:
    """One group's learning curve.

    Attributes:
        label: what sets the group apart from the others (or the run folder).
        episodes: ``[bins]`` the last episode of each window.
        mean: ``[bins]`` the mean over seeds of the window means.
        ci95: ``[bins]`` the half-width of the 95% interval (see the module docstring).
        runs: the group's run folders.
    """

    label: str
    episodes: np.ndarray
    mean: np.ndarray
    ci95: np.ndarray
    runs: list[Path]


def learning_curves(
    run_dirs: list[str | Path], metric: str = "return", window: int | None = None
) -> list[Curve]:
    """The curves of :func:`plot_runs` (one per group of seeds), without drawing them.

    Args:
        run_dirs: run folders (finished or still training: metrics.csv is rewritten at each
            segment's end).
        metric: a column of metrics.csv: ``return``, ``return/<agent>``, ``team/<team>``.
        window: episodes per window; default ``max(1, shortest run // 50)``.

    Raises:
        RunError: a folder without metrics.csv. ValueError: an unknown ``metric`` (naming
            the columns there are) or ``window < 1``.
    """
    from scipy import stats

    if not run_dirs:
        raise ValueError("give at least one run folder")
    dirs = [Path(d) for d in run_dirs]
    columns = {d: read_metrics(d) for d in dirs}
    for d, cols in columns.items():
        if metric not in cols:
            names = ", ".join(k for k in cols if k != "step")
            raise ValueError(f"--metric {metric!r} is not a column of {d}/metrics.csv ({names})")
    shortest = min(len(c[metric]) for c in columns.values())
    if window is None:
        window = max(1, shortest // 50)
    if isinstance(window, bool) or not isinstance(window, int) or window < 1:
        raise ValueError(f"--window must be an integer >= 1, got {window!r}")
    groups: dict[str, list[Path]] = {}
    settings = {d: _settings(d) for d in dirs}
    for d in dirs:
        groups.setdefault(json.dumps(settings[d], sort_keys=True), []).append(d)
    differing = sorted(
        {
            k
            for s in settings.values()
            for k in s
            if len({json.dumps(t.get(k)) for t in settings.values()}) > 1
        }
    )
    curves = []
    for members in groups.values():
        n_ep = min(len(columns[d][metric]) for d in members)
        bins = n_ep // window
        if bins == 0:
            raise ValueError(f"--window {window} is longer than {members[0]}'s {n_ep} episodes")
        means = np.stack(
            [
                columns[d][metric][: bins * window].reshape(bins, window).mean(axis=1)
                for d in members
            ]
        )  # [seeds, bins]
        n = len(members)
        if n > 1:
            ci = stats.t.ppf(0.975, n - 1) * means.std(axis=0, ddof=1) / math.sqrt(n)
            note = f"{n} seeds"
        else:
            x = columns[members[0]][metric][: bins * window].reshape(bins, window)
            ci = (
                1.959963984540054 * x.std(axis=1, ddof=1) / math.sqrt(window)
                if window > 1
                else np.zeros(bins)
            )
            note = "1 seed: interval within the window"
        s = settings[members[0]]
        label = ", ".join(f"{k}={s.get(k)}" for k in differing) or str(members[0])
        curves.append(
            Curve(
                f"{label} ({note})",
                window * (np.arange(bins) + 1),
                means.mean(axis=0),
                np.asarray(ci),
                members,
            )
        )
    return curves


def plot_runs(
    run_dirs: list[str | Path],
    out: str | Path,
    metric: str = "return",
    window: int | None = None,
) -> tuple[Path, Path]:
    """Draw the learning curves of ``run_dirs`` to the PNG ``out``, and their data beside it.

    Args:
        run_dirs: as :func:`learning_curves`.
        out: the PNG; its data goes to the same name with ``.csv`` (columns ``curve``,
            ``episode``, ``mean``, ``ci95``, ``seeds``). Both are written atomically.
        metric: as :func:`learning_curves`.
        window: as :func:`learning_curves`.

    Returns:
        ``(png, csv)`` paths.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    curves = learning_curves(run_dirs, metric, window)
    out = Path(out)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for c in curves:
        (line,) = ax.plot(c.episodes, c.mean, label=c.label)
        ax.fill_between(
            c.episodes, c.mean - c.ci95, c.mean + c.ci95, alpha=0.25, color=line.get_color()
        )
    ax.set_xlabel("training episode")
    ax.set_ylabel(f"{metric} (window mean)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    atomic_write(out, lambda tmp: fig.savefig(tmp, format="png", dpi=120))
    plt.close(fig)
    data = out.with_suffix(".csv")

    def write(tmp: Path) -> None:
        with tmp.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(["curve", "episode", "mean", "ci95", "seeds"])
            for c in curves:
                for e, m, h in zip(c.episodes, c.mean, c.ci95, strict=True):
                    w.writerow([c.label, int(e), f"{m:.6g}", f"{h:.6g}", len(c.runs)])

    atomic_write(data, write)
    return out, data
