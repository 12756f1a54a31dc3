"""Ctrl-C and SIGTERM for the run command.

The first SIGINT or SIGTERM raises :class:`Interrupted` (a KeyboardInterrupt) in the main
thread, wherever the run is: in set-up, every participant constructed so far is aborted (one
whose ``start()`` was interrupted too); in the window loop, the scheme aborts every participant
and the observers close their files (the history is readable up to the last accepted window).
The exit code is 128 + the signal number (130 for SIGINT, 143 for SIGTERM).

A second signal while that runs forces: ``kill()`` on every participant (their child processes
end at once), then the process exits without further clean-up (``os._exit``). The files
written per window stay readable: each window is flushed when it is accepted.
"""

from __future__ import annotations

import os
import signal
import sys
import threading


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
        self._previous: dict = {}

    def watch(self, participant) -> None:
        """Kill ``participant`` too if a second signal comes."""
        self.participants.append(participant)

    def __enter__(self) -> "Interrupts":
        if threading.current_thread() is threading.main_thread():
            for s in self.SIGNALS:
                self._previous[s] = signal.signal(s, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for s, handler in self._previous.items():
            signal.signal(s, handler)
        self._previous.clear()

    def _handle(self, signum, frame) -> None:
        """First signal: raise; second: force; a third during the kill: exit at once."""
        self.received += 1
        if self.received == 1:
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
