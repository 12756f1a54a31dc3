"""Resume: the coupler's state at every write window, and a run continued from it.

At every write window, after every participant accepted it (and wrote its own restart data) and
every other observer recorded it, :class:`StateWriter` replaces ``<output_dir>/coupler_state.npz``
atomically (temporary name, fsync, rename). It holds the window (index, end time, dt), every
coupled field's accepted value and its past values (the predictor's history), the accelerator's
state (``get_state()``: IQN's columns V, W of the reused windows with their Gram matrix and
window tags, IQN-IMVJ's inverse Jacobian, Aitken's last factor, the per-data scaling) and the
case's fingerprint (dt, t_start, scheme, participants, data, accelerator and predictor types).
No convergence measure carries anything from one window to the next (each resets in
``new_window``), so the criteria have no state; neither have the predictors (their past values
live in the data).

A resumed run (``python -m coupler run CASE --resume``; ``case.build(..., resume=point)``)
checks the fingerprint against the case file, calls ``resume_at(t, index)`` on every
participant before ``start()``, restores the data and the accelerator, reopens the history,
watch points and recorded data truncated to the window, and goes on with window index + 1. The
windows after it are then computed from the same numbers as in an uninterrupted run: with
participants that restart exactly (the reference participants here), the resumed run is
bit-identical to the uninterrupted one.

The file is an ``.npz`` without pickles: the arrays, and the tree around them as JSON
(``__meta__``; Python writes floats as their shortest exact repr, so scalars round-trip exactly).
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .observers import Observer, OutputError
from .participant import ParticipantError
from .run_dir import RESTART, STATE, ResumeError, RunDirError, write_atomic

FORMAT = 1
_ARRAY = "__array__"
_KEYS = {"dt": "run.dt", "t_start": "run.t_start", "scheme": "coupling.scheme", "participants": "participants",
         "data": "data", "acceleration": "coupling.acceleration.type", "predictor": "coupling.predictor"}


# -- trees of arrays in one file ------------------------------------------------------------------
def _flatten(value, arrays: dict):
    """The JSON part of ``value``; its arrays go to ``arrays`` under generated names."""
    if isinstance(value, np.ndarray):
        key = f"a{len(arrays)}"
        arrays[key] = value
        return {_ARRAY: key}
    if isinstance(value, dict):
        return {str(k): _flatten(v, arrays) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_flatten(v, arrays) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def _unflatten(meta, arrays):
    """The tree of :func:`_flatten`'s JSON part with its arrays put back."""
    if isinstance(meta, dict):
        if set(meta) == {_ARRAY}:
            return np.array(arrays[meta[_ARRAY]])
        return {k: _unflatten(v, arrays) for k, v in meta.items()}
    if isinstance(meta, list):
        return [_unflatten(v, arrays) for v in meta]
    return meta


def write_tree(path: Path, tree: dict) -> None:
    """Write a tree (dicts, lists, numpy arrays, numbers, strings, None) atomically."""
    arrays: dict = {}
    meta = json.dumps(_flatten(tree, arrays))
    buf = io.BytesIO()
    np.savez(buf, __meta__=np.array(meta), **arrays)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    write_atomic(Path(path), buf.getvalue())


def read_tree(path: Path) -> dict:
    """The tree written by :func:`write_tree`."""
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files if k != "__meta__"}
        return _unflatten(json.loads(str(z["__meta__"])), arrays)


# -- the coupler's state ----------------------------------------------------------------------------
@dataclass(frozen=True)
class ResumePoint:
    """The last written state of a run: window ``index`` ended at time ``t``."""

    index: int
    t: float
    state: dict
    path: Path


def load_point(directory: Path) -> ResumePoint:
    """The state of the run in ``directory`` (``coupler_state.npz``)."""
    path = Path(directory) / STATE
    try:
        state = read_tree(path)
    except FileNotFoundError:
        raise RunDirError(f"{directory}: nothing to resume: no {STATE}") from None
    except (OSError, ValueError, KeyError) as exc:
        raise ResumeError(f"{path}: unreadable coupler state: {exc}") from None
    if state.get("format") != FORMAT:
        raise ResumeError(f"{path}: state format {state.get('format')!r}, this coupler reads {FORMAT}")
    return ResumePoint(int(state["index"]), float(state["t"]), state, path)


def fingerprint(case) -> dict:
    """What a resumed run must keep from the run it continues."""
    cc = case.coupling
    return {"dt": case.run.dt, "t_start": case.run.t_start, "scheme": cc.scheme,
            "participants": {n: case.participants[n].type for n in cc.order},
            "data": [[d.name, d.writer, d.reader] for d in case.data],
            "acceleration": cc.acceleration.type if cc.acceleration else None,
            "predictor": cc.predictor.type}


