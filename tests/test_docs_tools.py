"""The docs' own tools (docs/tools/) print what results.md quotes, from the committed CSVs."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

from effcomm.experiments.csvio import read_table, write_table
from effcomm.experiments.seed_table import SeedRow, read_seed_table, write_seed_table

ROOT = Path(__file__).resolve().parents[1]
BN_CSV = "docs/data/bn_grid_world_p01_default_learning.csv"


def _run(*args: str) -> str:
    proc = subprocess.run(
        [sys.executable, *args], capture_output=True, text=True, cwd=ROOT, timeout=120, check=True
    )
    return proc.stdout


def test_row_gaps_prints_each_rows_ratio_difference_and_interval():
    out = _run("docs/tools/row_gaps.py", BN_CSV, "BINARY", "HAMMING (HC)").splitlines()
    _, xs, cols = read_table(ROOT / BN_CSV)
    a, b = cols["BINARY"][0], cols["HAMMING (HC)"][0]
    half = math.hypot(cols["BINARY_CI95"][0], cols["HAMMING (HC)_CI95"][0])
    assert out[0] == "BINARY - HAMMING (HC)"
    beyond = "*" if abs(a - b) > half else " "
    assert (
        out[1]
        == f"  SNR = {xs[0]:g}: {100 * (a / b - 1):+.1f}%, {a - b:+.3f} ± {half:.3f} {beyond}"
    )
    assert len(out) == 1 + len(xs)


def test_paired_seeds_prints_one_line_per_x_and_reference():
    csv = "docs/data/bsc_grid_world_default_alternating_3seeds_seeds.csv"
    col = "BINARY (CTDE, FAST SCOUT, ALTERNATING)"
    out = _run("docs/tools/paired_seeds.py", csv, col, "HAMMING (HC)").splitlines()
    assert out[0] == f"{col} - HAMMING (HC)"
    assert len(out) == 1 + 7 and all("(3 seeds)" in line for line in out[1:])


def test_a_column_the_csv_lacks_is_a_usage_error():
    proc = subprocess.run(
        [sys.executable, "docs/tools/row_gaps.py", BN_CSV, "NOPE", "BINARY"],
        capture_output=True, text=True, cwd=ROOT, timeout=120,
    )  # fmt: skip
    assert proc.returncode == 2 and "column 'NOPE' is not in" in proc.stderr


def test_add_seed_puts_a_one_seed_csvs_values_into_a_seed_table(tmp_path):
    csv = "docs/data/ch_coding_bn01_per_snr_5x_default.csv"
    table = tmp_path / "bn01_seeds.csv"
    col = "A2C (PER SNR, 5X EPISODES)"
    _run("docs/tools/add_seed.py", csv, "HAMMING", col, "--seed", "0", "--into", str(table),
         "--x", "0", "--x", "5")  # fmt: skip
    _, xs, cols = read_table(ROOT / csv)
    x_name, rows = read_seed_table(table)
    assert x_name == "SNR" and len(rows) == 4  # two columns at two x
    got = {(r.column, r.x): (r.value, r.ci95, r.seed) for r in rows}
    i = xs.index(5.0)
    assert got[(col, 5.0)] == (cols[col][i], cols[f"{col}_CI95"][i], 0)
    # a second seed pairs with it
    write_seed_table(table, "SNR", [SeedRow(5.0, col, 1, 0.03, 0.001, 0),
                                    SeedRow(5.0, "HAMMING", 1, 0.04, 0.001, 0)])  # fmt: skip
    out = _run("docs/tools/paired_seeds.py", str(table), col, "HAMMING").splitlines()
    assert out[-1].startswith("  SNR = 5: ") and "(2 seeds)" in out[-1]


def test_add_seed_rejects_a_negative_seed_and_a_missing_column(tmp_path):
    csv, into = "docs/data/ch_coding_bn01_per_snr_5x_default.csv", str(tmp_path / "t.csv")
    for extra in (["HAMMING", "--seed", "-1"], ["NOPE", "--seed", "0"]):
        proc = subprocess.run(
            [sys.executable, "docs/tools/add_seed.py", csv, *extra, "--into", into],
            capture_output=True, text=True, cwd=ROOT, timeout=120,
        )  # fmt: skip
        assert proc.returncode == 2, proc.stderr
        assert "--seed must be >= 0" in proc.stderr or "column 'NOPE' is not in" in proc.stderr
    assert not (tmp_path / "t.csv").exists()


def test_seed_means_writes_the_mean_and_t_interval_of_each_point(tmp_path):
    """Three seeds 2.0 / 2.2 / 2.4 at one point: mean 2.2, half-width t95(3) * 0.2 / sqrt(3)
    = 4.303 * 0.1155 = 0.4968; the exact LB (one seed, as a run computes it) gets no _CI95; a
    point with two seeds of three is a usage error, and so is an exact column that differs."""
    table = tmp_path / "t_seeds.csv"
    rows = [SeedRow(0.0, "BINARY", s, v, 0.02, 0) for s, v in enumerate((2.0, 2.2, 2.4))]
    rows += [SeedRow(0.0, "LB", 0, 2.375, math.nan, 0)]
    write_seed_table(table, "SNR", rows)
    out = tmp_path / "t.csv"
    _run("docs/tools/seed_means.py", str(table), str(out), "--seeds", "3")
    x_name, xs, cols = read_table(out)
    assert (x_name, xs) == ("SNR", [0.0])
    assert math.isclose(cols["BINARY"][0], 2.2) and cols["LB"] == [2.375]
    assert math.isclose(cols["BINARY_CI95"][0], 4.302653 * 0.2 / math.sqrt(3), rel_tol=1e-4)
    assert "LB_CI95" not in cols
    for name, bad, msg in (("short", rows[:2] + rows[3:], "'BINARY' has 2 seeds at SNR = 0"),
                           ("lb", [*rows, SeedRow(0.0, "LB", 1, 2.4, math.nan, 0)],
                            "the exact column 'LB' differs across seeds")):  # fmt: skip
        path = write_seed_table(tmp_path / f"{name}_seeds.csv", "SNR", bad)
        cmd = [sys.executable, "docs/tools/seed_means.py", str(path), str(out), "--seeds", "3"]
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
        assert proc.returncode == 2 and msg in proc.stderr


def test_join_columns_adds_a_column_where_the_shared_ones_agree(tmp_path):
    """BINARY (with its _CI95) joins a CSV whose HAMMING equals the other's; a HAMMING that
    differs in one digit, a different grid, or a column the other CSV lacks is a usage error."""
    snr = [0.0, 3.0]
    base, other, out = (tmp_path / f"{n}.csv" for n in ("base", "other", "out"))
    write_table(base, "SNR", snr, {"ALT": [3.3, 2.6], "HAMMING": [3.58, 2.67]})
    write_table(other, "SNR", snr, {"BINARY": [4.5, 3.0], "BINARY_CI95": [0.05, 0.03],
                                    "HAMMING": [3.58, 2.67]})  # fmt: skip
    _run("docs/tools/join_columns.py", str(base), str(other), "BINARY", "--out", str(out))
    x_name, xs, cols = read_table(out)
    assert (x_name, xs) == ("SNR", snr)
    assert cols == {"ALT": [3.3, 2.6], "HAMMING": [3.58, 2.67], "BINARY": [4.5, 3.0],
                    "BINARY_CI95": [0.05, 0.03]}  # fmt: skip
    bad = (("HAMMING", [3.581, 2.67], snr, "BINARY", "column 'HAMMING' differs"),
           ("HAMMING", [3.58, 2.67], [0.0, 6.0], "BINARY", "different x grids"),
           ("HAMMING", [3.58, 2.67], snr, "REAL", "column 'REAL' is not in"))  # fmt: skip
    for name, values, xs2, col, msg in bad:
        write_table(other, "SNR", xs2, {"BINARY": [4.5, 3.0], name: values})
        cmd = [sys.executable, "docs/tools/join_columns.py", str(base), str(other), col,
               "--out", str(out)]  # fmt: skip
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
        assert proc.returncode == 2 and msg in proc.stderr, proc.stderr
