"""The ``effcomm`` command line.

Most tests call :func:`effcomm.cli.main` in-process (a subprocess pays 8-17 s of ``import torch``
on a loaded machine); the two ``*_as_a_subprocess`` tests run the entry point like a user would:
the exit status, stdout and stderr of a real process.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from effcomm.cli import main
from effcomm.experiments.csvio import read_table, write_table
from effcomm.experiments.registry import REGISTRY
from effcomm.io import atomic_write

REAL_MAX = "REAL (MAX TARGET, HAMMING SCOUT)"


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
    (line,) = {ln for ln in r.stdout.splitlines() if ln.strip().startswith(REAL_MAX)}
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
        (["codebook", "/nonexistent/run", "--rtol", "1"], "--rtol must be in [0, 1), got 1.0"),
        (["codebook", "/nonexistent/run", "--snr", "nan"], "--snr must be a number of dB"),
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


# --- issue 24: every bad input a clear error (exit 2, one line, nothing written) -------------


@pytest.fixture
def sep_run(tmp_path) -> Path:
    """A finished guided-robot run folder (a separation scheme: no training)."""
    import torch

    from effcomm.baselines import optimal_separation
    from effcomm.channels.spec import ChannelSpec
    from effcomm.codes import hc_mapping
    from effcomm.train.guided_robot import save_separation

    table = torch.as_tensor(optimal_separation(8, 0.0, hc_mapping()).policy)
    return save_separation(tmp_path / "run", table, "HC", ChannelSpec("bsc", p_e=0.1), 0.0, {})


def one_error_line(code: int, err: str, expected: str) -> None:
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("effcomm") and expected in lines[0], err
    assert "Traceback" not in err


BROKEN_RUNS = {
    "garbage": (lambda d: (d / "checkpoint.pt").write_bytes(b"\x00garbage\xff" * 10), "corrupt"),
    "empty": (lambda d: (d / "checkpoint.pt").write_bytes(b""), "checkpoint.pt is corrupt"),
    "pickle": (
        lambda d: (d / "checkpoint.pt").write_bytes(__import__("pickle").dumps({"a": 1})),
        "checkpoint.pt is corrupt",
    ),
    "no config": (lambda d: (d / "config.json").unlink(), "config.json is missing"),
}


@pytest.mark.parametrize("command", ["eval", "play"])
@pytest.mark.parametrize("broken", list(BROKEN_RUNS))
def test_eval_play_on_a_broken_run_folder_exit_2(command, broken, sep_run, capsys):
    damage, expected = BROKEN_RUNS[broken]
    damage(sep_run)
    code, out, err = cli(capsys, command, str(sep_run), "--episodes", "2")
    one_error_line(code, err, expected)
    assert "not a guided-robot run" not in err and out == ""


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["eval", "--seed", "-5"], "--seed must be an integer [0, 2147483647], got -5"),
        (["play", "--seed", "-1"], "--seed must be an integer [0, 2147483647], got -1"),
        (["eval", "--seed", "2147483648"], "--seed must be an integer [0, 2147483647]"),
        (["eval", "--episodes", "1000000000"], "--episodes must be an integer [1, 1000000]"),
        (["eval", "--episodes", "0"], "--episodes must be an integer [1, 1000000], got 0"),
        (["play", "--episodes", "100000000"], "--episodes must be an integer [1, 1000]"),
    ],
)
def test_eval_play_bad_seed_or_episodes_exit_2(args, expected, sep_run, capsys):
    code, out, err = cli(capsys, args[0], str(sep_run), *args[1:])
    one_error_line(code, err, expected)
    assert "not a guided-robot run" not in err and out == ""


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--seed", "-1"], "--seed must be an integer [0, 2147483647], got -1"),
        (["--seed", "99999999999999999999"], "--seed must be an integer [0, 2147483647]"),
        (
            ["--seed", "2147483647", "--seeds", "2"],
            "--seed must be an integer [0, 2147483646] (with 2 seeds), got 2147483647",
        ),
        (["--columns", ""], "--columns needs at least one column name; valid columns: BINARY"),
        (["--columns", ","], "--columns needs at least one column name"),
        (["--csv", ""], "is not a CSV of bsc_grid_world; valid: bsc_grid_world.csv"),
    ],
)
def test_reproduce_bad_seed_or_empty_list_exit_2(args, expected, tmp_path, capsys):
    out_dir = tmp_path / "o"
    code, out, err = cli(capsys, "reproduce", "bsc_grid_world", *args, "--out", str(out_dir))
    one_error_line(code, err, expected)
    assert out == "" and not out_dir.exists()


def test_reproduce_empty_out_exits_2(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = cli(capsys, "reproduce", "ch_coding_bler", "--columns", "SP59", "--out", "")
    one_error_line(code, err, "--out must name a folder, got ''")
    assert out == "" and os.listdir(tmp_path) == []


def test_reproduce_jobs_capped_at_the_task_count_with_one_note(tmp_path, capsys, monkeypatch):
    from effcomm.experiments import backends, sweep

    seen = []

    def fake_local(tasks, jobs, on_start, on_done):  # in this process: no pool to spawn
        seen.append((len(tasks), jobs))
        backends.run_local(tasks, 1, on_start, on_done)

    monkeypatch.setattr(sweep, "run_local", fake_local)
    monkeypatch.setattr(sweep, "_cores", lambda: 2)
    args = ["reproduce", "ch_coding_bler", "--columns", "SP59", "--no-progress", "--jobs", "50"]
    code, _, err = cli(capsys, *args, "--out", str(tmp_path))
    assert code == 0, err
    assert seen == [(6, 6)]  # 6 points, 6 workers, not 50
    notes = [ln for ln in err.splitlines() if ln.startswith("note: --jobs")]
    assert notes == ["note: --jobs 6 is more workers than the 2 CPU cores; they share them"]


TRAIN = ["train", "--env", "effcomm.envs.speaker_listener_v0:parallel_env", "--channel", "none"]


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--seed", "-1"], "--seed must be an integer [0, 2147483647], got -1"),
        (["--seed", "99999999999999999999"], "--seed must be an integer [0, 2147483647]"),
        (["--lr", "inf"], "--lr must be a finite number > 0, got inf"),
        (["--lr", "nan"], "--lr must be a finite number > 0, got nan"),
        (["--lr", "0"], "--lr must be a finite number > 0, got 0.0"),
        (["--out", ""], "--out must name a folder, got ''"),
        (["--out", "FILE"], "is not a writable directory"),
        (["--out", "FILE/sub"], "is not a writable directory"),
    ],
)
def test_train_bad_option_exits_2_before_training(args, expected, tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    args = [a.replace("FILE", str(blocker)) for a in args]
    if "--out" not in args:
        args += ["--out", str(tmp_path / "o")]
    code, out, err = cli(capsys, *TRAIN, "--episodes", "1", *args)
    one_error_line(code, err, expected)
    assert out == "" and sorted(os.listdir(tmp_path)) == ["file"]
    assert blocker.read_text() == "not a folder"


def _sweep(tmp_path: Path, tasks: dict) -> Path:
    (tmp_path / "sweep.json").write_text(json.dumps({"tasks": tasks, "commands": []}))
    return tmp_path


@pytest.mark.parametrize(
    ("tasks", "expected"),
    [
        ({"runs/a": {"label": "a"}}, "task 'runs/a' has no config_hash"),
        ({"runs/a": "x"}, "task 'runs/a' has no config_hash"),
        ({"../outside": {"label": "a", "config_hash": "0"}}, "points outside"),
        ({"runs/../../x": {"label": "a", "config_hash": "0"}}, "points outside"),
        ({"/etc": {"label": "a", "config_hash": "0"}}, "points outside"),
        ({"runs/a": {"label": "a", "config_hash": "0", "rows": "x"}}, "bad rows count 'x'"),
    ],
)
def test_status_on_a_bad_sweep_record_exits_2(tasks, expected, tmp_path, capsys):
    (tmp_path / "o").mkdir()
    out_dir = _sweep(tmp_path / "o", tasks)
    code, out, err = cli(capsys, "status", str(out_dir))
    one_error_line(code, err, expected)
    assert out == ""


def test_status_keeps_inside_the_sweep_folder(tmp_path, capsys):
    out_dir = tmp_path / "o"
    (out_dir / "runs").mkdir(parents=True)
    (tmp_path / "elsewhere").mkdir()
    (out_dir / "runs" / "link").symlink_to(tmp_path / "elsewhere")
    _sweep(out_dir, {"runs/link": {"label": "a", "config_hash": "0"}})
    code, _, err = cli(capsys, "status", str(out_dir))
    one_error_line(code, err, "points outside")


BSC = "PE,BINARY,HAMMING (HC),HAMMING (RC)\r\n0,2.4,2.4,2.4\r\n0.1,3,3.5,3.6\r\n0.2,4,5,6\r\n"


@pytest.mark.parametrize(
    ("content", "why"),
    [
        (BSC[:-9].encode(), "truncated: the last line is incomplete"),  # cut mid-row
        (BSC[: BSC.index("\r\n0.2")] + "\r\n0.2,4\r\n", "line 4 has 2 fields, the header 4"),
        (b"\x89PNG\r\n\x1a\n\x00\x00garbage", "not a text file"),
        (b"hello world\n", "no header and data rows"),
        (b"PE,BINARY\nx,y\n", "could not convert string to float"),
        (b"", "empty"),
    ],
)
def test_report_warns_on_a_garbage_or_truncated_csv_and_calls_it_not_run(
    content, why, tmp_path, capsys
):
    data = tmp_path / "Data"
    data.mkdir()
    path = data / "bsc_grid_world.csv"
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    code, _, err = cli(capsys, "report", str(tmp_path))
    assert code == 0, err
    (note,) = err.strip().splitlines()
    assert note.startswith(f"note: {path} is unreadable (") and why in note, note
    assert note.endswith("its claims are NOT RUN")
    (row,) = [r for r in (tmp_path / "REPORT.md").read_text().splitlines() if "the BSC" in r]
    assert "**NOT RUN**" in row
    # the same CSV written whole is judged, without a note
    path.write_text(BSC.replace("\r\n", "\n"))
    code, _, err = cli(capsys, "report", str(tmp_path))
    assert code == 0 and err == ""
    (row,) = [r for r in (tmp_path / "REPORT.md").read_text().splitlines() if "the BSC" in r]
    assert "**PASS**" in row


def test_a_sweep_note_is_printed_once(tmp_path, capsys):
    """A note the sweep prints as it happens (here: a corrupt point it recomputes) is not
    repeated in the command's summary, with or without the progress bar."""
    from effcomm.cli import main

    args = ["reproduce", "ch_coding_bler", "--columns", "HAMMING", "--rows", "0",
            "--out", str(tmp_path), "--no-progress"]  # fmt: skip
    assert main(args) == 0
    result = tmp_path / "runs" / "ch_coding_awgn" / "hamming" / "quick-s0" / "row0"
    (result / "task_result.json").write_text("garbage")
    capsys.readouterr()
    assert main(args) == 0
    out, err = capsys.readouterr()
    assert (out + err).count("is truncated or corrupt") == 1


def test_every_column_name_can_be_named_in_columns():
    """--columns splits at commas outside parentheses: names such as
    "REAL (MAX TARGET, HAMMING SCOUT)" come through whole, in any list."""
    from effcomm.cli import split_names

    for fig in REGISTRY.values():
        for spec in fig.csvs:
            names = [c.name for c in spec.columns]
            assert split_names(",".join(names)) == names
            assert split_names(" , ".join(reversed(names)) + ",") == names[::-1]
    assert split_names("LB,,OPT (HC)") == ["LB", "OPT (HC)"]


def test_a_column_with_a_comma_in_its_name_passes_the_column_check(tmp_path, capsys):
    # The columns are checked before --seeds: the one error left is the bad --seeds.
    argv = ["reproduce", "awgn_grid_world", "--out", str(tmp_path / "o"), "--seeds", "0",
            "--columns", f"LB,{REAL_MAX}"]  # fmt: skip
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "--seeds" in err and "unknown column" not in err