def check_case(case, point: ResumePoint, history: Path | None = None) -> None:
    """The case file may change the number of windows, tolerances and outputs, not what the
    saved state means; and it must ask for more windows than the run has. ``history``: the
    history file the resumed run continues (it must be there)."""
    now, was = fingerprint(case), point.state.get("case", {})
    for key, value in now.items():
        if was.get(key) != value:
            raise ResumeError(f"{case.path}: {_KEYS[key]}: {value!r} differs from the run being resumed in "
                              f"{point.path.parent} ({was.get(key)!r}); a resumed run must keep it")
    if point.index >= case.run.windows:
        raise RunDirError(f"{point.path.parent}: the run has {point.index} windows already and the case asks for "
                          f"{case.run.windows}: nothing to resume (raise run.end_time or run.windows to go on)")
    if history is not None and not Path(history).is_file():
        raise ResumeError(f"{history}: missing: the resumed run would continue it (the run had no history: "
                          "resume with --no-history)")


def scheme_state(scheme, window, case_fingerprint: dict) -> dict:
    """The coupler's part of a restart point, after ``window`` was accepted."""
    acc = scheme.accelerator
    return {"format": FORMAT, "index": window.index, "t": window.t_end, "dt": window.dt,
            "case": case_fingerprint,
            "data": {n: {"value": d.value, "past": list(d.past)} for n, d in scheme.data.items()},
            "accelerator": acc.get_state() if acc is not None else None}


def restore(point: ResumePoint, data: list, accelerator) -> None:
    """Put the saved values, past values and accelerator state back (after ``start()``)."""
    saved = point.state["data"]
    for d in data:
        if d.name not in saved:
            raise ResumeError(f"{point.path}: holds no data {d.name!r}")
        value = np.asarray(saved[d.name]["value"], float)
        if value.shape != tuple(d.shape):
            raise ResumeError(f"{point.path}: data {d.name!r} has shape {value.shape} there and {tuple(d.shape)} "
                              "now (an interface mesh changed)")
        d.value = value.copy()
        d.past = [np.array(p, float) for p in saved[d.name]["past"]]
    if accelerator is not None:
        try:
            accelerator.set_state(point.state["accelerator"])
        except (ValueError, KeyError, TypeError) as exc:
            raise ResumeError(f"{point.path}: the accelerator's state does not fit this case: {exc}") from None


class StateWriter(Observer):
    """Writes the coupler's state at every write window; told last of every window, so that a
    state names a window that every participant and every other observer has written."""

    def __init__(self, path: Path, case_fingerprint: dict):
        self.path, self.fingerprint = Path(path), case_fingerprint

    def window_accepted(self, scheme, window, record) -> None:
        """At a write window: the state, atomically (OutputError naming it if that fails)."""
        if not window.write:
            return
        try:
            write_tree(self.path, scheme_state(scheme, window, self.fingerprint))
        except OSError as exc:
            raise OutputError(self.path, window.index, exc) from exc


# -- restart data of in-process numpy participants ----------------------------------------------------
def restart_file(participant, index: int) -> Path:
    """``<run_dir>/restart/<name>/<index>.npz``: where a participant without an output place
    of its own keeps the restart data of write window ``index``."""
    return Path(participant.run_dir) / RESTART / participant.name / f"{index:06d}.npz"


class NumpyRestart:
    """Restart for an in-process participant whose state is a few numpy arrays (mixin, before
    :class:`~coupler.participant.Participant`). The class defines ``restart_state()`` (a tree of
    arrays) and ``set_restart_state(tree)``, calls :meth:`write_restart` in ``accept`` and
    :meth:`apply_restart` at the end of ``start``."""

    _restart: dict | None = None

    def restart_state(self) -> dict:
        """The accepted state as a tree of arrays (override)."""
        raise NotImplementedError

    def set_restart_state(self, state: dict) -> None:
        """Take the state of :meth:`restart_state` back, in ``start()`` (override)."""
        raise NotImplementedError

    def write_restart(self, window) -> None:
        """At a write window (and when the runner gave a run directory): the restart file."""
        if not window.write or getattr(self, "run_dir", None) is None:
            return
        path = restart_file(self, window.index)
        try:
            write_tree(path, {"index": window.index, "t": window.t_end, "state": self.restart_state()})
        except OSError as exc:
            raise ParticipantError(f"{self.name}: cannot write its restart file {path}: {exc}") from exc

    def resume_at(self, t: float, index: int) -> None:
        """Read the restart data of write window ``index`` (ended at ``t``); start() applies them."""
        if getattr(self, "run_dir", None) is None:
            raise ParticipantError(f"{self.name}: cannot resume without a run directory")
        path = restart_file(self, index)
        try:
            tree = read_tree(path)
        except (OSError, ValueError, KeyError) as exc:
            raise ParticipantError(f"{self.name}: no restart data for window {index} ({path}): {exc}") from None
        if tree["index"] != index or abs(tree["t"] - t) > 1e-12 * max(1.0, abs(t)):
            raise ParticipantError(f"{self.name}: {path} is window {tree['index']} at t = {tree['t']!r}, "
                                   f"not window {index} at t = {t!r}")
        self._restart = tree["state"]

    def apply_restart(self) -> None:
        """At the end of ``start()``: the state read by :meth:`resume_at`, if any."""
        if self._restart is not None:
            self.set_restart_state(self._restart)
            self._restart = None
