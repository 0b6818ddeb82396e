"""Reproduction of trained columns, in-process with a tiny training budget."""

from __future__ import annotations

import math
import shutil

import pytest

from effcomm.experiments import reproduce as rep
from effcomm.experiments.codebook import codebook_report
from effcomm.experiments.csvio import read_table
from effcomm.experiments.reproduce import reproduce
from effcomm.runs import RunError, load_run

REAL_MAX = "REAL (MAX TARGET, HAMMING SCOUT)"


@pytest.fixture
def tiny_budget(set_budget):
    tiny = {"episodes": 100_000, "batch_size": 2_000, "eval_every": 50_000, "eval_blocks": 2_000}
    set_budget("quick", coding=tiny)


def test_learned_coding_columns_train_once_and_are_evaluated_at_every_snr(tmp_path, tiny_budget):
    res = reproduce(
        "ch_coding_bler",
        tmp_path,
        columns=["HAMMING", "AE (KNOWN CHANNEL)", "SP59"],
        progress=False,
    )
    _, xs, table = read_table(tmp_path / "Data" / "ch_coding_awgn.csv")
    assert xs == [0, 1, 2, 3, 4, 5]
    assert all(0 < v < 1 for v in table["AE (KNOWN CHANNEL)"])
    assert all(c > 0 for c in table["AE (KNOWN CHANNEL)_CI95"])
    # Plumbing, not learning quality (tests/train/test_channel_coding.py checks that): one model
    # evaluated at every SNR, so its BLER falls with SNR by more than both intervals.
    ae, ci = table["AE (KNOWN CHANNEL)"], table["AE (KNOWN CHANNEL)_CI95"]
    assert ae[-1] + ci[-1] < ae[0] - ci[0]
    # The gains file holds a row per learned column of the CSV.
    gains_table = (tmp_path / "Data" / "ch_coding_gains.csv").read_text()
    assert "ch_coding_awgn.csv,AE (KNOWN CHANNEL)," in gains_table
    assert [r[1] for r in res.gains] == ["AE (KNOWN CHANNEL)"]
    run = tmp_path / "runs" / "ch_coding_awgn" / "ae_known_channel" / "quick-s0"
    config, state, result = load_run(run)
    assert config["method"] == "ae" and len(result["bler"]) == 6
    assert state["method"] == "ae" and "transmitter" in state
    text, png = codebook_report(run)
    assert "minimum distance d_min" in text and "Hamming(7,4) BPSK" in text and png.exists()

    # Hamming's column of the profile: d_min sqrt(12), 56 nearest pairs, 7 per codeword, and
    # its distance histogram (56 pairs at sqrt(12), 56 at 4, 8 at sqrt(28)).
    def cells(prefix: str) -> list[str]:
        (line,) = [line for line in text.splitlines() if line.startswith(prefix)]
        return line.split()

    assert cells("minimum distance d_min")[-1] == "3.464"
    assert cells("pairs within 2% of d_min")[-1] == "56"
    assert cells("nearest neighbours per codeword (within 2%)")[-3:] == ["7.00", "/", "7"]
    assert [cells(f"  [{b}")[-1] for b in ("3.25,", "4.00,", "5.25,")] == ["56", "56", "8"]
    from effcomm.cli import main

    assert main(["codebook", str(run), "--rtol", "0.05"]) == 0


def test_convergence_csv_has_one_x_column_for_all_methods(tmp_path, tiny_budget):
    cols = ["REINFORCE", "AE (KNOWN CHANNEL)"]
    reproduce("ch_coding_convergence", tmp_path, columns=cols, progress=False)
    x_name, xs, table = read_table(tmp_path / "Data" / "conv_ch_code.csv")
    assert x_name == "Step" and xs == [0, 48_000, 96_000, 100_000]
    lines = (tmp_path / "Data" / "conv_ch_code.csv").read_text().splitlines()
    assert [line.split(",")[0] for line in lines[1:]] == ["0", "48000", "96000", "100000"]
    for col in ("REINFORCE", "AE (KNOWN CHANNEL)"):
        assert not any(math.isnan(v) for v in table[col]), col


def test_corrupt_checkpoint_is_reported(tmp_path, tiny_budget):
    reproduce("ch_coding_bler", tmp_path, columns=["AE (KNOWN CHANNEL)"], progress=False)
    run = tmp_path / "runs" / "ch_coding_awgn" / "ae_known_channel" / "quick-s0"
    ckpt = run / "checkpoint.pt"
    ckpt.write_bytes(ckpt.read_bytes()[:100])
    with pytest.raises(RunError, match="corrupt"):
        load_run(run)
    (run / "result.json").unlink()
    with pytest.raises(RunError, match="not a finished run"):
        load_run(run)


