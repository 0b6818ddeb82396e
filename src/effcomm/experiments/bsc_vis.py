"""The bsc_vis figure: one episode of separate learning (HC) and one of joint learning (BINARY),
M = 7, BSC p_e = 0.2, delta = 0, from the same start: the grid, the scout's path, and per step
the codeword sent, the word received (bit errors marked) and the move taken.

The agents are the bsc_grid_world ones: the BINARY member at p_e = 0.2 and the noiseless DQN of
``OUT/runs/noiseless_dqn/`` are loaded when a bsc_grid_world run of the same fidelity and seed
left them in ``OUT``, and trained otherwise (one member, the same config as in the sweep).

The episode shown: the first evaluation seed (0, 1, ...) whose start is at least 3 moves from the
treasure, in which the separate scheme's scout receives a word with 2 or more bit errors (the case
the paper illustrates), and in which both episodes take at most 10 steps (legibility). The same
seed gives the two schemes the same start; their channel noise is drawn from the same stream, so
the first step's error pattern is shared.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import torch

from effcomm.baselines.grid_optimal import shortest_path_steps
from effcomm.baselines.separation import HammingSeparation
from effcomm.channels import BSC
from effcomm.codes import hc_mapping
from effcomm.envs import GuidedRobotVecEnv
from effcomm.envs.guided_robot import MOVES
from effcomm.experiments.grid_columns import noiseless_tables, train_joint_rows
from effcomm.experiments.registry import REGISTRY
from effcomm.experiments.tasks import GRID_L, GRID_T_MAX, Task, run_dir
from effcomm.fidelity import get_fidelity
from effcomm.io import atomic_write
from effcomm.play import EpisodeTrace, render_episode, trace_episode
from effcomm.runs import is_finished
from effcomm.train.guided_robot import load_trained

__all__ = ["VIS_P_E", "VisResult", "pick_episode", "plot_bsc_vis", "reproduce_bsc_vis"]

VIS_P_E = 0.2
_MIN_START_STEPS = 3
_MAX_SEEDS = 500
_MAX_STEPS = 10  # longer episodes clutter the drawing


@dataclass
class VisResult:
    png_path: Path
    text_path: Path
    seed: int
    notes: list[str]


def _errors(trace: EpisodeTrace) -> list[int]:
    return [int((torch.sign(s.received) != torch.sign(s.sent)).sum()) for s in trace.steps]


def _env(seed: int) -> GuidedRobotVecEnv:
    return GuidedRobotVecEnv(
        1, L=GRID_L, delta=0.0, t_max=GRID_T_MAX, M=7, channel=BSC(VIS_P_E), seed=seed
    )


def pick_episode(separate, joint, max_seeds: int = _MAX_SEEDS):
    """``(seed, separate_trace, joint_trace)`` of the first seed meeting the module's rule (or
    the last seed tried if none does)."""
    dist = shortest_path_steps(GRID_L)
    for seed in range(max_seeds):
        env = _env(seed)
        env.reset()
        start = int(dist[int(env.scout_cell[0]), int(env.treasure_cell[0])])
        sep = trace_episode(separate, env)
        if start >= _MIN_START_STEPS and max(_errors(sep)) >= 2 and len(sep.steps) <= _MAX_STEPS:
            env = _env(seed)
            env.reset()
            joint_trace = trace_episode(joint, env)
            if len(joint_trace.steps) <= _MAX_STEPS:
                return seed, sep, joint_trace
    env = _env(seed)
    env.reset()
    return seed, sep, trace_episode(joint, env)  # none met the rule: the last seed tried


def _move(i: int) -> tuple[int, int]:
    return tuple(int(v) for v in MOVES[i].tolist())  # type: ignore[return-value]


def _bits(x: torch.Tensor) -> str:
    return "".join("0" if v > 0 else "1" for v in x.tolist())


def _panel(ax, trace: EpisodeTrace, title: str, L: int) -> None:
    """Grid with the origin at the top left (as the paper), the path, and the step table."""
    ax.set_xlim(-0.5, L - 0.5)
    ax.set_ylim(L - 0.5, -0.5)
    ax.set_xticks(range(L))
    ax.set_yticks(range(L))
    ax.set_xticks([v - 0.5 for v in range(L + 1)], minor=True)
    ax.set_yticks([v - 0.5 for v in range(L + 1)], minor=True)
    ax.grid(which="minor", color="0.8", lw=0.6)
    ax.tick_params(which="minor", length=0)
    ax.set_aspect("equal")
    tx, ty = trace.treasure
    ax.plot(tx, ty, marker="*", ms=18, color="gold", mec="black", zorder=3)
    pts = [s.scout for s in trace.steps] + [trace.final]
    for i, s in enumerate(trace.steps):
        (x0, y0), (x1, y1) = pts[i], pts[i + 1]
        bad = s.intended is not None and s.intended != s.move
        colour = "tab:red" if bad else "tab:blue"
        if (x0, y0) == (x1, y1):  # a move off the grid leaves the scout in place
            ax.plot(x0, y0, "x", ms=9, mew=2, color=colour, zorder=4)
            xm, ym = x0 + 0.25, y0 + 0.25
        else:
            ax.annotate("", (x1, y1), (x0, y0),
                        arrowprops={"arrowstyle": "->", "lw": 2, "color": colour})  # fmt: skip
            xm, ym = (x0 + x1) / 2, (y0 + y1) / 2
        ax.text(
            xm,
            ym,
            str(i + 1),
            fontsize=8,
            ha="center",
            va="center",
            zorder=5,
            bbox={"boxstyle": "circle,pad=0.15", "fc": "white", "ec": colour, "lw": 0.8},
        )
    sx, sy = pts[0]
    ax.plot(sx, sy, "o", ms=10, color="tab:blue", zorder=3)
    ax.set_title(title, fontsize=10)
    rows = []
    for i, (s, e) in enumerate(zip(trace.steps, _errors(trace), strict=True)):
        meant = "" if s.intended is None else str(_move(s.intended))
        rows.append(
            [str(i + 1), _bits(s.sent), _bits(s.received), str(e), meant, str(_move(s.move))]
        )
    header = ["step", "sent", "received", "errors", "meant", "move"]
    if all(s.intended is None for s in trace.steps):
        header, rows = header[:4] + header[5:], [r[:4] + r[5:] for r in rows]
    table = ax.table(cellText=rows[:12], colLabels=header, loc="bottom", bbox=[0, -0.75, 1, 0.6])
    table.auto_set_font_size(False)
    table.set_fontsize(8)
    for (r, c), cell in table.get_celld().items():
        if r > 0 and header[c] == "errors" and rows[r - 1][c] != "0":
            cell.set_facecolor("#fde0dd")


def plot_bsc_vis(separate: EpisodeTrace, joint: EpisodeTrace, path: str | Path) -> Path:
    """Two panels (separate HC | joint BINARY), written atomically to ``path``."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 7))
    _panel(axes[0], separate, f"Separate learning and communication (HC): "
           f"{len(separate.steps)} steps", GRID_L)  # fmt: skip
    _panel(axes[1], joint, f"Joint learning and communication (BINARY): "
           f"{len(joint.steps)} steps", GRID_L)  # fmt: skip
    fig.suptitle(f"M = 7 uses of a BSC, p_e = {VIS_P_E:g}, delta = 0 (origin top left; "
                 "red arrow: decoded move differs from the one meant)", fontsize=10)  # fmt: skip
    fig.subplots_adjust(top=0.93, bottom=0.3, wspace=0.25)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, lambda tmp: fig.savefig(tmp, format="png", dpi=120))
    plt.close(fig)
    return path


