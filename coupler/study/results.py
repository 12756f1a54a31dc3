"""What a study reads from a finished scene: its HDF5 history (coupler/history.py), its watch-point
CSVs and recorded fields (data.h5), and the errors of its quantities against the reference.

Errors are compared on the reference's time axis (its window end times). A scene with the same
windows is compared window by window; one with another window size is interpolated linearly in
time onto the reference's windows that lie within its own first and last window (the scene's
``interpolated`` flag). The error of a series s against the reference r is reported relative to
the reference's range R = max(r) - min(r) over the whole run (all points and components of a
field): ``max`` = max |s - r| / R, ``rms`` = sqrt(mean (s - r)^2) / R; None when R = 0 or when
the series cannot be compared (a field on another interface mesh).
"""

from __future__ import annotations

import csv
from pathlib import Path

import h5py
import numpy as np

from .. import history
from .spec import Quantity


def summary(run_dir: Path, participants: list[str]) -> dict:
    """Windows, iterations per window (mean, max), solves of each participant and the seconds
    spent in it, from the scene's history: the solves are the history's per-window count
    /windows/solves/<participant> (its solve calls, a lead's first solve and any extra solve a
    scheme makes included); a history without that series counts one solve per coupling
    iteration, which is what every scheme of coupler/schemes without a lead does."""
    w = history.read(Path(run_dir) / "history.h5")["windows"]
    it = np.asarray(w["iterations"], int)
    n = len(it)
    recorded = w.get("solves", {})
    solves = {p: int(np.sum(recorded[p])) if p in recorded else int(it.sum()) for p in participants}
    seconds = w.get("participant_time", {})
    return {
        "windows": n,
        "iterations_mean": float(np.mean(it)) if n else 0.0,
        "iterations_max": int(np.max(it)) if n else 0,
        "solves": solves,
        "solves_per_window": {p: s / n if n else 0.0 for p, s in solves.items()},
        "participant_time": {p: float(np.sum(seconds[p])) for p in participants if p in seconds},
    }


def _watch(path: Path) -> tuple[np.ndarray, dict]:
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    head = rows[0] if rows else ["time"]
    body = np.array(rows[1:], dtype=float).reshape(-1, len(head))
    return body[:, 0], {h: body[:, i] for i, h in enumerate(head) if i > 0}


def series(run_dir: Path, q: Quantity) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The window end times and the columns of one quantity of a finished run."""
    run_dir = Path(run_dir)
    if q.kind == "watch":
        return _watch(run_dir / f"watch_{q.name}.csv")
    if q.kind == "record":
        with h5py.File(run_dir / "data.h5", "r") as f:
            return f["time"][()], {q.name: f[q.name][()]}
    w = history.read(run_dir / "history.h5")["windows"]
    value = w
    for part in q.name.split("/"):
        value = value[part]
    return np.asarray(w["time"]), {q.name: np.asarray(value, float)}


def _interpolate(t: np.ndarray, v: np.ndarray, tq: np.ndarray) -> np.ndarray:
    """v(t) at the times tq (within t[0] .. t[-1]), linear in time; any trailing shape."""
    i = np.clip(np.searchsorted(t, tq, side="right") - 1, 0, len(t) - 2)
    w = ((tq - t[i]) / (t[i + 1] - t[i])).reshape((-1,) + (1,) * (v.ndim - 1))
    return v[i] * (1.0 - w) + v[i + 1] * w


def on_reference_times(t_ref: np.ndarray, t: np.ndarray, v: np.ndarray):
    """(mask of the reference windows compared, the values there, whether interpolated)."""
    if len(t) == len(t_ref) and np.allclose(t, t_ref, rtol=1e-9, atol=0.0):
        return np.ones(len(t_ref), bool), v, False
    eps = 1e-9 * max(1.0, float(np.max(np.abs(t_ref))) if len(t_ref) else 1.0)
    inside = (t_ref >= t[0] - eps) & (t_ref <= t[-1] + eps) if len(t) else np.zeros(len(t_ref), bool)
    if len(t) < 2:
        return inside, v[:inside.sum()], True
    return inside, _interpolate(t, v, np.clip(t_ref[inside], t[0], t[-1])), True


def signal_range(values: np.ndarray) -> float:
    return float(np.max(values) - np.min(values)) if np.size(values) else 0.0


def column_error(ref: np.ndarray, inside: np.ndarray, values: np.ndarray) -> dict | None:
    """max and rms of values - ref[inside], relative to the reference's range (module doc)."""
    r = ref[inside]
    span = signal_range(ref)
    if span == 0.0 or r.shape != values.shape or not len(r):
        return None
    d = np.abs(values - r)
    return {"max": float(np.max(d)) / span, "rms": float(np.sqrt(np.mean(d**2))) / span}


def errors(reference: dict, scene: dict) -> tuple[dict, bool]:
    """Errors of every column of a scene against the reference; both given as
    {spec: (times, {column: values})}. Returns ({column: {max, rms} or None}, interpolated)."""
    out, interpolated = {}, False
    for spec, (t_ref, ref_cols) in reference.items():
        t, cols = scene[spec]
        for name, ref in ref_cols.items():
            if name not in cols or cols[name].shape[1:] != ref.shape[1:]:
                out[name] = None
                continue
            inside, values, interp = on_reference_times(t_ref, t, cols[name])
            interpolated |= interp
            out[name] = column_error(ref, inside, values)
    return out, interpolated
