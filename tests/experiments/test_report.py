"""`effcomm report`: claims checked against a hand-written OUT folder."""

from __future__ import annotations

import json
from pathlib import Path

from effcomm.cli import main
from effcomm.experiments.csvio import write_table
from effcomm.experiments.report import evaluate_claims
from effcomm.experiments.seed_table import SeedRow, write_seed_table

PE = [0.0, 0.1, 0.2]
SNR = [0.0, 3.0, 6.0, 9.0]


REAL_MAX = "REAL (MAX TARGET, HAMMING SCOUT)"
LB_TARGET = "BINARY within 2% of LB at p_e = 0 and at SNR >= 15 dB; no episode at t_max"


def _status(claims, start: str) -> str:
    (c,) = [c for c in claims if c.claim.startswith(start)]
    return c.status


def _out(tmp_path: Path) -> Path:
    data = tmp_path / "Data"
    # BSC: joint (BINARY) below both separate columns at the noisy points: PASS.
    write_table(
        data / "bsc_grid_world.csv",
        "PE",
        PE,
        {
            "BINARY": [2.4, 3.0, 4.0],
            "HAMMING (HC)": [2.4, 3.5, 5.0],
            "HAMMING (RC)": [2.4, 3.6, 6.0],
        },
    )
    # AWGN: separate beats joint (FAIL); REAL beats BINARY, most at low SNR (PASS, PASS).
    write_table(
        data / "awgn_grid_world.csv",
        "SNR",
        SNR,
        {
            "BINARY": [9.0, 6.0, 4.0, 3.0],
            "REAL": [6.0, 4.5, 3.8, 2.9],
            "HAMMING (HC)": [5.0, 4.0, 3.0, 2.5],
            "HAMMING (RC)": [5.5, 4.1, 3.1, 2.6],
        },
    )
    # M = 10 worse than M = 7 for BINARY: FAIL.
    write_table(
        data / "awgn_grid_world_m10.csv",
        "SNR",
        SNR,
        {
            "BINARY": [9.5, 6.5, 4.5, 3.5],
            "REAL": [5.0, 4.0, 3.5, 2.8],
        },
    )
    gains = data / "ch_coding_gains.csv"
    gains.write_text(
        "FILE,COLUMN,GAIN_OVER_HAMMING_DB,GAP_TO_SP59_DB,GAP_TO_AE_DB\n"
        "ch_coding_awgn.csv,DDPG,1.000,3.000,2.000\n"
        "ch_coding_awgn.csv,REINFORCE,-0.500,4.500,3.000\n"
        "ch_coding_awgn.csv,A2C,2.000,2.000,0.500\n"
    )
    write_table(
        data / "conv_ch_code.csv",
        "Step",
        [0, 10, 20, 30],
        {
            "DDPG": [0.9, 0.5, 0.2, 0.1],
            "REINFORCE": [0.9, 0.6, 0.3, 0.08],
            "A2C": [0.9, 0.2, 0.05, 0.01],
        },
    )
    (tmp_path / "figures").mkdir()
    (tmp_path / "figures" / "bsc_grid_world.png").write_bytes(b"\x89PNG fake")
    return tmp_path


def test_claims_pass_fail_and_not_run(tmp_path):
    claims = evaluate_claims(_out(tmp_path))
    assert (
        _status(claims, "Joint learning beats separate learning (Hamming(7,4)) over the BSC")
        == "PASS"
    )
    assert (
        _status(claims, "Joint learning beats separate learning (Hamming(7,4)) over AWGN") == "FAIL"
    )
    assert (
        _status(claims, "Joint learning beats separate learning (Hamming(7,4)) over bursty")
        == "NOT RUN"
    )
    assert _status(claims, "REAL channel inputs beat BPSK") == "PASS"
    assert _status(claims, "REAL's gain over BPSK is largest at low SNR") == "PASS"
    assert _status(claims, "M = 10 channel uses beat M = 7") == "FAIL"
    assert _status(claims, "The gain of joint learning over separation is larger") == "NOT RUN"
    assert _status(claims, "DDPG beats Hamming") == "PASS"
    assert _status(claims, "REINFORCE beats Hamming") == "FAIL"
    assert _status(claims, "A2C beats Hamming") == "PASS"
    assert _status(claims, "A2C beats REINFORCE beats DDPG") == "FAIL"
    assert _status(claims, "A2C converges fastest") == "PASS"
    assert _status(claims, "The learned code's encode-decode time") == "NOT RUN"
    assert _status(claims, "No learned code beats the SP59") == "PASS"
    assert _status(claims, "A2C is within 1 dB of AE") == "PASS"
    (c,) = [
        c
        for c in claims
        if c.claim.startswith("Joint learning beats separate") and "BSC" in c.claim
    ]
    assert "joint 3.50 vs separate 4.25 steps" in c.ours  # mean over PE > 0


def _convergence_claim(out, curves: dict[str, list[float]]):
    """The "A2C converges fastest" claim on ``curves`` at episodes 0, 10, 20, 30."""
    write_table(out / "Data" / "conv_ch_code.csv", "Step", [0, 10, 20, 30], curves)
    (c,) = [c for c in evaluate_claims(out) if c.claim.startswith("A2C converges fastest")]
    return c


