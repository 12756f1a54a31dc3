"""A run directory's files, read for the report (coupler/report/__init__.py)."""

from __future__ import annotations

import csv
import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..history import read
from ..run_dir import HISTORY, MARKER, WATCH_GLOB


class ReportError(ValueError):
    """The run directory cannot be reported on: the message names the file."""


@dataclass
class RunData:
    """What the report reads: ``windows`` and ``iterations`` (the history's groups as numpy
    arrays; only the iterations of accepted windows), ``attrs`` of the history, ``warnings``,
    ``watch`` (file stem -> column -> array), ``status`` (run.json, or None) and the
    convergence ``limits`` by measure key (from the case file, when it can be read)."""

    path: Path
    windows: dict
    iterations: dict
    attrs: dict
    warnings: list
    watch: dict = field(default_factory=dict)
    status: str | None = None
    limits: dict = field(default_factory=dict)
    watched: dict = field(default_factory=dict)     # watch name -> its data's name (case file)


def load(run_dir: str | Path) -> RunData:
    """Read the run directory; a clear error when its history is missing or unreadable."""
    path = Path(run_dir)
    hist = path / HISTORY
    if not hist.is_file():
        raise ReportError(f"{hist}: no history (was the run made with --no-history, or is this not a run directory?)")
    try:
        h = read(hist)
    except OSError as exc:
        raise ReportError(f"{hist}: cannot read the history: {exc}") from None
    windows = h.get("windows", {})
    accepted = set(np.asarray(windows.get("index", []), int).tolist())
    its = h.get("iterations", {})
    keep = np.isin(np.asarray(its.get("window", []), int), list(accepted))
    case = read_case(h.get("attrs", {}).get("case"), path)
    return RunData(path, windows, filter_rows(its, keep), h.get("attrs", {}),
                   [str(w) for w in np.atleast_1d(h.get("warnings", []))], read_watch(path),
                   read_status(path / MARKER), limits(case),
                   {w.get("name"): w.get("data") for w in case.get("run", {}).get("watch", [])})


def filter_rows(group: dict, keep: np.ndarray) -> dict:
    """Every array of a nested dict of per-iteration series, rows ``keep`` only."""
    return {k: filter_rows(v, keep) if isinstance(v, dict) else np.asarray(v)[keep] for k, v in group.items()}


def read_watch(path: Path) -> dict:
    """stem -> column -> float array of every ``watch_*.csv`` (a half-written last row is dropped)."""
    out = {}
    for f in sorted(path.glob(WATCH_GLOB)):
        with open(f, newline="") as fh:
            rows = list(csv.reader(fh))
        if not rows:
            continue
        head, body = rows[0], [r for r in rows[1:] if len(r) == len(rows[0])]
        out[f.stem] = {c: np.array([float(r[i]) for r in body]) for i, c in enumerate(head)}
    return out


def read_status(marker: Path) -> str | None:
    try:
        return json.loads(marker.read_text()).get("status")
    except (OSError, ValueError):
        return None


def read_case(case: str | None, run_dir: Path) -> dict:
    """The run's case file as a TOML tree (empty when it is gone or unreadable: the report goes
    on without the limits and units it gives)."""
    if not case:
        return {}
    p = Path(case)
    for cand in (p, Path.cwd() / p, run_dir / p):
        try:
            return tomllib.loads(cand.read_text())
        except (OSError, ValueError):
            continue
    return {}


def limits(case: dict) -> dict:
    """measure key ``<data>:<type>:<i>`` -> limit of the case's [[coupling.convergence]]."""
    conv = case.get("coupling", {}).get("convergence", [])
    return {f"{c.get('data')}:{c.get('type')}:{i}": float(c["limit"]) for i, c in enumerate(conv) if "limit" in c}


UNITS = {"displacement": "m", "force": "N", "pressure": "Pa", "traction": "Pa", "velocity": "m/s"}


def unit(data: str | None) -> str | None:
    """The SI unit of a coupled data field by its usual name (None when the name says none)."""
    return UNITS.get((data or "").lower())
