"""Solve and connect timeouts: ``[run] solve_timeout`` and ``[run] connect_timeout``, handed to
every participant through ``Participant.set_timeouts(solve, connect)`` (coupler/participant.py).

The participant enforces them (one that waits for another process gives up after the limit and
raises a ParticipantError naming itself). An explicit ``solve_timeout`` is used from the start.
Without one, the first windows run under a start-up limit of STARTUP_SOLVE_S, and after
MEASURED_WINDOWS windows the limit becomes

    solve_timeout = max(MIN_SOLVE_S, FACTOR x the slowest coupling iteration of those windows),

an iteration's time being the window's wall time over its iterations: no solve of an iteration
takes longer than the iteration, so this bounds every participant's solve from above (the first
window's start-up costs included). ``connect_timeout`` not given: the participant's own default.
"""

from __future__ import annotations

from .observers import Observer

STARTUP_SOLVE_S = 1800.0   # until the first windows are measured
MIN_SOLVE_S = 60.0
FACTOR = 20.0
MEASURED_WINDOWS = 3


def derived_solve_timeout(iteration_seconds: list[float]) -> float:
    """The default solve timeout from the iteration times of the first windows."""
    return max(MIN_SOLVE_S, FACTOR * max(iteration_seconds))


def give(participants, solve: float | None, connect: float | None) -> None:
    """``set_timeouts(solve, connect)`` on every participant."""
    for p in participants:
        p.set_timeouts(solve, connect)


class SolveTimeouts(Observer):
    """Derives the default solve timeout from the first windows and gives it to the
    participants (nothing to do when the case file states one)."""

    def __init__(self, participants, solve: float | None, connect: float | None):
        self.participants = list(participants)
        self.explicit, self.connect = solve, connect
        self.samples: list[float] = []
        self.value = solve if solve is not None else STARTUP_SOLVE_S

    def window_accepted(self, scheme, window, record) -> None:
        """One more measured window; after the last of them, the derived limit is given."""
        if self.explicit is not None or len(self.samples) >= MEASURED_WINDOWS:
            return
        self.samples.append(record.timings.wall / max(record.iterations, 1))
        if len(self.samples) == MEASURED_WINDOWS:
            self.value = derived_solve_timeout(self.samples)
            give(self.participants, self.value, self.connect)