def test_a2c_converges_fastest_only_beyond_the_intervals(tmp_path):
    # Level 0.1 (DDPG's best): the point estimates reach it at 20 (A2C) and 30 (the others).
    out = _out(tmp_path)
    curves = {
        "DDPG": [0.9, 0.5, 0.2, 0.1],
        "REINFORCE": [0.9, 0.6, 0.3, 0.08],
        "A2C": [0.9, 0.2, 0.05, 0.01],
    }

    def with_ci(a2c: list[float], reinforce: list[float]) -> str:
        ci = {"DDPG_CI95": [0.0] * 4, "REINFORCE_CI95": reinforce, "A2C_CI95": a2c}
        return _convergence_claim(out, curves | ci).status

    # REINFORCE's lower bound reaches the level at 20, A2C's upper bound there too: a tie, first.
    assert with_ci([0.0, 0.01, 0.01, 0.01], [0.0, 0.0, 0.25, 0.0]) == "PASS"
    # A2C's upper bound only at 30: first on the point estimates, not beyond the intervals.
    assert with_ci([0.0, 0.1, 0.06, 0.0], [0.0, 0.0, 0.25, 0.0]) == "FAIL"
    assert with_ci([0.0, 0.1, 0.06, 0.0], [0.0, 0.0, 0.0, 0.0]) == "PASS"


def test_a_method_that_did_not_learn_sets_no_convergence_level(tmp_path):
    # REINFORCE at chance (as at `paper`): the level must not become its best BLER, 0.85,
    # which A2C and DDPG reach at once; among the learners DDPG reaches A2C's best first.
    out = _out(tmp_path)
    curves = {
        "DDPG": [0.9, 0.1, 0.05, 0.04],
        "REINFORCE": [0.94, 0.9, 0.85, 0.92],
        "A2C": [0.94, 0.4, 0.2, 0.12],
    }
    c = _convergence_claim(out, curves)
    assert c.status == "FAIL"
    assert "BLER ≤ 0.12" in c.ours and "REINFORCE did not learn (best BLER 0.85)" in c.ours
    # A2C itself at chance: FAIL, saying so.
    c = _convergence_claim(out, curves | {"A2C": [0.94, 0.93, 0.9, 0.88]})
    assert c.status == "FAIL" and "A2C did not learn" in c.ours
    # REINFORCE learning slowly (best 0.3, below LEARNED_BLER) sets the level, 0.3: A2C and
    # DDPG reach it first, at 10, a tie, so PASS.
    c = _convergence_claim(
        out, curves | {"A2C": [0.94, 0.05, 0.02, 0.01], "REINFORCE": [0.94, 0.6, 0.45, 0.3]}
    )
    assert c.status == "PASS" and "BLER ≤ 0.3:" in c.ours


def test_timing_claim_reads_the_bench_file(tmp_path):
    out = _out(tmp_path)
    (out / "bench").mkdir()
    (out / "bench" / "encode_decode.json").write_text(
        json.dumps({"learned_us": 3.0, "hamming_us": 2.0})
    )
    assert _status(evaluate_claims(out), "The learned code's encode-decode") == "FAIL"
    (out / "bench" / "encode_decode.json").write_text(
        json.dumps({"learned_us": 2.2, "hamming_us": 2.0})
    )
    assert _status(evaluate_claims(out), "The learned code's encode-decode") == "PASS"


def test_report_command_writes_markdown_with_figures_and_table(tmp_path, capsys):
    out = _out(tmp_path)
    assert main(["report", str(out)]) == 0
    assert "REPORT:" in capsys.readouterr().out
    text = (out / "REPORT.md").read_text()
    assert "![bsc_grid_world](figures/bsc_grid_world.png)" in text
    assert "| **PASS** |" in text and "| **FAIL** |" in text and "| **NOT RUN** |" in text
    assert "## Beyond the paper" in text


def test_report_time_measures_the_a2c_code_and_hamming(tmp_path, capsys, monkeypatch):
    import functools

    from effcomm.experiments import timing
    from effcomm.runs import save_run
    from effcomm.train import train_channel_code

    # Best of 3 means over 200 calls instead of 20 over 2000 (some 84K encode-decode calls, the
    # bulk of this test's time): the plumbing is under test here, not the timing's precision.
    few = functools.partial(timing.time_encode_decode, repeats=3, inner=200)
    monkeypatch.setattr(timing, "time_encode_decode", few)
    out = _out(tmp_path)
    assert main(["report", str(out), "--time"]) == 2  # no trained A2C code yet
    assert "holds no finished A2C run" in capsys.readouterr().err
    code = train_channel_code("a2c", 5.0, episodes=2_000, batch_size=500, eval_snr_db=None)
    save_run(out / "runs/ch_coding_awgn/a2c/quick-s0", {}, code.state_dict(), {})
    assert main(["report", str(out), "--time"]) == 0
    assert "encode+decode per message: learned" in capsys.readouterr().out
    bench = json.loads((out / "bench" / "encode_decode.json").read_text())
    assert bench["learned_us"] > 0 and bench["hamming_us"] > 0
    assert (bench["repeats"], bench["inner"]) == (3, 200)
    assert _status(evaluate_claims(out), "The learned code's encode-decode") in ("PASS", "FAIL")


