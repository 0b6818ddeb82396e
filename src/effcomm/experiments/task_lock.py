"""A point folder's lock: one process computes a task, a second one on the same OUT waits.

Two ``effcomm reproduce`` runs into one output folder (two terminals, two cluster jobs on a
shared filesystem) plan the same tasks. Each task is computed inside :func:`claim_task`: the
first process takes an exclusive ``flock`` on ``<point folder>/.task.lock``; a second one blocks
there until the first is done, then finds the result written and reuses it
(:func:`effcomm.experiments.backends.execute`). The kernel drops a ``flock`` when its process
dies, so a run killed with ``kill -9`` leaves no stale lock: the next run takes it at once and
resumes the point from its checkpoint. The lock file is hidden, so a result never vouches for it.
Where ``fcntl`` is missing (not POSIX) there is no lock, and the two runs compute the task twice,
which is safe (results are written atomically) but slower.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

try:
    import fcntl
except ImportError:  # not POSIX
    fcntl = None

__all__ = ["TASK_LOCK", "claim_task"]

TASK_LOCK = ".task.lock"


@contextmanager
def claim_task(folder: Path, on_wait: Callable[[], None] | None = None) -> Iterator[None]:
    """Hold ``folder``'s task lock for the ``with`` block (creating the folder).

    Args:
        folder: the task's point folder.
        on_wait: called once, before blocking, when another process holds the lock.
    """
    folder.mkdir(parents=True, exist_ok=True)
    if fcntl is None:
        yield
        return
    with (folder / TASK_LOCK).open("a") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            if on_wait is not None:
                on_wait()
            fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)
