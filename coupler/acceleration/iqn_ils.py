"""IQN-ILS: interface quasi-Newton with an approximation of the inverse Jacobian from a least-
squares model (Degroote, Bathe & Vierendeels, "Performance of a new partitioned procedure
versus a monolithic procedure in fluid-structure interaction", Comput. Struct. 87 (2009)
793-801). The equations are written out below.

Given V (residual differences) and W (output differences), the coefficients solve
min_alpha ||V alpha + r_k|| (in the weighted norm), via the QR of V (from the filter):
alpha = -R^{-1} Q^T r_k, and the update is  dx = W alpha + r_k,  i.e.
x_{k+1} = x~_k + W alpha. For a linear problem of size n this reaches the fixed point after at
most n+1 iterations (Haelterman, Degroote, Van Heule & Vierendeels, "The quasi-Newton least
squares method: a new and fast secant method analyzed for linear systems", SIAM J. Numer.
Anal. 47 (2009)).

``converged_columns = true`` also keeps the column of each window's converged iteration
(r_conv - r_prev, x~_conv - x~_prev), which no update uses in its own window but which the
next ``reuse`` windows see: the secant information of the last, smallest step (preCICE keeps
it too). Off by default: measured on the 3-D tube and the 1-D tube in
docs/results/elastic_tube_3d.md.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_triangular

from .quasi_newton import QuasiNewton


class IQNILS(QuasiNewton):
    DEFAULTS = {**QuasiNewton.DEFAULTS, "converged_columns": False}

    def __init__(self, **params):
        super().__init__(**params)
        if not isinstance(self.params["converged_columns"], bool):
            raise ValueError(f"converged_columns must be true or false, got {self.params['converged_columns']!r}")
        self.converged_columns = self.params["converged_columns"]

    def converged(self, r: np.ndarray, x: np.ndarray) -> None:
        """Keep the converged iteration's column (see the module docstring)."""
        if not self.converged_columns or self._r_prev is None:
            return
        self._sync_weights()
        xt = x + r
        self._add_column(r - self._r_prev, xt - self._xt_prev)
        self._r_prev = self._xt_prev = None

    def _qn_update(self, V, W, Vw, r, Q, R) -> np.ndarray:
        rw = r if self.weights is None else self.weights * r
        alpha = solve_triangular(R, -(Q.T @ rw), check_finite=False)
        return W @ alpha + r


PLUGIN = IQNILS