def test_grid_beyond_rows_check_baselines_and_lb(tmp_path):
    data = tmp_path / "Data"
    write_table(
        data / "bsc_grid_world.csv",
        "PE",
        PE,
        {
            "BINARY": [2.45, 3.0, 4.0],  # +3.2% over LB: PASS
            "HAMMING (HC)": [2.4, 2.9, 4.9],  # within 5% of OPT (HC)
            "HAMMING (RC)": [2.4, 3.2, 5.0],  # 3.2 vs 2.95: +8.5%: FAIL
            "OPT (HC)": [2.4, 2.85, 4.7],
            "OPT (RC)": [2.4, 2.95, 4.9],
            "LB": [2.375, 2.375, 2.375],
        },
    )
    claims = evaluate_claims(tmp_path)
    assert _status(claims, "BINARY within 5% of LB") == "PASS"
    assert _status(claims, "HAMMING (HC/RC) within 5%") == "FAIL"
    (row,) = [c for c in claims if c.claim.startswith("HAMMING (HC/RC)")]
    assert "RC: worst +8.5%" in row.ours and row.beyond


def test_the_opt_in_real_column_gets_its_own_claims_only_where_it_was_run(tmp_path):
    out = _out(tmp_path)
    names = [c.claim for c in evaluate_claims(out)]
    assert not any(n.startswith("REAL (MAX TARGET") for n in names)
    binary, ci = [9.0, 6.0, 4.0, 3.0], [0.1, 0.1, 0.1, 0.1]  # the difference's half-width 0.14

    def claims_with(real_max):
        write_table(out / "Data" / "awgn_grid_world.csv", "SNR", SNR,
                    {"BINARY (HAMMING SCOUT)": binary, REAL_MAX: real_max,
                     "BINARY (HAMMING SCOUT)_CI95": ci, REAL_MAX + "_CI95": ci})  # fmt: skip
        return evaluate_claims(out)

    # better at 0-3 dB, above BINARY by 0.1 at 6 dB (inside 0.14) and level at 9 dB: PASS
    claims = claims_with([8.0, 5.5, 4.1, 3.0])
    (mine,) = [c for c in claims if c.claim.startswith(f"{REAL_MAX} is no worse")]
    assert mine.status == "PASS" and mine.beyond and "δ=0: no worse" in mine.ours
    assert _status(claims, f"{REAL_MAX}'s gain over BPSK is largest at low SNR") == "PASS"
    # 0.2 above BINARY at 9 dB, outside the interval: FAIL, and the point is named
    claims = claims_with([8.0, 5.5, 4.1, 3.2])
    (mine,) = [c for c in claims if c.claim.startswith(f"{REAL_MAX} is no worse")]
    assert mine.status == "FAIL" and "worse at 9 dB (+0.20 > 0.14)" in mine.ours


def test_issue_21_targets_pass_fail_and_name_the_failing_points(tmp_path):
    """Each target checks its own rows, with its own tolerance, and says NOT RUN without data."""
    pe = [0.0, 0.05, 0.1, 0.15, 0.2, 0.25]
    ci = [0.05] * len(pe)  # the difference's half-width: 0.0707
    cols = {
        "LB": [2.375] * len(pe),
        "BINARY": [2.40, 2.52, 2.86, 3.30, 4.30, 9.0],  # 2.40 / 2.375: +1.1%
        "HAMMING (RC)": [2.38, 2.53, 2.89, 3.60, 4.69, 6.5],
        "HAMMING (HC)": [2.38, 2.52, 2.85, 3.49, 4.47, 6.2],
        "OPT (HC)": [2.38, 2.52, 2.83, 3.44, 4.38, 6.0],
    }
    cols.update({f"{c}_CI95": ci for c in ("BINARY", "HAMMING (RC)", "HAMMING (HC)", "OPT (HC)")})
    write_table(tmp_path / "Data" / "bsc_grid_world.csv", "PE", pe, cols)
    claims = {c.claim: c for c in evaluate_claims(tmp_path)}
    lb = claims[LB_TARGET]
    assert lb.status == "PASS" and lb.beyond and "BSC: +1.1% on average" in lb.ours
    assert claims["BINARY no worse than HAMMING (RC) at p_e 0.05-0.2"].status == "PASS"
    assert claims["BINARY within 3% of HAMMING (HC) at p_e 0.05-0.2"].status == "PASS"
    # 3.30 and 4.30 are below OPT (HC) by more than 0.0707, but 9.0 at p_e = 0.25 is not
    opt = claims["BINARY below OPT (HC) at p_e >= 0.15"]
    assert opt.status == "FAIL" and "fails at 0.25" in opt.ours
    assert claims["BINARY below HAMMING (HC) at 0 and 3 dB (AWGN)"].status == "NOT RUN"
    assert claims["REAL no worse than BINARY at 0 and 3 dB"].ours == "not run"
    # 2.6 at p_e = 0 is 9.5% above LB
    write_table(tmp_path / "Data" / "bsc_grid_world.csv", "PE", pe,
                {**cols, "BINARY": [2.6, *cols["BINARY"][1:]]})  # fmt: skip
    claims = {c.claim: c for c in evaluate_claims(tmp_path)}
    assert claims[LB_TARGET].status == "FAIL"


def _point(out: Path, column: str, kind: str, pe: list[float], truncated: list[int],
           file: str = "bsc_grid_world.csv") -> None:  # fmt: skip
    """A finished point folder of ``column`` in CSV ``file`` (seed 0, one row per x value
    ``pe``) whose greedy evaluations had ``truncated`` episodes at t_max, as the sweep writes
    it."""
    folder = out / "runs" / file.removesuffix(".csv") / kind.lower() / "default-s0"
    folder.mkdir(parents=True)
    task = {"csv": {"file": file, "points": pe},
            "column": {"name": column, "kind": kind}, "rows": list(range(len(pe)))}  # fmt: skip
    (folder / "task.json").write_text(json.dumps(task))
    infos = [{"truncated": n} for n in truncated]
    (folder / "task_result.json").write_text(json.dumps({"result": {"infos": infos}}))


