"""Per-window coupling history in HDF5 (h5py): an observer of the window loop
(coupler/observers.py). Accepted windows are kept in memory and written in one batch (one
resize per series, then a flush) at every write window, at the end of the run, after an error
or an interrupt, and otherwise at most ``flush_s`` seconds after the last batch (``[run]
history_flush``, default 1 s; 0 writes every window). A window's rows then cost a few
microseconds instead of a resize of every series (about 10 ms per window on the flap); a run
killed with SIGKILL loses at most the last ``flush_s`` seconds of rows, one that stops in any
other way keeps every accepted window and the reason it stopped.

Layout (all datasets grow along axis 0)::

    /windows/index, time, iterations, converged, relaxation, wall_time,
             coupler_time, mapping_time, acceleration_time
    /windows/residual/<data>          final residual norm per data field
    /windows/participant_time/<name>  wall time spent in each participant (s)
    /windows/solves/<name>            solves of each participant in the window (a lead's pre-solve counts)
    /iterations/window, iteration, relaxation, residual/<data>, measure/<key>
    /warnings                          strings "window <n>: <text>"
    attrs: as given (the case runner: case, scheme, accelerator, dt, windows); resumed: the
           windows a resumed run continued after, comma-separated

A batch is written whole or not at all: a write that fails (a full disk) or is interrupted is
undone (every series cut back to the last written batch) before the error goes on, as an :class:`~coupler.observers.OutputError` naming the file and the window. A resumed
run reopens the file and cuts every series back to the window it continues after (rows,
iterations and warnings of later windows are dropped), then appends.
"""

from __future__ import annotations

import time
from pathlib import Path

import h5py
import numpy as np

from .observers import IterationRecord, Observer, OutputError, WindowRecord
from .run_dir import ResumeError

_STR = h5py.string_dtype()


def _nan(value):
    return np.nan if value is None else value


_WINDOW_SERIES = (("index", "i8"), ("time", "f8"), ("iterations", "i8"), ("converged", "i1"),
                  ("relaxation", "f8"), ("wall_time", "f8"), ("coupler_time", "f8"),
                  ("mapping_time", "f8"), ("acceleration_time", "f8"))


def _series(group) -> list:
    """Every dataset below ``group``."""
    out = []
    group.visititems(lambda name, obj: out.append(obj) if isinstance(obj, h5py.Dataset) else None)
    return out


def _warning_window(text: str) -> int:
    """The window of a warning ``window <n>: ...`` (0 if it names none)."""
    try:
        return int(text.split(":", 1)[0].split()[1])
    except (IndexError, ValueError):
        return 0


