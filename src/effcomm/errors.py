"""Errors that the CLI reports as one line (exit status 2), with no traceback, and the
interruptions it stops on (Ctrl-C, SIGTERM)."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

__all__ = [
    "DeferredInterrupts",
    "Terminated",
    "UsageError",
    "deferred_interrupts",
    "interrupted_status",
]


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


class _DefaultAction(BaseException):
    """Unwinds a deferred signal whose own action is the default one (the process ends)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


class DeferredInterrupts:
    """The Ctrl-C and SIGTERM that arrived inside :func:`deferred_interrupts`, held until
    :meth:`check` (a point where no lock is held) delivers them."""

    def __init__(self, previous: dict[int, object]) -> None:
        self.previous = previous
        self.pending: list[int] = []

    def record(self, signum: int, frame: object) -> None:
        self.pending.append(signum)

    def check(self) -> None:
        """Deliver the first pending signal as its own handler would: raise ``KeyboardInterrupt``
        (Ctrl-C), :class:`Terminated` (the CLI's SIGTERM), or end the process (``SIG_DFL``)."""
        if not self.pending:
            return
        signum = self.pending.pop(0)
        self.pending.clear()
        handler = self.previous[signum]
        if callable(handler):
            handler(signum, None)
        elif handler == signal.SIG_DFL:
            raise _DefaultAction(signum)


@contextlib.contextmanager
def deferred_interrupts() -> Iterator[DeferredInterrupts]:
    """Hold Ctrl-C and SIGTERM until the block calls ``check()`` (and once more at its end).

    A ``KeyboardInterrupt`` raised at an arbitrary bytecode can land inside
    ``concurrent.futures.wait``, after it has taken a future's lock and before it can release it;
    the executor's manager thread then blocks on that lock when the pool is shut down, and so
    does the interpreter's exit, which joins that thread. Recording the signal and raising it
    where the driver polls avoids that. Outside the main thread, where signal handlers cannot be
    set, the block runs with the handlers as they are and ``check()`` does nothing.
    """
    if threading.current_thread() is not threading.main_thread():
        yield DeferredInterrupts({})
        return
    watched = [s for s in (signal.SIGINT, signal.SIGTERM) if signal.getsignal(s) != signal.SIG_IGN]
    deferred = DeferredInterrupts({s: signal.getsignal(s) for s in watched})
    for s in watched:
        signal.signal(s, deferred.record)
    try:
        yield deferred
    except _DefaultAction as e:
        _restore(deferred.previous)
        signal.raise_signal(e.signum)  # SIG_DFL: the process ends here
        raise
    finally:
        _restore(deferred.previous)
    if deferred.pending:  # arrived after the block's last check: the handler's own action now
        signal.raise_signal(deferred.pending[0])


def _restore(previous: dict[int, object]) -> None:
    for s, handler in previous.items():
        signal.signal(s, handler)  # type: ignore[arg-type]
