"""Meshes for the wall solver: gmsh layered rings/tubes (one physical group per layer),
rectangles (flags, flaps), and a loader for any gmsh model/file with physical groups.

Cell tags are the layers (gmsh physical groups of top dimension). Facet tags of the
generated meshes are set geometrically after the mesh is distributed (so they are exact on
every rank); a gmsh file brings its own facet physical groups.
"""

from __future__ import annotations

from dataclasses import dataclass

from .mpi import MPI  # noqa: F401  (before dolfinx / petsc4py)

import numpy as np
import dolfinx
from dolfinx import mesh as dmesh

# facet tags of the generated meshes, also known to the case-file check
from .mesh_tags import BOTTOM, INLET, INNER, INTERFACE0, LEFT, OUTER, OUTLET, RIGHT, SYM_X, SYM_Y, TOP  # noqa: F401


@dataclass
class WallMesh:
    """A mesh with its layer (cell) tags and facet tags."""

    mesh: dmesh.Mesh
    cell_tags: dmesh.MeshTags
    facet_tags: dmesh.MeshTags
    info: dict


def tag_facets(msh, markers: dict[int, callable], interior: bool = False) -> dmesh.MeshTags:
    """Facet tags from marker functions {tag: f(x) -> bool per point}: a facet gets the tag
    whose marker holds at all its vertices (the first marker wins where two do)."""
    tdim = msh.topology.dim
    msh.topology.create_connectivity(tdim - 1, tdim)
    idx, val = [], []
    for tag, fn in markers.items():
        f = dmesh.locate_entities(msh, tdim - 1, fn)
        idx.append(f)
        val.append(np.full(len(f), tag, dtype=np.int32))
    idx = np.concatenate(idx) if idx else np.zeros(0, np.int32)
    val = np.concatenate(val) if val else np.zeros(0, np.int32)
    idx, first = np.unique(idx, return_index=True)
    return dmesh.meshtags(msh, tdim - 1, idx.astype(np.int32), val[first])


def ring_mesh(radii, n_circ: int = 16, n_rad=2, *, sector: str = "quarter", length: float | None = None,
              n_axial: int = 10, order: int = 2, quads: bool = False, comm=MPI.COMM_WORLD) -> WallMesh:
    """Layered ring (2-D, ``length`` None) or tube (3-D, extruded along z to ``length``).

    ``radii`` r_0 < ... < r_N bound N layers, cell tags 1..N (inner to outer). ``n_circ``
    elements per quarter arc, ``n_rad`` elements through each layer (int or list).
    ``sector`` "quarter" (symmetry planes x=0 and y=0 tagged SYM_Y / SYM_X) or "full".
    ``order`` the gmsh geometry order (2 = curved edges, for P2 elements).
    Facet tags: INNER, OUTER, SYM_X (y=0), SYM_Y (x=0), INLET (z=0), OUTLET (z=L),
    INTERFACE0 + k (r = r_{k+1}).
    """
    import gmsh

    radii = [float(r) for r in radii]
    n_layers = len(radii) - 1
    n_rad = [n_rad] * n_layers if np.isscalar(n_rad) else list(n_rad)
    gdim = 2 if length is None else 3
    init_here = not gmsh.isInitialized()
    if init_here:
        gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    model = gmsh.model
    if comm.rank == 0:
        model.add("ring")
        layers = _ring_layers(model.geo, radii, n_circ, n_rad, 1 if sector == "quarter" else 4,
                              quads or gdim == 3)
        if gdim == 3:
            layers = [_extrude(model.geo, surfs, length, n_axial) for surfs in layers]
        model.geo.synchronize()
        for j, ents in enumerate(layers):
            model.addPhysicalGroup(gdim, ents, tag=j + 1, name=f"layer{j + 1}")
        model.mesh.generate(gdim)
        model.mesh.setOrder(order)
    data = dolfinx.io.gmsh.model_to_mesh(model, comm, 0, gdim=gdim)
    if init_here:
        gmsh.finalize()
    else:
        model.remove() if comm.rank == 0 else None
    ft = tag_facets(data.mesh, _ring_markers(radii, sector, length))
    return WallMesh(data.mesh, data.cell_tags, ft, {"radii": radii, "sector": sector, "length": length,
                                                    "gdim": gdim})


