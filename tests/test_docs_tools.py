"""The docs' own tools (docs/tools/) print what results.md quotes, from the committed CSVs."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

from effcomm.experiments.csvio import read_table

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
