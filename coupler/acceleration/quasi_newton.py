"""Quasi-Newton base for IQN-ILS and IQN-IMVJ (the fixed algorithm lives here).

Per iteration k of a window, with r_k = x~_k - x_k:

1. append the differences  v = r_k - r_{k-1},  w = x~_k - x~_{k-1}  as the newest columns of V, W
   (Degroote, Bathe & Vierendeels, Comput. Struct. 87 (2009) 793-801);
2. keep the columns of up to ``reuse`` previous windows (same paper: reuse of time steps), at most
   ``max_columns`` in all (oldest dropped);
3. filter (weighted) linearly dependent columns, newest first (:func:`qr_filter`);
4. the subclass computes the update from V, W and r_k (``_qn_update``, the only override);
5. without any column (first iteration of the first window) use constant relaxation
   ``initial_relaxation``.

Design note (what was considered, and why this shape won):

* Columns are stored *unscaled*; the per-data weights D are applied when the least-squares
  problem is formed, so that weights may change between windows without invalidating reused
  columns.
* Two exact ways to solve min ||D (V a + r)|| are implemented (``solver``):
  ``qr`` - a fresh QR of D V every iteration, built column by column together with the filter
  (CGS2; O(m n^2) per iteration);
  ``gram`` - the Gram matrix G = V^T D^2 V is kept *incrementally* (one matrix-vector product
  per new column, a full rebuild only when the weights change), the filter and the solve are
  done on G by a pivot-dropping Cholesky (whose pivots are exactly the |R_ii| of the QR), and
  the coefficients get one step of iterative refinement (corrected semi-normal equations,
  Bjorck 1987), which restores QR-level accuracy for the moderately conditioned V the filter
  leaves. Per iteration this costs three products with the m x n matrix V instead of a
  factorisation: it is what makes 1e4-point interfaces cost about a millisecond.
  ``auto`` uses ``qr`` when m n^2 < 2e6 (m unknowns, n columns) and ``gram`` above.
* An in-place QR update (preCICE) was not chosen: more code, and the Gram form is as cheap.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_triangular

from .base import Accelerator


def qr_filter(V: np.ndarray, kind: str, eps: float) -> np.ndarray:
    """Indices of the columns of ``V`` (newest first) kept by the QR filter; see
    :func:`filtered_qr`."""
    return filtered_qr(V, kind, eps)[0]


def filtered_qr(V: np.ndarray, kind: str, eps: float):
    """QR filter and the QR factors of the kept columns, in one pass.

    ``QR1`` (Degroote's filter as named by Haelterman et al. 2016): drop column i when
    |R_ii| < eps * ||V||_2. ``QR2`` (Haelterman, Bogaers, Scheufele, Uekermann & Mehl,
    "Improving the performance of the partitioned QN-ILS procedure for fluid-structure
    interaction problems: filtering", Comput. Struct. 171 (2016) 9-17): drop column i when its
    component orthogonal to the newer *kept* columns is small relative to itself,
    |R_ii| < eps * ||v_i||. ``none`` drops only numerically dependent columns
    (|R_ii| < 1e-13 ||v_i||).

    Columns are orthogonalised in order (newest first) against the kept ones by classical
    Gram-Schmidt with re-orthogonalisation (CGS2, as accurate as Householder QR here); a
    column that fails the test is dropped at once, so every test is against kept columns only.
    Returns (kept indices, Q (m x q), R (q x q)).
    """
    kind = kind.upper()
    if kind not in ("QR1", "QR2", "NONE"):
        raise ValueError(f"unknown QR filter {kind!r} (QR1, QR2 or none)")
    m, n = V.shape
    norms = np.linalg.norm(V, axis=0)
    if kind == "QR1":
        norm2 = float(np.sqrt(max(np.linalg.eigvalsh(V.T @ V).max(), 0.0))) if n else 0.0
    cap = min(m, n)
    Q = np.empty((m, cap))
    R = np.zeros((cap, cap))
    keep: list[int] = []
    for j in range(n):
        if norms[j] == 0.0 or len(keep) == cap:
            continue
        q = len(keep)
        v = V[:, j].copy()
        c = np.zeros(q)
        if q:
            Qq = Q[:, :q]
            for _ in range(2):  # CGS2
                cc = Qq.T @ v
                v -= Qq @ cc
                c += cc
        d = float(np.linalg.norm(v))
        tol = eps * norm2 if kind == "QR1" else (eps if kind == "QR2" else 1e-13) * norms[j]
        if d < tol or d == 0.0:
            continue
        R[:q, q] = c
        R[q, q] = d
        Q[:, q] = v / d
        keep.append(j)
    k = len(keep)
    return np.array(keep, dtype=int), Q[:, :k], R[:k, :k]


def gram_filter(G: np.ndarray, kind: str, eps: float, norm2: float | None = None):
    """Pivot-dropping Cholesky of the Gram matrix G = V^T V (columns newest first).

    Column j is tested against the kept columns before it: its orthogonal norm is the Cholesky
    pivot d_j = sqrt(G_jj - |l_j|^2) (= |R_jj| of the QR of the kept columns).
    Returns (kept indices, lower-triangular L of the kept columns with G_kk = L L^T).
    """
    kind = kind.upper()
    if kind not in ("QR1", "QR2", "NONE"):
        raise ValueError(f"unknown QR filter {kind!r} (QR1, QR2 or none)")
    n = G.shape[0]
    if kind == "QR1" and norm2 is None:
        norm2 = float(np.sqrt(max(np.linalg.eigvalsh(G).max(), 0.0))) if n else 0.0
    keep: list[int] = []
    L = np.zeros((n, n))
    for j in range(n):
        gjj = G[j, j]
        if gjj <= 0.0:
            continue
        m = len(keep)
        if m:
            l = solve_triangular(L[:m, :m], G[keep, j], lower=True, check_finite=False)
            d2 = gjj - float(l @ l)
        else:
            l = np.zeros(0)
            d2 = gjj
        if kind == "QR1":
            tol = eps * norm2
        elif kind == "QR2":
            tol = eps * np.sqrt(gjj)
        else:  # Gram pivots are accurate to about sqrt(machine eps) only
            tol = 1e-7 * np.sqrt(gjj)
        if d2 <= 0.0 or np.sqrt(d2) < tol:
            continue
        L[m, :m] = l
        L[m, m] = np.sqrt(d2)
        keep.append(j)
    k = len(keep)
    return np.array(keep, dtype=int), L[:k, :k]


class QuasiNewton(Accelerator):
    DEFAULTS = {
        "initial_relaxation": 0.1,  # relaxation of the first iteration when no columns exist
        "reuse": 8,                 # number of previous windows whose columns are reused
        "max_columns": 100,         # at most this many columns in V (newest kept)
        "filter": "QR2",            # QR1, QR2 or none
        "filter_limit": 1e-2,       # eps of the filter
        "solver": "auto",           # auto, qr or gram (see the module docstring)
    }

    def __init__(self, **params):
        super().__init__(**params)
        self.omega0 = float(self.params["initial_relaxation"])
        self.reuse = int(self.params["reuse"])
        self.max_columns = int(self.params["max_columns"])
        self.filter = str(self.params["filter"])
        self.filter_limit = float(self.params["filter_limit"])
        self.solver = str(self.params["solver"])
        if self.solver not in ("auto", "qr", "gram"):
            raise ValueError(f"solver must be auto, qr or gram, got {self.solver!r}")
        if self.filter.upper() not in ("QR1", "QR2", "NONE"):
            raise ValueError(f"unknown QR filter {self.filter!r} (QR1, QR2 or none)")
        # column store, oldest first (contiguous prefix of the buffers); window tag per column
        self._Vb = self._Wb = None
        self._G = None
        self._k = 0
        self._tag: list[int] = []
        self._win = 0
        self._gram_weights = None
        self._r_prev = self._xt_prev = None
        self.columns_used = 0

    # -- column store ---------------------------------------------------------------------------
    def _alloc(self, m: int) -> None:
        cap = self.max_columns + 1
        self._Vb = np.empty((m, cap), order="F")
        self._Wb = np.empty((m, cap), order="F")
        self._G = np.zeros((cap, cap))
        self._k = 0
        self._tag = []

    def _w2(self):
        return None if self.weights is None else self.weights**2

    def _add_column(self, v: np.ndarray, w: np.ndarray) -> None:
        if self._Vb is None or self._Vb.shape[0] != v.size:
            self._alloc(v.size)
        if self._k == self.max_columns:
            self._drop_oldest(1)
        k = self._k
        self._Vb[:, k] = v
        self._Wb[:, k] = w
        vw = v if self.weights is None else self._w2() * v
        g = self._Vb[:, : k + 1].T @ vw
        self._G[k, : k + 1] = g
        self._G[: k + 1, k] = g
        self._k = k + 1
        self._tag.append(self._win)

    def _drop_oldest(self, n: int) -> None:
        if n <= 0:
            return
        k = self._k
        self._Vb[:, : k - n] = self._Vb[:, n:k]
        self._Wb[:, : k - n] = self._Wb[:, n:k]
        self._G[: k - n, : k - n] = self._G[n:k, n:k]
        self._k = k - n
        del self._tag[:n]

    def _refresh_gram(self) -> None:
        """Rebuild G after a change of weights (once per window, parallel schemes only)."""
        k = self._k
        if k == 0:
            return
        V = self._Vb[:, :k]
        Vw = V if self.weights is None else self._w2()[:, None] * V
        self._G[:k, :k] = V.T @ Vw

    # -- hooks ----------------------------------------------------------------------------------
    def new_window(self) -> None:
        super().new_window()
        self._win += 1
        self._r_prev = self._xt_prev = None

    def _sync_weights(self) -> None:
        """Rebuild the Gram matrix if the weights changed (they change only between windows,
        or at a window's first update, before any column of that window exists)."""
        w = self.weights
        same = (w is None and self._gram_weights is None) or (
            w is not None and self._gram_weights is not None and np.array_equal(w, self._gram_weights)
        )
        if not same:
            self._refresh_gram()
            self._gram_weights = None if w is None else w.copy()

    def end_window(self) -> None:
        # keep the columns of the last ``reuse`` windows (this one included)
        if self._k:
            oldest_kept = self._win - self.reuse + 1
            n_old = sum(1 for t in self._tag if t < oldest_kept)
            self._drop_oldest(n_old)
        self._on_end_window()

    def _on_end_window(self) -> None:  # override point (IMVJ stores its Jacobian here)
        pass

    def get_state(self) -> dict:
        """The kept columns V, W (oldest first) with their Gram matrix exactly as built (so
        that a resumed run solves the same least-squares problems), their window tags, the
        window counter and the weights the Gram matrix was built with."""
        k = self._k
        cols = None
        if self._Vb is not None:
            cols = {"m": self._Vb.shape[0], "V": self._Vb[:, :k].copy(), "W": self._Wb[:, :k].copy(),
                    "G": self._G[:k, :k].copy(), "tag": list(self._tag)}
        return {**super().get_state(), "columns": cols, "win": self._win, "gram_weights": self._gram_weights,
                "columns_used": self.columns_used}

    def set_state(self, state: dict) -> None:
        super().set_state(state)
        cols = state["columns"]
        self._Vb = self._Wb = self._G = None
        self._k, self._tag = 0, []
        if cols is not None:
            self._alloc(int(cols["m"]))
            k = len(cols["tag"])
            j = max(k - self.max_columns, 0)   # max_columns lowered since: the newest are kept
            self._Vb[:, :k - j], self._Wb[:, :k - j] = cols["V"][:, j:], cols["W"][:, j:]
            self._G[:k - j, :k - j] = cols["G"][j:, j:]
            self._k, self._tag = k - j, [int(t) for t in cols["tag"][j:]]
        self._win = int(state["win"])
        gw = state["gram_weights"]
        self._gram_weights = None if gw is None else np.array(gw, float)
        self.columns_used = int(state["columns_used"])
        self._r_prev = self._xt_prev = None

    # -- the fixed algorithm --------------------------------------------------------------------
    def _use_gram(self, m: int, k: int) -> bool:
        if self.solver == "auto":
            return m * k * k >= 2e6
        return self.solver == "gram"

    def compute_update(self, r: np.ndarray, x: np.ndarray) -> np.ndarray:
        self._sync_weights()
        xt = x + r
        if self._r_prev is not None:
            self._add_column(r - self._r_prev, xt - self._xt_prev)
        self._r_prev, self._xt_prev = r.copy(), xt.copy()
        k = self._k
        if k:
            order = np.arange(k - 1, -1, -1)  # newest first
            V, W = self._Vb[:, :k], self._Wb[:, :k]
            if self._use_gram(r.size, k):
                keep_o, L = gram_filter(self._G[np.ix_(order, order)], self.filter, self.filter_limit)
                if keep_o.size:
                    self.columns_used = int(keep_o.size)
                    self.relaxation = None
                    return self._gram_update(V, W, order[keep_o], L, r)
            else:
                Vn = V[:, order]
                Vw = Vn if self.weights is None else self.weights[:, None] * Vn
                keep_o, Q, R = filtered_qr(Vw, self.filter, self.filter_limit)
                if keep_o.size:
                    self.columns_used = int(keep_o.size)
                    self.relaxation = None
                    idx = order[keep_o]
                    return self._qn_update(V[:, idx], W[:, idx], Vw[:, keep_o], r, Q, R)
        self.columns_used = 0
        return self._first_update(r)

    def _gram_coefficients(self, V, idx, L, r):
        """z = argmin ||D (V[:, idx] z - r)|| by semi-normal equations + one refinement."""
        w2 = self._w2()
        k = V.shape[1]

        def normal(rhs_vec):
            b = V.T @ (rhs_vec if w2 is None else w2 * rhs_vec)
            y = solve_triangular(L, b[idx], lower=True, check_finite=False)
            return solve_triangular(L.T, y, lower=False, check_finite=False)

        z = normal(r)
        full = np.zeros(k)
        full[idx] = z
        s = r - V @ full
        z = z + normal(s)
        full[:] = 0.0
        full[idx] = z
        return full

    def _gram_update(self, V, W, idx, L, r) -> np.ndarray:
        # IQN-ILS in Gram form: alpha = -z,  dx = W alpha + r  (overridden by IMVJ)
        z = self._gram_coefficients(V, idx, L, r)
        return r - W @ z

    def _first_update(self, r: np.ndarray) -> np.ndarray:
        self.relaxation = self.omega0
        return self.omega0 * r

    def _qn_update(self, V, W, Vw, r, Q, R) -> np.ndarray:  # override
        """Update from the kept columns V, W, their weighted Vw = D V = Q R, and r."""
        raise NotImplementedError