def _ring_layers(geo, radii, n_circ: int, n_rad: list, n_q: int, recombine: bool) -> list[list[int]]:
    """Transfinite gmsh surfaces of the layers (one list per layer) of ``n_q`` quarter arcs."""
    c = geo.addPoint(0, 0, 0)
    angles = [k * np.pi / 2 for k in range(n_q + 1)]
    pts = []  # pts[j][q]
    for r in radii:
        row = [geo.addPoint(r * np.cos(a), r * np.sin(a), 0) for a in angles[:n_q]]
        row.append(geo.addPoint(0, r, 0) if n_q == 1 else row[0])
        pts.append(row)
    n_layers = len(radii) - 1
    arcs = [[geo.addCircleArc(pts[j][q], c, pts[j][q + 1]) for q in range(n_q)] for j in range(len(radii))]
    rays = [[geo.addLine(pts[j][q], pts[j + 1][q]) for q in range(n_q + (1 if n_q == 1 else 0))]
            for j in range(n_layers)]
    surfs = [[] for _ in range(n_layers)]
    for j in range(n_layers):
        for q in range(n_q):
            r0 = rays[j][q]
            r1 = rays[j][(q + 1) % len(rays[j])] if n_q > 1 else rays[j][1]
            loop = geo.addCurveLoop([r0, arcs[j + 1][q], -r1, -arcs[j][q]])
            s = geo.addPlaneSurface([loop])
            surfs[j].append(s)
            geo.mesh.setTransfiniteCurve(arcs[j][q], n_circ + 1)
            geo.mesh.setTransfiniteCurve(arcs[j + 1][q], n_circ + 1)
            geo.mesh.setTransfiniteCurve(r0, n_rad[j] + 1)
            geo.mesh.setTransfiniteCurve(r1, n_rad[j] + 1)
            geo.mesh.setTransfiniteSurface(s)
            if recombine:
                geo.mesh.setRecombine(2, s)
    return surfs


def _extrude(geo, surfaces: list[int], length: float, n_axial: int) -> list[int]:
    """The hexahedral volumes of ``surfaces`` extruded along z to ``length``."""
    vols = []
    for s in surfaces:
        out = geo.extrude([(2, s)], 0, 0, length, numElements=[n_axial], recombine=True)
        vols += [e[1] for e in out if e[0] == 3]
    return vols


def _ring_markers(radii: list[float], sector: str, length: float | None) -> dict:
    """Facet markers of :func:`ring_mesh`: the radii, the symmetry planes and the tube ends."""
    tol = 1e-6 * radii[-1]
    rad = lambda x: np.sqrt(x[0] ** 2 + x[1] ** 2)  # noqa: E731
    markers = {INNER: lambda x: np.isclose(rad(x), radii[0], atol=tol),
               OUTER: lambda x: np.isclose(rad(x), radii[-1], atol=tol)}
    for k in range(1, len(radii) - 1):
        markers[INTERFACE0 + k - 1] = (lambda rk: (lambda x: np.isclose(rad(x), rk, atol=tol)))(radii[k])
    if sector == "quarter":
        markers[SYM_X] = lambda x: np.isclose(x[1], 0.0, atol=tol)
        markers[SYM_Y] = lambda x: np.isclose(x[0], 0.0, atol=tol)
    if length is not None:
        markers[INLET] = lambda x: np.isclose(x[2], 0.0, atol=tol)
        markers[OUTLET] = lambda x: np.isclose(x[2], length, atol=tol)
    return markers


