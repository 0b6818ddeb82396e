"""Text rendering of guided-robot episodes: the grid, the path, and per step the codeword sent
and received and the move taken (the basis of the bsc_vis figure).

Works with a one-member :class:`~effcomm.train.guided_robot.TrainedJoint` (joint learning) and a
:class:`~effcomm.baselines.HammingSeparation` (separate learning, OPT or HAMMING).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from effcomm.envs.guided_robot import MOVES, GuidedRobotVecEnv

__all__ = ["EpisodeTrace", "StepTrace", "play_episodes", "render_episode", "trace_episode"]


@dataclass(frozen=True)
class StepTrace:
    """One step: positions before the move, the message sent ``[M]``, received ``[M]``, the
    move taken and (separation only) the move the guide meant."""

    scout: tuple[int, int]
    sent: Tensor
    received: Tensor
    move: int
    intended: int | None


@dataclass(frozen=True)
class EpisodeTrace:
    treasure: tuple[int, int]
    steps: list[StepTrace]
    final: tuple[int, int]
    reached: bool


def _chain(agent, env: GuidedRobotVecEnv) -> tuple[Tensor, Tensor, Tensor, Tensor | None]:
    """Message, channel output, move (and intended move) of one step: each ``[1, ...]``."""
    if hasattr(agent, "encode") and hasattr(agent, "decode") and hasattr(agent, "moves"):
        intended = agent.moves(env)
        sent = agent.encode(intended)
        received = env.transmit(sent)
        return sent, received, agent.decode(received), intended
    sent = agent.message(env)
    received = env.transmit(sent)
    return sent, received, agent.decode(received), None


def trace_episode(agent, env: GuidedRobotVecEnv) -> EpisodeTrace:
    """Play one greedy episode in a one-env ``env`` (from its current state) and record it."""
    if env.num_envs != 1:
        raise ValueError(f"trace_episode needs an env with num_envs=1, got {env.num_envs}")
    treasure = tuple(int(v) for v in env.treasure_pos[0])
    steps: list[StepTrace] = []
    reached = False
    for _ in range(env.t_max):
        scout = tuple(int(v) for v in env.scout_pos[0])
        sent, received, move, intended = _chain(agent, env)
        _, _, term, trunc, info = env.step(move)
        steps.append(
            StepTrace(scout, sent[0].cpu(), received[0].cpu(), int(move[0]),
                      None if intended is None else int(intended[0]))
        )  # fmt: skip
        if bool(term[0]) or bool(trunc[0]):
            reached = bool(term[0])
            final_cell = info["final_observation"][0, : env.L * env.L].argmax()
            final = (int(final_cell) // env.L, int(final_cell) % env.L)
            return EpisodeTrace(treasure, steps, final, reached)
    raise RuntimeError("episode did not end within t_max")  # unreachable: truncation ends it


def _word(x: Tensor) -> str:
    """``+-1`` words as bits (0 for +1), real words as numbers."""
    if bool(((x == 1) | (x == -1)).all()):
        return "".join("0" if v > 0 else "1" for v in x.tolist())
    return " ".join(f"{v:+.2f}" for v in x.tolist())


def render_episode(trace: EpisodeTrace, L: int) -> str:
    """The grid (``T`` treasure, ``0..9``/letters the scout's position before each step, ``*``
    the final position) and a table of the steps."""
    grid = [["." for _ in range(L)] for _ in range(L)]
    marks = "0123456789abcdefghijklmnopqrstuvwxyz"
    for i, s in enumerate(trace.steps):
        x, y = s.scout
        grid[x][y] = marks[i] if i < len(marks) else "+"
    fx, fy = trace.final
    grid[fx][fy] = "*"
    tx, ty = trace.treasure
    grid[tx][ty] = "T"
    # Rows are y from top (L-1) to bottom (0), columns x, so moves read as on paper.
    lines = ["   " + "".join(f"{x:>2}" for x in range(L))]
    for y in range(L - 1, -1, -1):
        lines.append(f"{y:>2} " + "".join(f"{grid[x][y]:>2}" for x in range(L)))
    lines.append(
        f"treasure {trace.treasure}, {len(trace.steps)} steps, "
        f"{'reached' if trace.reached else 'not reached (t_max)'}"
    )
    lines.append("step  scout    sent     received  errors  move")
    for i, s in enumerate(trace.steps):
        errors = int((torch.sign(s.received) != torch.sign(s.sent)).sum())
        mv = tuple(MOVES[s.move].tolist())
        extra = ""
        if s.intended is not None and s.intended != s.move:
            extra = f"  (meant {tuple(MOVES[s.intended].tolist())})"
        lines.append(
            f"{i:>4}  {s.scout!s:<7}  {_word(s.sent):<7}  {_word(s.received):<8}  "
            f"{errors:>6}  {mv}{extra}"
        )
    return "\n".join(lines)


def play_episodes(agent, env: GuidedRobotVecEnv, episodes: int = 3) -> str:
    """Render ``episodes`` consecutive greedy episodes of ``agent`` in a one-env ``env``."""
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes!r}")
    env.reset()
    out = []
    for e in range(episodes):
        trace = trace_episode(agent, env)  # the env auto-resets after the episode
        out.append(f"episode {e + 1}\n" + render_episode(trace, env.L))
    return "\n\n".join(out)
