"""Observers of the time-window loop: everything a run records or shows, outside the algorithm.

The scheme (coupler/schemes/base.py) emits six events to every object in
``scheme.observers``, in this order::

    run_started(scheme)
      window_started(scheme, window)             once per window, before save_state
        iteration_done(scheme, window, record)   after every coupling iteration (IterationRecord)
      window_converged(scheme, window)           after the last iteration, before accept(): an
                                                 observer may set ``scheme.stop_reason`` (the
                                                 window is then written and the run ends after it)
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
import io
import os
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np

from .run_dir import ResumeError


class OutputError(RuntimeError):
    """Writing a run's output failed: the message names the file and the window; the file
    keeps every window before it (the observers here undo a half-written window)."""

    def __init__(self, path, window: int | None, error: BaseException):
        when = f"window {window}" if window is not None else "before the first window"
        super().__init__(f"{path}: {when}: cannot write: {getattr(error, 'strerror', None) or error}")
        self.path, self.window = path, window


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


def bar_width(file) -> dict:
    """tqdm's width options: follow the terminal, or 100 columns where it reports none (a
    pseudo-terminal without a size prints an empty bar otherwise)."""
    try:
        cols = os.get_terminal_size(file.fileno()).columns
    except (AttributeError, OSError, ValueError):
        cols = 0
    return {"dynamic_ncols": True} if cols > 0 else {"ncols": 100}


class ProgressBar(Observer):
    """One updating terminal line for a run (tqdm): windows done / total, the simulated time
    and the iterations of the last window, elapsed and left, seconds per window (the mean over
    the windows run in this process). A window accepted unconverged is printed as a line of its
    own above the bar. ``first`` > 1: a resumed run (the bar starts at ``first - 1``). Used by
    the command line only when stdout is a terminal (coupler/cli.py); logs keep the lines of
    :class:`Progress`."""

    FORMAT = ("{desc}{percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} windows{postfix} "
              "[{elapsed}<{remaining}, {rate_inv_fmt}]")

    def __init__(self, total: int, first: int = 1, file=None, desc: str = ""):
        self.total, self.first, self.file, self.desc = int(total), int(first), file, desc
        self.bar = None

    def run_started(self, scheme) -> None:
        from tqdm import tqdm

        self.bar = tqdm(total=self.total, initial=self.first - 1, file=self.file, desc=self.desc,
                        unit="window", bar_format=self.FORMAT, leave=True, **bar_width(self.file))

    def window_accepted(self, scheme, window, record: WindowRecord) -> None:
        if self.bar is None:
            return
        if not record.converged:
            self.bar.write(f"window {window.index}: NOT CONVERGED after {record.iterations} iterations, accepted",
                           file=self.file)
        self.bar.set_postfix_str(f"t = {window.t_end:.4g} s, it = {record.iterations}", refresh=False)
        self.bar.update(1)

    def run_finished(self, scheme, error) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None


def _csv_line(values) -> bytes:
    """One CSV row as the csv module writes it (CRLF line ends)."""
    buf = io.StringIO()
    csv.writer(buf).writerow(values)
    return buf.getvalue().encode()


def _csv_rows_end(path: Path, rows: int) -> int:
    """The byte offset after the header and the first ``rows`` rows of a CSV file."""
    data = path.read_bytes()
    end = -1
    for _ in range(rows + 1):
        end = data.find(b"\n", end + 1)
        if end < 0:
            have = max(data.count(b"\n") - 1, 0)
            raise ResumeError(f"{path}: has {have} windows, the state to resume is at window {rows}")
    return end + 1


class WatchPoint(Observer):
    """The value of a coupled data field at the interface point nearest to ``point``, every
    window, as CSV columns ``time, <name>_x, <name>_y[, <name>_z]``.

    ``points`` are the coordinates of the mesh the data lives on (the writer's mesh).
    ``resume``: continue the file after window ``resume`` (later rows are dropped; a missing
    file starts anew). A row is written whole or not at all (a failed write is cut off).
    """

    def __init__(self, name: str, data: str, points: np.ndarray, point, path: Path, resume: int | None = None):
        self.name, self.data = name, data
        q = np.zeros(3)
        q[: len(point)] = point
        self.index = int(np.argmin(np.linalg.norm(np.asarray(points, float) - q, axis=1)))
        self.path = Path(path)
        self._header = resume is not None and self.path.is_file()
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            if self._header:
                end = _csv_rows_end(self.path, resume)
                self._fh = open(self.path, "r+b")
                self._fh.truncate(end)
                self._fh.seek(end)
            else:
                self._fh = open(self.path, "wb")
        except OSError as exc:
            raise OutputError(self.path, None, exc) from exc
        self._committed = self._fh.tell()

    def window_accepted(self, scheme, window, record) -> None:
        """The window's row (with the header first), flushed; cut off again if it fails."""
        v = np.asarray(scheme.data[self.data].value)[self.index]
        line = b"" if self._header else _csv_line(["time"] + [f"{self.name}_{c}" for c in "xyz"[: len(v)]])
        line += _csv_line([repr(window.t_end)] + [repr(float(x)) for x in v])
        try:
            self._fh.write(line)
            self._fh.flush()
        except BaseException as exc:
            self._cut()
            if isinstance(exc, OSError):
                raise OutputError(self.path, window.index, exc) from exc
            raise
        self._header = True
        self._committed = self._fh.tell()

    def _cut(self) -> None:
        """Drop a half-written row."""
        try:
            self._fh.seek(self._committed)
            self._fh.truncate()
        except (OSError, ValueError):
            pass

    def run_finished(self, scheme, error) -> None:
        try:
            self._fh.close()
        except OSError:
            pass


class DataRecorder(Observer):
    """Every accepted window's values of the named data, appended to an HDF5 file
    (``/<data>`` of shape (windows, n, components), ``/time``); used to replay a run's
    interface motion without its solid (coupler/reference/replay.py). ``resume``: continue the
    file after window ``resume`` (a missing file starts anew)."""

    def __init__(self, path: Path, names: list[str], points: dict[str, np.ndarray] | None = None,
                 resume: int | None = None):
        self.path = Path(path)
        self.names = list(names)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            if resume is not None and self.path.is_file():
                self.f = h5py.File(self.path, "r+")
                self._truncate(resume, check=True)
            else:
                self.f = h5py.File(self.path, "w")
                self.f.create_dataset("time", shape=(0,), maxshape=(None,), dtype="f8")
                for name, pts in (points or {}).items():   # the writer's mesh, for a replay
                    self.f.create_dataset(f"points/{name}", data=np.asarray(pts, float))
        except OSError as exc:
            raise OutputError(self.path, None, exc) from exc
        self._rows = self.f["time"].shape[0]

    def _truncate(self, rows: int, check: bool = False) -> None:
        """Keep the first ``rows`` windows of every series."""
        if check and self.f["time"].shape[0] < rows:
            raise ResumeError(f"{self.path}: has {self.f['time'].shape[0]} windows, the state to resume is at "
                              f"window {rows}")
        for name in ["time"] + [n for n in self.names if n in self.f]:
            ds = self.f[name]
            ds.resize((min(rows, ds.shape[0]),) + ds.shape[1:])

    def window_accepted(self, scheme, window, record) -> None:
        """The window's values, flushed; every series cut back if that fails."""
        try:
            self._append(scheme, window)
            self.f.flush()
        except BaseException as exc:
            try:
                self._truncate(self._rows)
            except Exception:
                pass
            if isinstance(exc, OSError):
                raise OutputError(self.path, window.index, exc) from exc
            raise
        self._rows += 1

    def _append(self, scheme, window) -> None:
        """One more row of ``time`` and of every recorded data."""
        n = self._rows
        self.f["time"].resize((n + 1,))
        self.f["time"][n] = window.t_end
        for name in self.names:
            v = np.asarray(scheme.data[name].value, float)
            if name not in self.f:
                self.f.create_dataset(name, shape=(0,) + v.shape, maxshape=(None,) + v.shape, dtype="f8")
            ds = self.f[name]
            ds.resize((n + 1,) + v.shape)
            ds[n] = v

    def run_finished(self, scheme, error) -> None:
        if self.f.id.valid:
            self.f.close()
