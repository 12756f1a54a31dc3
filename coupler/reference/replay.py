"""A participant that replays recorded interface data (coupler/observers.py DataRecorder):
window n writes the values recorded for window n, on the recorded mesh, and ignores what it
reads. With it the fluid alone can be run through the same motion as a coupled run, one pass
per window, to measure what the coupling itself costs."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np

from ..participant import InterfaceMesh, Participant


class ReplayParticipant(Participant):
    DEFAULTS = {"file": "", "data": "Displacement", "reads": "Force", "mesh_name": "replay"}

    def __init__(self, file: str = "", data: str = "Displacement", reads: str = "Force",
                 mesh_name: str = "replay"):
        super().__init__()
        if not file:
            raise ValueError("key 'file' (the recorded data.h5) is missing")
        self.file, self.data, self.mesh_name = Path(file), data, mesh_name
        self.writes = {data: mesh_name}
        self.reads = {reads: mesh_name} if reads else {}

    def start(self) -> dict[str, InterfaceMesh]:
        if not self.file.exists():
            raise FileNotFoundError(f"replay: recorded file {self.file} does not exist")
        with h5py.File(self.file) as f:
            if self.data not in f or f"points/{self.data}" not in f:
                raise KeyError(f"replay: {self.file} has no recorded {self.data!r} with its points")
            self.values = f[self.data][...]
            self.times = f["time"][...]
            pts = f[f"points/{self.data}"][...]
        return {self.mesh_name: InterfaceMesh(self.mesh_name, pts)}

    def solve(self, window, inputs):
        n = window.index - 1
        if n >= len(self.values):
            raise IndexError(f"replay: window {window.index} beyond the {len(self.values)} recorded")
        if abs(self.times[n] - window.t_end) > 1e-9 * max(1.0, abs(window.t_end)):
            raise ValueError(f"replay: window {window.index} ends at {window.t_end}, recorded {self.times[n]}")
        return {self.data: self.values[n].copy()}

    def resume_at(self, t, index):
        """Nothing to restore: window n replays record n (start() checks the file)."""
