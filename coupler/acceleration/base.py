"""Accelerator interface (Kratos-CoSimulation-like: ``update(r, x)`` returns the update).

Life cycle per time window, driven by the coupling scheme only::

    new_window()                       # a new window starts
    dx = update(r, x)                  # each non-converged iteration: x_next = x + dx
    end_window()                       # the window was accepted (store data for reuse)

``get_state()`` / ``set_state(state)`` between windows: what carries over to the next window
(the reused columns, a factor, a Jacobian), for a resumed run (coupler/resume.py).

``r = x~ - x`` is the residual of the fixed-point operator x~ = H(x). ``weights`` (set by the
wrapper for each window, None = unit) scale the inner products: the accelerator then works in the
norm ||W r||, which is how parallel schemes balance data of different magnitudes.
"""

from __future__ import annotations

import numpy as np


class Accelerator:
    DEFAULTS: dict = {}

    def __init__(self, **params):
        self.params = {**self.DEFAULTS, **params}
        self.weights: np.ndarray | None = None
        self.relaxation: float | None = None  # last relaxation factor used (for histories)
        self.iteration = 0                     # iterations in the current window

    # -- hooks ----------------------------------------------------------------------------------
    def new_window(self) -> None:
        self.iteration = 0

    def update(self, r: np.ndarray, x: np.ndarray) -> np.ndarray:
        dx = self.compute_update(np.asarray(r, float), np.asarray(x, float))
        self.iteration += 1
        return dx

    def compute_update(self, r: np.ndarray, x: np.ndarray) -> np.ndarray:  # override
        raise NotImplementedError

    def converged(self, r: np.ndarray, x: np.ndarray) -> None:  # override
        """The window's last iteration converged with residual ``r`` at input ``x`` (no update
        follows). Default: nothing is kept."""

    def end_window(self) -> None:
        pass

    # -- state between windows (coupler/resume.py) ----------------------------------------------
    def get_state(self) -> dict:
        """What the next window depends on, as a tree of numbers and arrays: written at every
        write window so that a resumed run goes on exactly as an uninterrupted one."""
        return {"relaxation": self.relaxation, "weights": self.weights}

    def set_state(self, state: dict) -> None:
        """Restore what :meth:`get_state` gave (between windows)."""
        self.relaxation = state["relaxation"]
        self.weights = None if state["weights"] is None else np.array(state["weights"], float)

    # -- helpers --------------------------------------------------------------------------------
    def _w(self, v: np.ndarray) -> np.ndarray:
        return v if self.weights is None else self.weights * v

    def dot(self, a: np.ndarray, b: np.ndarray) -> float:
        return float(np.dot(self._w(a), self._w(b)))