def test_the_lb_target_fails_where_a_paper_joint_point_had_episodes_at_t_max(tmp_path):
    """The target's "no episode at t_max" reads the point folders of OUT/runs: a BINARY point
    with one truncated greedy episode fails it and is named; an opt-in column's does not."""
    pe = [0.0, 0.1]
    write_table(tmp_path / "Data" / "bsc_grid_world.csv", "PE", pe,
                {"LB": [2.375, 2.375], "BINARY": [2.39, 3.0]})  # fmt: skip
    assert {c.claim: c for c in evaluate_claims(tmp_path)}[LB_TARGET].status == "PASS"

    _point(tmp_path, "BINARY (HAMMING SCOUT)", "BINARY_HS", pe, [0, 3])  # opt-in: not the target's
    assert {c.claim: c for c in evaluate_claims(tmp_path)}[LB_TARGET].status == "PASS"
    _point(tmp_path, "BINARY", "BINARY", pe, [0, 1])
    lb = {c.claim: c for c in evaluate_claims(tmp_path)}[LB_TARGET]
    assert lb.status == "FAIL"
    assert "episodes at t_max: BINARY bsc_grid_world.csv x = 0.1 (1)" in lb.ours
    assert "HAMMING SCOUT" not in lb.ours


ALT = "BINARY (CTDE, FAST SCOUT, ALTERNATING)"


def test_a_learned_opt_in_column_gets_the_bsc_targets_and_a_hamming_scout_one_does_not(tmp_path):
    """Issue 21's BSC targets are checked for each learned opt-in column a run has, after the
    paper's claims (whose numbers stay); a fixed-Hamming-scout column is not a learned team."""
    pe = [0.0, 0.1, 0.2]
    ci = [0.05] * len(pe)  # the difference's half-width: 0.0707
    cols = {
        "LB": [2.375] * 3,
        "HAMMING (RC)": [2.38, 2.90, 4.66],
        "HAMMING (HC)": [2.38, 2.85, 4.47],
        "OPT (HC)": [2.38, 2.83, 4.39],
        "BINARY (HAMMING SCOUT)": [2.38, 2.84, 4.40],
    }
    cols.update({f"{c}_CI95": ci for c in ("HAMMING (RC)", "HAMMING (HC)", "OPT (HC)")})
    write_table(tmp_path / "Data" / "bsc_grid_world.csv", "PE", pe, cols)
    before = [c.claim for c in evaluate_claims(tmp_path)]
    assert not any("HAMMING SCOUT" in c for c in before)
    # 2.377 at p_e = 0 (+0.1% over LB); 3.05 at 0.1 is 7.0% above HC and beyond RC's interval
    write_table(tmp_path / "Data" / "bsc_grid_world.csv", "PE", pe,
                {**cols, ALT: [2.377, 3.05, 4.30], f"{ALT}_CI95": ci})  # fmt: skip
    after = evaluate_claims(tmp_path)
    assert [c.claim for c in after[: len(before)]] == before
    mine = {c.claim: c for c in after[len(before) :]}
    assert list(mine) == [f"{ALT} within 2% of LB at p_e = 0; no episode at t_max",
                          f"{ALT} no worse than HAMMING (RC) at p_e 0.05-0.2",
                          f"{ALT} within 3% of HAMMING (HC) at p_e 0.05-0.2",
                          f"{ALT} below OPT (HC) at p_e >= 0.15"]  # fmt: skip
    statuses = [c.status for c in mine.values()]
    assert statuses == ["PASS", "FAIL", "FAIL", "PASS"]
    assert all(c.beyond for c in mine.values())
    assert "fails at 0.1" in mine[f"{ALT} within 3% of HAMMING (HC) at p_e 0.05-0.2"].ours

    # one greedy episode at t_max at one of the column's points fails its first target only
    _point(tmp_path, ALT, "BINARY_CTDE_FAST_ALT", pe, [0, 0, 2])
    claims = {c.claim: c for c in evaluate_claims(tmp_path)}
    lb = claims[f"{ALT} within 2% of LB at p_e = 0; no episode at t_max"]
    assert lb.status == "FAIL"
    assert f"episodes at t_max: {ALT} bsc_grid_world.csv x = 0.2 (2)" in lb.ours


