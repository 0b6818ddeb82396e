"""``Data/ch_coding_gains.csv``: average gains between BLER curves, in dB, under both readings.

The paper reports "average gains" over Hamming(7,4) without defining them; two readings are
written side by side, one row per learned column of each channel-coding CSV:

* ``GAIN_OVER_HAMMING_DB``, the horizontal reading: how much less SNR the column needs than
  HAMMING at equal BLER, interpolated on log BLER and averaged over the BLER range both curves
  span (:func:`effcomm.baselines.bounds.snr_gain_db`). Under it SP59 caps any (7,4) code.
* ``GAIN_BLER_RATIO_DB``, the vertical reading: the mean over the SNR points of
  ``10 log10(BLER_HAMMING / BLER)`` (:func:`effcomm.baselines.bounds.bler_ratio_gain_db`; a
  point with a NaN or a zero BLER is left out), with ``GAIN_BLER_RATIO_DB_CI95``, its
  Monte-Carlo 95% half-width from the CSV's ``_CI95`` columns (NaN without them).

``GAP_TO_SP59_DB`` and ``GAP_TO_AE_DB`` are horizontal gaps to SP59 and to AE (KNOWN CHANNEL)
(positive: the column needs more SNR than the bound or the reference). Positive gains mean the
column is better than HAMMING. NaN where the curves cannot be compared.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import NamedTuple

from effcomm.baselines.bounds import bler_ratio_gain_ci95, bler_ratio_gain_db, snr_gain_db
from effcomm.io import atomic_write

__all__ = [
    "GAINS_FILE",
    "GAINS_HEADER",
    "LEARNED_CODING_COLUMNS",
    "GainRow",
    "gain_rows",
    "horizontal_gain",
    "ratio_gain",
    "write_gains",
]

GAINS_FILE = "ch_coding_gains.csv"
#: the learned columns a gains row is written for, where a CSV has them (the (PER SNR) ones
#: are opt-in; GAP_TO_AE_DB is to the paper-recipe AE (KNOWN CHANNEL) for every column).
LEARNED_CODING_COLUMNS = ("DDPG", "REINFORCE", "A2C", "AE (KNOWN CHANNEL)",
                          "REINFORCE (PER SNR)", "A2C (PER SNR)",
                          "AE (KNOWN CHANNEL) (PER SNR)", "A2C (PER SNR, 5X EPISODES)")  # fmt: skip


class GainRow(NamedTuple):
    """One row of ``ch_coding_gains.csv`` (dB; NaN where not comparable)."""

    FILE: str
    COLUMN: str
    GAIN_OVER_HAMMING_DB: float
    GAIN_BLER_RATIO_DB: float
    GAIN_BLER_RATIO_DB_CI95: float
    GAP_TO_SP59_DB: float
    GAP_TO_AE_DB: float


GAINS_HEADER = list(GainRow._fields)


def horizontal_gain(xs, a, b) -> float:
    """dB by which curve ``a`` beats curve ``b`` horizontally (``xs``, ``a``, ``b``: ``[n_snr]``);
    NaN when they cannot be compared."""
    try:
        return snr_gain_db(xs, a, xs, b)
    except ValueError:  # a flat or non-overlapping curve (e.g. an untrained quick model)
        return math.nan


def ratio_gain(
    table: dict[str, list[float]], col: str, ref: str = "HAMMING"
) -> tuple[float, float]:
    """``(GAIN_BLER_RATIO_DB, its 95% half-width)`` of ``table[col]`` over ``table[ref]``.

    Args:
        table: column name -> ``[n_snr]`` BLERs (and ``<name>_CI95`` half-widths where known).
    """
    if col not in table or ref not in table:
        return math.nan, math.nan
    g = bler_ratio_gain_db(table[col], table[ref])
    ca, cr = table.get(f"{col}_CI95"), table.get(f"{ref}_CI95")
    ci = math.nan if ca is None or cr is None else bler_ratio_gain_ci95(
        table[col], ca, table[ref], cr
    )  # fmt: skip
    return g, ci


def gain_rows(file: str, xs: list[float], table: dict[str, list[float]]) -> list[GainRow]:
    """The gains rows of one CSV's table (``xs``: ``[n_snr]``; ``table``: column -> ``[n_snr]``)."""
    rows = []
    for col in LEARNED_CODING_COLUMNS:
        if col not in table:
            continue
        y = table[col]
        over_hamming = horizontal_gain(xs, y, table["HAMMING"]) if "HAMMING" in table else math.nan
        ratio, ratio_ci = ratio_gain(table, col)
        to_sp59 = horizontal_gain(xs, table["SP59"], y) if "SP59" in table else math.nan
        ae = table.get("AE (KNOWN CHANNEL)")
        mine = ae is not None and col != "AE (KNOWN CHANNEL)"
        to_ae = horizontal_gain(xs, ae, y) if mine else math.nan
        rows.append(GainRow(file, col, over_hamming, ratio, ratio_ci, to_sp59, to_ae))
    return rows


def write_gains(data_dir: Path, rows: list[GainRow]) -> Path:
    """Merge ``rows`` into ``data_dir/ch_coding_gains.csv`` (atomically).

    Rows of other files are kept; a file written before a column was added keeps its rows, with
    ``nan`` in the columns it lacks (its CSV's next reproduction fills them in).
    """
    path = Path(data_dir) / GAINS_FILE
    files = {r[0] for r in rows}
    kept: list[list[str]] = []
    if path.exists():
        with path.open(newline="") as f:
            old = list(csv.reader(f))
        if old and old[0][:2] == GAINS_HEADER[:2]:
            where = {name: i for i, name in enumerate(old[0])}
            for r in old[1:]:
                if len(r) == len(old[0]) and r[0] not in files:
                    kept.append([r[where[c]] if c in where else "nan" for c in GAINS_HEADER])

    def fmt(v) -> str:
        return v if isinstance(v, str) else ("nan" if math.isnan(v) else f"{v:.3f}")

    def write(tmp: Path) -> None:
        with tmp.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(GAINS_HEADER)
            w.writerows(kept)
            w.writerows([[fmt(v) for v in r] for r in rows])

    return atomic_write(path, write)