@pytest.fixture
def tiny_grid_budget(set_budget):
    # 4096 env steps: 64 vector steps, 48 updates after learning_starts (1024). The tests using
    # it check plumbing (rows, folders, reloads, resumes), not how well the agents learn.
    small = {"episodes": 10**9, "env_steps": 4_096, "num_envs": 64, "updates_per_step": 1.0,
             "epsilon_decay_episodes": 500.0}  # fmt: skip
    set_budget("quick", joint={**small, "scout_delay_episodes": 500},
               noiseless=small)  # fmt: skip


@pytest.mark.slow
def test_trained_grid_columns_run_save_and_reload(tmp_path, tiny_grid_budget, capsys):
    """Plumbing of the grid-world columns on a tiny budget (learning quality is tested in
    tests/train/test_guided_robot.py): every row evaluated, a run folder per row that
    `effcomm eval` re-evaluates, and one noiseless DQN shared by HC and RC."""
    from effcomm.cli import main

    cols = ["BINARY", "HAMMING (HC)", "HAMMING (RC)"]
    reproduce("bsc_grid_world", tmp_path, columns=cols, progress=False)
    _, xs, table = read_table(tmp_path / "Data" / "bsc_grid_world.csv")
    assert len(xs) == 7
    for col in cols:
        assert all(1 <= v <= 200 for v in table[col]) and all(c >= 0 for c in table[col + "_CI95"])
    shared = list((tmp_path / "runs" / "noiseless_dqn").iterdir())
    assert [p.name for p in shared] == ["quick-s0-delta0"]
    row = tmp_path / "runs" / "bsc_grid_world" / "binary" / "quick-s0" / "row3"
    assert main(["eval", str(row), "--episodes", "200"]) == 0
    assert "steps (95% CI) over 200 episodes" in capsys.readouterr().out
    assert main(["play", str(row), "--episodes", "1"]) == 0
    assert "sent" in capsys.readouterr().out


def test_the_soft_decision_hamming_column_is_a_default_column_sharing_the_noiseless_dqn(
    tmp_path, tiny_grid_budget
):
    """HAMMING (HC, SOFT) is a default column of the real-output grid figures (not of
    bsc_grid_world, whose outputs are bits), written after the paper's; it reuses HAMMING
    (HC)'s noiseless DQN (that soft decisions beat hard ones with the same moves is
    tests/baselines/test_separation.py's: at this budget the moves are poor)."""
    from effcomm.experiments.registry import REGISTRY

    soft = "HAMMING (HC, SOFT)"
    for fig in ("awgn_grid_world", "bn_grid_world"):
        for csv in REGISTRY[fig].csvs:
            (col,) = [c for c in csv.columns if c.name == soft]
            assert col.extra and not col.opt_in and col.mapping == "HC"
    assert all(c.name != soft for csv in REGISTRY["bsc_grid_world"].csvs for c in csv.columns)
    reproduce("awgn_grid_world", tmp_path, columns=[soft, "HAMMING (HC)"],
              csvs=["awgn_grid_world.csv"], progress=False)  # fmt: skip
    assert [p.name for p in (tmp_path / "runs" / "noiseless_dqn").iterdir()] == ["quick-s0-delta0"]
    _, xs, table = read_table(tmp_path / "Data" / "awgn_grid_world.csv")
    assert list(table)[:2] == ["HAMMING (HC)", soft]  # the paper's column first
    assert len(xs) == 9 and all(1 <= v <= 200 for v in table[soft])


@pytest.mark.slow
@pytest.mark.parametrize(
    ("figure", "csv_file", "col", "row"),
    [("bsc_grid_world", "bsc_grid_world.csv", "BINARY (CTDE, FAST SCOUT, ALTERNATING)", 3),
     ("awgn_grid_world", "awgn_grid_world.csv", "REAL (CTDE, FAST SCOUT, ALTERNATING)", 0)],
)  # fmt: skip
def test_the_alternating_column_runs_its_phases_and_its_run_folders_say_so(
    tmp_path, tiny_grid_budget, figure, csv_file, col, row
):
    """Plumbing of the (CTDE, FAST SCOUT, ALTERNATING) columns, BINARY and REAL (their phases
    are tested in tests/train/test_alternation.py): every row evaluated, each row's config.json
    records the recipe, the metrics log goes through the 9 phases, and no checkpoint is left."""
    import csv

    from effcomm.train.guided_robot import load_trained

    res = reproduce(figure, tmp_path, columns=[col], csvs=[csv_file], progress=False)
    assert res.computed == 1 and not res.failures
    _, _, table = read_table(tmp_path / "Data" / csv_file)
    assert all(1 <= v <= 200 for v in table[col] if not math.isnan(v))
    kind = col.lower().replace(" (", "_").replace(", ", "_").replace(")", "").replace(" ", "_")
    base = tmp_path / "runs" / csv_file.removesuffix(".csv") / kind / "quick-s0"
    cfg = load_trained(base / f"row{row}").agent.config
    assert (cfg.scout_updates, cfg.alternation_rounds, cfg.scout_target) == (4, 4, "guide")
    with (base / "metrics.csv").open() as f:
        rows = list(csv.DictReader(f))
    phases = [int(float(r["phase"])) for r in rows]
    # in order, through the last of the 9 phases (a tiny phase may end between two rows)
    assert phases == sorted(phases) and (phases[0], phases[-1]) == (0, 9)
    assert len(set(phases)) >= 8
    assert not (base / "train_state.pt").exists()


