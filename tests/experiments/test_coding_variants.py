"""The channel-coding figures' additions beyond the paper: the opt-in burst time-scale figure
(ch_coding_bler_bn_time_scales) and the BEST FOUND CODE (ML) reference of ch_coding_bler."""

from __future__ import annotations

import dataclasses
import itertools
import json

import matplotlib.pyplot as plt
import pytest

from effcomm.channels import BurstNoise
from effcomm.experiments import reproduce as rep
from effcomm.experiments.columns import make_tasks
from effcomm.experiments.csvio import read_table
from effcomm.experiments.plots import plot_figure
from effcomm.experiments.registry import CROSSING_EPISODES_FACTOR, GE_P_HH, REGISTRY
from effcomm.experiments.store import task_config
from effcomm.experiments.tasks import make_channel, x_value
from effcomm.fidelity import FIDELITIES

BEST = "BEST FOUND CODE (ML)"
SCALES = "ch_coding_bler_bn_time_scales"
#: the keys of a task's CSV setting before the time-scale option existed (its cache key).
PAPER_CSV_KEYS = {"file", "x", "problem", "channel", "points", "delta", "M", "p_b"}


def test_the_paper_s_bursty_figure_is_unchanged():
    fig = REGISTRY["ch_coding_bler_bn"]
    assert not fig.opt_in
    assert [c.file for c in fig.csvs] == ["ch_coding_bn01.csv", "ch_coding_bn02.csv"]
    quick = FIDELITIES["quick"]
    for csv in fig.csvs:
        assert (csv.time_scale, csv.p_hh) == ("use", None)
        assert BEST not in [c.name for c in csv.columns]
        for col in csv.columns:
            for task in make_tasks(csv, col, 0, quick, "cpu"):
                assert set(task_config(task)["csv"]) == PAPER_CSV_KEYS
        ch = make_channel(csv, 0)
        assert (ch.time_scale, ch.p_lh, ch.p_hh) == ("use", csv.p_b, csv.p_b)


def test_the_time_scale_figure_is_opt_in_and_says_its_time_scales():
    fig, paper = REGISTRY[SCALES], REGISTRY["ch_coding_bler_bn"]
    assert fig.opt_in
    files = [c.file for c in fig.csvs]
    assert files == ["ch_coding_bn01.csv", "ch_coding_bn02.csv",
                     "ch_coding_bn01_per_message.csv", "ch_coding_bn02_per_message.csv",
                     "ch_coding_bn01_gilbert_elliott.csv",
                     "ch_coding_bn02_gilbert_elliott.csv"]  # fmt: skip
    # The paper's CSVs are shared (their points too), only their panel titles differ.
    quick = FIDELITIES["quick"]
    for mine, theirs in zip(fig.csvs[:2], paper.csvs, strict=True):
        assert dataclasses.replace(mine, panel=theirs.panel) == theirs
        for col in mine.columns:
            assert [task_config(t) for t in make_tasks(mine, col, 0, quick, "cpu")] == [
                task_config(t) for t in make_tasks(theirs, col, 0, quick, "cpu")
            ]
    want = {"": ("use", None), "_per_message": ("message", None),
            "_gilbert_elliott": ("use", GE_P_HH)}  # fmt: skip
    for csv in fig.csvs:
        suffix = csv.file[len("ch_coding_bn01") : -len(".csv")]
        assert (csv.time_scale, csv.p_hh) == want[suffix]
        assert ("per message" in csv.panel) == (suffix == "_per_message")
        for i, x in enumerate(csv.points):
            ch = make_channel(csv, i)
            assert isinstance(ch, BurstNoise) and ch.time_scale == csv.time_scale
            assert ch.stationary_high == pytest.approx(csv.p_b)
            assert x_value(csv, i) == pytest.approx(x, abs=1e-4)  # the paper's expected SNR
            if csv.p_hh is not None:
                assert ch.p_hh == csv.p_hh and ch.p_lh < ch.p_hh
        if suffix:  # its own cache key: the setting names the burst model
            (task,) = make_tasks(csv, csv.columns[0], 0, quick, "cpu")[:1]
            extra = {k: v for k, v in task_config(task)["csv"].items() if k not in PAPER_CSV_KEYS}
            per_message = suffix == "_per_message"
            assert extra == ({"time_scale": "message"} if per_message else {"p_hh": GE_P_HH})


