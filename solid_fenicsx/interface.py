"""Wet-boundary vertices of a distributed mesh, in a fixed global order, and the data movement
between them and the solver (the MPI wrapper around the numerical core).

Ordering: the interface points are the mesh vertices of the facets with the wet tag, sorted by
their *input* (gmsh / mesh-generator) node index. That index does not depend on how the mesh is
partitioned, so serial and parallel runs present the same points in the same order.

Parallel exchange goes through rank 0: :meth:`gather` collects each rank's owned values on rank
0 in the global order and broadcasts the full array, so every rank returns identical data;
:meth:`scatter` takes rank 0's array (the coupler's) and broadcasts it. That is fine to about
1e6 interface points (docs/decisions.md, "Beyond one machine").
"""

from __future__ import annotations

from .mpi import MPI

import numpy as np
from dolfinx import fem, mesh as dmesh


def _vertex_dofs(V: fem.FunctionSpace, vertices: np.ndarray) -> np.ndarray:
    """Block dof of each vertex in a Lagrange space (via a cell's local vertex dof)."""
    msh = V.mesh
    tdim = msh.topology.dim
    msh.topology.create_connectivity(0, tdim)
    msh.topology.create_connectivity(tdim, 0)
    v2c = msh.topology.connectivity(0, tdim)
    c2v = msh.topology.connectivity(tdim, 0)
    layout = V.dofmap.dof_layout
    out = np.empty(len(vertices), dtype=np.int32)
    for k, v in enumerate(vertices):
        c = v2c.links(v)[0]
        local = int(np.flatnonzero(c2v.links(c) == v)[0])
        out[k] = V.dofmap.cell_dofs(c)[layout.entity_dofs(0, local)[0]]
    return out


class VertexInterface:
    """The vertices of the facets tagged ``tag`` (one tag or a list, e.g. the three wet sides
    of a flap) and their dofs in the solver spaces."""

    def __init__(self, solver, tag):
        self.solver = solver
        msh = solver.msh
        self.comm = comm = msh.comm
        tdim = msh.topology.dim
        tags = [int(t) for t in (tag if isinstance(tag, (list, tuple)) else [tag])]
        self.tags = tags
        self._areas = None
        facets = np.unique(np.concatenate([solver.wall.facet_tags.find(t) for t in tags])).astype(np.int32)
        msh.topology.create_connectivity(tdim - 1, 0)
        verts = dmesh.compute_incident_entities(msh.topology, facets, tdim - 1, 0)
        verts = np.unique(verts).astype(np.int32)
        self._verts = verts
        msh.topology.create_connectivity(0, tdim)
        geo = dmesh.entities_to_geometry(msh, 0, verts).reshape(-1)
        keys = msh.geometry.input_global_indices[geo].astype(np.int64)
        coords = msh.geometry.x[geo]
        dofs_u = _vertex_dofs(solver.V, verts)
        dofs_t = _vertex_dofs(solver.Vt, verts)
        owned = dofs_u < solver.V.dofmap.index_map.size_local
        all_keys = comm.gather(keys[owned], root=0)
        all_x = comm.gather(coords[owned], root=0)
        if comm.rank == 0:
            k = np.concatenate(all_keys)
            x = np.concatenate(all_x)
            order = np.argsort(k, kind="stable")
            k, x = k[order], x[order]
            if len(np.unique(k)) != len(k):
                raise RuntimeError("interface vertex owned by more than one rank")
        else:
            k = x = None
        self.keys = comm.bcast(k, root=0)
        self.points = comm.bcast(x, root=0)
        if self.keys is None or len(self.keys) == 0:
            raise ValueError(f"facet tag {tag}: no interface vertices")
        pos = np.searchsorted(self.keys, keys)
        self.pos_all = pos.astype(np.int64)           # every local (owned + ghost) vertex
        self.dofs_t_all = dofs_t
        self.pos_owned = pos[owned].astype(np.int64)
        self.dofs_u_owned = dofs_u[owned]
        self.gdim = solver.gdim
        self.size = len(self.keys)

    # -- data movement ----------------------------------------------------------------------
    def scatter(self, values) -> np.ndarray:
        """Rank 0's (n, >=gdim) array broadcast to all ranks, as (n, gdim)."""
        if self.comm.rank == 0:
            arr = np.asarray(values, dtype=float)
            if arr.ndim != 2 or arr.shape[0] != self.size or arr.shape[1] < self.gdim:
                raise ValueError(f"interface data: expected ({self.size}, {self.gdim}|3), got {arr.shape}")
            arr = np.ascontiguousarray(arr[:, : self.gdim])
        else:
            arr = np.empty((self.size, self.gdim))
        if self.comm.size > 1:
            self.comm.Bcast(arr, root=0)
        return arr

    def gather(self, func: fem.Function) -> np.ndarray:
        """Vertex values of ``func`` (a function of solver.V) as a (n, 3) array on every rank."""
        bs = self.gdim
        arr = func.x.array.reshape(-1, bs)[self.dofs_u_owned]
        full = np.zeros((self.size, 3))
        full[self.pos_owned, :bs] = arr
        if self.comm.size > 1:
            self.comm.Allreduce(MPI.IN_PLACE, full, op=MPI.SUM)
        return full

    def apply_forces(self, values) -> None:
        """Nodal, conservative: the force of interface vertex k goes to its vertex dof."""
        arr = self.scatter(values)
        self.solver.set_nodal_forces(self.dofs_u_owned, arr[self.pos_owned])

    def lumped_areas(self) -> np.ndarray:
        """A_k = integral over the wet facets of the P1 hat function of vertex k (length per
        unit depth in 2-D), in the interface order; computed once."""
        if self._areas is None:
            import ufl
            from dolfinx import la

            V1 = fem.functionspace(self.solver.msh, ("Lagrange", 1))
            b = fem.assemble_vector(fem.form(ufl.TestFunction(V1) * self.solver.ds(tuple(self.tags))))
            b.scatter_reverse(la.InsertMode.add)
            dofs = _vertex_dofs(V1, self._verts)
            owned = dofs < V1.dofmap.index_map.size_local
            full = np.zeros(self.size)
            full[self.pos_all[owned]] = b.array[dofs[owned]]
            if self.comm.size > 1:
                self.comm.Allreduce(MPI.IN_PLACE, full, op=MPI.SUM)
            self._areas = full
        return self._areas

    def forces_to_tractions(self, values) -> np.ndarray:
        """Vertex forces F_k -> vertex tractions F_k / A_k. Integrated as the P1 interpolant
        against the solver's test functions, the load is smooth on quadratic elements and its
        total is exactly sum_k F_k (the P1 hats sum to one on the wet surface)."""
        arr = self.scatter(values)
        return arr / self.lumped_areas()[:, None]

    def apply_tractions(self, values) -> None:
        """Vertex tractions interpolated (P1) into the boundary traction function."""
        arr = self.scatter(values)
        t = self.solver.traction
        t.x.array.reshape(-1, self.gdim)[self.dofs_t_all] = arr[self.pos_all]
        t.x.scatter_forward()
