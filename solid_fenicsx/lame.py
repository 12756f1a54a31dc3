"""Analytic plane-strain Lame solution of a pressurised cylinder made of N bonded layers.

docs/references.md section 5. In layer i (r_i <= r <= r_{i+1}) the plane-strain solution is

    sigma_r = A_i - B_i / r^2,      sigma_theta = A_i + B_i / r^2,
    u_r     = (1 + nu_i) / E_i * ((1 - 2 nu_i) A_i r + B_i / r),

and the 2N constants (A_i, B_i) follow from sigma_r(r_0) = -p_inner, sigma_r(r_N) = -p_outer
and continuity of sigma_r and u_r at the N - 1 interfaces. Plain numpy; no dolfinx.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LameSolution:
    """Constants (A_i, B_i) of an N-layer plane-strain Lame solution, with evaluators."""

    radii: np.ndarray      # (N + 1,) r_0 < r_1 < ... < r_N
    E: np.ndarray          # (N,)
    nu: np.ndarray         # (N,)
    A: np.ndarray          # (N,)
    B: np.ndarray          # (N,)

    def layer_of(self, r) -> np.ndarray:
        r = np.asarray(r, dtype=float)
        return np.clip(np.searchsorted(self.radii, r, side="right") - 1, 0, len(self.E) - 1)

    def sigma_r(self, r, layer=None):
        r = np.asarray(r, dtype=float)
        i = self.layer_of(r) if layer is None else layer
        return self.A[i] - self.B[i] / r**2

    def sigma_theta(self, r, layer=None):
        r = np.asarray(r, dtype=float)
        i = self.layer_of(r) if layer is None else layer
        return self.A[i] + self.B[i] / r**2

    def sigma_z(self, r, layer=None):
        """Plane strain: sigma_z = nu (sigma_r + sigma_theta) = 2 nu_i A_i."""
        r = np.asarray(r, dtype=float)
        i = self.layer_of(r) if layer is None else layer
        return 2.0 * self.nu[i] * self.A[i] + 0.0 * r

    def u_r(self, r, layer=None):
        r = np.asarray(r, dtype=float)
        i = self.layer_of(r) if layer is None else layer
        E, nu = self.E[i], self.nu[i]
        return (1.0 + nu) / E * ((1.0 - 2.0 * nu) * self.A[i] * r + self.B[i] / r)

    @property
    def interface_pressures(self) -> np.ndarray:
        """-sigma_r at the N - 1 internal interfaces r_1 .. r_{N-1}."""
        return np.array([-self.sigma_r(self.radii[k], layer=k) for k in range(1, len(self.E))])


def lame_layers(radii, E, nu, p_inner: float, p_outer: float = 0.0) -> LameSolution:
    """Solve the 2N x 2N system for (A_i, B_i) of N bonded plane-strain layers
    (docs/references.md section 5)."""
    radii = np.asarray(radii, dtype=float)
    E = np.atleast_1d(np.asarray(E, dtype=float))
    nu = np.atleast_1d(np.asarray(nu, dtype=float))
    n = len(E)
    if len(radii) != n + 1 or len(nu) != n or np.any(np.diff(radii) <= 0):
        raise ValueError("lame_layers: need N + 1 increasing radii and N (E, nu)")
    M = np.zeros((2 * n, 2 * n))
    rhs = np.zeros(2 * n)

    def srow(i, r):  # coefficients of sigma_r(r) in layer i on (A_i, B_i)
        return np.array([1.0, -1.0 / r**2])

    def urow(i, r):
        c = (1.0 + nu[i]) / E[i]
        return np.array([c * (1.0 - 2.0 * nu[i]) * r, c / r])

    M[0, 0:2] = srow(0, radii[0]); rhs[0] = -p_inner
    M[1, 2 * n - 2:] = srow(n - 1, radii[-1]); rhs[1] = -p_outer
    row = 2
    for k in range(1, n):
        r = radii[k]
        M[row, 2 * (k - 1):2 * k] = srow(k - 1, r); M[row, 2 * k:2 * k + 2] = -srow(k, r)
        M[row + 1, 2 * (k - 1):2 * k] = urow(k - 1, r); M[row + 1, 2 * k:2 * k + 2] = -urow(k, r)
        row += 2
    x = np.linalg.solve(M, rhs)
    return LameSolution(radii=radii, E=E, nu=nu, A=x[0::2].copy(), B=x[1::2].copy())
