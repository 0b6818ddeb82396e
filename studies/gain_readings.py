"""Both readings of the paper's "average gain over Hamming(7,4)", from a ch_coding CSV.

For each column of the CSV other than HAMMING: the horizontal gain (SNR saved at equal BLER,
:func:`effcomm.baselines.bounds.snr_gain_db`, the ``GAIN_OVER_HAMMING_DB`` of
``Data/ch_coding_gains.csv``) and the BLER-ratio gain (``mean_i 10 log10(BLER_HAMMING /
BLER)`` over the SNR points, :func:`effcomm.baselines.bounds.bler_ratio_gain_db`, the
``GAIN_BLER_RATIO_DB``) with its Monte-Carlo 95% half-width, beside the paper's figure. SP59's row
is the cap of each reading: no code of 16 words in 7 channel uses gains more.

    .venv/bin/python studies/gain_readings.py docs/data/ch_coding_awgn_default.csv
"""

from __future__ import annotations

import math
import sys

from effcomm.experiments.csvio import read_table
from effcomm.experiments.gains import horizontal_gain, ratio_gain
from effcomm.experiments.report import PAPER_GAINS_DB


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print("usage: gain_readings.py CSV (a ch_coding CSV, HAMMING among its columns)",
              file=sys.stderr)  # fmt: skip
        return 2
    _, xs, table = read_table(argv[0])
    if "HAMMING" not in table:
        print(f"{argv[0]} has no HAMMING column", file=sys.stderr)
        return 2
    cols = [c for c in table if not c.endswith("_CI95") and c != "HAMMING"]
    print(f"{argv[0]}: SNR {', '.join(f'{x:g}' for x in xs)} dB")
    print(f"{'column':<20} {'horizontal':>11} {'BLER ratio':>18} {'paper':>7}")
    for col in cols:
        hz = horizontal_gain(xs, table[col], table["HAMMING"])
        ratio, ci = ratio_gain(table, col)
        ci_text = f" ± {ci:.3f}" if math.isfinite(ci) else " " * 8
        paper = PAPER_GAINS_DB.get(col)
        print(f"{col:<20} {hz:>+11.3f} {ratio:>+10.3f}{ci_text} "
              f"{'' if paper is None else f'{paper:+.2f}':>7}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
