"""The framework examples run end to end as subprocesses with a tiny budget (smoke tests)."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TINY = ["--episodes", "16", "--eval-episodes", "16", "--mc", "500"]


@pytest.mark.slow
@pytest.mark.parametrize(
    "script, rows",
    [("speaker_listener_noise", 18), ("mac_interference", 6)],
)
def test_example_runs(script, rows, tmp_path):
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MPLBACKEND": "Agg"}
    proc = subprocess.run(
        [sys.executable, str(ROOT / "examples" / f"{script}.py"), *TINY, "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / f"{script}.png").stat().st_size > 10_000
    with (tmp_path / f"{script}.csv").open() as f:
        assert len(list(csv.DictReader(f))) == rows


@pytest.mark.slow
def test_torchrl_example_runs(tmp_path):
    pytest.importorskip("torchrl", reason="pip install effcomm[torchrl]")
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    tiny = ["--pe", "0.1", "--episodes", "16", "--frames", "100", "--eval-episodes", "16",
            "--algos", "dqn,mappo", "--seeds", "2"]  # fmt: skip
    script = ROOT / "examples" / "torchrl_speaker_listener.py"
    proc = subprocess.run(
        [sys.executable, str(script), *tiny, "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    assert proc.returncode == 0, proc.stderr
    with (tmp_path / "torchrl_speaker_listener.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [(r["algo"], r["seed"]) for r in rows] == [
        (a, s) for a in ("dqn", "mappo") for s in ("0", "1")
    ]
    assert proc.stdout.count("mean over 2 seeds") == 2
    summary = subprocess.run(
        [
            sys.executable,
            str(script),
            "--summarize",
            str(tmp_path / "torchrl_speaker_listener.csv"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
    )
    assert summary.returncode == 0, summary.stderr
    lines = summary.stdout.strip().splitlines()
    assert len(lines) == 2 and all("over 2 seeds" in line for line in lines), lines
    assert all(float(r["best_code_ml"]) == pytest.approx(0.81, abs=0.001) for r in rows)
