"""A participant with first-order relaxation dynamics, for tests of steady-state marching
(coupler/steady.py) with a closed-form discrete solution.

``RelaxingSolid`` reads ``force`` and writes ``displacement`` on the points it is given:

    tau d' = c F / A - d,        backward Euler:  d_{n+1} = (d_n + (dt / tau) c F / A) / (1 + dt / tau).

Coupled with coupler/reference/synthetic.py's fluid F = (f0 - m d) A and converged in every
window, the coupled discrete solution is the geometric sequence

    d_n = d* + (d_0 - d*) rho^n,   d* = c f0 / (1 + m c),   rho = 1 / (1 + dt (1 + m c) / tau),

so the steady criterion's stop window and the error left at it follow exactly
(tests/test_steady.py).
"""

from __future__ import annotations

import numpy as np

from ..participant import InterfaceMesh, Participant


class RelaxingSolid(Participant):
    reads = {"force": "nodes"}
    writes = {"displacement": "nodes"}
    components = {"displacement": 3}

    def __init__(self, points, areas, compliance=1.0, tau=1.0, name="solid"):
        super().__init__()
        self.name = name
        self.points, self.areas = np.asarray(points, float), np.asarray(areas, float)
        self.c, self.tau = float(compliance), float(tau)
        self.written: list[int] = []          # the windows accepted with Window.write

    def start(self):
        self.d_old = np.zeros((len(self.points), 3))
        self.d = self.d_old.copy()
        return {"nodes": InterfaceMesh("nodes", self.points)}

    def solve(self, window, inputs):
        k = window.dt / self.tau
        self.d = (self.d_old + k * self.c * inputs["force"] / self.areas[:, None]) / (1.0 + k)
        return {"displacement": self.d.copy()}

    def save_state(self):
        self._ckpt = self.d_old.copy()

    def restore_state(self):
        self.d_old = self._ckpt.copy()

    def accept(self, window):
        self.d_old = self.d.copy()
        if window.write:
            self.written.append(window.index)
