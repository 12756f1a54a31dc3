"""IQN-IMVJ: interface quasi-Newton with multi-vector inverse-Jacobian update (Lindner, Mehl,
Scheufele & Uekermann, "A comparison of various quasi-Newton schemes for partitioned
fluid-structure interaction", Coupled Problems 2015; the multi-vector idea of Bogaers, Kok,
Reddy & Franz, "Quasi-Newton methods for implicit black-box FSI coupling", CMAME 279 (2014)).

An approximate inverse Jacobian of the residual operator is carried between windows, J_prev
(coupler/acceleration/imvj_jacobian.py: dense n x n, or the matrix-free pairs of Scheufele &
Mehl, SIAM J. Sci. Comput. 39 (2017), with a restart choice). Within a window, with the
window's columns V (residual differences), W (output differences), W~ = W - V:

    J = J_prev + (W~ - J_prev V) Z,   Z = (V^T D^2 V)^{-1} V^T D^2,     dx = -J r_k
      = -J_prev r_k - (W~ - J_prev V) z,   z = Z r_k  (the least-squares coefficients, by QR)

and at the window end J_prev <- J (the pair A = W~ - J_prev V, Z is stored). Only the current
window's columns are used (no ``reuse``): the old information lives in J_prev. The first
window starts from J_prev = -I, for which the update is exactly IQN-ILS's.

Parameters: ``form`` = "matrix-free" (default; any interface size, memory O(n * columns)) or
"dense" (n x n, at most ``max_size`` unknowns; restart "none" only); ``restart`` = "none",
"slide", "zero" or "svd" with ``chunks`` (windows kept by slide / between zero restarts),
``truncation`` and ``max_rank`` (svd). Measured choices: docs/results/elastic_tube_3d.md.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_triangular

from .imvj_jacobian import RESTARTS, DenseJacobian, LowRankJacobian
from .quasi_newton import QuasiNewton

FORMS = ("matrix-free", "dense")


class IQNIMVJ(QuasiNewton):
    DEFAULTS = {**QuasiNewton.DEFAULTS, "reuse": 0, "max_size": 5000, "solver": "qr",
                "form": "matrix-free", "restart": "svd", "chunks": 8, "truncation": 1e-3, "max_rank": 200}

    def __init__(self, **params):
        super().__init__(**params)
        self.reuse = 0   # only the current window's columns (the past lives in J_prev)
        self.solver = "qr"
        self.max_size = int(self.params["max_size"])
        self.form, self.restart = str(self.params["form"]), str(self.params["restart"])
        if self.form not in FORMS:
            raise ValueError(f"iqn-imvj form must be one of {', '.join(FORMS)}, got {self.form!r}")
        if self.restart not in RESTARTS:
            raise ValueError(f"iqn-imvj restart must be one of {', '.join(RESTARTS)}, got {self.restart!r}")
        if self.form == "dense" and self.restart != "none":
            raise ValueError(f"iqn-imvj form 'dense' keeps the whole Jacobian: restart must be 'none', "
                             f"got {self.restart!r}")
        for key in ("chunks", "max_rank"):
            if int(self.params[key]) < 1:
                raise ValueError(f"iqn-imvj {key} must be >= 1, got {self.params[key]!r}")
        if not 0.0 <= float(self.params["truncation"]) < 1.0:
            raise ValueError(f"iqn-imvj truncation must be in [0, 1), got {self.params['truncation']!r}")
        self._jac = None
        self._last: tuple[np.ndarray, np.ndarray] | None = None

    def _jacobian(self, n: int):
        if self._jac is None or self._jac.n != n:
            if self.form == "dense":
                if n > self.max_size:
                    raise ValueError(f"iqn-imvj form 'dense' keeps a {n}x{n} Jacobian; limit max_size="
                                     f"{self.max_size} (use form = 'matrix-free')")
                self._jac = DenseJacobian(n)
            else:
                p = self.params
                self._jac = LowRankJacobian(n, self.restart, p["chunks"], p["truncation"], p["max_rank"])
        return self._jac

    def _empty(self) -> bool:
        return self._jac is None or self._jac.columns == 0

    def _qn_update(self, V, W, Vw, r, Q, Rm) -> np.ndarray:
        jac = self._jacobian(r.size)
        dX = W - V   # residual operator R(x) = H(x) - x: dr = V, dx = W - V
        rw = r if self.weights is None else self.weights * r
        if self._empty():   # J_prev = -I: IQN-ILS
            alpha = solve_triangular(Rm, -(Q.T @ rw))
            dx = W @ alpha + r
        else:
            z = solve_triangular(Rm, Q.T @ rw)
            dx = -jac.apply(r) - (dX - jac.apply(V)) @ z
        self._last = (V, dX, Q, Rm)
        return dx

    def _first_update(self, r: np.ndarray) -> np.ndarray:
        if self._empty():
            return super()._first_update(r)
        self.relaxation = None
        return -self._jacobian(r.size).apply(r)

    def _on_end_window(self) -> None:
        if self._last is None:
            return
        V, dX, Q, Rm = self._last
        jac = self._jacobian(V.shape[0])
        # Z^T = D Q R^{-T}  (Z = R^{-1} Q^T D with D V = Q R, so that Z V = I)
        Zt = solve_triangular(Rm, Q.T).T
        if self.weights is not None:
            Zt = Zt * self.weights[:, None]
        jac.add(dX - jac.apply(V), Zt)
        self._last = None

    @property
    def stored_columns(self) -> int:
        """Columns held for J_prev (matrix-free) or n (dense)."""
        return 0 if self._jac is None else self._jac.columns

    def get_state(self) -> dict:
        """The quasi-Newton state and the inverse Jacobian carried between windows."""
        jac = None if self._jac is None else {"n": self._jac.n, **self._jac.get_state()}
        return {**super().get_state(), "jacobian": jac}

    def set_state(self, state: dict) -> None:
        super().set_state(state)
        self._jac, self._last = None, None
        jac = state.get("jacobian")
        if jac is None and state.get("Jinv") is not None:   # a state written before the forms
            jac = {"n": len(state["Jinv"]), "form": "dense", "J": state["Jinv"]}
        if jac is not None:
            if jac["form"] != self.form:
                raise ValueError(f"iqn-imvj state of form {jac['form']!r}, the case has form {self.form!r}")
            self._jacobian(int(jac["n"])).set_state(jac)


PLUGIN = IQNIMVJ
