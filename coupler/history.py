"""Per-window coupling history in HDF5 (h5py): an observer of the window loop
(coupler/observers.py), flushed after every accepted window so that a crashed or killed run
keeps everything up to its last accepted window, and the reason it stopped.

Layout (all datasets grow along axis 0)::

    /windows/index, time, iterations, converged, relaxation, wall_time,
             coupler_time, mapping_time, acceleration_time
    /windows/residual/<data>          final residual norm per data field
    /windows/participant_time/<name>  wall time spent in each participant (s)
    /windows/solves/<name>            solves of each participant in the window (a lead's pre-solve counts)
    /iterations/window, iteration, relaxation, residual/<data>, measure/<key>
    /warnings                          strings "window <n>: <text>"
    attrs: as given (the case runner: case, scheme, accelerator, dt, windows)
"""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

from .observers import IterationRecord, Observer, WindowRecord

_STR = h5py.string_dtype()


def _nan(value):
    return np.nan if value is None else value


class History(Observer):
    """The history file as an observer of the window loop (layout above)."""

    def __init__(self, path: str | Path, data: list[str], participants: list[str], attrs: dict | None = None):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.f = h5py.File(self.path, "w")
        for k, v in (attrs or {}).items():
            self.f.attrs[k] = v if not isinstance(v, (list, tuple)) else ",".join(map(str, v))
        self.data, self.participants = list(data), list(participants)
        w = self.f.create_group("windows")
        for k, dt in (("index", "i8"), ("time", "f8"), ("iterations", "i8"), ("converged", "i1"),
                      ("relaxation", "f8"), ("wall_time", "f8"), ("coupler_time", "f8"),
                      ("mapping_time", "f8"), ("acceleration_time", "f8")):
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
        self._pending: list = []   # (window index, IterationRecord) of the current window
        self._window = 1
        self.closed = False

    @staticmethod
    def _ds(group, name, dtype):
        return group.create_dataset(name, shape=(0,), maxshape=(None,), dtype=dtype, chunks=(256,))

    @staticmethod
    def _append(ds, value):
        n = ds.shape[0]
        ds.resize((n + 1,))
        ds[n] = value

    # -- events (coupler/observers.py) ----------------------------------------------------------
    def window_started(self, scheme, window) -> None:
        self._window = window.index

    def iteration_done(self, scheme, window, record: IterationRecord) -> None:
        """Buffered in memory; written with the window's record (one resize per dataset)."""
        if not self.closed:
            self._pending.append((window.index, record))

    def window_accepted(self, scheme, window, record: WindowRecord) -> None:
        if self.closed:
            return
        self._write_iterations()
        w, t = self.f["windows"], record.timings
        for k, v in (("index", window.index), ("time", window.t_end), ("iterations", record.iterations),
                     ("converged", int(record.converged)), ("relaxation", _nan(record.relaxation)),
                     ("wall_time", t.wall), ("coupler_time", t.coupler), ("mapping_time", t.mapping),
                     ("acceleration_time", t.acceleration)):
            self._append(w[k], v)
        for d in self.data:
            self._append(w["residual"][d], record.residuals.get(d, np.nan))
        for p in self.participants:
            self._append(w["participant_time"][p], t.participants.get(p, 0.0))
            self._append(w["solves"][p], record.solves.get(p, 0))
        if record.warning:
            self.warning(window.index, record.warning, flush=False)
        self.f.flush()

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
        n1 = n0 + len(rows)

        def put(ds, vals):
            ds.resize((n1,))
            ds[n0:n1] = vals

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

    def warning(self, window: int, text: str, flush: bool = True) -> None:
        if self.closed:
            return
        self._append(self.f["warnings"], f"window {window}: {text}")
        if flush:
            self.f.flush()

    def close(self) -> None:
        if not self.closed:
            self._write_iterations()
            self.f.close()
            self.closed = True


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
