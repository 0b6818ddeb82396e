"""Run folders: what one trained model leaves on disk.

A run folder holds ``config.json`` (what was trained, with its hash), ``checkpoint.pt`` (the
state dicts, loadable with ``torch.load(..., weights_only=True)``) and ``result.json``. Each file
is written atomically and ``result.json`` last, so a folder with a readable ``result.json`` is a
finished run. While a run trains, :class:`Checkpointer` keeps its latest training state (for
resuming an interrupted run) and :class:`MetricsLog` its ``metrics.csv``.
"""

from __future__ import annotations

import csv
import gzip
import hashlib
import importlib.util
import io
import json
import math
import os
import time
import warnings
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import torch

from effcomm.io import atomic_write

__all__ = [
    "Checkpointer",
    "MetricsLog",
    "RunError",
    "capture_state",
    "config_hash",
    "is_finished",
    "load_checkpoint_file",
    "load_run",
    "restore_state",
    "save_run",
]

CONFIG, CHECKPOINT, RESULT = "config.json", "checkpoint.pt", "result.json"


class RunError(ValueError):
    """A run folder that is missing, unfinished or corrupt."""


def config_hash(config: dict[str, Any]) -> str:
    """A short stable hash of a JSON-serialisable config."""
    blob = json.dumps(config, sort_keys=True, default=str).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def _write_json(path: Path, obj: dict[str, Any]) -> None:
    atomic_write(path, lambda tmp: tmp.write_text(json.dumps(obj, indent=2, default=str) + "\n"))


def _jsonable(obj: Any) -> Any:
    """``obj`` with arrays and tensors turned into lists (as JSON will hold it)."""

    def default(o: Any) -> Any:
        if hasattr(o, "tolist"):
            return o.tolist()
        raise TypeError(f"not JSON serialisable: {type(o).__name__}")

    return json.loads(json.dumps(obj, default=default))


def _to_cpu(state: Any) -> Any:
    """``state`` with every tensor detached and on the CPU (nested dicts and lists)."""
    if isinstance(state, torch.Tensor):
        return state.detach().cpu()
    if isinstance(state, dict):
        return {k: _to_cpu(v) for k, v in state.items()}
    if isinstance(state, list | tuple):
        return type(state)(_to_cpu(v) for v in state)
    return state


def save_run(
    run_dir: str | Path, config: dict[str, Any], state: dict[str, Any], result: dict[str, Any]
) -> Path:
    """Write a finished run: config (with its hash), checkpoint, then the result.

    Args:
        run_dir: created if missing.
        config: what was trained (tensors and arrays are written as lists).
        state: name -> state dict (or other ``torch.save``-able data); tensors are saved on
            the CPU, loadable with ``torch.load(..., weights_only=True)``.
        result: metrics (as ``config``).

    Returns:
        ``run_dir`` as a :class:`~pathlib.Path`.
    """
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / RESULT).unlink(missing_ok=True)  # a run being rewritten is not finished
    config = _jsonable(config)
    _write_json(run_dir / CONFIG, {**config, "config_hash": config_hash(config)})
    cpu = _to_cpu(state)
    atomic_write(run_dir / CHECKPOINT, lambda tmp: torch.save(cpu, tmp))
    _write_json(run_dir / RESULT, _jsonable(result))
    return run_dir


def is_finished(run_dir: str | Path) -> bool:
    """True when the folder has all three files and a readable result."""
    try:
        load_json = json.loads((Path(run_dir) / RESULT).read_text())
    except (OSError, ValueError):
        return False
    return isinstance(load_json, dict) and (Path(run_dir) / CHECKPOINT).exists()


