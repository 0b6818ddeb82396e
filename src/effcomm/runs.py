"""Run folders: what one trained model leaves on disk.

A run folder holds ``config.json`` (what was trained, with its hash), ``checkpoint.pt`` (the
state dicts, loadable with ``torch.load(..., weights_only=True)``) and ``result.json``. Each file
is written atomically and ``result.json`` last, so a folder with a readable ``result.json`` is a
finished run.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import torch

from effcomm.io import atomic_write

__all__ = ["RunError", "config_hash", "is_finished", "load_run", "save_run"]

CONFIG, CHECKPOINT, RESULT = "config.json", "checkpoint.pt", "result.json"


class RunError(ValueError):
    """A run folder that is missing, unfinished or corrupt."""


def config_hash(config: dict[str, Any]) -> str:
    """A short stable hash of a JSON-serialisable config."""
    blob = json.dumps(config, sort_keys=True, default=str).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def _write_json(path: Path, obj: dict[str, Any]) -> None:
    atomic_write(path, lambda tmp: tmp.write_text(json.dumps(obj, indent=2, default=str) + "\n"))


def save_run(
    run_dir: str | Path, config: dict[str, Any], state: dict[str, Any], result: dict[str, Any]
) -> Path:
    """Write a finished run: config (with its hash), checkpoint, then the result."""
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    (run_dir / RESULT).unlink(missing_ok=True)  # a run being rewritten is not finished
    _write_json(run_dir / CONFIG, {**config, "config_hash": config_hash(config)})
    atomic_write(run_dir / CHECKPOINT, lambda tmp: torch.save(state, tmp))
    _write_json(run_dir / RESULT, result)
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
        state = torch.load(run_dir / CHECKPOINT, map_location=map_location, weights_only=True)
    except FileNotFoundError:
        raise RunError(f"{run_dir} has no {CHECKPOINT}") from None
    except Exception as e:  # truncated or not a torch file
        raise RunError(f"{run_dir}/{CHECKPOINT} is corrupt ({type(e).__name__})") from None
    return config, state, result
