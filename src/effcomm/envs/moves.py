"""The guided robot's action set and transition-noise displacements (paper, Section "Guided Robot
with Point-to-Point Communications"), as plain data shared by the env, the codes and the
baselines."""

from __future__ import annotations

__all__ = ["MOVE_LIST", "NEIGHBOUR_LIST"]

#: The scout's 16 moves ``(dx, dy)`` in the paper's order; a move's index is the scout's action.
MOVE_LIST: tuple[tuple[int, int], ...] = (
    (1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, 1), (-1, -1), (1, -1),
    (2, 0), (-2, 0), (0, 2), (0, -2), (2, 2), (-2, 2), (-2, -2), (2, -2),
)  # fmt: skip

#: The 8 transition-noise displacements ``z`` in the paper's order.
NEIGHBOUR_LIST: tuple[tuple[int, int], ...] = (
    (1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (0, -1), (-1, -1), (1, -1),
)  # fmt: skip
