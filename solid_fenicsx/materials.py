"""Wall materials: per-layer (per cell tag) constants and the seed's layer-moduli rule."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Material:
    """Isotropic material of one layer (one gmsh physical group / cell tag)."""

    E: float
    nu: float
    rho: float = 0.0

    def __post_init__(self):
        """E > 0, -1 < nu < 0.5 (a positive-definite isotropic strain energy) and rho >= 0,
        all finite (inf and nan pass a bare comparison or give nan stiffnesses)."""
        finite = all(math.isfinite(float(x)) for x in (self.E, self.nu, self.rho))
        if not (finite and self.E > 0 and -1.0 < self.nu < 0.5 and self.rho >= 0):
            raise ValueError(f"invalid material E={self.E}, nu={self.nu}, rho={self.rho}: needs finite "
                             "E > 0, -1 < nu < 0.5, rho >= 0")

    @property
    def mu(self) -> float:
        return self.E / (2.0 * (1.0 + self.nu))

    @property
    def lmbda(self) -> float:
        """Lame's first parameter, plane strain / 3-D."""
        return self.E * self.nu / ((1.0 + self.nu) * (1.0 - 2.0 * self.nu))

    @classmethod
    def from_mu(cls, mu: float, nu: float, rho: float = 0.0) -> "Material":
        return cls(E=2.0 * mu * (1.0 + nu), nu=nu, rho=rho)


def layer_moduli(E_wall: float = 6.5e6, wall: float = 0.002, lumen_radius: float = 0.010,
                 ratios=(1.0, 6.0, 3.0), stiffness=(1.0, 3.0, 1.0)) -> tuple[float, ...]:
    """Layer moduli (intima, media, adventitia) by seed 001, Eqs. 33-35.

    The area-weighted modulus of the layered wall equals the one-layer modulus (Eq. 33),
    E A = sum_k E_k A_k, with the annulus areas of a straight vessel (Eq. 35),
    A_k ~ 2 r_k t_k + t_k^2 with r_k the inner radius of layer k, thickness ratios 1/6/3 and
    E_media = 3 E_intima = 3 E_adventitia. Returns (E_i, E_m, E_a).

    The seed's 2.984140 / 8.952421 MPa follow with a lumen radius r = 0.010 m (the 0.024 m
    vessel diameter read as outer diameter); r = 0.012 m gives 2.979549 / 8.938646 MPa
    (docs/references.md section 7).
    """
    total = float(sum(ratios))
    t = [wall * c / total for c in ratios]
    lhs = E_wall * (2.0 * lumen_radius * wall + wall**2)
    r = lumen_radius
    denom = 0.0
    for tk, sk in zip(t, stiffness):
        denom += sk * (2.0 * r * tk + tk**2)
        r += tk
    e0 = lhs / denom
    return tuple(e0 * s for s in stiffness)


def layer_moduli_report() -> dict:
    """Both readings of docs/references.md section 7, against the seed's published values."""
    paper = (2.984140e6, 8.952421e6)
    out = {}
    for r in (0.010, 0.012):
        Ei, Em, Ea = layer_moduli(lumen_radius=r)
        out[f"r={r:.3f}"] = {"E_i": Ei, "E_m": Em, "E_a": Ea,
                             "rel_diff_paper_E_i": Ei / paper[0] - 1.0,
                             "rel_diff_paper_E_m": Em / paper[1] - 1.0}
    return out
