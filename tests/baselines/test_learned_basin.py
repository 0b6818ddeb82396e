"""The claim of studies/README.md, "Joint moves from the learned teams": exact joint descent, its
joint moves included, from an archived alternating team ends above the guide's exact best
response to a plain Hamming(7,4) decoder (exact values, so the comparisons are exact)."""

from pathlib import Path

from effcomm.baselines.joint_opt import _Model, evaluate_joint, hamming_decoder, joint_descent

ROOT = Path(__file__).resolve().parents[2]
RUNS = (ROOT / "archive/bsc_grid_world_default/runs/bsc_grid_world"
        / "binary_ctde_fast_scout_alternating")  # fmt: skip


def test_joint_moves_from_the_learned_team_at_p_e_02_stop_above_word_hc(load_study):
    tables = load_study("joint_gap").tables  # a run folder read into exact tables
    policy, decoder, p_e, _ = tables(RUNS / "default-s2/row4")  # p_e = 0.2, the quickest
    assert p_e == 0.2
    learned = _Model(p_e, 0.0, 8, 7).mean(evaluate_joint(policy, decoder, p_e))
    alternation = joint_descent(decoder, p_e, policy=policy, joint_moves=False).mean_steps
    descent = joint_descent(decoder, p_e, policy=policy)
    word_hc = joint_descent(hamming_decoder(), p_e, max_rounds=1, joint_moves=False,
                            scout_steps=False).mean_steps  # fmt: skip
    assert descent.mean_steps <= alternation < learned
    # studies/README.md's table: 4.430 (alternation ends there too) against WORD (HC) 4.366
    assert descent.mean_steps > word_hc * 1.01
