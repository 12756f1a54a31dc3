"""The inverse Jacobian carried between windows by IQN-IMVJ, in two storage forms.

Both hold J_prev, the approximate inverse Jacobian of the residual operator r(x) = H(x) - x,
built window by window by the multi-vector update (Bogaers, Kok, Reddy & Franz, CMAME 279
(2014); Lindner, Mehl, Scheufele & Uekermann, Coupled Problems 2015, eq. of the IMVJ update):

    J_0 = -I,        J_i = J_{i-1} + (W~_i - J_{i-1} V_i) Z_i,     Z_i = (V_i^T D^2 V_i)^{-1} V_i^T D^2

(V_i, W~_i = W_i - V_i the residual and input differences of window i, D the data weights).

:class:`DenseJacobian` keeps the n x n matrix (memory n^2: small interfaces only).

:class:`LowRankJacobian` is the matrix-free form of Scheufele & Mehl, "Robust multisecant
quasi-Newton variants for parallel fluid-structure simulations - and other multiphysics
applications", SIAM J. Sci. Comput. 39 (2017) S404-S433, section 3: unrolling the recursion,

    J_k = -I + sum_{i<=k} A_i Z_i,       A_i = W~_i - J_{i-1} V_i    (n x m_i),

so J_prev is applied to a vector with the stored pairs (A_i, Z_i^T) at O(n * columns). Restart
choices (the paper's section 3.2) bound the memory:

* ``none``: every pair kept (exactly the dense J up to round-off; memory grows with windows);
* ``slide`` (RS-SLIDE): the pairs of the last ``chunks`` windows only;
* ``zero`` (RS-0): after ``chunks`` windows all pairs dropped (J_prev = -I again);
* ``svd`` (RS-SVD): the sum kept as one truncated SVD  J_prev + I = U diag(s) P^T, updated
  by each window's pair (QR of [U A] and [P Z^T], SVD of the small core) and truncated to the
  singular values s_j >= ``truncation`` * s_max (at most ``max_rank``): with truncation 0 it
  is the exact J_prev again, to round-off.
"""

from __future__ import annotations

import numpy as np

RESTARTS = ("none", "slide", "zero", "svd")


class DenseJacobian:
    """J_prev as an n x n array (None until the first window ends: J_prev = -I)."""

    def __init__(self, n: int):
        self.n = n
        self.J: np.ndarray | None = None

    def apply(self, X: np.ndarray) -> np.ndarray:
        """J_prev @ X (X a vector or an n x m array)."""
        return -X if self.J is None else self.J @ X

    def add(self, A: np.ndarray, Zt: np.ndarray) -> None:
        """J_prev += A Z  (A: n x m, Zt = Z^T: n x m)."""
        J = -np.eye(self.n) if self.J is None else self.J
        self.J = J + A @ Zt.T

    @property
    def columns(self) -> int:
        return self.n if self.J is not None else 0

    def get_state(self) -> dict:
        return {"form": "dense", "J": self.J}

    def set_state(self, state: dict) -> None:
        self.J = None if state["J"] is None else np.array(state["J"], float)


class LowRankJacobian:
    """J_prev = -I + sum_i A_i Z_i, stored as pairs (or one truncated SVD); see the module."""

    def __init__(self, n: int, restart: str = "svd", chunks: int = 8, truncation: float = 1e-3,
                 max_rank: int = 200):
        if restart not in RESTARTS:
            raise ValueError(f"iqn-imvj restart must be one of {', '.join(RESTARTS)}, got {restart!r}")
        self.n, self.restart, self.chunks = n, restart, int(chunks)
        self.truncation, self.max_rank = float(truncation), int(max_rank)
        self.pairs: list[tuple[np.ndarray, np.ndarray]] = []   # (A_i, Z_i^T), oldest first
        self.windows = 0                                       # windows since the last RS-0

    def apply(self, X: np.ndarray) -> np.ndarray:
        """J_prev @ X at O(n * columns) per vector."""
        out = -np.array(X, float)
        for A, Zt in self.pairs:
            out += A @ (Zt.T @ X)
        return out

    def add(self, A: np.ndarray, Zt: np.ndarray) -> None:
        """One window's pair, then the restart choice."""
        self.windows += 1
        if self.restart == "zero" and self.windows > self.chunks:
            self.pairs, self.windows = [], 1
        self.pairs.append((np.array(A, float), np.array(Zt, float)))
        if self.restart == "slide":
            del self.pairs[:-self.chunks]
        elif self.restart == "svd":
            self.pairs = [self._compress()]

    def _compress(self) -> tuple[np.ndarray, np.ndarray]:
        """sum_i A_i Z_i as U diag(s) P^T, truncated; returned as the pair (U diag(s), P)."""
        A = np.hstack([a for a, _ in self.pairs])
        Zt = np.hstack([z for _, z in self.pairs])
        Qa, Ra = np.linalg.qr(A, mode="reduced")
        Qz, Rz = np.linalg.qr(Zt, mode="reduced")
        u, s, vt = np.linalg.svd(Ra @ Rz.T)
        if s.size == 0 or s[0] == 0.0:
            return A[:, :0], Zt[:, :0]
        keep = min(int(np.count_nonzero(s >= self.truncation * s[0])), self.max_rank)
        keep = max(keep, 1)
        return (Qa @ u[:, :keep]) * s[:keep], Qz @ vt[:keep].T

    @property
    def columns(self) -> int:
        """Stored columns (of the A's; the Z^T's have as many)."""
        return sum(a.shape[1] for a, _ in self.pairs)

    def get_state(self) -> dict:
        return {"form": "matrix-free", "A": [a for a, _ in self.pairs], "Zt": [z for _, z in self.pairs],
                "windows": self.windows}

    def set_state(self, state: dict) -> None:
        self.pairs = [(np.array(a, float), np.array(z, float)) for a, z in zip(state["A"], state["Zt"])]
        self.windows = int(state["windows"])
