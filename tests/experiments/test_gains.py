"""``Data/ch_coding_gains.csv``: both readings of "gain" per learned column, merged atomically."""

from __future__ import annotations

import csv
import math

import pytest

from effcomm.experiments.gains import GAINS_HEADER, gain_rows, write_gains

SNR = [0.0, 1.0, 2.0]
TABLE = {
    "HAMMING": [0.2, 0.1, 0.05],
    "HAMMING_CI95": [0.02, 0.01, 0.005],
    "A2C": [0.1, 0.01, 0.005],  # 3.0103, 10 and 10 dB below HAMMING at equal SNR
    "A2C_CI95": [0.01, 0.001, 0.0005],
    "DDPG": [0.2, math.nan, 0.0],  # one comparable point: 0 dB
}


def _rows(path):
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def test_gain_rows_carry_both_readings():
    rows = {r.COLUMN: r for r in gain_rows("ch_coding_awgn.csv", SNR, TABLE)}
    assert list(rows) == ["DDPG", "A2C"]  # learned columns only, in registry order
    a2c = rows["A2C"]
    ratio, ratio_ci = a2c.GAIN_BLER_RATIO_DB, a2c.GAIN_BLER_RATIO_DB_CI95
    assert ratio == pytest.approx((10 * math.log10(2) + 10 + 10) / 3)
    # every point +-10% on both curves: (10 / ln 10) * sqrt(0.1^2 + 0.1^2) / sqrt(3)
    h = 10 / math.log(10) * math.hypot(0.1, 0.1) / math.sqrt(3)
    assert ratio_ci == pytest.approx(h)
    # horizontal: A2C reaches HAMMING's BLERs at lower SNR
    assert a2c.GAIN_OVER_HAMMING_DB > 0
    # DDPG: only the 0 dB point counts (NaN and 0 left out); no CI95 column: NaN; its curve has
    # one positive point, so the horizontal reading cannot compare it: NaN
    ddpg = rows["DDPG"]
    assert ddpg.GAIN_BLER_RATIO_DB == 0.0
    assert math.isnan(ddpg.GAIN_BLER_RATIO_DB_CI95) and math.isnan(ddpg.GAIN_OVER_HAMMING_DB)
    assert math.isnan(a2c.GAP_TO_SP59_DB)  # no SP59 column


def test_write_gains_has_both_columns_and_keeps_other_files(tmp_path):
    path = write_gains(tmp_path, gain_rows("ch_coding_awgn.csv", SNR, TABLE))
    header = path.read_text().splitlines()[0].split(",")
    assert header == GAINS_HEADER
    assert header[2:4] == ["GAIN_OVER_HAMMING_DB", "GAIN_BLER_RATIO_DB"]
    write_gains(tmp_path, gain_rows("ch_coding_bn01.csv", SNR, {"HAMMING": TABLE["HAMMING"],
                                                                "A2C": TABLE["A2C"]}))  # fmt: skip
    rows = _rows(path)
    assert [(r["FILE"], r["COLUMN"]) for r in rows] == [
        ("ch_coding_awgn.csv", "DDPG"),
        ("ch_coding_awgn.csv", "A2C"),
        ("ch_coding_bn01.csv", "A2C"),
    ]
    assert float(rows[1]["GAIN_BLER_RATIO_DB"]) == pytest.approx(7.670, abs=5e-4)
    assert rows[2]["GAIN_BLER_RATIO_DB_CI95"] == "nan"
    assert [p.name for p in tmp_path.iterdir()] == ["ch_coding_gains.csv"]  # no temporary left


def test_a_gains_file_from_before_the_ratio_column_keeps_its_rows(tmp_path):
    old = tmp_path / "ch_coding_gains.csv"
    old.write_text(
        "FILE,COLUMN,GAIN_OVER_HAMMING_DB,GAP_TO_SP59_DB,GAP_TO_AE_DB\n"
        "ch_coding_bn02.csv,A2C,-0.260,1.000,0.500\n"
    )
    write_gains(tmp_path, gain_rows("ch_coding_awgn.csv", SNR, TABLE))
    rows = _rows(old)
    (bn,) = [r for r in rows if r["FILE"] == "ch_coding_bn02.csv"]
    assert bn["GAIN_OVER_HAMMING_DB"] == "-0.260" and bn["GAP_TO_AE_DB"] == "0.500"
    assert bn["GAIN_BLER_RATIO_DB"] == "nan"
    assert len(rows) == 3
