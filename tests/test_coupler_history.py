"""The HDF5 history survives a crash: it is flushed after every accepted window."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from coupler.history import read
from coupler.reference.tube1d import TubeWall

ROOT = Path(__file__).resolve().parents[1]


class CrashingWall(TubeWall):
    """A tube wall whose process dies abruptly (no clean-up at all) in window ``crash_at``."""

    DEFAULTS = {**TubeWall.DEFAULTS, "crash_at": 3}

    def __init__(self, crash_at=3, **params):
        super().__init__(**params)
        self.crash_at = crash_at

    def solve(self, window, inputs):
        if window.index == self.crash_at:
            os._exit(17)
        return super().solve(window, inputs)


def test_history_survives_hard_crash(tmp_path):
    case = (ROOT / "cases/tube1d/case.toml").read_text()
    case = case.replace('type = "tube1d.wall"', 'type = "test_coupler_history:CrashingWall"\ncrash_at = 4')
    case = case.replace("[run]\n", "[run]\nhistory_flush = 0          # every window on disk: a SIGKILL loses none\n")
    p = tmp_path / "case.toml"
    p.write_text(case)
    env = {"PYTHONPATH": f"{ROOT}{os.pathsep}{ROOT / 'tests'}", "PATH": "/usr/bin:/bin"}
    out = subprocess.run([sys.executable, "-m", "coupler", "run", str(p), "--output", str(tmp_path / "out"), "--quiet"],
                         capture_output=True, text=True, cwd=ROOT, env=env)
    assert out.returncode == 17, out.stderr
    h = read(tmp_path / "out" / "history.h5")
    np.testing.assert_array_equal(h["windows"]["index"], [1, 2, 3])
    assert h["windows"]["converged"].all()
    assert (h["windows"]["coupler_time"] > 0).all()