def test_reproduce_all_leaves_the_opt_in_figure_out(tmp_path, monkeypatch):
    seen = []

    def fake(plan, *args):  # the sweep's plan; returns the ReproduceResult it was given
        seen.extend(fig.name for fig, _ in plan)
        return args[-1]

    monkeypatch.setattr(rep, "_reproduce", fake)
    monkeypatch.setattr(rep, "_draw", lambda *a, **k: rep.ReproduceResult())
    rep.reproduce_all(tmp_path, progress=False)
    assert "ch_coding_bler_bn" in seen and SCALES not in seen


def test_the_time_scale_figure_draws_a_panel_per_csv(tmp_path, monkeypatch):
    fig = REGISTRY[SCALES]
    tables = {c.file: ("SNR", list(c.points), {"HAMMING": [0.3 / (i + 1) for i in range(6)]})
              for c in fig.csvs}  # fmt: skip
    drawn = []
    monkeypatch.setattr(plt, "close", lambda f: drawn.append(f))
    plot_figure(fig, tables, tmp_path / "f.png")
    titles = [ax.get_title() for ax in drawn[0].axes if ax.get_visible()]
    assert len(titles) == 6 and sum("per message" in t for t in titles) == 2
    assert sum("Gilbert-Elliott" in t for t in titles) == 2
    plt.close("all")


def test_best_found_code_is_a_reference_line_of_ch_coding_bler(tmp_path, monkeypatch):
    """Computed like HAMMING (SOFT), on the same blocks; at quick its BLER is soft-ML Hamming's
    within their intervals (the 2.8% difference needs far more blocks) and falls with SNR."""
    (csv,) = REGISTRY["ch_coding_bler"].csvs
    assert BEST in [c.name for c in csv.columns]
    drawn = []
    monkeypatch.setattr(plt, "close", lambda f: drawn.append(f))
    rep.reproduce("ch_coding_bler", tmp_path, columns=[BEST, "HAMMING (SOFT)"], progress=False)
    _, _, t = read_table(tmp_path / "Data" / "ch_coding_awgn.csv")
    best, ci = t[BEST], t[BEST + "_CI95"]
    soft, soft_ci = t["HAMMING (SOFT)"], t["HAMMING (SOFT)_CI95"]
    assert all(a > b for a, b in itertools.pairwise(best))
    assert all(abs(b - s) <= c + sc for b, s, c, sc in zip(best, soft, ci, soft_ci, strict=True))
    labels = [ln.get_label() for ln in drawn[0].axes[0].get_lines()]
    assert "Best 16-point code found (ML decoding)" in labels
    plt.close("all")


def test_the_a2c_to_ae_claim_reads_the_default_figures_only(tmp_path):
    """An OUT that also holds the opt-in time-scale CSVs gives the claim the verdict it gives
    without them: a 5 dB gap per message does not turn a 0.5 dB AWGN gap into a FAIL."""
    from effcomm.experiments.report import evaluate_claims

    (tmp_path / "Data").mkdir()
    (tmp_path / "Data" / "ch_coding_gains.csv").write_text(
        "FILE,COLUMN,GAIN_OVER_HAMMING_DB,GAP_TO_SP59_DB,GAP_TO_AE_DB\n"
        "ch_coding_awgn.csv,A2C,0.5,1.0,0.5\n"
        "ch_coding_bn01_per_message.csv,A2C,-1.0,4.0,5.0\n"
    )
    (claim,) = [c for c in evaluate_claims(tmp_path) if c.claim.startswith("A2C is within")]
    assert claim.status == "PASS" and "per_message" not in claim.ours


LONG_PER_SNR = f"A2C (PER SNR, {CROSSING_EPISODES_FACTOR}X EPISODES)"
PER_SNR = ("REINFORCE (PER SNR)", "A2C (PER SNR)", "AE (KNOWN CHANNEL) (PER SNR)", LONG_PER_SNR)


