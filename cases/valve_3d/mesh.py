"""Meshes of the 1/6 valve: gmsh tetrahedral wedge (fluid, fixed) and a structured hexahedral
leaflet on its reference (closed, stress-free) configuration."""

from __future__ import annotations

import numpy as np
from mpi4py import MPI

import basix.ufl
from dolfinx import mesh as dmesh

from . import params as P


def sinus_map(x):
    """The radial map of the straight wedge onto the sinus root (params.py): (x, y, z) ->
    (x (1 + b / r), y (1 + b / r), z), b = sinus_bulge(theta, z). theta and z are kept, so the
    planes y = 0, theta = theta_c and z = const map onto themselves, and the wall rho = r maps
    onto rho = r + b."""
    x = np.array(x, dtype=float)
    th = np.arctan2(x[:, 1], x[:, 0])
    f = 1.0 + P.sinus_bulge(th, x[:, 2]) / P.R
    x[:, 0] *= f
    x[:, 1] *= f
    return x


def fluid_mesh(h_near: float, h_far: float, comm=MPI.COMM_SELF, root: str = "sinus"):
    """Tetrahedral fluid wedge with facet tags (inlet, outlet, wall, symmetry, contact plane).
    root="sinus" maps the straight-wedge mesh with ``sinus_map``; its pre-image is refined by
    1 / (1 + b / r), so the mapped cells have about the requested size (radially and
    circumferentially; axially they are finer by up to 1 + d_s / r = 1.48)."""
    if root not in P.ROOTS:
        raise ValueError(f"root must be one of {P.ROOTS}")
    import gmsh
    from dolfinx.io import gmsh as iogmsh

    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add("wedge")
    occ = gmsh.model.occ
    vol = occ.addCylinder(0, 0, P.Z_IN, 0, 0, P.Z_OUT - P.Z_IN, P.R, angle=P.THETA_C)
    occ.synchronize()
    gmsh.model.addPhysicalGroup(3, [vol], 1)
    groups = {k: [] for k in (P.TAG_INLET, P.TAG_OUTLET, P.TAG_WALL, P.TAG_SYM, P.TAG_CONTACT)}
    for _, s in gmsh.model.getEntities(2):
        c = occ.getCenterOfMass(2, s)
        if abs(c[2] - P.Z_IN) < 1e-6:
            groups[P.TAG_INLET].append(s)
        elif abs(c[2] - P.Z_OUT) < 1e-6:
            groups[P.TAG_OUTLET].append(s)
        elif abs(c[1]) < 1e-9:
            groups[P.TAG_SYM].append(s)
        elif np.hypot(c[0], c[1]) < 0.8 * P.R:
            groups[P.TAG_CONTACT].append(s)
        else:
            groups[P.TAG_WALL].append(s)
    for k, v in groups.items():
        gmsh.model.addPhysicalGroup(2, v, k)
    f = gmsh.model.mesh.field
    box = f.add("Box")
    f.setNumber(box, "VIn", h_near)
    f.setNumber(box, "VOut", h_far)
    for k, v in (("XMin", -1), ("XMax", 1), ("YMin", -1), ("YMax", 1),
                 ("ZMin", -0.004), ("ZMax", P.H_C + 0.010)):
        f.setNumber(box, k, v)
    f.setNumber(box, "Thickness", 0.006)
    f.setAsBackgroundMesh(box)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    if root == "sinus":
        def size(dim, tag, x, y, z, lc):
            return lc / (1.0 + float(P.sinus_bulge(np.arctan2(y, x), z)) / P.R)
        gmsh.model.mesh.setSizeCallback(size)
    gmsh.model.mesh.generate(3)
    data = iogmsh.model_to_mesh(gmsh.model, comm, 0, gdim=3)
    gmsh.finalize()
    msh = data.mesh
    if root == "sinus":
        msh.geometry.x[:, :] = sinus_map(msh.geometry.x)
    return msh, data.facet_tags


def leaflet_mesh(n_rad: int, n_circ: int, n_thick: int, comm=MPI.COMM_SELF):
    """Hexahedral half leaflet (rho in [RHO0 r, r_out], theta in [0, 60 deg], thickness along
    z around the mid-surface z_mid). Returns mesh, facet tags (TAG_CLAMP at the wall, TAG_LSYM
    on the symmetry plane) and the ventricular (upstream, lower) face quads (nf, 4, 3) in
    cyclic order, where the control points go."""
    r_out = 0.999 * P.R
    s = np.linspace(0, 1, n_rad + 1)
    t = np.linspace(0, 1, n_circ + 1)
    k = np.linspace(-0.5, 0.5, n_thick + 1)
    rho = P.R * P.RHO0 + (r_out - P.R * P.RHO0) * s
    th = P.THETA_C * t
    idx = -np.ones((n_rad + 1, n_circ + 1, n_thick + 1), dtype=np.int64)
    pts = []
    for a in range(n_rad + 1):
        for b in range(n_circ + 1):
            zm = P.z_mid(rho[a], th[b])
            for c in range(n_thick + 1):
                idx[a, b, c] = len(pts)
                pts.append((rho[a] * np.cos(th[b]), rho[a] * np.sin(th[b]), zm + k[c] * P.T_LEAF))
    cells = []
    for a in range(n_rad):
        for b in range(n_circ):
            for c in range(n_thick):
                v = lambda i, j, l: idx[a + i, b + j, c + l]
                cells.append((v(0, 0, 0), v(1, 0, 0), v(0, 1, 0), v(1, 1, 0),
                              v(0, 0, 1), v(1, 0, 1), v(0, 1, 1), v(1, 1, 1)))
    x = np.array(pts)
    el = basix.ufl.element("Lagrange", "hexahedron", 1, shape=(3,))
    msh = dmesh.create_mesh(comm, np.array(cells, dtype=np.int64), el, x)
    msh.topology.create_connectivity(2, 3)
    clamp = dmesh.locate_entities_boundary(msh, 2, lambda x: np.hypot(x[0], x[1]) > r_out - 1e-9)
    sym = dmesh.locate_entities_boundary(msh, 2, lambda x: np.abs(x[1]) < 1e-12)
    ents = np.concatenate([clamp, sym])
    vals = np.concatenate([np.full(len(clamp), P.TAG_CLAMP), np.full(len(sym), P.TAG_LSYM)])
    ents, i = np.unique(ents, return_index=True)
    ft = dmesh.meshtags(msh, 2, ents.astype(np.int32), vals[i].astype(np.int32))
    quads = np.array([[x[idx[a, b, 0]], x[idx[a + 1, b, 0]], x[idx[a + 1, b + 1, 0]], x[idx[a, b + 1, 0]]]
                      for a in range(n_rad) for b in range(n_circ)])
    return msh, ft, quads
