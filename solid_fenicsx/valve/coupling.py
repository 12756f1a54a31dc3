"""Fluid-structure coupling blocks of the Lagrange-multiplier fictitious-domain method.

Seed 000, section 2: the no-slip constraint v_f - v_s = 0 on the immersed interface gamma^i
(Eq. 5) is enforced weakly with a multiplier lambda (Eqs. 6-8). Each component of lambda is
piecewise constant; it lives at N control points x_k placed in the centres of the structural
element sides that lie on gamma^i (Fig. 2). With ``per_side`` = m > 1 each side is cut into m
equal parts and a control point sits in the centre of each part (a denser T_gamma, the knob the
seed's section 5 names against penetration). A control point k carries the length (2-D) or
area (3-D) w_k of its part, so the discrete versions of the coupling integrals are

    int_gamma lambda . w_f  ~  sum_k w_k lambda_k . w_f(x_k)        (fluid equation, Eq. 6)
    int_gamma lambda . w_s  ~  sum_k w_k lambda_k . w_s(X_k)        (structure equation, Eq. 7)
    int_gamma l . (v_f - v_s) ~ sum_k w_k l_k . (v_f(x_k) - v_s(X_k))  (constraint, Eq. 8)

i.e. two point-evaluation matrices: C_s (rows: gdim*k + i, columns: leaflet displacement dofs,
entries w_k psi_j(X_k)) is constant, since the leaflet is written on its reference mesh; C_f
(entries w_k phi_j(x_k)) changes each time step, because the control points move through the
fixed fluid mesh. As in the seed ("the fluid-structure coupling through Eq. (8) is enforced using
the location of gamma^i defined at the beginning of the current time step") C_f is built once per
step from x_k = X_k + d^n(X_k).

Evaluating the fluid basis at x_k "requires identification of the fluid element and the
isoparametric coordinates" of x_k (seed 000, section 2): a bounding-box tree finds the cell, the
coordinate map pulls x_k back to the reference cell, and basix tabulates the element there.

Serial (one MPI rank): the valve path is run on a single process (docs/valve.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from dolfinx import geometry


@dataclass
class ComponentDofs:
    """Cell-wise dof indices, one (num_cells, ndofs_cell) array per vector component, in the
    index space of the assembled matrix, plus the scalar basix element they belong to."""

    arrays: list
    basix_element: object
    ncols: int

    @classmethod
    def blocked(cls, V) -> "ComponentDofs":
        """A blocked vector space (bs = gdim): component i of dof j is bs*j + i."""
        bs = V.dofmap.index_map_bs
        cd = np.asarray(V.dofmap.list)
        n = V.dofmap.index_map.size_local * bs
        return cls([bs * cd + i for i in range(bs)], V.element.basix_element, n)

    @classmethod
    def mixed_velocity(cls, W, gdim: int) -> "ComponentDofs":
        """Velocity components of a mixed (velocity, pressure) space, indices in W."""
        arrs = [np.asarray(W.sub(0).sub(i).dofmap.list) for i in range(gdim)]
        el = W.sub(0).sub(0).element.basix_element
        n = W.dofmap.index_map.size_local * W.dofmap.index_map_bs
        return cls(arrs, el, n)


class PointLocator:
    """Cell search and pull-back on one mesh (fluid background or leaflet reference mesh).

    ``tolerance`` [length]: a point outside the mesh by at most this distance is taken in its
    closest cell, with reference coordinates just outside it (the cell's polynomials extended;
    e.g. a leaflet pressed against a contact plane by a penalty, whose control points pass the
    plane by the penalty's penetration p / kappa, microns). 0: every point must be inside."""

    def __init__(self, mesh, tolerance: float = 0.0):
        self.mesh = mesh
        self.tolerance = float(tolerance)
        self._midpoints = None
        self.tdim = mesh.topology.dim
        self.gdim = mesh.geometry.dim
        self.tree = geometry.bb_tree(mesh, self.tdim)
        self.cmap = mesh.geometry.cmaps[0]
        self.x = mesh.geometry.x
        self.gdofs = mesh.geometry.dofmaps[0]

    def locate(self, points: np.ndarray):
        """(cells, reference coordinates) of points (N, gdim). Raises if a point is outside."""
        p3 = np.zeros((len(points), 3))
        p3[:, : self.gdim] = points
        cand = geometry.compute_collisions_points(self.tree, p3)
        coll = geometry.compute_colliding_cells(self.mesh, cand, p3)
        cells = np.empty(len(points), dtype=np.int32)
        ref = np.empty((len(points), self.tdim))
        for k in range(len(points)):
            links = coll.links(k)
            c = links[0] if len(links) else self._closest_within_tolerance(p3[k])
            if c < 0:
                raise RuntimeError(f"control point {points[k]} lies outside the mesh")
            cells[k] = c
            cg = self.x[self.gdofs[c], : self.gdim]
            ref[k] = self.cmap.pull_back(points[k : k + 1], cg)[0]
        return cells, ref

    def _closest_within_tolerance(self, p: np.ndarray) -> int:
        """The closest cell if p lies within ``tolerance`` of it, else -1."""
        if self.tolerance <= 0.0:
            return -1
        if self._midpoints is None:
            ncell = self.mesh.topology.index_map(self.tdim).size_local
            self._midpoints = geometry.create_midpoint_tree(self.mesh, self.tdim,
                                                            np.arange(ncell, dtype=np.int32))
        c = int(geometry.compute_closest_entity(self.tree, self._midpoints, self.mesh,
                                                p.reshape(1, 3))[0])
        if c < 0:
            return -1
        verts = np.zeros((len(self.gdofs[c]), 3))
        verts[:, : self.gdim] = self.x[self.gdofs[c], : self.gdim]
        dist = np.linalg.norm(geometry.compute_distance_gjk(p, verts))
        return c if dist <= self.tolerance else -1


def evaluation_matrix(locator: PointLocator, dofs: ComponentDofs, points: np.ndarray,
                      weights: np.ndarray) -> sp.csr_matrix:
    """Weighted point-evaluation matrix E, shape (gdim*N, ncols):
    (E x)[gdim*k + i] = w_k * (component i of the field with coefficients x, at point k).

    This is the discrete coupling operator of seed 000 Eq. (8) (and, transposed, the coupling
    terms of Eqs. 6-7) for piecewise-constant multipliers at control points."""
    gdim = len(dofs.arrays)
    cells, ref = locator.locate(points)
    tab = dofs.basix_element.tabulate(0, ref)[0, :, :]  # (N, ndofs_cell)
    if tab.ndim == 3:
        tab = tab[..., 0]
    nloc = tab.shape[1]
    N = len(points)
    rows = np.empty((N, gdim, nloc), dtype=np.int64)
    cols = np.empty((N, gdim, nloc), dtype=np.int64)
    vals = np.empty((N, gdim, nloc))
    for i in range(gdim):
        rows[:, i, :] = (gdim * np.arange(N) + i)[:, None]
        cols[:, i, :] = dofs.arrays[i][cells]
        vals[:, i, :] = weights[:, None] * tab
    E = sp.coo_matrix((vals.ravel(), (rows.ravel(), cols.ravel())),
                      shape=(gdim * N, dofs.ncols)).tocsr()
    E.sum_duplicates()
    return E


def control_points_on_sides(side_vertices: np.ndarray, per_side: int = 1):
    """Control points and weights on straight element sides (2-D: segments).

    side_vertices: (nsides, 2, gdim) end points of the structural element sides on gamma^i.
    Seed 000, section 2 / Fig. 2: one point in the centre of each side (per_side = 1); more
    points: centres of per_side equal sub-segments. Returns (points (N, gdim), weights (N,))."""
    a = side_vertices[:, 0, :]
    b = side_vertices[:, 1, :]
    s = (np.arange(per_side) + 0.5) / per_side
    pts = a[:, None, :] + s[None, :, None] * (b - a)[:, None, :]
    length = np.linalg.norm(b - a, axis=1)
    w = np.repeat(length / per_side, per_side)
    return pts.reshape(-1, a.shape[1]), w


def control_points_on_quads(quad_vertices: np.ndarray, per_side: int = 1):
    """3-D analogue for quadrilateral element faces (vertices in cyclic order a, b, c, d):
    per_side^2 points at the centres of a per_side x per_side bilinear subdivision, weight =
    the sub-face area (two-triangle estimate)."""
    a, b, c, d = (quad_vertices[:, i, :] for i in range(4))
    s = (np.arange(per_side) + 0.5) / per_side
    pts, w = [], []
    for f in range(len(a)):
        for u in s:
            for v in s:
                p = ((1 - u) * (1 - v) * a[f] + u * (1 - v) * b[f] + u * v * c[f]
                     + (1 - u) * v * d[f])
                pts.append(p)
        area = 0.5 * (np.linalg.norm(np.cross(b[f] - a[f], c[f] - a[f]))
                      + np.linalg.norm(np.cross(c[f] - a[f], d[f] - a[f])))
        w.extend([area / per_side**2] * per_side**2)
    return np.array(pts), np.array(w)


class Coupling:
    """The coupling blocks between one fluid velocity space and one leaflet displacement space.

    ``C_s`` (constant) and ``C_f`` (rebuilt by :meth:`update` at each step start) as described in
    the module docstring; ``positions`` gives the current control-point locations
    x_k = X_k + d(X_k)."""

    def __init__(self, fluid_locator: PointLocator, fluid_dofs: ComponentDofs,
                 solid_locator: PointLocator, solid_dofs: ComponentDofs,
                 ref_points: np.ndarray, weights: np.ndarray):
        self.fluid_locator = fluid_locator
        self.fluid_dofs = fluid_dofs
        self.X = np.asarray(ref_points, dtype=float)
        self.w = np.asarray(weights, dtype=float)
        self.N = len(self.X)
        self.gdim = self.X.shape[1]
        self.C_s = evaluation_matrix(solid_locator, solid_dofs, self.X, self.w)
        # unweighted evaluation of the leaflet displacement at the control points
        self._eval_s = evaluation_matrix(solid_locator, solid_dofs, self.X, np.ones(self.N))
        self.C_f = None

    @property
    def nrows(self) -> int:
        return self.gdim * self.N

    def positions(self, d_coeffs: np.ndarray) -> np.ndarray:
        return self.X + (self._eval_s @ d_coeffs).reshape(self.N, self.gdim)

    def update(self, d_coeffs: np.ndarray) -> sp.csr_matrix:
        """Rebuild C_f at x_k = X_k + d^n(X_k) (seed 000: location at the start of the step)."""
        self.C_f = evaluation_matrix(self.fluid_locator, self.fluid_dofs,
                                     self.positions(d_coeffs), self.w)
        return self.C_f