def test_mdp_convergence_curve(tmp_path, tiny_grid_budget):
    reproduce("mdp_convergence", tmp_path, columns=["BPSK BSC"], progress=False)
    x_name, xs, table = read_table(tmp_path / "Data" / "conv_mdp.csv")
    assert x_name == "Step" and len(xs) >= 2 and xs == sorted(xs)
    assert all(1 <= v <= 200 for v in table["BPSK BSC"])
    assert "BPSK BSC_CI95" not in table  # training-episode means carry no interval


def test_one_panel_then_the_whole_figure_reuses_its_points(tmp_path):
    cols = ["OPT (HC)", "LB"]
    part = rep.reproduce("awgn_grid_world", tmp_path, columns=["OPT (HC)"],
                         csvs=["awgn_grid_world.csv"], progress=False)  # fmt: skip
    assert part.computed == 9 and part.cached == 0
    assert (tmp_path / "Data" / "awgn_grid_world.csv").exists()
    assert not (tmp_path / "Data" / "awgn_grid_world_noisy.csv").exists()
    whole = rep.reproduce("awgn_grid_world", tmp_path, columns=cols, progress=False)
    assert whole.cached == 9  # the panel's OPT (HC) points
    assert whole.computed == 9 + 18  # its LB, and both columns of the delta = 0.05 panel
    with pytest.raises(rep.UsageError, match=r"valid: awgn_grid_world\.csv"):
        rep.reproduce("awgn_grid_world", tmp_path, csvs=["nope.csv"], progress=False)


@pytest.mark.slow
def test_the_opt_in_real_max_target_column_trains_only_when_named(tmp_path, tiny_grid_budget):
    """``REAL (MAX TARGET, HAMMING SCOUT)`` is left out of a default run and trains its own
    recipe when named: the 256-256 critic bootstrapped from the best candidate word, in its own
    run folder."""
    from effcomm.experiments.registry import REGISTRY
    from effcomm.train.guided_robot import load_trained

    fig = REGISTRY["awgn_grid_world"]
    assert REAL_MAX not in [c.name for c in rep.select_columns(fig, None)]
    assert [c.kind for c in rep.select_columns(fig, [REAL_MAX])] == ["REAL_MAX"]
    res = reproduce("awgn_grid_world", tmp_path, columns=[REAL_MAX],
                    csvs=["awgn_grid_world.csv"], progress=False)  # fmt: skip
    assert res.computed == 2 and not res.failures  # a task per SNR: 0 and 23 dB at quick
    _, _, table = read_table(tmp_path / "Data" / "awgn_grid_world.csv")
    trained = [v for v in table[REAL_MAX] if not math.isnan(v)]
    assert len(trained) == 2 and all(1 <= v <= 200 for v in trained)
    base = tmp_path / "runs" / "awgn_grid_world" / "real_max_target_hamming_scout" / "quick-s0"
    runs = {row: load_trained(base / row) for row in ("row0", "row8")}
    ddpg = runs["row0"].agent.config.guide_ddpg
    assert (ddpg.candidates, ddpg.max_target, ddpg.critic_widths) == (16, True, (256, 256))
    # each SNR is a one-member run of its own seed, its point in its own folder
    assert [r.agent.config.channels[0].snr_db for r in runs.values()] == [0.0, 23.0]
    assert runs["row0"].agent.config.seed != runs["row8"].agent.config.seed
    assert not (base / "train_state.pt").exists() and not (base / "task.json").exists()
    # an interrupted sweep keeps the SNRs it finished: only the lost one trains again
    shutil.rmtree(base / "row8")
    again = reproduce("awgn_grid_world", tmp_path, columns=[REAL_MAX],
                      csvs=["awgn_grid_world.csv"], progress=False)  # fmt: skip
    assert (again.computed, again.cached) == (1, 1)


