"""Fixtures of the framework's tests."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

#: the ``on_note`` of a training that kills its own process right after its second checkpoint.
_KILL_AFTER_SECOND_CHECKPOINT = """
import os, signal
saved = []

def note(line):
    if line.startswith("checkpoint after"):
        saved.append(line)
        if len(saved) == 2:
            os.kill(os.getpid(), signal.SIGKILL)  # kill -9 right after the second checkpoint
"""


@pytest.fixture
def killed_after_two_checkpoints() -> Callable[[str], subprocess.CompletedProcess]:
    """Run a script in a fresh interpreter that defines ``note`` (kill -9 after the second
    checkpoint); the script passes ``on_note=note`` to its training call."""

    def run(script: str) -> subprocess.CompletedProcess:
        env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "OMP_NUM_THREADS": "1"}
        code = _KILL_AFTER_SECOND_CHECKPOINT + script
        return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                              text=True)  # fmt: skip

    return run