def test_the_bsc_targets_check_the_delta_005_panel_through_the_noisy_twins(tmp_path):
    """bsc_grid_world's delta = 0.05 columns (``*_NOISY``) are a second panel of each BSC
    target: a twin that fails fails the target and is named by panel, one that passes keeps the
    status; a run with only the twin of an opt-in column still gets that column's targets."""
    pe = [0.0, 0.1, 0.2]
    ci = [0.05] * len(pe)  # the difference's half-width: 0.0707
    base = {"HAMMING (RC)": [2.38, 2.90, 4.66], "HAMMING (HC)": [2.38, 2.85, 4.47],
            "OPT (HC)": [2.38, 2.83, 4.39], "LB": [2.375] * 3}  # fmt: skip
    cols = {**base, **{k.replace(" ", "_NOISY ", 1) if " " in k else k + "_NOISY":
                       [v + 0.05 for v in vals] for k, vals in base.items()}}  # fmt: skip
    cols["BINARY"] = [2.38, 2.86, 4.48]  # within 3% of HC and of RC's interval at delta = 0
    cols.update({f"{c}_CI95": ci for c in cols if c not in ("LB", "LB_NOISY")})
    hc = "BINARY within 3% of HAMMING (HC) at p_e 0.05-0.2"

    def claims(extra):
        write_table(tmp_path / "Data" / "bsc_grid_world.csv", "PE", pe, {**cols, **extra})
        return {c.claim: c for c in evaluate_claims(tmp_path)}

    assert claims({})[hc].status == "PASS" and "δ=0.05" not in claims({})[hc].ours
    # the twin 2.96 at p_e = 0.1 is 2.1% above HAMMING_NOISY (HC) 2.90: still PASS
    ok = claims({"BINARY_NOISY": [2.43, 2.96, 4.55], "BINARY_NOISY_CI95": ci})
    assert ok[hc].status == "PASS" and "δ=0.05: +1.4% on average" in ok[hc].ours
    assert "BSC δ=0.05: +0.2% on average" in ok[LB_TARGET].ours
    # 3.10 at p_e = 0.1 is 6.9% above 2.90: FAIL, named in its panel only
    bad = claims({"BINARY_NOISY": [2.43, 3.10, 4.55], "BINARY_NOISY_CI95": ci})[hc]
    assert bad.status == "FAIL" and "δ=0.05: +3.8% on average, fails at 0.1" in bad.ours
    assert "δ=0: +0.3% on average;" in bad.ours

    # the opt-in column's twin alone: its targets are checked on the delta = 0.05 panel
    twin = ALT.replace("BINARY", "BINARY_NOISY", 1)
    mine = claims({twin: [2.43, 3.10, 4.40], f"{twin}_CI95": ci})
    lb = mine[f"{ALT} within 2% of LB at p_e = 0; no episode at t_max"]
    assert lb.status == "PASS" and lb.ours.startswith("BSC δ=0.05: +0.2% on average")
    opt = mine[f"{ALT} below OPT (HC) at p_e >= 0.15"]
    assert opt.status == "FAIL" and opt.ours.startswith("δ=0.05: ") and "fails at 0.2" in opt.ours
    # a greedy episode at t_max at one of the twin's points fails the twin's first target
    _point(tmp_path, twin, "BINARY_CTDE_FAST_ALT", pe, [0, 1, 0])
    lb = claims({twin: [2.43, 3.10, 4.40], f"{twin}_CI95": ci})[
        f"{ALT} within 2% of LB at p_e = 0; no episode at t_max"
    ]
    assert lb.status == "FAIL" and f"{twin} bsc_grid_world.csv x = 0.1 (1)" in lb.ours


def test_a_learned_opt_in_column_of_awgn_grid_world_gets_the_awgn_targets(tmp_path):
    """The AWGN targets of BINARY are checked for a learned opt-in column of awgn_grid_world,
    in both panels for HAMMING (HC); an episode at t_max in an awgn point fails its LB target
    and not the same column's BSC one."""
    snr = [0.0, 3.0, 15.0]
    ci = [0.05] * len(snr)  # the difference's half-width: 0.0707
    base = {
        "HAMMING (HC)": [3.58, 2.67, 2.38],
        "HAMMING (HC)_CI95": ci,
        "LB": [2.375] * 3,
        "HAMMING (HC, SOFT)": [3.17, 2.51, 2.38],
        "HAMMING (HC, SOFT)_CI95": ci,
    }
    # 3.40 at 0 dB is 0.18 below HC (beyond 0.0707), 2.64 at 3 dB only 0.03: FAIL at 3
    write_table(tmp_path / "Data" / "awgn_grid_world.csv", "SNR", snr,
                {**base, ALT: [3.40, 2.64, 2.39], f"{ALT}_CI95": ci})  # fmt: skip
    write_table(tmp_path / "Data" / "awgn_grid_world_noisy.csv", "SNR", snr,
                {**base, ALT: [3.30, 2.50, 2.39], f"{ALT}_CI95": ci})  # fmt: skip
    pe = [0.0, 0.1]
    write_table(tmp_path / "Data" / "bsc_grid_world.csv", "PE", pe,
                {"LB": [2.375] * 2, ALT: [2.377, 2.9]})  # fmt: skip
    lb_awgn = f"{ALT} within 2% of LB at SNR >= 15 dB; no episode at t_max (AWGN)"
    lb_bsc = f"{ALT} within 2% of LB at p_e = 0; no episode at t_max"
    below = f"{ALT} below HAMMING (HC) at 0 and 3 dB (AWGN)"
    claims = {c.claim: c for c in evaluate_claims(tmp_path)}
    assert claims[lb_awgn].status == "PASS" and claims[lb_awgn].beyond
    assert claims[below].status == "FAIL"
    assert "awgn_grid_world.csv: -3.1% on average, fails at 3" in claims[below].ours
    # 3.30 / 2.50 against 3.58 / 2.67: -7.8% and -6.4%, both beyond the interval
    assert "awgn_grid_world_noisy.csv: -7.1% on average (to pass" in claims[below].ours
    assert claims[lb_bsc].status == "PASS"
    # soft-decision separation: 3.40 / 2.64 are above 3.17 / 2.51 in the first panel; in the
    # second, 3.30 is above 3.17 too, 2.50 below 2.51 by less than the interval
    soft = claims[f"{ALT} below HAMMING (HC, SOFT) at 0 and 3 dB (AWGN)"]
    assert soft.status == "FAIL" and "separation with ML decoding" in soft.paper
    assert "awgn_grid_world.csv: +6.2% on average, fails at 0, 3" in soft.ours
    assert "awgn_grid_world_noisy.csv: +1.9% on average, fails at 0, 3" in soft.ours

    _point(tmp_path, ALT, "BINARY_CTDE_FAST_ALT", snr, [0, 0, 4], file="awgn_grid_world.csv")
    claims = {c.claim: c for c in evaluate_claims(tmp_path)}
    assert claims[lb_awgn].status == "FAIL"
    assert f"episodes at t_max: {ALT} awgn_grid_world.csv x = 15 (4)" in claims[lb_awgn].ours
    assert claims[lb_bsc].status == "PASS"  # the awgn point is not the BSC target's


