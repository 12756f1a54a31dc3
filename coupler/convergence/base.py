"""Convergence measure interface: ``new_window()``, then ``measure(r, x_tilde)`` per iteration,
returning (value, converged). ``value`` is what is compared with ``limit`` (stored in histories).

``on`` says where the data are measured: ``"writer"`` (default, the data as the writer produced
them, on its mesh) or ``"reader"`` (after the data's mapping, as the reader receives them; the
mappings are linear, so the mapped residual is the residual of the mapped data). The reader's
view is the one the coupled solution is defined by: a conservative force mapping discards the
part of the fluid's face forces that no solid node feels, and in a parallel (Jacobi) scheme that
part would otherwise have to converge too before the window is accepted.
"""

from __future__ import annotations

import numpy as np


class Measure:
    DEFAULTS = {"data": "", "limit": 1e-6, "on": "writer"}

    def __init__(self, **params):
        self.params = {**self.DEFAULTS, **params}
        self.data = str(self.params["data"])
        self.limit = float(self.params["limit"])
        if not self.limit > 0:
            raise ValueError(f"convergence limit must be > 0, got {self.limit}")
        self.on = str(self.params["on"])
        if self.on not in ("writer", "reader"):
            raise ValueError(f"convergence 'on' must be 'writer' or 'reader', got {self.on!r}")
        self.value = np.inf

    def new_window(self) -> None:
        self.value = np.inf

    def measure(self, r: np.ndarray, x_tilde: np.ndarray) -> tuple[float, bool]:
        self.value, ok = self._measure(np.asarray(r, float), np.asarray(x_tilde, float))
        return self.value, ok

    def _measure(self, r, x_tilde):  # override
        raise NotImplementedError
