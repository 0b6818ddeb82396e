"""Errors that the CLI reports as one line (exit status 2), with no traceback."""

from __future__ import annotations

__all__ = ["UsageError"]


class UsageError(ValueError):
    """Bad input to a command: the CLI prints it as one line and exits with status 2."""