def load_run(
    run_dir: str | Path, map_location: str | torch.device = "cpu"
) -> tuple[dict[str, Any], dict[str, Any], dict[str, Any]]:
    """``(config, state, result)`` of a finished run, or :class:`RunError` saying what is wrong."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RunError(f"{run_dir} is not a run folder")
    try:
        config = json.loads((run_dir / CONFIG).read_text())
        result = json.loads((run_dir / RESULT).read_text())
    except FileNotFoundError as e:
        raise RunError(
            f"{run_dir} is not a finished run: {Path(e.filename).name} is missing"
        ) from None
    except ValueError as e:
        raise RunError(f"{run_dir} has a corrupt JSON file ({e})") from None
    try:
        with warnings.catch_warnings():  # e.g. a plain pickle's "Detected pickle protocol 4"
            warnings.simplefilter("ignore")
            state = torch.load(run_dir / CHECKPOINT, map_location=map_location, weights_only=True)
    except FileNotFoundError:
        raise RunError(f"{run_dir} has no {CHECKPOINT}") from None
    except Exception as e:  # truncated or not a torch file
        raise RunError(f"{run_dir}/{CHECKPOINT} is corrupt ({type(e).__name__})") from None
    return config, state, result


_GZIP_MAGIC = b"\x1f\x8b"


def load_checkpoint_file(path: str | Path) -> Any:
    """What :class:`Checkpointer` saved at ``path`` (gzip-compressed, or an uncompressed
    ``torch.save`` file), loaded on the CPU with ``weights_only=True``."""
    data = Path(path).read_bytes()
    if data[:2] == _GZIP_MAGIC:
        data = gzip.decompress(data)
    return torch.load(io.BytesIO(data), map_location="cpu", weights_only=True)


class Checkpointer:
    """Periodic, atomic saves of a training state to a run folder, and its reload on restart.

    A trainer builds its state as a dict of tensors, numbers, strings and nested lists/dicts
    (loadable with ``torch.load(..., weights_only=True)``: optimiser and RNG states included),
    calls :meth:`load` once before training and :meth:`maybe_save` after each step. A corrupt or
    truncated checkpoint is reported (``on_note``), moved aside to ``<name>.corrupt`` and
    ignored, so training starts over instead of using it.

    The file is a ``torch.save`` stream compressed with gzip (level 1), so that a long run's
    folder is small enough to copy or keep: measured 2026-12-24, a `quick` guided-robot
    ensemble's state early in training 77 MB -> 10 MB (0.4 s of compression), a `paper` A2C
    channel-coding state with its replays of real-valued outputs 14 MB -> 6 MB (0.2 s).
    :meth:`load` also reads an uncompressed ``torch.save`` file (the format before then);
    :func:`load_checkpoint_file` reads either outside a trainer.

    Args:
        path: the checkpoint file, e.g. ``RUN_DIR/train_state.pt``.
        every_s: save when this many wall-clock seconds have passed since the last save.
        every_steps: save every this many steps (checked with ``step % every_steps == 0``);
            at least one of ``every_s`` and ``every_steps`` must be given.
        tag: a string (e.g. a config hash) stored with the state; :meth:`load` ignores a
            checkpoint with another tag (it belongs to another configuration).
        on_note: called with one line for each event worth reporting (default: ignored).

    Example:
        >>> import tempfile
        >>> ck = Checkpointer(Path(tempfile.mkdtemp()) / "state.pt", every_steps=2)
        >>> ck.load() is None
        True
        >>> ck.maybe_save(2, lambda: {"w": torch.zeros(3)})
        True
        >>> ck.load()["w"].shape
        torch.Size([3])
    """

    def __init__(
        self,
        path: str | Path,
        every_s: float | None = 60.0,
        every_steps: int | None = None,
        tag: str = "",
        on_note: Callable[[str], None] | None = None,
    ) -> None:
        if every_s is None and every_steps is None:
            raise ValueError("give every_s or every_steps (or both)")
        if every_s is not None and not every_s > 0:
            raise ValueError(f"every_s must be > 0, got {every_s!r}")
        if every_steps is not None and (isinstance(every_steps, bool) or every_steps < 1):
            raise ValueError(f"every_steps must be an int >= 1, got {every_steps!r}")
        self.path = Path(path)
        self.every_s, self.every_steps, self.tag = every_s, every_steps, tag
        self.on_note = on_note or (lambda _line: None)
        self._last = time.monotonic()
        self.saves = 0

    def load(self) -> dict[str, Any] | None:
        """The saved state, or None (no checkpoint, another tag, or a corrupt file)."""
        if not self.path.exists():
            return None
        try:
            blob = load_checkpoint_file(self.path)
            if not isinstance(blob, dict) or "state" not in blob:
                raise ValueError("not a checkpoint of effcomm.runs.Checkpointer")
        except Exception as e:  # truncated, not a torch file, or unsafe content
            aside = self.path.with_name(self.path.name + ".corrupt")
            os.replace(self.path, aside)
            self.on_note(
                f"corrupt checkpoint {self.path} ({type(e).__name__}: {e}); moved to "
                f"{aside.name}, training starts over"
            )
            return None
        if blob.get("tag") != self.tag:
            self.on_note(f"checkpoint {self.path} belongs to another config; starting over")
            return None
        self.on_note(f"resuming from checkpoint {self.path} (step {blob.get('step')})")
        return blob["state"]

    def maybe_save(self, step: int, state: Callable[[], dict[str, Any]]) -> bool:
        """Save ``state()`` if a period has elapsed at ``step``; True when it saved."""
        due = self.every_steps is not None and step % self.every_steps == 0
        due = due or (self.every_s is not None and time.monotonic() - self._last >= self.every_s)
        if due:
            self.save(step, state())
        return due

    def save(self, step: int, state: dict[str, Any]) -> None:
        """Write ``state`` atomically (the previous checkpoint stays valid until the rename)."""
        blob = {"tag": self.tag, "step": int(step), "state": state}
        raw = io.BytesIO()
        torch.save(blob, raw)
        data = gzip.compress(raw.getbuffer(), compresslevel=1, mtime=0)
        atomic_write(self.path, lambda tmp: Path(tmp).write_bytes(data))
        self._last = time.monotonic()
        self.saves += 1

    def clear(self) -> None:
        """Remove the checkpoint (after the run's final result is saved)."""
        self.path.unlink(missing_ok=True)


class MetricsLog:
    """A run's training metrics as ``metrics.csv`` (and TensorBoard scalars when available).

    Rows are kept in memory and the CSV is rewritten atomically at each :meth:`log`, so it is
    always complete; :meth:`state` / :meth:`load_state` carry the rows through a checkpoint, so a
    resumed run's CSV has no duplicate or missing rows. TensorBoard event files go to
    ``RUN_DIR/tb`` when the ``tensorboard`` package is importable (``tensorboard=None``: auto),
    through :class:`torch.utils.tensorboard.SummaryWriter`.

    Args:
        run_dir: the run folder.
        tensorboard: True / False to force, None to use it when importable.
    """

    FILE = "metrics.csv"

    def __init__(self, run_dir: str | Path, tensorboard: bool | None = None) -> None:
        self.run_dir = Path(run_dir)
        self.rows: list[dict[str, float]] = []
        if tensorboard is None:
            tensorboard = importlib.util.find_spec("tensorboard") is not None
        self._tb_enabled = tensorboard
        self._tb: Any = None

    def _writer(self, purge_step: int | None = None) -> Any:
        if self._tb is None and self._tb_enabled:
            from torch.utils.tensorboard import SummaryWriter

            self._tb = SummaryWriter(str(self.run_dir / "tb"), purge_step=purge_step)
        return self._tb

    def log(self, step: int, **values: float) -> None:
        """Append one row ``{"step": step, **values}`` and rewrite the CSV."""
        self.log_rows([(step, values)])

    def log_rows(self, rows: Iterable[tuple[int, dict[str, float]]]) -> None:
        """Append the rows ``(step, values)`` of :meth:`log` at once (one rewrite)."""
        rows = list(rows)
        for step, values in rows:
            row = {"step": float(step), **{k: float(v) for k, v in values.items()}}
            self.rows.append(row)
        names: list[str] = []
        for r in self.rows:
            names += [k for k in r if k not in names]

        def write(tmp: Path) -> None:
            with tmp.open("w", newline="") as f:
                w = csv.writer(f)
                w.writerow(names)
                for r in self.rows:
                    w.writerow([_fmt_metric(r.get(k, math.nan)) for k in names])

        atomic_write(self.run_dir / self.FILE, write)
        tb = self._writer()
        if tb is not None:
            for step, values in rows:
                for k, v in values.items():
                    tb.add_scalar(k, float(v), step)
            tb.flush()

    def state(self) -> list[dict[str, float]]:
        """The rows so far (for a checkpoint)."""
        return [dict(r) for r in self.rows]

    def load_state(self, rows: list[dict[str, float]]) -> None:
        """Restore the rows of a checkpoint; TensorBoard drops its events after the last one."""
        self.rows = [dict(r) for r in rows]
        if self._tb_enabled and self.rows:
            self._writer(purge_step=int(self.rows[-1]["step"]) + 1)

    def close(self) -> None:
        if self._tb is not None:
            self._tb.close()
            self._tb = None


def _fmt_metric(v: float) -> str:
    return str(int(v)) if float(v).is_integer() else f"{v:.6g}"


_PLAIN = (int, float, bool, str, type(None))


def _plain_tree(v: Any) -> bool:
    """True for numbers, strings, None and tensors, and (nested) lists of them."""
    if isinstance(v, list):
        return all(_plain_tree(x) for x in v)
    return isinstance(v, (torch.Tensor, *_PLAIN))


def capture_state(obj: object, depth: int = 2) -> dict[str, Any]:
    """The mutable training state of ``obj`` (a learner, an env, a replay buffer...), for a
    :class:`Checkpointer`: for each attribute, module and optimiser state dicts (plus a module's
    plain tensor and number attributes, e.g. a channel's Markov state), generator states,
    tensors, numbers, (nested) lists of them, dicts of tensors, and the same of helper objects
    (replay buffers, recorders, noise processes) down to ``depth``.

    Everything is loadable with ``torch.load(..., weights_only=True)``; restore it in place with
    :func:`restore_state` into an object built the same way. Attributes of other types (devices,
    tuples, callables) are configuration, not state, and are left out.
    """
    out: dict[str, Any] = {}
    for name, v in vars(obj).items():
        if isinstance(v, torch.nn.Module):
            attrs = {k: a for k, a in vars(v).items() if isinstance(a, (torch.Tensor, *_PLAIN))}
            out[name] = {"state_dict": v.state_dict(), "attrs": attrs}
        elif isinstance(v, torch.optim.Optimizer):
            out[name] = {"state_dict": v.state_dict()}
        elif isinstance(v, torch.Generator):
            out[name] = {"generator": v.get_state()}
        elif isinstance(v, (torch.Tensor, *_PLAIN)) or (isinstance(v, list) and _plain_tree(v)):
            out[name] = {"value": v}
        elif isinstance(v, dict) and all(isinstance(t, torch.Tensor) for t in v.values()):
            out[name] = {"tensors": dict(v)}
        elif depth > 1 and hasattr(v, "__dict__") and not isinstance(v, torch.device | type):
            out[name] = {"object": capture_state(v, depth - 1)}
    return out


def restore_state(obj: object, state: dict[str, Any]) -> None:
    """Inverse of :func:`capture_state`, in place."""
    for name, entry in state.items():
        v = getattr(obj, name)
        if "state_dict" in entry:
            v.load_state_dict(entry["state_dict"])
            for k, a in entry.get("attrs", {}).items():
                setattr(v, k, a)
        elif "generator" in entry:
            v.set_state(entry["generator"])
        elif "value" in entry:
            setattr(obj, name, entry["value"])
        elif "tensors" in entry:
            v.clear()
            v.update(entry["tensors"])
        elif "object" in entry:
            restore_state(v, entry["object"])
