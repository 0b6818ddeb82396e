"""Baselines that need no learning: exact grid-world solutions, separation schemes, Hamming BLER,
and the model-based joint reference JOINT OPT."""

from effcomm.baselines.bler import hamming_bler, simulate_bler
from effcomm.baselines.grid_optimal import (
    GridSolution,
    lower_bound,
    next_cell_table,
    optimal_policy,
    shortest_path_steps,
    value_iteration,
)
from effcomm.baselines.joint_opt import (
    JointOptimum,
    JointSolution,
    bsc_word_channel,
    evaluate_joint,
    hamming_decoder,
    joint_descent,
    joint_optimum,
    opt_hc_words,
    random_decoder,
)
from effcomm.baselines.separation import HammingSeparation, optimal_separation

__all__ = [
    "GridSolution",
    "HammingSeparation",
    "JointOptimum",
    "JointSolution",
    "bsc_word_channel",
    "evaluate_joint",
    "hamming_bler",
    "hamming_decoder",
    "joint_descent",
    "joint_optimum",
    "lower_bound",
    "next_cell_table",
    "opt_hc_words",
    "optimal_policy",
    "optimal_separation",
    "random_decoder",
    "shortest_path_steps",
    "simulate_bler",
    "value_iteration",
]
