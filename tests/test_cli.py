"""The ``effcomm`` command line.

Most tests call :func:`effcomm.cli.main` in-process (a subprocess pays 8-17 s of ``import torch``
on a loaded machine); the two ``*_as_a_subprocess`` tests run the entry point like a user would:
the exit status, stdout and stderr of a real process.
"""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import pytest

from effcomm.cli import main
from effcomm.experiments.csvio import read_table, write_table
from effcomm.experiments.registry import REGISTRY
from effcomm.io import atomic_write


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "effcomm.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=600,
    )


def cli(capsys, *args: str) -> tuple[int, str, str]:
    """``effcomm ARGS`` in-process: (exit status, stdout, stderr).

    argparse reports a usage error by raising ``SystemExit(2)``: that is the exit status the
    console script gives. Any other exception fails the test (it would be a traceback).
    """
    capsys.readouterr()  # drop what came before
    try:
        code = main(list(args))
    except SystemExit as e:
        code = e.code
    out = capsys.readouterr()
    return code, out.out, out.err


def header(path: Path) -> list[str]:
    with path.open() as f:
        return next(csv.reader(f))


def test_list_names_every_figure_and_availability_as_a_subprocess():
    r = run("list")
    assert r.returncode == 0, r.stderr
    for name in REGISTRY:
        assert name in r.stdout
    assert "OPT (HC)" in r.stdout and "available" in r.stdout
    assert "bsc_vis" in r.stdout and "figure only" in r.stdout
    # one line per panel of awgn_grid_world, both alike
    (line,) = {ln for ln in r.stdout.splitlines() if ln.strip().startswith("REAL (MAX TARGET)")}
    assert "(opt-in: only when named in --columns)" in line and "(a task per row" in line
    assert all("(a task per row" not in ln for ln in r.stdout.splitlines() if "BINARY" in ln)


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        # effcomm's own usage error, and one of argparse's
        (["reproduce", "bsc_grid_world", "--jobs", "0"], "effcomm: error: --jobs must be >= 1"),
        (["reproduce", "bsc_grid_world", "--seed", "x"], "--seed: invalid int value: 'x'"),
    ],
)
def test_bad_input_exits_2_with_one_line_as_a_subprocess(args, expected, tmp_path):
    r = run(*args, "--out", str(tmp_path / "o"))
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and expected in lines[0], r.stderr
    assert "Traceback" not in r.stderr and r.stdout == ""
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["reproduce", "fig_nope"], "valid figures: bsc_grid_world"),
        (["reproduce", "bsc_grid_world", "--columns", "NOPE"], "valid columns: BINARY"),
        (["reproduce", "bsc_grid_world", "--fidelity", "fast"], "valid: quick, default, paper"),
        (["reproduce", "bsc_grid_world", "--jobs", "0"], "--jobs must be >= 1"),
        (["reproduce", "bsc_grid_world", "--device", "tpu"], "--device must be cpu or cuda"),
        (["reproduce", "bsc_vis", "--columns", "BINARY"], "--columns cannot be used"),
        (["reproduce", "awgn_grid_world", "--csv", "x.csv"], "valid: awgn_grid_world.csv,"),
        (["reproduce", "all", "--csv", "awgn_grid_world.csv"], "--csv cannot be used"),
        (["reproduce", "bsc_grid_world", "--threads", "0"], "--threads must be >= 1"),
        (["reproduce", "bsc_grid_world", "--rows", "0.1,x"], "--rows must be comma-separated"),
        (["reproduce", "bsc_grid_world", "--rows", "0.12"], "--rows: 0.12 is not an x value"),
        (["reproduce", "bsc_vis", "--rows", "0.2"], "--rows cannot be used"),
        (["eval", "/nonexistent/run"], "not a finished run folder"),
        (["codebook", "/nonexistent/run"], "not a run folder"),
        (["reproduce", "bsc_grid_world", "--seed", "x"], "invalid int value"),
        (["frobnicate"], "invalid choice"),
    ],
)
def test_bad_input_exits_2_with_one_line(args, expected, tmp_path, capsys):
    extra = ["--out", str(tmp_path / "o")] if args[0] == "reproduce" else []
    code, out, err = cli(capsys, *args, *extra)
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("effcomm") and expected in lines[0]
    assert out == ""
    assert not (tmp_path / "o").exists()  # nothing created on bad input


def test_unwritable_out_exits_2(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    code, _, err = cli(capsys, "reproduce", "ch_coding_bler", "--out", str(blocker / "sub"))
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "not a writable directory" in err


def test_reproduce_channel_coding_writes_registry_csv_and_png(tmp_path, capsys):
    cols = "HAMMING,HAMMING (SOFT),SP59,NORMAL APPROX"  # no training here: see test_reproduce
    code, out, err = cli(
        capsys,
        "reproduce",
        "ch_coding_bler",
        "--columns",
        cols,
        "--out",
        str(tmp_path),
        "--no-progress",
    )
    assert code == 0, err
    path = tmp_path / "Data" / "ch_coding_awgn.csv"
    assert f"CSV: {path}" in out and "PNG:" in out
    # The paper's column first, ours after it, the 95% half-widths last; the bounds are exact.
    assert header(path) == [
        "SNR",
        "HAMMING",
        "HAMMING (SOFT)",
        "SP59",
        "NORMAL APPROX",
        "HAMMING_CI95",
        "HAMMING (SOFT)_CI95",
    ]
    png = tmp_path / "figures" / "ch_coding_bler.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    _, xs, cols = read_table(path)
    assert xs == [0, 1, 2, 3, 4, 5]
    assert all(a > b for a, b in zip(cols["HAMMING"], cols["HAMMING"][1:], strict=False))
    assert all(s < h for s, h in zip(cols["HAMMING (SOFT)"], cols["HAMMING"], strict=True))
    assert all(b < s for b, s in zip(cols["SP59"], cols["HAMMING (SOFT)"], strict=True))


@pytest.mark.slow
def test_same_seed_same_csv_whatever_the_jobs(tmp_path, capsys):
    a, b = tmp_path / "a", tmp_path / "b"
    args = ["reproduce", "ch_coding_bler_bn", "--columns", "HAMMING", "--no-progress"]
    assert cli(capsys, *args, "--out", str(a))[0] == 0
    assert cli(capsys, *args, "--out", str(b), "--jobs", "2")[0] == 0  # worker processes
    for f in ("ch_coding_bn01.csv", "ch_coding_bn02.csv"):
        assert (a / "Data" / f).read_text() == (b / "Data" / f).read_text()


def test_columns_run_merges_into_existing_csv(tmp_path, capsys):
    args = ["reproduce", "ch_coding_bler", "--out", str(tmp_path), "--no-progress"]
    assert cli(capsys, *args, "--columns", "HAMMING (SOFT)")[0] == 0
    assert cli(capsys, *args, "--columns", "HAMMING")[0] == 0
    assert header(tmp_path / "Data" / "ch_coding_awgn.csv")[:3] == [
        "SNR",
        "HAMMING",
        "HAMMING (SOFT)",
    ]


def test_atomic_write_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "x.csv"

    def broken(tmp: Path) -> None:
        tmp.write_text("half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write(target, broken)
    assert os.listdir(tmp_path) == []
    write_table(target, "SNR", [0.0, 1.0], {"A": [0.1, 0.2], "A_CI95": [0.01, 0.02], "B": [1, 2]})
    assert header(target) == ["SNR", "A", "B", "A_CI95"]
