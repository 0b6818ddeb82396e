"""Baselines that need no learning: exact grid-world solutions, separation schemes, Hamming BLER."""

from effcomm.baselines.bler import hamming_bler, simulate_bler
from effcomm.baselines.grid_optimal import (
    GridSolution,
    lower_bound,
    next_cell_table,
    optimal_policy,
    shortest_path_steps,
    value_iteration,
)
from effcomm.baselines.separation import HammingSeparation, optimal_separation

__all__ = [
    "GridSolution",
    "HammingSeparation",
    "hamming_bler",
    "lower_bound",
    "next_cell_table",
    "optimal_policy",
    "optimal_separation",
    "shortest_path_steps",
    "simulate_bler",
    "value_iteration",
]