def test_a_seed_table_pairs_the_interval_of_a_difference_by_seed(tmp_path):
    """With ``Data/<name>_seeds.csv`` holding the seeds behind both columns, "below beyond the
    interval of the difference" uses the t-interval of the seed-by-seed differences; without
    it, or where the table's seeds are not the CSV's, the two half-widths' root sum of
    squares."""
    snr = [0.0, 3.0]
    # three seeds; at 3 dB the team is below HC by 0.06-0.08 at every seed, but the seeds'
    # spread (common to both columns) makes each column's own t-interval wide
    alt = {0.0: [3.30, 3.40, 3.50], 3.0: [2.51, 2.60, 2.69]}
    hc = {0.0: [3.50, 3.60, 3.70], 3.0: [2.57, 2.67, 2.77]}
    rows = [SeedRow(x, c, s, v[x][s], 0.02, 0) for c, v in ((ALT, alt), ("HAMMING (HC)", hc))
            for x in snr for s in range(3)]  # fmt: skip
    t95_2 = 4.302653  # t(0.975, 2)
    half = lambda v: t95_2 * (sum((u - sum(v) / 3) ** 2 for u in v) / 2) ** 0.5 / 3**0.5  # noqa: E731
    mean = lambda v: sum(v) / 3  # noqa: E731
    cols = {c: [mean(v[x]) for x in snr] for c, v in ((ALT, alt), ("HAMMING (HC)", hc))}
    cols.update({f"{c}_CI95": [half(v[x]) for x in snr]
                 for c, v in ((ALT, alt), ("HAMMING (HC)", hc))})  # fmt: skip
    data = tmp_path / "Data"
    write_table(data / "awgn_grid_world.csv", "SNR", snr, cols)
    below = f"{ALT} below HAMMING (HC) at 0 and 3 dB (AWGN)"
    # unpaired at 3 dB: 0.07 below, against hypot(0.224, 0.248) = 0.334
    claim = {c.claim: c for c in evaluate_claims(tmp_path)}[below]
    assert claim.status == "FAIL" and "fails at 0, 3" in claim.ours
    assert "paired" not in claim.ours
    # paired: differences -0.20 (sd 0) at 0 dB, -0.06 / -0.07 / -0.08 at 3 dB: half-width
    # t95_2 * 0.01 / sqrt(3) = 0.025 < 0.07
    write_seed_table(data / "awgn_grid_world_seeds.csv", "SNR", rows)
    claim = {c.claim: c for c in evaluate_claims(tmp_path)}[below]
    assert claim.status == "PASS", claim.ours
    assert "2 of 2 intervals paired by seed" in claim.ours
    # a table whose seeds are not the CSV's (seed 2 rerun with other values): unpaired again
    write_seed_table(data / "awgn_grid_world_seeds.csv", "SNR",
                     [r._replace(value=r.value + 0.5) for r in rows if r.seed == 2])  # fmt: skip
    claim = {c.claim: c for c in evaluate_claims(tmp_path)}[below]
    assert claim.status == "FAIL" and "paired" not in claim.ours
    # one column with a seed the other lacks: unpaired
    (data / "awgn_grid_world_seeds.csv").unlink()
    write_seed_table(data / "awgn_grid_world_seeds.csv", "SNR",
                     [r for r in rows if not (r.column == ALT and r.seed == 2)])  # fmt: skip
    claim = {c.claim: c for c in evaluate_claims(tmp_path)}[below]
    assert claim.status == "FAIL" and "paired" not in claim.ours
    # a garbled table is noted and ignored
    (data / "awgn_grid_world_seeds.csv").write_text("garbage\n")
    notes: list[str] = []
    claim = {c.claim: c for c in evaluate_claims(tmp_path, notes.append)}[below]
    assert claim.status == "FAIL" and any("awgn_grid_world_seeds.csv" in n for n in notes)


def test_the_real_alternating_column_is_checked_against_the_binary_one(tmp_path):
    """REAL (CTDE, FAST SCOUT, ALTERNATING) gets the AWGN targets of a learned opt-in column
    and, where the run has its BINARY twin, BINARY's "REAL no worse than BINARY at 0 and 3 dB"
    against that twin (not against the paper's BINARY)."""
    real = "REAL (CTDE, FAST SCOUT, ALTERNATING)"
    snr = [0.0, 3.0, 15.0]
    ci = [0.05] * len(snr)  # the difference's half-width: 0.0707
    cols = {"HAMMING (HC)": [3.58, 2.67, 2.38], "LB": [2.375] * 3, real: [3.20, 2.70, 2.38],
            f"{real}_CI95": ci, "BINARY": [9.0, 9.0, 9.0], "BINARY_CI95": ci}  # fmt: skip
    write_table(tmp_path / "Data" / "awgn_grid_world.csv", "SNR", snr, cols)
    name = f"{real} no worse than {ALT} at 0 and 3 dB"
    claims = {c.claim: c for c in evaluate_claims(tmp_path)}
    assert f"{real} below HAMMING (HC) at 0 and 3 dB (AWGN)" in claims
    assert name not in claims  # no BINARY twin in the run
    # the twin: 3.20 is 0.10 below 3.30 at 0 dB; 2.70 is 0.10 above 2.60 at 3 dB, beyond 0.0707
    cols.update({ALT: [3.30, 2.60, 2.38], f"{ALT}_CI95": ci})
    write_table(tmp_path / "Data" / "awgn_grid_world.csv", "SNR", snr, cols)
    claims = {c.claim: c for c in evaluate_claims(tmp_path)}
    assert claims[name].status == "FAIL" and "fails at 3" in claims[name].ours
    assert claims["REAL no worse than BINARY at 0 and 3 dB"].status == "NOT RUN"  # no REAL


