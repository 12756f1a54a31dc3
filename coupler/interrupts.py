"""Ctrl-C and SIGTERM for the run command.

The first SIGINT or SIGTERM raises :class:`Interrupted` (a KeyboardInterrupt) in the main
thread, wherever the run is: in set-up, every participant constructed so far is aborted (one
whose ``start()`` was interrupted too); in the window loop, the scheme aborts every participant
and the observers close their files (the history is readable up to the last accepted window).
The exit code is 128 + the signal number (130 for SIGINT, 143 for SIGTERM).

A second signal while that runs forces: ``kill()`` on every participant (their child processes
end at once), then the process exits without further clean-up (``os._exit``). The files
written per window stay readable: the history is written in whole batches.
"""

from __future__ import annotations

import os
import signal
import sys
import threading


# signals received before an :class:`Interrupts` was entered (``python -m coupler`` records them
# from its first line on, coupler/__main__.py)
EARLY: list[int] = []


def record_early() -> None:
    """From now on until an :class:`Interrupts` is entered, SIGINT and SIGTERM raise
    KeyboardInterrupt as Python's default does, and are remembered: a KeyboardInterrupt that
    lands in a callback during the imports is swallowed by Python ("Exception ignored in ..."),
    and the run would go on as if nothing was asked. Entering :class:`Interrupts` raises a
    remembered one."""
    def early(signum, frame):
        EARLY.append(signum)
        raise KeyboardInterrupt(signal.Signals(signum).name)

    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, early)


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM received; ``signum`` says which."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(signal.Signals(signum).name)


def exit_code(exc: BaseException) -> int:
    """128 + the signal number of an interrupt (a plain KeyboardInterrupt is SIGINT)."""
    return 128 + getattr(exc, "signum", signal.SIGINT)


class Interrupts:
    """Context manager: SIGINT and SIGTERM handled as above while it is entered (in the main
    thread only; elsewhere it does nothing). :meth:`watch` is given every participant as soon
    as it is constructed."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self, echo=None):
        self.echo = echo or (lambda line: print(line, file=sys.stderr, flush=True))
        self.participants: list = []
        self.received = 0
        self.pending: int | None = None
        self._previous: dict = {}

    def watch(self, participant) -> None:
        """Kill ``participant`` too if a second signal comes; a first signal that was swallowed
        is raised now (:meth:`raise_pending`)."""
        self.participants.append(participant)
        self.raise_pending()

    def raise_pending(self) -> None:
        """Raise the first signal again if it was received: Python swallows an exception raised
        in a callback, a finaliser or a weakref callback ('Exception ignored in ...'), and a
        Ctrl-C landing there during the set-up's imports would otherwise be lost (the run went on
        to rc 0). Called when a participant is constructed and before every window; once the
        first :class:`Interrupted` has reached the command's handler, nothing calls it again."""
        if self.pending is not None:
            raise Interrupted(self.pending)

    def __enter__(self) -> "Interrupts":
        if threading.current_thread() is threading.main_thread():
            for s in self.SIGNALS:
                self._previous[s] = signal.signal(s, self._handle)
            if EARLY:                       # a signal before this point that was swallowed
                self.received = 1
                self.pending = EARLY.pop(0)
                raise Interrupted(self.pending)
        return self

    def __exit__(self, *exc) -> None:
        for s, handler in self._previous.items():
            signal.signal(s, handler)
        self._previous.clear()

    def _handle(self, signum, frame) -> None:
        """First signal: raise; second: force; a third during the kill: exit at once."""
        self.received += 1
        if self.received == 1:
            self.pending = signum
            raise Interrupted(signum)
        if self.received > 2:      # a third one while the participants are being killed
            os._exit(128 + signum)
        self.force(signum)

    def force(self, signum: int) -> None:
        """Kill every participant's processes and exit now."""
        self.echo(f"{signal.Signals(signum).name} again: killing the participants' processes and exiting now")
        for p in self.participants:
            try:
                p.kill()
            except BaseException:
                pass
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(128 + signum)


class PendingInterrupt:
    """Observer (coupler/observers.py): before every window, a first signal that was swallowed
    is raised (:meth:`Interrupts.raise_pending`), so the scheme aborts its participants."""

    def __init__(self, interrupts: Interrupts):
        self.interrupts = interrupts

    def window_started(self, scheme, window) -> None:
        self.interrupts.raise_pending()
