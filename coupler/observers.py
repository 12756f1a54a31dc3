"""Observers of the time-window loop: everything a run records or shows, outside the algorithm.

The scheme (coupler/schemes/base.py) emits five events to every object in
``scheme.observers``, in this order::

    run_started(scheme)
      window_started(scheme, window)             once per window, before save_state
        iteration_done(scheme, window, record)   after every coupling iteration (IterationRecord)
      window_accepted(scheme, window, record)    after accept() on every participant (WindowRecord)
    run_finished(scheme, error)                  error: the exception that stopped the run, or None

An observer subclasses :class:`Observer` and overrides the events it needs; it reads the data
of the window from ``scheme.data[name].value`` (the accepted values in ``window_accepted``).
Files are closed in ``run_finished``, which is also called when a run fails. The observers of
this module write per window and flush, so a run that stops early leaves its series up to the
last accepted window on disk. The HDF5 history (coupler/history.py) is one of them.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np


@dataclass(frozen=True)
class IterationRecord:
    """One coupling iteration ``k`` of a window: the residual norm |r| per data field, the
    convergence measures by key ``<data>:<type>:<i>`` (empty for explicit schemes) and the
    relaxation factor applied to this iteration's residual (None for quasi-Newton updates and
    for the last iteration of a window)."""

    k: int
    residuals: dict
    measures: dict
    relaxation: float | None


@dataclass(frozen=True)
class WindowTimings:
    """Seconds spent in one window: in each participant's hooks, in the coupler itself (mapping,
    residuals, convergence test, acceleration), of that in mapping and in acceleration, and the
    window's wall time."""

    participants: dict
    coupler: float
    mapping: float
    acceleration: float
    wall: float


@dataclass(frozen=True)
class WindowRecord:
    """One accepted window: its iterations, whether it converged, the final residual norms per
    data field, the accelerator's last relaxation factor, its timings, the warning recorded
    when it was accepted unconverged (policy ``on_max_iterations = "accept"``) and how many
    times each participant solved in the window (its ``solve_begin`` calls: with a lead, the
    lead's pre-solve counts)."""

    iterations: int
    converged: bool
    residuals: dict
    relaxation: float | None
    timings: WindowTimings
    warning: str | None = None
    solves: dict = field(default_factory=dict)


class Observer:
    """Base class of observers; every event is optional and does nothing by default."""

    def run_started(self, scheme) -> None:
        pass

    def window_started(self, scheme, window) -> None:
        pass

    def iteration_done(self, scheme, window, record: IterationRecord) -> None:
        pass

    def window_accepted(self, scheme, window, record: WindowRecord) -> None:
        pass

    def run_finished(self, scheme, error: BaseException | None) -> None:
        pass


def handler(observer, event: str):
    """The observer's method for ``event``, or None. Old-style observers that only have
    ``window(scheme, window)`` and ``close()`` are still served for ``window_accepted`` and
    ``run_finished`` (kept until the case scripts and tests have moved to :class:`Observer`)."""
    method = getattr(observer, event, None)
    if method is not None:
        return method
    if event == "window_accepted" and hasattr(observer, "window"):
        return lambda scheme, window, record: observer.window(scheme, window)
    if event == "run_finished" and hasattr(observer, "close"):
        return lambda scheme, error: observer.close()
    return None


def notify(observers, event: str, *args) -> None:
    """Call ``event(*args)`` on every observer that has it, in list order."""
    for obs in observers:
        method = handler(obs, event)
        if method is not None:
            method(*args)


