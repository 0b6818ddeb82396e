"""Errors that the CLI reports as one line (exit status 2), with no traceback, and the
interruptions it stops on (Ctrl-C, SIGTERM)."""

from __future__ import annotations

import signal

__all__ = ["Terminated", "UsageError", "interrupted_status"]


class UsageError(ValueError):
    """Bad input to a command: the CLI prints it as one line and exits with status 2."""


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Ctrl-C's ``KeyboardInterrupt`` is, so that ``kill PID`` (or a batch
    scheduler's preemption) stops a run as Ctrl-C does: a sweep's workers are stopped, finished
    points and checkpoints are kept. A shell's background jobs ignore SIGINT, so for them
    ``kill -INT`` does nothing and SIGTERM is the way to stop them."""


def interrupted_status(e: KeyboardInterrupt) -> int:
    """The shell's exit status of a run stopped by SIGTERM (143) or by Ctrl-C (130)."""
    return 128 + (signal.SIGTERM if isinstance(e, Terminated) else signal.SIGINT)