def test_the_per_snr_columns_are_opt_in_with_a_task_per_row_of_the_snr_grids():
    fig_csvs = [c for name in ("ch_coding_bler", "ch_coding_bler_bn") for c in REGISTRY[name].csvs]
    quick = FIDELITIES["quick"]
    for csv in fig_csvs:
        cols = {c.name: c for c in csv.columns}
        for name in PER_SNR:
            col = cols[name]
            assert col.opt_in and col.split_rows and col.extra
            tasks = make_tasks(csv, col, 0, quick, "cpu")
            assert [t.rows for t in tasks] == [(i,) for i in range(len(csv.points))]
    # the convergence CSV trains at 5 dB only: no per-SNR column
    (conv,) = REGISTRY["ch_coding_convergence"].csvs
    assert not set(PER_SNR) & {c.name for c in conv.columns}


def test_a_per_snr_column_trains_each_row_at_its_own_snr(tmp_path, set_budget):
    """Each named row gets its own model, trained at that row's SNR only (its config says so),
    and the other rows stay empty. Plumbing, not learning quality: the 5 dB model at 5 dB is
    below the 0 dB model at 0 dB beyond both intervals."""
    set_budget("quick", coding={"episodes": 100_000, "batch_size": 2_000, "eval_every": 50_000,
                                "eval_blocks": 2_000})  # fmt: skip
    name = "AE (KNOWN CHANNEL) (PER SNR)"
    rep.reproduce("ch_coding_bler", tmp_path, columns=[name], rows=[0.0, 5.0], progress=False)
    _, xs, t = read_table(tmp_path / "Data" / "ch_coding_awgn.csv")
    assert xs == [0, 1, 2, 3, 4, 5]
    per, per_ci = t[name], t[name + "_CI95"]
    assert all(v == v for v in (per[0], per[5])) and all(v != v for v in per[1:5])
    assert per[5] + per_ci[5] < per[0] - per_ci[0]
    base = tmp_path / "runs" / "ch_coding_awgn" / "ae_known_channel_per_snr" / "quick-s0"
    for row, snr in ((0, 0.0), (5, 5.0)):
        config = json.loads((base / f"row{row}" / "config.json").read_text())
        assert config["train_snr_db"] == [snr] and config["method"] == "ae"


def test_the_long_per_snr_a2c_trains_each_row_at_its_snr_on_the_episodes_factor(
    tmp_path, set_budget
):
    """The opt-in A2C (PER SNR, 5X EPISODES): its row's SNR only, CROSSING_EPISODES_FACTOR x
    the fidelity's episodes, seeded as A2C (the same initialisation as A2C (PER SNR))."""
    set_budget("quick", coding={"episodes": 8_000, "batch_size": 2_000, "eval_every": 4_000,
                                "eval_blocks": 2_000})  # fmt: skip
    (csv,) = [c for c in REGISTRY["ch_coding_bler_bn"].csvs if c.file == "ch_coding_bn01.csv"]
    cols = {c.name: c for c in csv.columns}
    assert cols[LONG_PER_SNR].seed_name == cols["A2C (PER SNR)"].seed_name == "A2C"
    rep.reproduce("ch_coding_bler_bn", tmp_path, csvs=["ch_coding_bn01.csv"],
                  columns=[LONG_PER_SNR], rows=[5.0], progress=False)  # fmt: skip
    _, _, t = read_table(tmp_path / "Data" / "ch_coding_bn01.csv")
    assert t[LONG_PER_SNR][5] == t[LONG_PER_SNR][5] and all(v != v for v in t[LONG_PER_SNR][:5])
    run = tmp_path / "runs" / "ch_coding_bn01" / "a2c_per_snr_5x_episodes" / "quick-s0" / "row5"
    config = json.loads((run / "config.json").read_text())
    assert config["train_snr_db"] == [5.0] and config["method"] == "a2c"
    summary = json.loads((run / "result.json").read_text())
    assert summary["episodes"] == CROSSING_EPISODES_FACTOR * 8_000
