"""Case parameters of the two-leaflet channel (docs/references.md section 7; CGS: cm, g, s, dyn).

Channel L = 8, H = 1.61; fluid mu = 10 P, rho = 100 g/cm^3; leaflets rho = 100, E = 5.6e7
dyn/cm^2, nu = 0.4, thickness 0.0212, length 0.70, at x = 1.9788 ... 2.0 (the downstream face at
x = 2.000, thickness 0.0212), one from each wall (gap 0.21); inflow
u = 5 (sin(2 pi t) + 1.1) y (H - y) cm/s at x = 0; 3 s.

The leaflet data are E and nu = 0.4 (compressible), so the 2-D check uses the compressible
neo-Hookean model (plane strain) of ``solid_fenicsx.valve.leaflet``, not seed 000's
incompressible Eq. (2).
"""

from dataclasses import dataclass

import numpy as np

L = 8.0
H = 1.61
MU_F = 10.0
RHO_F = 100.0
RHO_S = 100.0
E_S = 5.6e7
NU_S = 0.4
THICK = 0.0212
LEN = 0.70
X_DOWN = 2.0
X_UP = X_DOWN - THICK
T_END = 3.0
PERIOD = 1.0

TAG_INLET, TAG_OUTLET, TAG_WALL, TAG_LEAFLET = 1, 2, 3, 4
TAG_CLAMP, TAG_IFACE = 1, 2


def inflow(x, t):
    """u = 5 (sin(2 pi t) + 1.1) y (H - y), v = 0 (docs/references.md section 7)."""
    ux = 5.0 * (np.sin(2.0 * np.pi * t) + 1.1) * x[1] * (H - x[1])
    return np.vstack([ux, np.zeros_like(ux)])


@dataclass(frozen=True)
class Level:
    """One mesh level: fluid sizes near / far from the leaflets, leaflet cells through the
    thickness and along the length (seed 000 section 2: aspect ratio at most 1:7 for correct
    bending with quadratic elements; here thick/long = (0.0212/nt)/(0.70/nl))."""

    name: str
    h_near: float
    h_far: float
    n_thick: int
    n_len: int


LEVELS = {
    "coarse": Level("coarse", 0.04, 0.16, 2, 20),
    "fine": Level("fine", 0.028, 0.12, 2, 25),
}
