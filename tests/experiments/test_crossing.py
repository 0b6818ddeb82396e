"""The opt-in crossing figure (ch_coding_crossing, issue 22): BLERs on a fixed number of blocks
around 1e-2, the SNR at which each column crosses it, and the model-free target's claim."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from effcomm.experiments import reproduce as rep
from effcomm.experiments.columns import make_tasks
from effcomm.experiments.crossings import (
    CROSSINGS_FILE,
    CROSSINGS_HEADER,
    REFERENCE_COLUMN,
    crossing_draws,
    crossing_rows,
    read_crossings,
)
from effcomm.experiments.registry import (
    CROSSING_BLER,
    CROSSING_EPISODES_FACTOR,
    CROSSING_TRAIN_SNR_DB,
    REGISTRY,
)
from effcomm.experiments.report import BEST_CODE_GAP_DB, evaluate_claims
from effcomm.experiments.store import task_config
from effcomm.fidelity import FIDELITIES

FIG = "ch_coding_crossing"
LONG = f"A2C ({CROSSING_TRAIN_SNR_DB:g} DB, {CROSSING_EPISODES_FACTOR}X EPISODES)"


def _curve(xs, slope=0.5, at=4.7, target=CROSSING_BLER):
    """An exactly log-linear BLER curve through ``target`` at ``at`` dB."""
    return [target * 10 ** (-slope * (x - at)) for x in xs]


def test_a_log_linear_curve_crosses_where_it_was_drawn_through():
    xs = [4.4, 4.5, 4.6, 4.7, 4.8, 4.9, 5.0]
    snr, boot = crossing_draws(xs, _curve(xs, at=4.63), [0.0] * 7, 1e-2, np.random.default_rng(0))
    assert snr == pytest.approx(4.63, abs=1e-9)
    assert np.allclose(boot, 4.63)  # exact points: no spread
    # not computed points (NaN) are skipped; a curve that never reaches the target is NaN
    ys = _curve(xs, at=4.63)
    ys[3] = math.nan
    assert crossing_draws(xs, ys, None, 1e-2, np.random.default_rng(0))[0] == pytest.approx(4.63)
    high = [0.5] * 7
    assert math.isnan(crossing_draws(xs, high, None, 1e-2, np.random.default_rng(0))[0])
    with pytest.raises(ValueError, match="target"):
        crossing_draws(xs, ys, None, 1.0, np.random.default_rng(0))


def test_the_crossing_interval_covers_the_true_crossing_95_percent_of_the_time():
    """Binomial BLERs on 10^5 blocks around an exactly log-linear curve: the bootstrap
    interval of :func:`crossing_rows` (1,000 draws) covers the true 4.655 dB in 95% of 400
    replications. With
    400, the coverage's standard error is sqrt(0.95 * 0.05 / 400) = 0.011; we accept 3 of them
    (0.917..0.983). The curve's log-linearity makes the interpolation exact, so the interval's
    coverage is the bootstrap's alone."""
    xs = [4.4, 4.5, 4.6, 4.7, 4.8, 4.9, 5.0]
    true_p = _curve(xs, at=4.655)
    rng, n, covered = np.random.default_rng(7), 100_000, 0
    reps = 400
    for i in range(reps):
        p = rng.binomial(n, true_p) / n
        ci = 1.96 * np.sqrt(p * (1 - p) / n)
        table = {"X": list(p), "X_CI95": list(ci)}
        (row,) = crossing_rows("f.csv", xs, table, 1e-2, seed=i, draws=1000)
        covered += row.SNR_CI95_LO <= 4.655 <= row.SNR_CI95_HI
    se = math.sqrt(0.95 * 0.05 / reps)
    assert abs(covered / reps - 0.95) <= 3 * se


def test_gaps_are_to_the_best_found_code_with_their_interval():
    xs = [4.4, 4.5, 4.6, 4.7, 4.8, 4.9, 5.0]
    half = [1e-4] * 7
    table = {"A": _curve(xs, at=4.73), "A_CI95": half,
             REFERENCE_COLUMN: _curve(xs, at=4.70), f"{REFERENCE_COLUMN}_CI95": half}  # fmt: skip
    ref, a = crossing_rows("f.csv", xs, table, 1e-2)
    assert ref.COLUMN == REFERENCE_COLUMN and math.isnan(ref.GAP_TO_BEST_DB)
    assert pytest.approx(0.03, abs=1e-9) == a.GAP_TO_BEST_DB
    assert a.GAP_CI95_LO < 0.03 < a.GAP_CI95_HI
    # the gap's interval is wider than either curve's own: both are drawn
    assert a.GAP_CI95_HI - a.GAP_CI95_LO > a.SNR_CI95_HI - a.SNR_CI95_LO
    assert crossing_rows("f.csv", xs, table, 1e-2) == [ref, a]  # seeded: reproducible