def rectangle_mesh(x0, x1, nx: int, ny: int, *, diagonal: str = "crossed", quads: bool = False,
                   comm=MPI.COMM_WORLD, tag: int = 1) -> WallMesh:
    """Rectangle [x0, x1] (2-D corners) with all cells tagged ``tag`` and facet tags
    LEFT / RIGHT / BOTTOM / TOP."""
    ct = dmesh.CellType.quadrilateral if quads else dmesh.CellType.triangle
    kw = {} if quads else {"diagonal": getattr(dmesh.DiagonalType, diagonal)}
    msh = dmesh.create_rectangle(comm, [np.asarray(x0, float), np.asarray(x1, float)], [nx, ny],
                                 cell_type=ct, **kw)
    tdim = msh.topology.dim
    ncell = msh.topology.index_map(tdim).size_local
    cells = np.arange(ncell, dtype=np.int32)
    ctags = dmesh.meshtags(msh, tdim, cells, np.full(ncell, tag, dtype=np.int32))
    tol = 1e-9 * max(abs(x1[0] - x0[0]), abs(x1[1] - x0[1]))
    ft = tag_facets(msh, {LEFT: lambda x: np.isclose(x[0], x0[0], atol=tol),
                           RIGHT: lambda x: np.isclose(x[0], x1[0], atol=tol),
                           BOTTOM: lambda x: np.isclose(x[1], x0[1], atol=tol),
                           TOP: lambda x: np.isclose(x[1], x1[1], atol=tol)})
    return WallMesh(msh, ctags, ft, {"gdim": 2, "box": (tuple(x0), tuple(x1))})


def gmsh_file_mesh(path: str, gdim: int, comm=MPI.COMM_WORLD) -> WallMesh:
    """Read a .msh file: cell physical groups are the layers, facet physical groups the
    boundaries (wet surface, clamps, ...)."""
    data = dolfinx.io.gmsh.read_from_msh(path, comm, 0, gdim=gdim)
    return WallMesh(data.mesh, data.cell_tags, data.facet_tags,
                    {"gdim": gdim, "file": str(path),
                     "physical_groups": {k: (v.dim, v.tag) for k, v in data.physical_groups.items()}})


def containing_cells(msh, points: np.ndarray, bb=None) -> np.ndarray:
    """For each point (n, 3) the local cell that contains it (-1: no bounding box on this rank
    holds the point).

    Among the bounding-box candidates, the cell whose pull-back X (reference coordinates) lies
    inside the reference cell, or the least outside (points on a curved boundary face, where
    the sample point and the quadratic geometry differ by round-off or by the geometry error).
    dolfinx's ``compute_colliding_cells`` tests the convex hull of a cell's nodes, which for
    curved (quadratic-geometry) cells is not the cell: next to an interface on a convex side it
    can return the neighbour and miss the cell that holds the point (measured on the aortic arch's
    Q2 wall: 40 of 333 along-arch sample points landed in the wrong layer)."""
    from dolfinx import geometry

    x = np.ascontiguousarray(points, dtype=np.float64)
    if bb is None:
        bb = geometry.bb_tree(msh, msh.topology.dim)
    cmap, gx, dm = msh.geometry.cmaps[0], msh.geometry.x, msh.geometry.dofmaps[0]
    simplex = msh.topology.cell_type.name in ("interval", "triangle", "tetrahedron")
    tdim = msh.topology.dim
    cand = geometry.compute_collisions_points(bb, x)
    out = np.full(len(x), -1, dtype=np.int32)
    for i in range(len(x)):
        best = np.inf
        for c in cand.links(i):
            X = cmap.pull_back(x[i:i + 1], gx[dm[c]])[0][:tdim]
            far = float(np.sum(X)) - 1.0 if simplex else float(np.max(X - 1.0))
            d = max(float(np.max(-X)), far, 0.0)
            if d < best - 1e-12:
                out[i], best = c, d
    return out