def test_a_learned_opt_in_column_gets_the_bursty_and_bandwidth_targets(tmp_path):
    """BINARY's bursty-noise target (no worse than HAMMING (HC) at every SNR of every
    bn_grid_world panel) and its M = 10 target (below its own M = 7 values at 0 and 3 dB) are
    checked for a learned opt-in column that the run has in those CSVs, and only then."""
    snr = [0.0, 3.0, 6.0]
    ci = [0.05] * len(snr)  # the difference's half-width: 0.0707
    hc = {"HAMMING (HC)": [4.0, 3.0, 2.5], "HAMMING (HC)_CI95": ci}
    bursty = f"{ALT} no worse than HAMMING (HC) at every SNR (bursty noise)"
    m10 = f"{ALT} with M = 10 below M = 7 at 0 and 3 dB"
    write_table(tmp_path / "Data" / "awgn_grid_world.csv", "SNR", snr,
                {**hc, ALT: [3.6, 2.9, 2.45], f"{ALT}_CI95": ci})  # fmt: skip
    claims = {c.claim: c for c in evaluate_claims(tmp_path)}
    assert bursty not in claims and m10 not in claims  # no bn or M = 10 CSV with the column

    # p_b = 0.1: within the interval of HC everywhere (+0.05 < 0.0707); p_b = 0.2, delta = 0:
    # 0.1 above at 6 dB, beyond it
    for name, alt in (("bn_grid_world_p01.csv", [4.05, 3.0, 2.5]),
                      ("bn_grid_world_noisy_p01.csv", [3.9, 3.05, 2.5]),
                      ("bn_grid_world_p02.csv", [4.0, 3.0, 2.6]),
                      ("bn_grid_world_noisy_p02.csv", [3.5, 2.8, 2.4])):  # fmt: skip
        write_table(tmp_path / "Data" / name, "SNR", snr, {**hc, ALT: alt, f"{ALT}_CI95": ci})
    # 0 dB: 3.45 is 0.15 below M = 7's 3.6 (beyond 0.0707); 3 dB: 2.85 only 0.05 below
    write_table(tmp_path / "Data" / "awgn_grid_world_m10.csv", "SNR", snr,
                {ALT: [3.45, 2.85, 2.3], f"{ALT}_CI95": ci})  # fmt: skip
    claims = {c.claim: c for c in evaluate_claims(tmp_path)}
    assert claims[bursty].status == "FAIL" and claims[bursty].beyond
    assert "bn_grid_world_p02.csv: +1.3% on average, fails at 6" in claims[bursty].ours
    assert "bn_grid_world_p01.csv: +0.4% on average; " in claims[bursty].ours
    assert "fails at" not in claims[bursty].ours.split("bn_grid_world_p02.csv")[0]
    assert claims[m10].status == "FAIL"
    assert "M=10 vs M=7: -2.9% on average, fails at 3" in claims[m10].ours

    write_table(tmp_path / "Data" / "awgn_grid_world_m10.csv", "SNR", snr,
                {ALT: [3.45, 2.75, 2.3], f"{ALT}_CI95": ci})  # fmt: skip
    write_table(tmp_path / "Data" / "bn_grid_world_p02.csv", "SNR", snr,
                {**hc, ALT: [4.0, 3.0, 2.55], f"{ALT}_CI95": ci})  # fmt: skip
    claims = {c.claim: c for c in evaluate_claims(tmp_path)}
    assert claims[m10].status == "PASS" and claims[bursty].status == "PASS"


def _coding_out(tmp_path: Path) -> Path:
    """A gains file with both readings and a ch_coding_awgn.csv with HAMMING and SP59."""
    data = tmp_path / "Data"
    # SP59 a factor 10 below HAMMING at every SNR: ratio cap 10 dB; horizontal cap 1 dB (both
    # curves fall a decade per dB, so SP59 reaches HAMMING's BLERs 1 dB earlier).
    write_table(data / "ch_coding_awgn.csv", "SNR", [0.0, 1.0, 2.0, 3.0],
                {"HAMMING": [0.5, 0.05, 0.005, 0.0005],
                 "SP59": [0.05, 0.005, 0.0005, 0.00005]})  # fmt: skip
    (data / "ch_coding_gains.csv").write_text(
        "FILE,COLUMN,GAIN_OVER_HAMMING_DB,GAIN_BLER_RATIO_DB,GAIN_BLER_RATIO_DB_CI95,"
        "GAP_TO_SP59_DB,GAP_TO_AE_DB\n"
        "ch_coding_awgn.csv,DDPG,0.800,1.100,0.030,0.200,nan\n"  # ratio within 0.25 of 1.24
        "ch_coding_awgn.csv,REINFORCE,0.900,2.600,0.030,0.100,nan\n"  # ratio within 0.25 of 2.58
        "ch_coding_awgn.csv,A2C,0.950,3.200,nan,0.050,nan\n"  # ratio 0.50 below 3.70
    )
    return tmp_path