def test_the_crossing_figure_is_opt_in_and_keeps_the_other_keys():
    fig = REGISTRY[FIG]
    assert fig.opt_in
    (csv,) = fig.csvs
    assert csv.crossing_bler == CROSSING_BLER and csv.channel == "awgn"
    assert csv.points[0] < CROSSING_TRAIN_SNR_DB < csv.points[-1]
    cols = {c.name: c for c in csv.columns}
    assert {REFERENCE_COLUMN, "HAMMING (SOFT)", "A2C", "AE (KNOWN CHANNEL)", LONG} <= set(cols)
    assert cols[LONG].seed_name == "A2C" and cols[LONG].extra
    quick = FIDELITIES["quick"]
    (task,) = make_tasks(csv, cols[LONG], 0, quick, "cpu")
    assert task_config(task)["csv"]["crossing_bler"] == CROSSING_BLER
    # no other CSV's cache key gains the field
    for other in REGISTRY.values():
        for c in other.csvs:
            if c is not csv and c.columns:
                (t, *_) = make_tasks(c, c.columns[0], 0, quick, "cpu")
                assert "crossing_bler" not in task_config(t)["csv"]


def test_a_tiny_crossing_run_measures_fixed_blocks_and_writes_the_crossings(
    tmp_path, set_budget, monkeypatch
):
    """Plumbing at a tiny budget: every point on exactly the fidelity's blocks, the long A2C
    trained at the crossing's SNR on CROSSING_EPISODES_FACTOR x the episodes, the crossings
    file and the report's claim (PASS or FAIL, not NOT RUN) written from it."""
    set_budget("quick", coding={"episodes": 40_000, "batch_size": 2_000, "eval_every": 20_000,
                                "eval_blocks": 2_000})  # fmt: skip
    blocks = 30_000
    quick = dataclasses.replace(FIDELITIES["quick"], bler_max_blocks=blocks)
    monkeypatch.setitem(FIDELITIES, "quick", quick)
    cols = [REFERENCE_COLUMN, "HAMMING (SOFT)", LONG]
    result = rep.reproduce(FIG, tmp_path, columns=cols, progress=False)
    for task_file in (tmp_path / "runs").rglob("task_result.json"):
        infos = json.loads(task_file.read_text())["result"]["infos"]
        assert all(i["blocks"] == blocks for i in infos)
    run = tmp_path / "runs" / "ch_coding_crossing" / "a2c_4_7_db_5x_episodes" / "quick-s0"
    config = json.loads((run / "config.json").read_text())
    assert config["train_snr_db"] == [CROSSING_TRAIN_SNR_DB]
    summary = json.loads((run / "result.json").read_text())
    assert summary["episodes"] == CROSSING_EPISODES_FACTOR * 40_000
    rows = read_crossings(tmp_path / "Data" / CROSSINGS_FILE)
    assert [r.COLUMN for r in rows] == [r.COLUMN for r in result.crossings] == cols
    for mine, theirs in zip(rows, result.crossings, strict=True):  # written to 4 decimals
        assert pytest.approx(theirs.SNR_DB, abs=1e-4, nan_ok=True) == mine.SNR_DB
    assert math.isfinite(rows[0].SNR_DB)  # the reference crosses 1e-2 on this grid
    (claim,) = [c for c in evaluate_claims(tmp_path) if f"{BEST_CODE_GAP_DB:g} dB of" in c.claim]
    assert claim.status in ("PASS", "FAIL") and LONG in claim.ours