def test_a_default_selection_notes_the_opt_in_columns_it_leaves_out():
    from effcomm.experiments.registry import REGISTRY

    notes = {}
    for name in ("awgn_grid_world", "bsc_grid_world"):
        result = rep.ReproduceResult()
        rep._note_opt_in(REGISTRY[name], result)
        notes[name] = result.notes
    assert notes["awgn_grid_world"] == [
        "awgn_grid_world: opt-in columns not computed (name them in --columns): "
        "BINARY (HAMMING SCOUT), REAL (HAMMING SCOUT), BINARY (SCOUT WARM-UP), "
        "REAL (SCOUT WARM-UP), BINARY (CTDE, FAST SCOUT, ALTERNATING), "
        f"REAL (CTDE, FAST SCOUT, ALTERNATING), {REAL_MAX}"
    ]
    assert notes["bsc_grid_world"] == [
        "bsc_grid_world: opt-in columns not computed (name them in --columns): "
        "BINARY (HAMMING SCOUT), BINARY (SCOUT WARM-UP), BINARY (CTDE), BINARY (CTDE, NOISE "
        "CURRICULUM), BINARY (CTDE, FAST SCOUT, ALTERNATING), BINARY_NOISY (HAMMING SCOUT), "
        "BINARY_NOISY (SCOUT WARM-UP), BINARY_NOISY (CTDE), BINARY_NOISY (CTDE, NOISE "
        "CURRICULUM), BINARY_NOISY (CTDE, FAST SCOUT, ALTERNATING)"
    ]


def test_rows_computes_only_the_chosen_rows_and_keeps_the_finished_ones(tmp_path):
    """``rows`` runs the tasks of the chosen x values; the CSV's other rows hold the points
    already finished in OUT, and the points are the same as in a full run."""
    kw = dict(columns=["OPT (HC)"], csvs=["awgn_grid_world.csv"], progress=False)
    first = rep.reproduce("awgn_grid_world", tmp_path, rows=[6, 9], **kw)
    assert (first.computed, first.cached) == (2, 0)
    _, xs, table = read_table(tmp_path / "Data" / "awgn_grid_world.csv")
    filled = [x for x, v in zip(xs, table["OPT (HC)"], strict=True) if not math.isnan(v)]
    assert filled == [6, 9]
    second = rep.reproduce("awgn_grid_world", tmp_path, rows=[0], **kw)
    assert (second.computed, second.cached) == (1, 2)  # 6 and 9 dB read back, not rerun
    _, _, again = read_table(tmp_path / "Data" / "awgn_grid_world.csv")
    assert [x for x, v in zip(xs, again["OPT (HC)"], strict=True) if not math.isnan(v)] == [0, 6, 9]
    assert again["OPT (HC)"][2:4] == table["OPT (HC)"][2:4]
    whole = rep.reproduce("awgn_grid_world", tmp_path, **kw)
    assert (whole.computed, whole.cached) == (6, 3)


def test_rows_leaves_out_a_corrupt_point_of_another_row(tmp_path):
    """A corrupt result outside ``rows`` is reported and left out (NaN), not recomputed."""
    from effcomm.experiments.store import RESULT_FILE

    kw = dict(columns=["OPT (HC)"], csvs=["awgn_grid_world.csv"], progress=False)
    rep.reproduce("awgn_grid_world", tmp_path, rows=[0, 6], **kw)
    bad = next(p for p in (tmp_path / "runs").rglob(RESULT_FILE) if p.parent.name == "row2")
    bad.write_text(bad.read_text()[:-40])  # truncated result of 6 dB
    again = rep.reproduce("awgn_grid_world", tmp_path, rows=[0], **kw)
    assert (again.computed, again.cached) == (0, 1)
    notes = "\n".join(again.notes)
    assert "left out" in notes and "recomputing" not in notes
    _, xs, table = read_table(tmp_path / "Data" / "awgn_grid_world.csv")
    assert [x for x, v in zip(xs, table["OPT (HC)"], strict=True) if not math.isnan(v)] == [0]


def test_rows_names_the_valid_x_values():
    from effcomm.experiments.registry import REGISTRY

    fig = rep.select_csvs(REGISTRY["awgn_grid_world"], ["awgn_grid_world.csv"])
    assert rep.select_rows(fig, None) is None
    assert rep.select_rows(fig, [0, 23]) == {"awgn_grid_world.csv": {0, 8}}
    with pytest.raises(rep.UsageError, match=r"--rows: 7 is not an x value .* 0, 3, 6, 9,"):
        rep.select_rows(fig, [0, 7])
    with pytest.raises(rep.UsageError, match="training curves"):
        rep.select_rows(REGISTRY["mdp_convergence"], [1])
