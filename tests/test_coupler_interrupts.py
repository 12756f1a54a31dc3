"""A first SIGINT that Python swallows (raised inside a finaliser: 'Exception ignored in ...')
is not lost: the next check point raises it (coupler/interrupts.py). Exact properties: the
signal is delivered to this process's main thread by os.kill, the handler runs, and the check
raises the same signal's Interrupted."""

from __future__ import annotations

import gc
import os
import signal

import pytest

from coupler.interrupts import Interrupted, Interrupts, PendingInterrupt


class SwallowsInFinaliser:
    def __del__(self):
        os.kill(os.getpid(), signal.SIGINT)     # the handler runs here; Python ignores what it raises
        for _ in range(100):                     # bytecodes for the handler to run within __del__
            pass


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")  # the swallowing is the point
def test_a_swallowed_first_signal_is_raised_at_the_next_check():
    with Interrupts() as it:
        obj = SwallowsInFinaliser()
        del obj
        gc.collect()
        assert it.received == 1 and it.pending == signal.SIGINT
        with pytest.raises(Interrupted) as exc:
            PendingInterrupt(it).window_started(None, 1)
        assert exc.value.signum == signal.SIGINT
        with pytest.raises(Interrupted):
            it.watch(object())          # a participant constructed after it: raised again


def test_no_signal_nothing_raised():
    with Interrupts() as it:
        PendingInterrupt(it).window_started(None, 1)
        it.watch(object())
        assert it.received == 0 and it.pending is None