@pytest.mark.parametrize(("hi", "status"), [(0.04, "PASS"), (0.06, "FAIL")])
def test_the_claim_passes_on_the_upper_end_of_the_gap_interval(tmp_path, hi, status):
    data = tmp_path / "Data"
    data.mkdir()
    lines = [",".join(CROSSINGS_HEADER),
             f"ch_coding_crossing.csv,{REFERENCE_COLUMN},0.01,4.70,4.69,4.71,nan,nan,nan",
             "ch_coding_crossing.csv,A2C,0.01,4.80,4.79,4.81,0.1,0.09,0.11",
             f'ch_coding_crossing.csv,"{LONG}",0.01,4.73,4.72,4.74,0.03,0.01,{hi}']  # fmt: skip
    (data / CROSSINGS_FILE).write_text("\n".join(lines) + "\n")
    (claim,) = [c for c in evaluate_claims(tmp_path) if f"{BEST_CODE_GAP_DB:g} dB of" in c.claim]
    assert claim.status == status and "A2C 4.800 dB" in claim.ours


def test_an_unreadable_crossings_file_is_not_run_with_a_note(tmp_path):
    (tmp_path / "Data").mkdir()
    (tmp_path / "Data" / CROSSINGS_FILE).write_text("FILE,COLUMN\nx,y\n")
    notes: list[str] = []
    (claim,) = [c for c in evaluate_claims(tmp_path, notes.append)
                if f"{BEST_CODE_GAP_DB:g} dB of" in c.claim]  # fmt: skip
    assert claim.status == "NOT RUN" and any(CROSSINGS_FILE in n for n in notes)


def test_the_figure_zooms_on_the_curves_and_gives_each_crossing_in_its_legend(
    tmp_path, monkeypatch
):
    import matplotlib.pyplot as plt

    from effcomm.experiments.plots import plot_figure

    (csv,) = REGISTRY[FIG].csvs
    xs = list(csv.points)
    table = {REFERENCE_COLUMN: _curve(xs, at=4.63), "A2C": _curve(xs, at=4.71)}
    drawn = []
    monkeypatch.setattr(plt, "close", lambda f: drawn.append(f))
    plot_figure(REGISTRY[FIG], {csv.file: ("SNR", xs, table)}, tmp_path / "x.png")
    ax = drawn[0].axes[0]
    labels = [ln.get_label() for ln in ax.get_lines()]
    assert any(lb.endswith("(4.630 dB)") for lb in labels)
    assert any(lb.endswith("(4.710 dB)") for lb in labels)
    lo, hi = ax.get_ylim()  # a few percent around the curves, not a decade below them
    assert lo > min(min(v) for v in table.values()) / 1.1 and hi < 1.1 * max(table["A2C"])
    plt.close("all")


def test_the_cli_prints_each_crossing_and_the_crossings_file(tmp_path, capsys, monkeypatch):
    from effcomm.cli import main
    from effcomm.experiments.crossings import CrossingRow

    rows = [
        CrossingRow("c.csv", REFERENCE_COLUMN, 0.01, 4.7067, 4.7035, 4.7098, *[math.nan] * 3),
        CrossingRow("c.csv", LONG, 0.01, 4.7403, 4.7372, 4.7435, 0.0336, 0.0291, 0.0382),
    ]
    path = tmp_path / "Data" / CROSSINGS_FILE

    def fake(*args, **kwargs):
        return rep.ReproduceResult(crossings=rows, crossings_path=path)

    monkeypatch.setattr(rep, "reproduce", fake)
    assert main(["reproduce", FIG, "--out", str(tmp_path), "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert f"{REFERENCE_COLUMN}" in out and "4.707 [4.704, 4.710] | -" in out
    assert "4.740 [4.737, 4.744] | +0.034 [+0.029, +0.038]" in out
    assert f"CSV: {path}" in out


def test_draws_that_leave_the_range_widen_the_interval_instead_of_voiding_it():
    """A curve that crosses just inside the grid on few blocks: some draws' fits never reach
    the target on the range. They count as beyond its end (+inf), so the lower end of the
    interval stays finite and the upper end is infinite, instead of the whole row going NaN."""
    xs = [4.4, 4.5, 4.6, 4.7, 4.8, 4.9, 5.0]
    p = _curve(xs, at=4.98)
    half = [0.3 * v for v in p]  # very noisy points
    (row,) = crossing_rows("f.csv", xs, {"X": p, "X_CI95": half}, 1e-2)
    assert pytest.approx(4.98, abs=1e-6) == row.SNR_DB
    assert math.isfinite(row.SNR_CI95_LO) and math.inf == row.SNR_CI95_HI