class History(Observer):
    """The history file as an observer of the window loop (layout above). ``resume``: reopen
    the file of the run being resumed and continue after window ``resume``."""

    def __init__(self, path: str | Path, data: list[str], participants: list[str], attrs: dict | None = None,
                 resume: int | None = None, flush_s: float = 1.0):
        self.path = Path(path)
        self.flush_s = float(flush_s)
        self.data, self.participants = list(data), list(participants)
        try:
            if resume is None:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                self.f = h5py.File(self.path, "w")
                self._layout()
            else:
                self.f = self._reopen(resume)
            for k, v in (attrs or {}).items():
                self.f.attrs[k] = v if not isinstance(v, (list, tuple)) else ",".join(map(str, v))
            self.f.flush()
        except OSError as exc:
            raise OutputError(self.path, None, exc) from exc
        self._pending: list = []   # (window index, IterationRecord) not yet written
        self._windows: list = []   # (Window, WindowRecord) accepted, not yet written
        self._last_write = time.monotonic()
        self._window = 1
        self.closed = False
        self._commit()

    def _layout(self) -> None:
        """The empty series of a new file (module docstring)."""
        w = self.f.create_group("windows")
        for k, dt in _WINDOW_SERIES:
            self._ds(w, k, dt)
        for d in self.data:
            self._ds(w.require_group("residual"), d, "f8")
        for p in self.participants:
            self._ds(w.require_group("participant_time"), p, "f8")
            self._ds(w.require_group("solves"), p, "i8")
        it = self.f.create_group("iterations")
        for k, dt in (("window", "i8"), ("iteration", "i8"), ("relaxation", "f8")):
            self._ds(it, k, dt)
        for d in self.data:
            self._ds(it.require_group("residual"), d, "f8")
        it.create_group("measure")
        self._ds(self.f, "warnings", _STR)

    def _reopen(self, window: int):
        """The file of the run being resumed, cut back to ``window``."""
        try:
            f = h5py.File(self.path, "r+")
        except (OSError, FileNotFoundError) as exc:
            raise ResumeError(f"{self.path}: cannot reopen the history to resume: {exc}") from None
        w = f["windows"]
        missing = [f"residual/{d}" for d in self.data if d not in w["residual"]] + \
                  [f"participant_time/{p}" for p in self.participants if p not in w["participant_time"]]
        rows = int(np.count_nonzero(w["index"][()] <= window))
        if missing or rows < window:
            f.close()
            why = f"it has no {', '.join(missing)}" if missing else f"it has {rows} windows"
            raise ResumeError(f"{self.path}: cannot resume after window {window}: {why}")
        iters = int(np.count_nonzero(f["iterations/window"][()] <= window))
        kept = [t for t in f["warnings"].asstr()[()] if _warning_window(t) <= window]
        self.f = f
        self._cut(rows, iters, len(kept))
        f["warnings"][:] = kept
        resumed = str(f.attrs.get("resumed", ""))
        f.attrs["resumed"] = f"{resumed},{window}" if resumed else str(window)
        return f

    def _commit(self) -> None:
        """The current lengths are the accepted ones."""
        self._rows = self.f["windows/index"].shape[0]
        self._iters = self.f["iterations/window"].shape[0]
        self._warnings = self.f["warnings"].shape[0]

    def _cut(self, rows: int, iters: int, warnings: int) -> None:
        """Every series back to ``rows`` windows, ``iters`` iterations, ``warnings`` warnings."""
        for ds in _series(self.f["windows"]):
            ds.resize((min(rows, ds.shape[0]),))
        for ds in _series(self.f["iterations"]):
            ds.resize((min(iters, ds.shape[0]),))
        self.f["warnings"].resize((min(warnings, self.f["warnings"].shape[0]),))

    @staticmethod
    def _ds(group, name, dtype):
        return group.create_dataset(name, shape=(0,), maxshape=(None,), dtype=dtype, chunks=(256,))

    @staticmethod
    def _append(ds, values: list):
        """``values`` appended to the series ``ds`` (one resize)."""
        n = ds.shape[0]
        ds.resize((n + len(values),))
        ds[n:] = values

    # -- events (coupler/observers.py) ----------------------------------------------------------
    def window_started(self, scheme, window) -> None:
        self._window = window.index

    def iteration_done(self, scheme, window, record: IterationRecord) -> None:
        """Kept in memory; written with the window rows of its batch (one resize per series)."""
        if not self.closed:
            self._pending.append((window.index, record))

    def window_accepted(self, scheme, window, record: WindowRecord) -> None:
        """Kept in memory; the batch is written at a write window or when ``flush_s`` is up."""
        if self.closed:
            return
        self._windows.append((window, record))
        if window.write or time.monotonic() - self._last_write >= self.flush_s:
            self.write_batch()

    def write_batch(self) -> None:
        """The accepted windows and iterations not yet written, whole or not at all, then a
        flush."""
        if self.closed or not (self._windows or self._pending):
            return
        last = self._windows[-1][0].index if self._windows else self._window
        try:
            self._write_iterations()
            self._write_windows()
            self.f.flush()
        except BaseException as exc:
            self._windows, self._pending = [], []     # not on disk; the run stops with the error
            try:
                self._cut(self._rows, self._iters, self._warnings)
            except Exception:
                pass
            if isinstance(exc, OSError):
                raise OutputError(self.path, last, exc) from exc
            raise
        self._windows, self._pending = [], []
        self._last_write = time.monotonic()
        self._commit()

    def _write_windows(self) -> None:
        """The batch's window rows (one resize per series) and their warnings."""
        rows = self._windows
        if not rows:
            return
        w = self.f["windows"]
        for k, get in (("index", lambda n, r: n.index), ("time", lambda n, r: n.t_end),
                       ("iterations", lambda n, r: r.iterations), ("converged", lambda n, r: int(r.converged)),
                       ("relaxation", lambda n, r: _nan(r.relaxation)), ("wall_time", lambda n, r: r.timings.wall),
                       ("coupler_time", lambda n, r: r.timings.coupler), ("mapping_time", lambda n, r: r.timings.mapping),
                       ("acceleration_time", lambda n, r: r.timings.acceleration)):
            self._append(w[k], [get(n, r) for n, r in rows])
        for d in self.data:
            self._append(w["residual"][d], [r.residuals.get(d, np.nan) for _, r in rows])
        for p in self.participants:
            self._append(w["participant_time"][p], [r.timings.participants.get(p, 0.0) for _, r in rows])
            self._append(w["solves"][p], [r.solves.get(p, 0) for _, r in rows])
        warned = [f"window {n.index}: {r.warning}" for n, r in rows if r.warning]
        if warned:
            self._append(self.f["warnings"], warned)

    def run_finished(self, scheme, error) -> None:
        """Close the file; a failed run first records why, under the window it stopped in."""
        if error is not None:
            self.warning(self._window, f"aborted: {type(error).__name__}: {error}")
        self.close()

    # -- writing -------------------------------------------------------------------------------
    def _write_iterations(self) -> None:
        rows, self._pending = self._pending, []
        if not rows:
            return
        it = self.f["iterations"]
        n0 = it["window"].shape[0]
        put = self._append
        put(it["window"], [n for n, _ in rows])
        put(it["iteration"], [r.k for _, r in rows])
        put(it["relaxation"], [_nan(r.relaxation) for _, r in rows])
        for d in self.data:
            put(it["residual"][d], [r.residuals.get(d, np.nan) for _, r in rows])
        mg = it["measure"]
        keys = sorted({k for _, r in rows for k in r.measures} | set(mg.keys()))
        for k in keys:
            if k not in mg:
                ds = self._ds(mg, k, "f8")
                ds.resize((n0,))
                ds[:] = np.nan
            put(mg[k], [r.measures.get(k, np.nan) for _, r in rows])

    def warning(self, window: int, text: str) -> None:
        """``text`` recorded under ``window``, after every accepted window before it."""
        if self.closed:
            return
        self.write_batch()
        self._append(self.f["warnings"], [f"window {window}: {text}"])
        self.f.flush()
        self._commit()

    def close(self) -> None:
        if not self.closed:
            try:
                self.write_batch()
            finally:
                self.closed = True
                self.f.close()


def read(path: str | Path) -> dict:
    """The whole history as nested dicts of numpy arrays (for post-processing and tests)."""
    out: dict = {}
    with h5py.File(path, "r") as f:
        def walk(g, d):
            for k, v in g.items():
                if isinstance(v, h5py.Group):
                    walk(v, d.setdefault(k, {}))
                else:
                    d[k] = v.asstr()[()] if v.dtype == _STR else v[()]
        walk(f, out)
        out["attrs"] = dict(f.attrs)
    return out
