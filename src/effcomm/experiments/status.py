"""``effcomm status OUT``: how far the sweep recorded in ``OUT/sweep.json`` has got."""

from __future__ import annotations

import shlex
from dataclasses import dataclass, field
from pathlib import Path

from effcomm.experiments.store import PointState, corrupt_shared_runs, point_state
from effcomm.experiments.sweep import SWEEP_FILE, load_sweep

__all__ = ["STATES", "SweepStatus", "format_status", "sweep_status"]

#: the order in which states are reported.
STATES = ("done", "running", "failed", "corrupt", "interrupted", "stale", "missing")


@dataclass
class SweepStatus:
    """Every planned task of a sweep folder with its :class:`PointState`.

    Attributes:
        out: the sweep folder.
        points: ``(key, label, rows, state)`` per task; ``key`` is its folder under ``out``.
        commands: the commands that planned the sweep's tasks.
        corrupt_shared: one line per shared run folder (a noiseless DQN) that does not load.
    """

    out: Path
    points: list[tuple[str, str, int, PointState]] = field(default_factory=list)
    commands: list[list[str]] = field(default_factory=list)
    corrupt_shared: list[str] = field(default_factory=list)

    def count(self, state: str) -> int:
        """Points (rows of tasks) in ``state``."""
        return sum(rows for _, _, rows, s in self.points if s.state == state)

    @property
    def total(self) -> int:
        return sum(rows for _, _, rows, _ in self.points)


def sweep_status(out: str | Path) -> SweepStatus:
    """Classify every task recorded in ``OUT/sweep.json``.

    Raises:
        UsageError: ``out`` holds no sweep record.
    """
    from effcomm.errors import UsageError

    out = Path(out)
    data = load_sweep(out)
    if not data:
        raise UsageError(f"{out} has no readable {SWEEP_FILE}: not a sweep folder of effcomm")
    status = SweepStatus(out, commands=list(data.get("commands", [])))
    for key, entry in sorted(data["tasks"].items()):
        where = f"{out / SWEEP_FILE}: task {key!r}"
        if not _inside(out, key):
            raise UsageError(f"{where} points outside {out}: not a sweep record of effcomm")
        if not isinstance(entry, dict) or not isinstance(entry.get("config_hash"), str):
            raise UsageError(f"{where} has no config_hash: not a sweep record of effcomm")
        try:
            rows = int(entry.get("rows", 1))
        except (TypeError, ValueError):
            raise UsageError(f"{where} has a bad rows count {entry.get('rows')!r}") from None
        state = point_state(out / key, entry["config_hash"])
        status.points.append((key, str(entry.get("label", key)), rows, state))
    status.corrupt_shared = corrupt_shared_runs(out)
    return status


def _inside(out: Path, key: str) -> bool:
    """True when ``key`` is a relative path that stays inside ``out`` (no ``..``, no link out)."""
    rel = Path(key)
    if not key or rel.is_absolute() or ".." in rel.parts:
        return False
    root = out.resolve()
    return (root / rel).resolve().is_relative_to(root)


def format_status(status: SweepStatus, verbose: bool = False) -> str:
    """A summary line per state and the unfinished points (all with ``verbose``, else the
    first 20 of each state)."""
    lines = [f"sweep {status.out}: {status.total} points in {len(status.points)} tasks"]
    for command in status.commands:
        lines.append("command: " + shlex.join(command))
    for state in STATES:
        n = status.count(state)
        if n or state in ("done", "running", "failed", "missing"):
            lines.append(f"  {state:<12}{n:>6}")
    for state in STATES[1:]:
        listed = [p for p in status.points if p[3].state == state]
        shown = listed if verbose else listed[:20]
        for key, label, _, s in shown:
            detail = f": {s.detail}" if s.detail else ""
            lines.append(f"{state.upper():<12} {label} [{key}]{detail}")
        if len(listed) > len(shown):
            lines.append(f"  ... and {len(listed) - len(shown)} more {state} (use --verbose)")
    for line in status.corrupt_shared:
        lines.append(f"CORRUPT SHARED {line} (the HAMMING (HC/RC) points that use it are done; "
                     "their next run trains it again)")  # fmt: skip
    return "\n".join(lines)