def test_each_reading_of_the_gain_has_its_own_claims(tmp_path):
    claims = evaluate_claims(_coding_out(tmp_path))
    hz = "average gain over Hamming(7,4) is the paper's, horizontal reading"
    ratio = "average gain over Hamming(7,4) is the paper's, BLER-ratio reading"
    assert _status(claims, f"DDPG's {hz}") == "FAIL"  # 0.80 against 1.24: 0.44 > 0.25
    assert _status(claims, f"REINFORCE's {hz}") == "FAIL"
    assert _status(claims, f"DDPG's {ratio}") == "PASS"  # 1.10 against 1.24
    assert _status(claims, f"REINFORCE's {ratio}") == "PASS"
    assert _status(claims, f"A2C's {ratio}") == "FAIL"  # 3.20 against 3.70
    (row,) = [c for c in claims if c.claim.startswith(f"REINFORCE's {ratio}")]
    assert "+2.60 ± 0.03 dB (ours − paper +0.02 dB; SP59 +10.00 dB)" in row.ours
    assert not row.beyond and "GAIN_BLER_RATIO_DB" in row.data
    (row,) = [c for c in claims if c.claim.startswith(f"A2C's {ratio}")]
    assert row.ours.startswith("+3.20 dB (")  # no half-width: none shown
    # The ranking holds under both readings.
    assert _status(claims, "A2C beats REINFORCE beats DDPG") == "PASS"


def test_sp59_caps_the_gain_only_under_the_horizontal_reading(tmp_path):
    claims = evaluate_claims(_coding_out(tmp_path))
    (hz,) = [c for c in claims if c.claim.startswith("Under the horizontal reading")]
    (ratio,) = [c for c in claims if c.claim.startswith("Under the BLER-ratio reading")]
    assert hz.beyond and ratio.beyond
    assert hz.status == "FAIL" and "SP59's gain over HAMMING +1.00 dB" in hz.ours
    assert "DDPG, REINFORCE, A2C above the cap" in hz.ours
    assert ratio.status == "PASS" and "+10.00 dB" in ratio.ours


def test_a_gains_file_without_the_ratio_reading_leaves_its_claims_not_run(tmp_path):
    claims = evaluate_claims(_out(tmp_path))  # the old header: horizontal reading only
    ratio = "average gain over Hamming(7,4) is the paper's, BLER-ratio reading"
    for col in ("DDPG", "REINFORCE", "A2C"):
        assert _status(claims, f"{col}'s {ratio}") == "NOT RUN"
    hz = "average gain over Hamming(7,4) is the paper's, horizontal reading"
    assert _status(claims, f"DDPG's {hz}") == "PASS"  # 1.00 against 1.24: within 0.25
    assert _status(claims, f"A2C's {hz}") == "FAIL"  # 2.00 against 3.70
    assert _status(claims, "Under the horizontal reading") == "NOT RUN"  # no ch_coding_awgn.csv


def test_the_bursty_noise_target_needs_every_snr_below_hamming_and_the_ae_gap(tmp_path):
    data = tmp_path / "Data"
    per = "A2C (PER SNR)"
    for file in ("ch_coding_bn01.csv", "ch_coding_bn02.csv"):
        cols = {"HAMMING": [0.30, 0.044], "A2C": [0.26, 0.056], per: [0.25, 0.040]}
        cols |= {f"{c}_CI95": [0.002, 0.001] for c in list(cols)}
        write_table(data / file, "SNR", [0.0, 5.0], cols)
    (data / "ch_coding_gains.csv").write_text(
        "FILE,COLUMN,GAIN_OVER_HAMMING_DB,GAIN_BLER_RATIO_DB,GAIN_BLER_RATIO_DB_CI95,"
        "GAP_TO_SP59_DB,GAP_TO_AE_DB\n"
        "ch_coding_bn01.csv,A2C,0.2,0.2,0.03,nan,0.10\n"
        "ch_coding_bn02.csv,A2C,0.2,0.2,0.03,nan,0.10\n"
        "ch_coding_bn01.csv,A2C (PER SNR),0.4,0.6,0.03,nan,0.01\n"
        "ch_coding_bn02.csv,A2C (PER SNR),0.2,0.2,0.03,nan,0.21\n"
    )
    claims = evaluate_claims(tmp_path)
    target = "below HAMMING at every SNR, within 0.2 dB of AE (bursty noise)"
    (a2c,) = [c for c in claims if c.claim == f"A2C {target}"]
    assert a2c.status == "FAIL" and a2c.beyond  # above HAMMING at 5 dB
    assert "below at 1/2 SNRs (1 beyond the intervals)" in a2c.ours
    # every SNR below, but 0.21 dB from AE at p_b = 0.2
    assert _status(claims, f"{per} {target}") == "FAIL"
    text = (data / "ch_coding_gains.csv").read_text().replace("nan,0.21", "nan,0.19")
    (data / "ch_coding_gains.csv").write_text(text)
    assert _status(evaluate_claims(tmp_path), f"{per} {target}") == "PASS"
    (data / "ch_coding_bn02.csv").unlink()  # one p_b left: judged on what ran
    assert _status(evaluate_claims(tmp_path), f"{per} {target}") == "PASS"
