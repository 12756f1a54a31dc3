"""Geometry of the seed-001 aortic arch (seed 001, section 2.B; docs/references.md section 7) and
its gmsh meshes: a uniform vessel made of an ascending straight segment, a 180-degree arch of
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

Both meshes are structured hexahedra: the cross-section (an O-grid disk for the fluid, an
annulus of three layers for the wall) is meshed transfinitely and swept with gmsh's built-in
kernel (extrude, two 90-degree revolves, extrude).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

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


@dataclass(frozen=True)
class Resolution:
    """Cell counts. ``n_q``: cells per quarter circumference; fluid ``n_core`` = n_q (core
    square) and ``n_ring`` radial cells of the O-grid ring; wall ``n_layers`` radial cells per
    layer; axial cells per segment (ascending, each arch quarter, descending)."""

    n_q: int = 4
    n_ring: int = 3
    ring_grading: float = 0.8       # O-grid ring: cells shrink towards the wall
    n_layers: tuple = (1, 2, 1)
    n_asc: int = 8
    n_arc: int = 8                  # per 90 degrees
    n_desc: int = 12
    wall_order: int = 2             # gmsh geometry order of the wall mesh (curved for Q2)

    def fluid_cells(self) -> int:
        return (self.n_q**2 + 4 * self.n_q * self.n_ring) * self.axial

    def wall_cells(self) -> int:
        return 4 * self.n_q * sum(self.n_layers) * self.axial

    @property
    def axial(self) -> int:
        return self.n_asc + 2 * self.n_arc + self.n_desc


RESOLUTIONS = {
    "coarse": Resolution(),
    "medium": Resolution(n_q=6, n_ring=4, n_layers=(1, 3, 1), n_asc=12, n_arc=10, n_desc=18),
    "fine": Resolution(n_q=8, n_ring=6, n_layers=(2, 6, 3), n_asc=16, n_arc=14, n_desc=24),
}


def _sweep(geo, arch: Arch, res: Resolution, surfaces: list[int]):
    """Sweep the cross-section surfaces z = 0 along the centreline. Returns (volumes per input
    surface as lists, the outlet surfaces)."""
    vols: list[list[int]] = [[] for _ in surfaces]
    front = list(surfaces)

    def take(out):
        nonlocal front
        # per input surface, in order: (2, top), (3, volume), (2, lateral) ...
        idx = [i for i, (d, _) in enumerate(out) if d == 3]
        assert len(idx) == len(front), (len(idx), len(front))
        for k, i in enumerate(idx):
            assert out[i - 1][0] == 2
            vols[k].append(out[i][1])
        front = [out[i - 1][1] for i in idx]

    take(geo.extrude([(2, s) for s in front], 0, 0, arch.L_a, numElements=[res.n_asc], recombine=True))
    for _ in range(2):
        take(geo.revolve([(2, s) for s in front], arch.Rc, 0, arch.L_a, 0, 1, 0, math.pi / 2,
                         numElements=[res.n_arc], recombine=True))
    take(geo.extrude([(2, s) for s in front], 0, 0, -arch.L_d, numElements=[res.n_desc], recombine=True))
    return vols, front


def _classify_boundary(arch: Arch, gmsh) -> dict[str, list[int]]:
    """Boundary surfaces by position: inlet (z = 0 near the axis), outlet (z = L_a - L_d),
    and the lateral surfaces by their distance to the centreline."""
    out: dict[str, list[int]] = {}
    z_out = arch.L_a - arch.L_d
    vols = gmsh.model.getEntities(3)
    bnd = sorted({abs(t) for _, t in gmsh.model.getBoundary(vols, combined=True, oriented=False)})
    for s in bnd:
        lo, hi = gmsh.model.getParametrizationBounds(2, s)
        p = np.array(gmsh.model.getValue(2, s, [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2]))
        bb = gmsh.model.getBoundingBox(2, s)
        if abs(bb[2]) < 1e-9 and abs(bb[5]) < 1e-9:
            out.setdefault("inlet", []).append(s)
        elif abs(bb[2] - z_out) < 1e-9 and abs(bb[5] - z_out) < 1e-9:
            out.setdefault("outlet", []).append(s)
        else:
            r = float(arch.distance_to_centreline(p[None])[0])
            out.setdefault(f"r={r:.6f}", []).append(s)
    return out


def _quarter_points(geo, radius: float, centre: int, z: float = 0.0) -> list[int]:
    return [geo.addPoint(radius * math.cos(k * math.pi / 2), radius * math.sin(k * math.pi / 2), z) for k in range(4)]


def write_wall_msh(path: Path, arch: Arch = Arch(), res: Resolution = RESOLUTIONS["coarse"]) -> Path:
    """The three-layer wall (cell tags 1 intima, 2 media, 3 adventitia; thickness 1/6/3 of h)
    as hexahedra (27-node with ``wall_order = 2``), with facet tags 1 inner wall (wet),
    2 outer wall, 5 inlet ring face, 6 outlet ring face. Written as gmsh .msh 4."""
    import gmsh

    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("arch_wall")
        geo = gmsh.model.geo
        o = geo.addPoint(0, 0, 0)
        rings = [_quarter_points(geo, r, o) for r in arch.radii]
        arcs = [[geo.addCircleArc(p[k], o, p[(k + 1) % 4]) for k in range(4)] for p in rings]
        radial = [[geo.addLine(rings[j][k], rings[j + 1][k]) for k in range(4)] for j in range(3)]
        surfaces, layer_of = [], []
        for j in range(3):
            for k in range(4):
                loop = geo.addCurveLoop([arcs[j][k], radial[j][(k + 1) % 4], -arcs[j + 1][k], -radial[j][k]])
                s = geo.addPlaneSurface([loop])
                surfaces.append(s)
                layer_of.append(j + 1)
        geo.synchronize()
        for j in range(4):
            for c in arcs[j]:
                geo.mesh.setTransfiniteCurve(c, res.n_q + 1)
        for j in range(3):
            for c in radial[j]:
                geo.mesh.setTransfiniteCurve(c, res.n_layers[j] + 1)
        for s in surfaces:
            geo.mesh.setTransfiniteSurface(s)
            geo.mesh.setRecombine(2, s)
        vols, _ = _sweep(geo, arch, res, surfaces)
        geo.synchronize()
        groups = _classify_boundary(arch, gmsh)
        radii = {f"r={arch.radii[0]:.6f}", f"r={arch.radii[-1]:.6f}"}
        for key in groups:
            if key.startswith("r=") and key not in radii:
                raise RuntimeError(f"wall mesh: a surface at {key} is no wall or layer radius")
        gmsh.model.addPhysicalGroup(2, groups[f"r={arch.radii[0]:.6f}"], WET, "wet")
        gmsh.model.addPhysicalGroup(2, groups[f"r={arch.radii[-1]:.6f}"], OUTER, "outer")
        gmsh.model.addPhysicalGroup(2, groups["inlet"], INLET, "inlet")
        gmsh.model.addPhysicalGroup(2, groups["outlet"], OUTLET, "outlet")
        for tag in (INTIMA, MEDIA, ADVENTITIA):
            vv = [v for s_vols, lay in zip(vols, layer_of) if lay == tag for v in s_vols]
            gmsh.model.addPhysicalGroup(3, vv, tag, LAYER_NAMES[tag])
        gmsh.model.mesh.generate(3)
        if res.wall_order > 1:
            gmsh.model.mesh.setOrder(res.wall_order)
        gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        gmsh.write(str(path))
    finally:
        gmsh.finalize()
    return Path(path)


def write_fluid_msh(path: Path, arch: Arch = Arch(), res: Resolution = RESOLUTIONS["coarse"]) -> Path:
    """The lumen as an O-grid of hexahedra (core square of n_q x n_q cells, ring of n_ring
    cells graded towards the wall), physical surfaces inlet / outlet / wall and volume fluid,
    written as .msh 2.2 for gmshToFoam."""
    import gmsh

    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("arch_fluid")
        geo = gmsh.model.geo
        o = geo.addPoint(0, 0, 0)
        a = 0.5 * arch.R        # half diagonal of the core square (corners at 45 degrees)
        core = [geo.addPoint(a * math.cos(math.pi / 4 + k * math.pi / 2), a * math.sin(math.pi / 4 + k * math.pi / 2), 0)
                for k in range(4)]
        rim = [geo.addPoint(arch.R * math.cos(math.pi / 4 + k * math.pi / 2), arch.R * math.sin(math.pi / 4 + k * math.pi / 2), 0)
               for k in range(4)]
        sq = [geo.addLine(core[k], core[(k + 1) % 4]) for k in range(4)]
        arcs = [geo.addCircleArc(rim[k], o, rim[(k + 1) % 4]) for k in range(4)]
        spokes = [geo.addLine(core[k], rim[k]) for k in range(4)]
        s_core = geo.addPlaneSurface([geo.addCurveLoop(sq)])
        ring = []
        for k in range(4):
            loop = geo.addCurveLoop([sq[k], spokes[(k + 1) % 4], -arcs[k], -spokes[k]])
            ring.append(geo.addPlaneSurface([loop]))
        geo.synchronize()
        for c in sq + arcs:
            geo.mesh.setTransfiniteCurve(c, res.n_q + 1)
        for c in spokes:
            geo.mesh.setTransfiniteCurve(c, res.n_ring + 1, "Progression", res.ring_grading)
        for s in [s_core] + ring:
            geo.mesh.setTransfiniteSurface(s)
            geo.mesh.setRecombine(2, s)
        vols, _ = _sweep(geo, arch, res, [s_core] + ring)
        geo.synchronize()
        groups = _classify_boundary(arch, gmsh)
        walls = [s for k, v in groups.items() if k.startswith("r=") for s in v]
        for k in groups:
            if k.startswith("r=") and abs(float(k[2:]) - arch.R) > 1e-6:
                raise RuntimeError(f"fluid mesh: a boundary surface at {k}, not on the wall")
        gmsh.model.addPhysicalGroup(2, groups["inlet"], name="inlet")
        gmsh.model.addPhysicalGroup(2, groups["outlet"], name="outlet")
        gmsh.model.addPhysicalGroup(2, walls, name="wall")
        gmsh.model.addPhysicalGroup(3, [v for vv in vols for v in vv], name="fluid")
        gmsh.model.mesh.generate(3)
        gmsh.option.setNumber("Mesh.MshFileVersion", 2.2)
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        gmsh.write(str(path))
    finally:
        gmsh.finalize()
    return Path(path)
