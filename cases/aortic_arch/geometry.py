"""Geometry of the seed-001 aortic arch (seed 001, section 2.B; docs/references.md section 7), meshed
by mesh.py: a uniform vessel made of an ascending straight segment, a 180-degree arch of
centreline radius 0.03 m, and a descending straight segment; branches omitted as in the seed.

Lumen-radius reading (docs/references.md section 7 note): the vessel diameter 0.024 m is read as the
*outer* diameter, so the lumen radius is R = 0.010 m and the outer radius R + h = 0.012 m with
the wall h = 0.002 m. This is the reading under which the seed's Eq. 35 gives exactly the
published layer moduli (E_i = E_a = 2.984140 MPa, E_m = 8.952421 MPa). ``Arch(R=0.012)`` gives
the other reading.

Coordinates: the inlet is the disk z = 0 centred on the origin, the ascending aorta runs along
+z to z = L_a, the arch turns about the axis through C = (Rc, 0, L_a) along y in the plane
y = 0 (the median longitudinal section), and the descending aorta runs along -z from
(2 Rc, 0, L_a) to z = L_a - L_d. The arch angle alpha (0 at the end of the ascending segment,
90 at the top, 180 at the start of the descending one) gives the centreline point
c(alpha) = C + Rc n(alpha) with n(alpha) = (-cos alpha, 0, sin alpha) (pointing away from C,
i.e. to the greater curvature, the "outer wall") and tangent s(alpha) = (sin alpha, 0, cos alpha).

"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# layer cell tags (intima, media, adventitia) and facet tags of the wall mesh; they match the
# conventions of solid_fenicsx.meshes (1 inner, 2 outer, 5 z = 0 / inlet, 6 outlet)
INTIMA, MEDIA, ADVENTITIA = 1, 2, 3
WET, OUTER, INLET, OUTLET = 1, 2, 5, 6
LAYER_NAMES = {INTIMA: "intima", MEDIA: "media", ADVENTITIA: "adventitia"}
FLUID_PATCHES = {"inlet": "inlet", "outlet": "outlet", "wall": "coupled"}


@dataclass(frozen=True)
class Arch:
    """The parametrised vessel (SI units)."""

    R: float = 0.010            # lumen radius (see the module docstring for the reading)
    h: float = 0.002            # wall thickness
    Rc: float = 0.03            # arch (centreline) radius
    L_a: float = 0.04           # ascending segment
    L_d: float = 0.08           # descending segment
    ratios: tuple = (1.0, 6.0, 3.0)   # intima / media / adventitia thickness ratios

    @property
    def C(self) -> np.ndarray:
        return np.array([self.Rc, 0.0, self.L_a])

    @property
    def radii(self) -> list[float]:
        """Inner radius, the two layer interfaces, outer radius."""
        tot = sum(self.ratios)
        r = [self.R]
        for q in self.ratios:
            r.append(r[-1] + self.h * q / tot)
        return r

    @property
    def centreline_length(self) -> float:
        return self.L_a + math.pi * self.Rc + self.L_d

    def lumen_volume(self) -> float:
        """Analytic fluid volume: two cylinders plus half a torus (Pappus)."""
        return math.pi * self.R**2 * self.centreline_length

    def layer_volume(self, k: int) -> float:
        """Analytic volume of layer k (1 intima, 2 media, 3 adventitia); Pappus for the arch."""
        r = self.radii
        return math.pi * (r[k] ** 2 - r[k - 1] ** 2) * self.centreline_length

    def centre(self, alpha_deg) -> np.ndarray:
        a = np.radians(np.asarray(alpha_deg, float))
        return self.C + self.Rc * np.stack([-np.cos(a), np.zeros_like(a), np.sin(a)], axis=-1)

    def normal(self, alpha_deg) -> np.ndarray:
        a = np.radians(np.asarray(alpha_deg, float))
        return np.stack([-np.cos(a), np.zeros_like(a), np.sin(a)], axis=-1)

    def tangent(self, alpha_deg) -> np.ndarray:
        a = np.radians(np.asarray(alpha_deg, float))
        return np.stack([np.sin(a), np.zeros_like(a), np.cos(a)], axis=-1)

    def frame(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """For points x (n, 3): distance r to the centreline and the local orthonormal frame
        (e_r radial from the centreline, e_t circumferential, e_s longitudinal = flow
        direction), in the reference configuration."""
        x = np.atleast_2d(np.asarray(x, float))
        n = len(x)
        es = np.zeros((n, 3))
        foot = np.zeros((n, 3))
        asc = (x[:, 0] < self.Rc) & (x[:, 2] <= self.L_a)
        desc = (x[:, 0] >= self.Rc) & (x[:, 2] <= self.L_a)
        arc = ~(asc | desc)
        es[asc] = (0.0, 0.0, 1.0)
        foot[asc] = np.c_[np.zeros(asc.sum()), np.zeros(asc.sum()), x[asc, 2]]
        es[desc] = (0.0, 0.0, -1.0)
        foot[desc] = np.c_[np.full(desc.sum(), 2 * self.Rc), np.zeros(desc.sum()), x[desc, 2]]
        d = x[arc] - self.C
        alpha = np.degrees(np.arctan2(d[:, 2], -d[:, 0]))
        es[arc] = self.tangent(alpha)
        foot[arc] = self.centre(alpha)
        v = x - foot
        v -= (v * es).sum(axis=1)[:, None] * es
        r = np.linalg.norm(v, axis=1)
        er = v / np.maximum(r, 1e-300)[:, None]
        et = np.cross(es, er)
        return r, er, et, es

    def distance_to_centreline(self, x) -> np.ndarray:
        return self.frame(x)[0]
