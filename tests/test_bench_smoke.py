"""The benchmarks' own code paths still run (a rename in the library broke bench/paper_cost.py
once without any test noticing): each script's cheapest path, a few episodes, no timing
checked."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _bench(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=300,
        env={"PYTHONPATH": f"{ROOT / 'src'}:{ROOT}", "OMP_NUM_THREADS": "1", "PATH": ""},
    )  # fmt: skip


def test_paper_cost_bounds_a_channel_coding_figure():
    out = _bench("bench/paper_cost.py", "--figures", "ch_coding_convergence", "--episodes", "20")
    assert out.returncode == 0, out.stderr
    (row,) = [ln for ln in out.stdout.splitlines() if ln.startswith("ch_coding_convergence")]
    models, one, two = row.split()[1:]
    assert int(models) == 4 and float(one) > 0 and float(two) > 0
    assert "coding a2c:" in out.stdout


def test_the_paper_step_benchmark_trains_the_same_team_twice_bit_for_bit():
    out = _bench("bench/bench_paper_step.py", "--steps", "300", "--repeats", "2",
                 "--teams", "BPSK BSC")  # fmt: skip
    assert out.returncode == 0, out.stderr
    (row,) = out.stdout.splitlines()
    assert row.startswith("BPSK BSC: ") and "ms per env step" in row
    # one digest: both runs trained the same weights (two would be joined by "/")
    assert "/" not in row.split("digest ")[1]


def test_the_joint_cost_benchmark_times_each_column_against_the_first():
    out = _bench("bench/joint_cost.py", "--figure", "bsc_grid_world", "--csv",
                 "bsc_grid_world.csv", "--scale", "0.0002", "--repeats", "1",
                 "--scout-updates", "1")  # fmt: skip
    assert out.returncode == 0, out.stderr
    rows = [ln.split(" | ") for ln in out.stdout.splitlines() if ln.startswith("| ")][1:]
    names = [r[0].lstrip("| ") for r in rows]
    alt = "BINARY (CTDE, FAST SCOUT, ALTERNATING)"
    assert names == ["BINARY", alt, f"{alt} without its phases",
                     f"{alt}, 1 scout step per guide step"]  # fmt: skip
    assert rows[0][2].rstrip(" |") == "1.00"
    assert all(float(r[1]) > 0 for r in rows)


def test_the_joint_cost_benchmark_names_a_bad_scale_and_column():
    out = _bench("bench/joint_cost.py", "--scale", "0")
    assert out.returncode == 2 and "--scale must be in (0, 1], got 0.0" in out.stderr
    out = _bench("bench/joint_cost.py", "--column", "HAMMING (HC)")
    assert out.returncode == 2
    assert "--column: no joint column 'HAMMING (HC)' in awgn_grid_world.csv" in out.stderr
