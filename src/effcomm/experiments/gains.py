"""``Data/ch_coding_gains.csv``: average SNR gains between BLER curves, in dB.

For each learned column of each channel-coding CSV: its gain over HAMMING (positive: it needs
less SNR), and its gaps to SP59 and to AE (KNOWN CHANNEL) (positive: it needs more SNR than the
bound or the reference), each the horizontal distance between the curves at equal BLER,
interpolated on log BLER and averaged over the BLER range both curves span
(:func:`effcomm.baselines.bounds.snr_gain_db`).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

from effcomm.baselines.bounds import snr_gain_db
from effcomm.io import atomic_write

__all__ = ["GAINS_FILE", "LEARNED_CODING_COLUMNS", "gain_rows", "write_gains"]

GAINS_FILE = "ch_coding_gains.csv"
LEARNED_CODING_COLUMNS = ("DDPG", "REINFORCE", "A2C", "AE (KNOWN CHANNEL)")
_HEADER = ["FILE", "COLUMN", "GAIN_OVER_HAMMING_DB", "GAP_TO_SP59_DB", "GAP_TO_AE_DB"]


def _gain(xs, a, b) -> float:
    """dB by which curve ``a`` beats curve ``b``; NaN when they cannot be compared."""
    try:
        return snr_gain_db(xs, a, xs, b)
    except ValueError:  # a flat or non-overlapping curve (e.g. an untrained quick model)
        return math.nan


def gain_rows(file: str, xs: list[float], table: dict[str, list[float]]) -> list[list]:
    """The gains rows of one CSV's table."""
    rows = []
    for col in LEARNED_CODING_COLUMNS:
        if col not in table:
            continue
        y = table[col]
        over_hamming = _gain(xs, y, table["HAMMING"]) if "HAMMING" in table else math.nan
        to_sp59 = _gain(xs, table["SP59"], y) if "SP59" in table else math.nan
        ae = table.get("AE (KNOWN CHANNEL)")
        to_ae = _gain(xs, ae, y) if ae is not None and col != "AE (KNOWN CHANNEL)" else math.nan
        rows.append([file, col, over_hamming, to_sp59, to_ae])
    return rows


def write_gains(data_dir: Path, rows: list[list]) -> Path:
    """Merge ``rows`` into ``data_dir/ch_coding_gains.csv`` (rows of other files are kept)."""
    path = Path(data_dir) / GAINS_FILE
    files = {r[0] for r in rows}
    kept: list[list] = []
    if path.exists():
        with path.open(newline="") as f:
            old = list(csv.reader(f))
        kept = [r for r in old[1:] if old and old[0] == _HEADER and r and r[0] not in files]

    def fmt(v) -> str:
        return v if isinstance(v, str) else ("nan" if math.isnan(v) else f"{v:.3f}")

    def write(tmp: Path) -> None:
        with tmp.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow(_HEADER)
            w.writerows(kept)
            w.writerows([[fmt(v) for v in r] for r in rows])

    return atomic_write(path, write)
