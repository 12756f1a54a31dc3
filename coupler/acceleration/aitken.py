"""Aitken dynamic relaxation (Kuettler & Wall, Comput. Mech. 43 (2008) 61-72: the Aitken
delta^2 relaxation factor written out here).

    omega_k = -omega_{k-1} * r_{k-1}^T (r_k - r_{k-1}) / ||r_k - r_{k-1}||^2

with x_{k+1} = x_k + omega_k r_k. The first iteration of a window uses

    omega_0 = sign(omega_last) * min(|omega_last|, initial_relaxation)

(the last factor of the previous window, its sign kept, bounded by the initial factor; the
very first window uses ``initial_relaxation``), following the recommendation of Kuettler & Wall
so that a good factor carries over but a window never starts more aggressively than the user
allows. Every factor is clipped to ``min_relaxation <= |omega| <= max_relaxation`` keeping its
sign: a negative omega is legitimate (it follows from the secant and is what makes Aitken
converge when the Gauss-Seidel operator has a negative eigenvalue below -1).
"""

from __future__ import annotations

import math

import numpy as np

from .base import Accelerator


class Aitken(Accelerator):
    DEFAULTS = {"initial_relaxation": 0.5, "max_relaxation": 1.0, "min_relaxation": 0.0}

    def __init__(self, **params):
        super().__init__(**params)
        self.omega0 = float(self.params["initial_relaxation"])
        self.omega_max = float(self.params["max_relaxation"])
        self.omega_min = float(self.params["min_relaxation"])
        if not 0.0 < self.omega0 <= self.omega_max:
            raise ValueError("aitken: need 0 < initial_relaxation <= max_relaxation")
        if not 0.0 <= self.omega_min <= self.omega0:
            raise ValueError("aitken: need 0 <= min_relaxation <= initial_relaxation")
        self._omega_last: float | None = None
        self._r_prev: np.ndarray | None = None

    def _clip(self, omega: float) -> float:
        s = -1.0 if omega < 0 else 1.0
        return s * min(max(abs(omega), self.omega_min), self.omega_max)

    def new_window(self) -> None:
        super().new_window()
        self._r_prev = None

    def compute_update(self, r: np.ndarray, x: np.ndarray) -> np.ndarray:
        if self._r_prev is None:
            if self._omega_last is None:
                omega = self.omega0
            else:
                omega = math.copysign(min(abs(self._omega_last), self.omega0), self._omega_last)
        else:
            dr = r - self._r_prev
            denom = self.dot(dr, dr)
            omega = self.relaxation if denom == 0.0 else -self.relaxation * self.dot(self._r_prev, dr) / denom
        omega = self._clip(omega)
        self.relaxation = omega
        self._omega_last = omega
        self._r_prev = r.copy()
        return omega * r

    def get_state(self) -> dict:
        """The last factor (the next window starts from it); the residual is per window."""
        return {**super().get_state(), "omega_last": self._omega_last}

    def set_state(self, state: dict) -> None:
        super().set_state(state)
        self._omega_last = state["omega_last"]


PLUGIN = Aitken
