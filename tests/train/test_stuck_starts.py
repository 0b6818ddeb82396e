"""The claim of docs/results.md (awgn_grid_world, the alternating column, five seeds): the one
episode at t_max of seed 1's 18 dB team comes from a start it never leaves, and its 15 dB
neighbour has none. ``studies/stuck_starts.py`` plays every start; one greedy episode per start
finds it here (with 10 per start the study finds it at t_max in all 10)."""

from pathlib import Path

from effcomm.train.guided_robot.run_folder import load_trained

ROOT = Path(__file__).resolve().parents[2]
RUNS = (ROOT / "archive/awgn_grid_world_default/runs/awgn_grid_world"
        / "binary_ctde_fast_scout_alternating/default-s1")  # fmt: skip


def test_seed_1_at_18_db_has_one_stuck_start_and_15_db_none(load_study):
    study = load_study("stuck_starts")
    agent = load_trained(RUNS / "row6").agent  # 18 dB
    share = study.truncated_share(agent, repeats=1, seed=0)
    assert share.shape == (64, 64)
    assert bool(share.diagonal().isnan().all())  # treasure on the scout: not a start
    stuck = (share.nan_to_num(0.0) > 0).nonzero().tolist()
    assert stuck == [[5, 15]]  # treasure (0, 5), scout (1, 7): cells x * 8 + y
    assert share[5, 15] == 1.0
    # the guide's best word there is read as a move off the grid (studies/README.md)
    assert "read as move [-2, -2], word 64 " in study.trace(agent, 5, 15)  # best word, then 2nd
    neighbour = study.truncated_share(load_trained(RUNS / "row5").agent, repeats=1, seed=0)  # 15 dB
    assert int((neighbour.nan_to_num(0.0) > 0).sum()) == 0
