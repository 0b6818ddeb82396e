"""Ctrl-C and SIGTERM held by ``deferred_interrupts`` until a point where no lock is held."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading

import pytest

from effcomm.errors import Terminated, deferred_interrupts

pytestmark = pytest.mark.usefixtures("python_signal_handlers")


@pytest.mark.parametrize(
    ("sig", "error"), [(signal.SIGINT, KeyboardInterrupt), (signal.SIGTERM, Terminated)]
)
def test_a_signal_waits_for_check_then_raises_what_its_handler_raises(sig, error):
    before = signal.getsignal(sig)
    reached = []
    with pytest.raises(error), deferred_interrupts() as interrupts:
        os.kill(os.getpid(), sig)
        reached.append("after kill")  # the handler did not raise here
        interrupts.check()
        reached.append("after check")
    assert reached == ["after kill"]
    assert signal.getsignal(sig) is before


def test_a_signal_after_the_last_check_is_raised_when_the_block_ends():
    reached = []
    with pytest.raises(KeyboardInterrupt), deferred_interrupts():
        os.kill(os.getpid(), signal.SIGINT)
        reached.append("end of block")
    assert reached == ["end of block"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_an_ignored_signal_stays_ignored_and_a_quiet_block_raises_nothing():
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with deferred_interrupts() as interrupts:
            assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
            os.kill(os.getpid(), signal.SIGINT)
            interrupts.check()
    finally:
        signal.signal(signal.SIGINT, previous)
    with deferred_interrupts() as interrupts:
        interrupts.check()


def test_outside_the_main_thread_the_handlers_are_left_alone():
    seen = []

    def body():
        with deferred_interrupts() as interrupts:
            seen.append(signal.getsignal(signal.SIGINT))
            interrupts.check()

    t = threading.Thread(target=body)
    t.start()
    t.join()
    assert seen == [signal.default_int_handler]


def test_a_deferred_sigterm_with_the_default_action_still_ends_the_process():
    code = (
        "import os, signal\n"
        "from effcomm.errors import deferred_interrupts\n"
        "with deferred_interrupts() as interrupts:\n"
        "    os.kill(os.getpid(), signal.SIGTERM)\n"
        "    print('held', flush=True)\n"
        "    interrupts.check()\n"
        "print('not reached', flush=True)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == -signal.SIGTERM
    assert proc.stdout == "held\n"
