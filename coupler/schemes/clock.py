"""Where the seconds of one time window go (the timings of its :class:`WindowRecord`), and how
many times each participant solved in it."""

from __future__ import annotations

import time
from contextlib import contextmanager

from ..observers import WindowTimings


class Clock:
    """Seconds of the current window spent in each participant's hooks and in the coupler's
    own work, of which mapping and acceleration, and the solves of each participant (its
    ``solve_begin`` calls); :meth:`start` begins a window."""

    def __init__(self, participants: list[str]):
        self.names = list(participants)
        self.start()

    def start(self) -> None:
        self.t0 = time.perf_counter()
        self.participants = dict.fromkeys(self.names, 0.0)
        self.solves = dict.fromkeys(self.names, 0)
        self.coupler = self.mapping = self.acceleration = 0.0

    def book(self, participant: str, seconds: float, solve: bool = False) -> None:
        self.participants[participant] += seconds
        self.solves[participant] += int(solve)

    @contextmanager
    def coupler_work(self, kind: str | None = None):
        """Time the enclosed block as the coupler's; ``kind`` "mapping" or "acceleration" books
        it there as well."""
        t = time.perf_counter()
        try:
            yield
        finally:
            dt = time.perf_counter() - t
            self.coupler += dt
            if kind is not None:
                setattr(self, kind, getattr(self, kind) + dt)

    def timings(self) -> WindowTimings:
        return WindowTimings(dict(self.participants), self.coupler, self.mapping, self.acceleration,
                             time.perf_counter() - self.t0)
