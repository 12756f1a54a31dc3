"""Data gathering for accelerators: concatenates the coupled data arrays into one vector,
applies per-data scaling (parallel schemes), and splits the update back.

Scaling (``scaling`` parameter of the acceleration table):

* ``"none"``: unit weights (serial schemes accelerate one data field: nothing to balance);
* ``"value"`` (default for parallel schemes): the weight of data d in window n is
  1 / ||x_d|| from the first iterate of the window (the norm of the data *values*), so that,
  e.g., pressures of 1e3 Pa and displacements of 1e-5 m weigh equally in the least-squares
  problem (the idea of preCICE's pre-scaling of parallel IQN, applied to the values). If the
  first iterate of a field is all zero (typically the first window), the norm of its first
  output x~_d is used; if that is zero too, the previous window's weight (or 1). The weights are
  fixed at the first update of the window and stay constant within it.
* a table ``{data = factor}``: constant weights 1 / factor.
"""

from __future__ import annotations

import numpy as np


class AcceleratedData:
    def __init__(self, accelerator, names: list[str], shapes: dict[str, tuple], scaling="none"):
        self.acc = accelerator
        self.names = list(names)
        self.shapes = {n: tuple(shapes[n]) for n in self.names}
        self.sizes = {n: int(np.prod(self.shapes[n])) for n in self.names}
        self.offsets = {}
        off = 0
        for n in self.names:
            self.offsets[n] = (off, off + self.sizes[n])
            off += self.sizes[n]
        self.n = off
        self.scaling = scaling
        self._scale = {n: 1.0 for n in self.names}
        self._first = True

    def concat(self, values: dict[str, np.ndarray]) -> np.ndarray:
        return np.concatenate([np.asarray(values[n], float).ravel() for n in self.names])

    def split(self, vec: np.ndarray) -> dict[str, np.ndarray]:
        return {n: vec[a:b].reshape(self.shapes[n]).copy() for n, (a, b) in self.offsets.items()}

    def new_window(self) -> None:
        self._first = True
        self.acc.new_window()

    def _set_weights(self, x: dict[str, np.ndarray], x_tilde: dict[str, np.ndarray]) -> None:
        if isinstance(self.scaling, dict):
            for n in self.names:
                self._scale[n] = float(self.scaling.get(n, 1.0))
        elif self.scaling == "value":
            for n in self.names:
                for v in (x[n], x_tilde[n]):
                    s = float(np.linalg.norm(v))
                    if s > 0.0 and np.isfinite(s):
                        self._scale[n] = s
                        break
        if self.scaling == "none" or len(self.names) == 1 and not isinstance(self.scaling, dict):
            self.acc.weights = None
        else:
            w = np.empty(self.n)
            for n, (a, b) in self.offsets.items():
                w[a:b] = 1.0 / self._scale[n]
            self.acc.weights = w

    def update(self, x: dict[str, np.ndarray], x_tilde: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Next iterate from the input ``x`` and output ``x_tilde`` of the fixed-point operator."""
        if self._first:
            self._set_weights(x, x_tilde)
            self._first = False
        xv = self.concat(x)
        rv = self.concat(x_tilde) - xv
        return self.split(xv + self.acc.update(rv, xv))

    def converged(self, x: dict[str, np.ndarray], x_tilde: dict[str, np.ndarray]) -> None:
        """The window converged at input ``x`` with output ``x_tilde`` (no update follows)."""
        if self._first:        # converged at the first iteration: no weights set, nothing to keep
            return
        xv = self.concat(x)
        self.acc.converged(self.concat(x_tilde) - xv, xv)

    def end_window(self) -> None:
        self.acc.end_window()

    def get_state(self) -> dict:
        """The per-data scales (a window whose data are all zero keeps the last ones) and the
        accelerator's state (coupler/resume.py)."""
        return {"names": list(self.names), "scale": [self._scale[n] for n in self.names],
                "accelerator": self.acc.get_state()}

    def set_state(self, state: dict) -> None:
        if list(state["names"]) != self.names:
            raise ValueError(f"accelerated data {state['names']} in the state, {self.names} now")
        self._scale = {n: float(s) for n, s in zip(self.names, state["scale"])}
        self.acc.set_state(state["accelerator"])