class Timing(Observer):
    """What a run cost: iterations per window, solves per window of each participant, seconds
    in total per participant, in the coupler, in mapping and in acceleration, and the warnings
    of windows accepted unconverged."""

    def __init__(self):
        self.iterations: list[int] = []
        self.solves: dict[str, list[int]] = {}
        self.warnings: list[str] = []
        self.participants: dict[str, float] = {}
        self.coupler = self.mapping = self.acceleration = 0.0

    @property
    def total_iterations(self) -> int:
        return int(sum(self.iterations))

    def window_accepted(self, scheme, window, record: WindowRecord) -> None:
        self.iterations.append(record.iterations)
        for name, n in record.solves.items():
            self.solves.setdefault(name, []).append(n)
        if record.warning:
            self.warnings.append(record.warning)
        t = record.timings
        for name, s in t.participants.items():
            self.participants[name] = self.participants.get(name, 0.0) + s
        self.coupler += t.coupler
        self.mapping += t.mapping
        self.acceleration += t.acceleration


class Progress(Observer):
    """One line per accepted window to ``print_line``: index, end time, iterations and the
    convergence measures of the last iteration (the residual norms when nothing is measured)."""

    def __init__(self, print_line=print):
        self.print_line = print_line
        self.measures: dict = {}

    def iteration_done(self, scheme, window, record: IterationRecord) -> None:
        self.measures = record.measures

    def window_accepted(self, scheme, window, record: WindowRecord) -> None:
        if self.measures:
            shown = {"/".join(key.split(":")[:2]): v for key, v in self.measures.items()}
        else:
            shown = {f"|r[{m}]|": v for m, v in record.residuals.items()}
        flag = "" if record.converged else "  (NOT CONVERGED, accepted)"
        self.print_line(f"window {window.index:5d}  t = {window.t_end:.4e}  it = {record.iterations:3d}  "
                        + "  ".join(f"{m} = {v:.2e}" for m, v in shown.items()) + flag)


class WatchPoint(Observer):
    """The value of a coupled data field at the interface point nearest to ``point``, every
    window, as CSV columns ``time, <name>_x, <name>_y[, <name>_z]``.

    ``points`` are the coordinates of the mesh the data lives on (the writer's mesh).
    """

    def __init__(self, name: str, data: str, points: np.ndarray, point, path: Path):
        self.name, self.data = name, data
        q = np.zeros(3)
        q[: len(point)] = point
        self.index = int(np.argmin(np.linalg.norm(np.asarray(points, float) - q, axis=1)))
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh = open(self.path, "w", newline="")
        self._csv = csv.writer(self._fh)
        self._header = False

    def window_accepted(self, scheme, window, record) -> None:
        v = np.asarray(scheme.data[self.data].value)[self.index]
        if not self._header:
            self._csv.writerow(["time"] + [f"{self.name}_{c}" for c in "xyz"[: len(v)]])
            self._header = True
        self._csv.writerow([repr(window.t_end)] + [repr(float(x)) for x in v])
        self._fh.flush()

    def run_finished(self, scheme, error) -> None:
        self._fh.close()


class DataRecorder(Observer):
    """Every accepted window's values of the named data, appended to an HDF5 file
    (``/<data>`` of shape (windows, n, components), ``/time``); used to replay a run's
    interface motion without its solid (coupler/reference/replay.py)."""

    def __init__(self, path: Path, names: list[str], points: dict[str, np.ndarray] | None = None):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.names = list(names)
        self.f = h5py.File(self.path, "w")
        self.f.create_dataset("time", shape=(0,), maxshape=(None,), dtype="f8")
        for name, pts in (points or {}).items():   # the writer's mesh, for a replay
            self.f.create_dataset(f"points/{name}", data=np.asarray(pts, float))

    def window_accepted(self, scheme, window, record) -> None:
        n = self.f["time"].shape[0]
        self.f["time"].resize((n + 1,))
        self.f["time"][n] = window.t_end
        for name in self.names:
            v = np.asarray(scheme.data[name].value, float)
            if name not in self.f:
                self.f.create_dataset(name, shape=(0,) + v.shape, maxshape=(None,) + v.shape, dtype="f8")
            ds = self.f[name]
            ds.resize((n + 1,) + v.shape)
            ds[n] = v
        self.f.flush()

    def run_finished(self, scheme, error) -> None:
        if self.f.id.valid:
            self.f.close()
