"""The meshes of the aortic arch (geometry.py) and the command that writes the wall meshes the
case files read: ``python -m cases.aortic_arch.mesh [--resolution coarse medium ...]`` ->
build/runs/aortic_arch/mesh/wall_<resolution>.msh (the fluid mesh is written by the fluid
generator into its own case folder, fluid_case.py).

Both meshes are structured hexahedra: the cross-section (an O-grid disk for the fluid, an
annulus of three layers for the wall) is meshed transfinitely and swept with gmsh's built-in
kernel (extrude, two 90-degree revolves, extrude).
"""

from __future__ import annotations

import argparse
import math
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .geometry import ADVENTITIA, INLET, INTIMA, LAYER_NAMES, MEDIA, OUTER, OUTLET, WET, Arch

ROOT = Path(__file__).resolve().parents[2]
MESH_DIR = ROOT / "build" / "runs" / "aortic_arch" / "mesh"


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


@contextmanager
def _gmsh_model(name: str):
    """A fresh gmsh model ``name`` (quiet), finalised on the way out."""
    import gmsh

    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add(name)
        yield gmsh
    finally:
        gmsh.finalize()


def _write(gmsh, path: Path, version: float) -> Path:
    gmsh.option.setNumber("Mesh.MshFileVersion", version)
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    gmsh.write(str(path))
    return Path(path)


def write_wall_msh(path: Path, arch: Arch = Arch(), res: Resolution = RESOLUTIONS["coarse"]) -> Path:
    """The three-layer wall (cell tags 1 intima, 2 media, 3 adventitia; thickness 1/6/3 of h)
    as hexahedra (27-node with ``wall_order = 2``), with facet tags 1 inner wall (wet),
    2 outer wall, 5 inlet ring face, 6 outlet ring face. Written as gmsh .msh 4."""
    with _gmsh_model("arch_wall") as gmsh:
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
        return _write(gmsh, path, 4.1)


def write_fluid_msh(path: Path, arch: Arch = Arch(), res: Resolution = RESOLUTIONS["coarse"]) -> Path:
    """The lumen as an O-grid of hexahedra (core square of n_q x n_q cells, ring of n_ring
    cells graded towards the wall), physical surfaces inlet / outlet / wall and volume fluid,
    written as .msh 2.2 for gmshToFoam."""
    with _gmsh_model("arch_fluid") as gmsh:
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
        return _write(gmsh, path, 2.2)


def wall_mesh(resolution: str = "coarse", force: bool = False) -> Path:
    p = MESH_DIR / f"wall_{resolution}.msh"
    if force or not p.exists():
        write_wall_msh(p, Arch(), RESOLUTIONS[resolution])
    return p


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--resolution", nargs="+", default=["coarse"], choices=sorted(RESOLUTIONS))
    args = ap.parse_args(argv)
    for r in args.resolution:
        res = RESOLUTIONS[r]
        print(f"{wall_mesh(r, force=True)}  ({res.wall_cells()} wall cells; fluid {res.fluid_cells()} cells)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