def _agents(out: Path, fidelity_name: str, seed: int, device: str):
    """The bsc_grid_world BINARY member at p_e = 0.2 and the noiseless DQN (loaded or trained)."""
    grid = REGISTRY["bsc_grid_world"]
    csv = next(c for c in grid.csvs if c.delta == 0.0)
    col = next(c for c in csv.columns if c.kind == "BINARY")
    row = list(csv.points).index(VIS_P_E)
    task = Task(csv, col, (row,), seed, get_fidelity(fidelity_name), device, str(out))
    folder = run_dir(task) / f"row{row}"
    notes = []
    if is_finished(folder):
        joint = load_trained(folder).agent
        notes.append(f"joint agent loaded from {folder}")
    else:
        joint = train_joint_rows(task)[0]
        notes.append(f"joint agent trained for this figure (no finished run in {folder})")
    separate = HammingSeparation(noiseless_tables(task), hc_mapping())
    return separate, joint, notes


def reproduce_bsc_vis(
    out: str | Path, fidelity: str = "quick", seed: int = 0, device: str = "cpu"
) -> VisResult:
    """Write ``OUT/figures/bsc_vis.png`` and the episodes as text in ``OUT/Data/bsc_vis.txt``."""
    out = Path(out)
    separate, joint, notes = _agents(out, fidelity, seed, device)
    ep_seed, sep, jnt = pick_episode(separate, joint)
    png = plot_bsc_vis(sep, jnt, out / "figures" / "bsc_vis.png")
    text = (
        f"bsc_vis: M = 7, BSC p_e = {VIS_P_E:g}, delta = 0, episode seed {ep_seed}\n\n"
        "Separate learning and communication (HC)\n" + render_episode(sep, GRID_L)
        + "\n\nJoint learning and communication (BINARY)\n" + render_episode(jnt, GRID_L) + "\n"
    )  # fmt: skip
    txt = out / "Data" / "bsc_vis.txt"
    txt.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(txt, lambda tmp: tmp.write_text(text))
    return VisResult(png, txt, ep_seed, [*notes, f"episodes as text: {txt}"])
