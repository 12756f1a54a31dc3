"""IQN-IMVJ: interface quasi-Newton with multi-vector inverse-Jacobian update (Lindner, Mehl,
Scheufele & Uekermann, "A comparison of various quasi-Newton schemes for partitioned
fluid-structure interaction", Coupled Problems 2015; the multi-vector idea of Bogaers, Kok,
Reddy & Franz, "Quasi-Newton methods for implicit black-box FSI coupling", CMAME 279 (2014)).
The update is written out below.

The inverse Jacobian of the residual operator is kept explicitly between windows, J_prev
(n x n, dense: use for interfaces up to a few thousand unknowns). Within a window,

    J = J_prev + (W~ - J_prev V) (V^T V)^{-1} V^T,     W~ = W - V  (Jacobian of H minus I)
    dx = -J r_k ... written as  dx = r_k + (W_J) alpha  with the least-squares alpha

and at the window end J_prev <- J. Only the current window's columns are used (no ``reuse``):
the old information lives in J_prev. The first window starts from J_prev = -I, for which the
update reduces exactly to IQN-ILS.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_triangular

from .quasi_newton import QuasiNewton


class IQNIMVJ(QuasiNewton):
    DEFAULTS = {**QuasiNewton.DEFAULTS, "reuse": 0, "max_size": 5000, "solver": "qr"}

    def __init__(self, **params):
        super().__init__(**params)
        self.reuse = 0   # only the current window's columns (the past lives in J_prev)
        self.solver = "qr"
        self.max_size = int(self.params["max_size"])
        self._Jinv: np.ndarray | None = None  # inverse Jacobian of the residual r(x), approx.
        self._last: tuple[np.ndarray, np.ndarray] | None = None

    def _qn_update(self, V, W, Vw, r, Q, Rm) -> np.ndarray:
        n = r.size
        if n > self.max_size:
            raise ValueError(f"iqn-imvj keeps a dense {n}x{n} Jacobian; limit max_size={self.max_size}")
        # residual operator R(x) = H(x) - x: dr = V, dx = W - V
        dX = W - V
        rw = r if self.weights is None else self.weights * r
        if self._Jinv is None:
            # J_prev = -I: identical to IQN-ILS
            alpha = solve_triangular(Rm, -(Q.T @ rw))
            dx = W @ alpha + r
        else:
            # J = J_prev + (dX - J_prev V) Z,  Z = (V^T V)^-1 V^T (weighted);  dx = -J r
            z = solve_triangular(Rm, Q.T @ rw)
            Jr = self._Jinv @ r
            dx = -Jr - (dX - self._Jinv @ V) @ z
        self._last = (V, dX)
        return dx

    def _first_update(self, r: np.ndarray) -> np.ndarray:
        if self._Jinv is None:
            return super()._first_update(r)
        self.relaxation = None
        return -(self._Jinv @ r)

    def _on_end_window(self) -> None:
        if self._last is None:
            return
        V, dX = self._last
        n = V.shape[0]
        J = -np.eye(n) if self._Jinv is None else self._Jinv
        Vw = V if self.weights is None else self.weights[:, None] * V
        Q, Rm = np.linalg.qr(Vw, mode="reduced")
        # Z = R^-1 Q^T W  (W = diag weights) so that Z V = I
        Z = solve_triangular(Rm, Q.T)
        if self.weights is not None:
            Z = Z * self.weights[None, :]
        self._Jinv = J + (dX - J @ V) @ Z
        self._last = None

    def get_state(self) -> dict:
        """The quasi-Newton state and the inverse Jacobian carried between windows."""
        return {**super().get_state(), "Jinv": self._Jinv}

    def set_state(self, state: dict) -> None:
        super().set_state(state)
        self._Jinv = None if state["Jinv"] is None else np.array(state["Jinv"], float)
        self._last = None


PLUGIN = IQNIMVJ
