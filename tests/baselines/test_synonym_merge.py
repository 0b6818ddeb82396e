"""studies/synonym_merge.py: merging a learned code's synonyms, and the claim studies/README.md
makes with it on an archived team (exact values, so equalities are exact)."""

from pathlib import Path

import numpy as np

from effcomm.baselines.joint_opt import _Model, evaluate_joint, joint_descent

ROOT = Path(__file__).resolve().parents[2]
TEAM = (ROOT / "archive/bsc_grid_world_default/runs/bsc_grid_world"
        / "binary_ctde_fast_scout_alternating/default-s0/row2")  # fmt: skip


def test_merging_keeps_one_word_per_meaning_the_most_sent(load_study):
    study = load_study("synonym_merge")
    decoder = np.zeros(128, dtype=np.int64)
    decoder[[1, 2, 3]] = 5  # three words read as move 5, one (0) as move 0
    policy = np.array([[1, 1, 2], [3, 0, 1]])  # word 1 sent most among move 5's words
    merged = study.merge_synonyms(policy, decoder)
    assert merged.tolist() == [[1, 1, 1], [1, 0, 1]]
    # words 0 and 1 differ in one bit and mean different moves; 1, 2, 3 share a meaning
    assert study.min_distance(policy, decoder) == 1
    assert study.min_distance(np.array([[3, 3]]), decoder) == 99  # one meaning: no pair


def test_the_archived_team_at_p_e_01_alternates_to_the_same_point_merged_or_not(load_study):
    study = load_study("synonym_merge")
    policy, decoder, p_e, _ = study.tables(TEAM)
    merged = study.merge_synonyms(policy, decoder)
    model = _Model(p_e, 0.0, 8, 7)
    learned = model.mean(evaluate_joint(policy, decoder, p_e))
    assert abs(model.mean(evaluate_joint(merged, decoder, p_e)) / learned - 1) < 0.004
    a = joint_descent(decoder, p_e, policy=policy, joint_moves=False).mean_steps
    b = joint_descent(decoder, p_e, policy=merged, joint_moves=False).mean_steps
    assert a == b < learned
    assert study.min_distance(merged, decoder) == 1
