"""Incompressible Navier-Stokes on the fixed background mesh of the fictitious-domain valve.

Seed 000, Eq. (1) (rho_f (dv/dt + v . grad v) = -grad p + div 2 eta D, div v = 0) in the weak
form of Eq. (6), without the multiplier term (that is added by the monolithic system, see
``coupling.py``), time-discretised with backward Euler (Eq. 9). The fluid mesh never moves
(seed 000, section 5: "the fluid finite element mesh is not altered or interrupted in any way by
the presence of submerged structures").

Discretisation (``pair``): ``taylor_hood`` P2-P1, or ``crouzeix_raviart`` P2+bubble velocity with
discontinuous P1 pressure, the simplex member of the seed's Crouzeix-Raviart family (the seed
uses Q2 / discontinuous P1 hexahedra); both are inf-sup stable. The discontinuous pressure
conserves mass element by element and can jump across the element that holds a leaflet; with
the continuous P1 pressure of Taylor-Hood a held leaflet leaks about a fifth of the flow
through the smeared pressure jump (docs/valve.md), so ``crouzeix_raviart`` is the default of
the valve cases. The viscous term is either ``symmetric`` (2 eta D : grad w, as in
Eq. 6) or ``laplacian`` (eta grad v : grad w, equal for a divergence-free field with Dirichlet
walls; its natural condition is the do-nothing outflow, so the outlet does not flare). An
optional outflow backflow term, -beta rho/2 min(v.n, 0) v . w on the outlet, keeps a vortex
leaving the domain from destabilising Newton (it vanishes for pure outflow).

Everything that does not change between steps is built once: the compiled residual and Jacobian
forms, the PETSc matrix (its sparsity is fixed: the mesh does not move) and the Dirichlet dofs;
inflow values change through a ``Function`` interpolated each step. ``rho = 0`` gives Stokes.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import ufl
import basix.ufl
from dolfinx import fem, default_scalar_type

from .blocks import Block


def velocity_pressure_elements(cell, gdim: int, pair: str):
    """The (velocity, pressure) elements of ``pair``, both inf-sup stable (module docstring)."""
    if pair == "taylor_hood":
        return (basix.ufl.element("Lagrange", cell, 2, shape=(gdim,)),
                basix.ufl.element("Lagrange", cell, 1))
    if pair == "crouzeix_raviart":
        # P2 + cubic bubble velocity, discontinuous P1 pressure (the simplex member of the
        # seed's Crouzeix-Raviart family): element-wise mass conservation
        bub = basix.ufl.element("bubble", cell, gdim + 1)
        P2s = basix.ufl.enriched_element([basix.ufl.element("Lagrange", cell, 2), bub])
        return (basix.ufl.blocked_element(P2s, shape=(gdim,)),
                basix.ufl.element("DG", cell, 1, discontinuous=True))
    raise ValueError(f"pair={pair!r}: expected 'taylor_hood' or 'crouzeix_raviart'")


class FluidNS(Block):
    """Backward-Euler Navier-Stokes (seed 000 Eqs. 1, 6, 9) on a fixed mesh.

    Parameters: mesh, facet_tags, rho, mu, dt; ``inlet`` (tag, callable profile(x, t) returning
    (gdim, npts) velocities), ``walls`` (tags with no-slip), ``outlet`` (tag, do-nothing);
    ``extra_zero`` optional list of (sub-index, tag) pairs for component-wise zero velocity
    (symmetry planes normal to an axis); ``slip`` (tag, gamma) pairs: u.n = 0 on an inclined
    plane by a penalty gamma eta / h (approximate: the normal flux through the plane is of the
    order p h / (gamma eta)); ``normal_zero``: (tag, unit normal) pairs of flat planes on which
    u.n = 0 holds exactly, at every velocity node, through constraint rows ``B`` that the
    monolithic system appends to its multiplier block (:attr:`B`); ``backflow_tags``: where the
    backflow term acts (default: the outlet)."""

    def __init__(self, mesh, facet_tags, rho: float, mu: float, dt: float, inlet, walls,
                 outlet, viscous: str = "laplacian", backflow: float = 1.0,
                 extra_zero=(), pair: str = "taylor_hood", inlet_traction=None,
                 slip=(), backflow_tags=None, normal_zero=()):
        self.mesh = mesh
        self.gdim = mesh.geometry.dim
        self.facet_tags = facet_tags
        self.pair = pair
        elements = velocity_pressure_elements(mesh.basix_cell(), self.gdim, pair)
        self.W = fem.functionspace(mesh, basix.ufl.mixed_element(list(elements)))
        self.V = self.W.sub(0).collapse()[0]
        self.w = fem.Function(self.W)
        self.w_n = fem.Function(self.W)
        self.t = 0.0
        self.dt = fem.Constant(mesh, default_scalar_type(dt))
        self.rho = fem.Constant(mesh, default_scalar_type(rho))
        self.mu = fem.Constant(mesh, default_scalar_type(mu))
        self.p_in = fem.Constant(mesh, default_scalar_type(0.0))
        self.ds = ufl.Measure("ds", domain=mesh, subdomain_data=facet_tags)
        self.dx = ufl.Measure("dx", domain=mesh)
        if backflow_tags is None:
            backflow_tags = [outlet] if outlet is not None else []
        self._compile(self._residual(viscous, backflow, backflow_tags, slip, inlet_traction), self.w)
        self._dirichlet(inlet, walls, extra_zero)
        self._allocate()
        self.B = self._normal_constraints(normal_zero)

    def _residual(self, viscous: str, backflow: float, backflow_tags, slip, inlet_traction):
        """Eq. (6) without the multiplier term, backward Euler in time (Eq. 9), plus the
        outflow backflow term, the slip-plane penalties and the pressure-driven inlet."""
        u, p = ufl.split(self.w)
        u_n, _ = ufl.split(self.w_n)
        v, q = ufl.TestFunctions(self.W)
        n = ufl.FacetNormal(self.mesh)
        rho_, mu_ = self.rho, self.mu
        if viscous == "symmetric":
            visc = 2 * mu_ * ufl.inner(ufl.sym(ufl.grad(u)), ufl.grad(v))
        elif viscous == "laplacian":
            visc = mu_ * ufl.inner(ufl.grad(u), ufl.grad(v))
        else:
            raise ValueError(f"viscous={viscous!r}: expected 'laplacian' or 'symmetric'")
        F = (rho_ / self.dt * ufl.dot(u - u_n, v) + rho_ * ufl.dot(ufl.grad(u) * u, v)
             + visc - p * ufl.div(v) - q * ufl.div(u)) * self.dx
        if backflow:
            un = ufl.dot(u, n)
            for tag in backflow_tags:
                F += -backflow * 0.5 * rho_ * ufl.min_value(un, 0.0) * ufl.dot(u, v) * self.ds(tag)
        # slip (symmetry) planes of any orientation: penalty gamma mu / h (u.n)(w.n)
        h = ufl.CellDiameter(self.mesh)
        for tag, gamma in slip:
            F += gamma * mu_ / h * ufl.dot(u, n) * ufl.dot(v, n) * self.ds(tag)
        if inlet_traction is not None:  # pressure-driven inlet: traction -p_in n
            F += self.p_in * ufl.dot(n, v) * self.ds(inlet_traction)
        return F

    def _dirichlet(self, inlet, walls, extra_zero) -> None:
        """Dirichlet dofs fixed once; the inflow values change per step (:meth:`set_time`)."""
        W, V, ft = self.W, self.V, self.facet_tags
        fdim = self.mesh.topology.dim - 1
        self.mesh.topology.create_connectivity(fdim, fdim + 1)
        self.bcs = []
        self.u_in = fem.Function(V)
        self.profile = None
        if inlet is not None:
            tag, self.profile = inlet
            dofs = fem.locate_dofs_topological((W.sub(0), V), fdim, ft.find(tag))
            self.bcs.append(fem.dirichletbc(self.u_in, dofs, W.sub(0)))
        zero = fem.Function(V)
        for tag in walls:
            dofs = fem.locate_dofs_topological((W.sub(0), V), fdim, ft.find(tag))
            self.bcs.append(fem.dirichletbc(zero, dofs, W.sub(0)))
        for i, tag in extra_zero:
            Vi, _ = W.sub(0).sub(i).collapse()
            zi = fem.Function(Vi)
            dofs = fem.locate_dofs_topological((W.sub(0).sub(i), Vi), fdim, ft.find(tag))
            self.bcs.append(fem.dirichletbc(zi, dofs, W.sub(0).sub(i)))

    def _normal_constraints(self, normal_zero) -> sp.csr_matrix:
        """Rows n . u(x_j) = 0 at every velocity node x_j on the given flat planes (the nodal
        values of a Lagrange field define its trace, so u.n = 0 holds on the whole plane).
        Components fixed by a Dirichlet condition are left out of a row; nodes whose every
        component in the row is fixed (e.g. on a no-slip wall) get no row."""
        rows, cols, vals = [], [], []
        fdim = self.mesh.topology.dim - 1
        gdim = self.gdim
        nrow = 0
        fixed = np.zeros(self.ndofs, dtype=bool)
        fixed[self.bc_dofs] = True
        for tag, normal in normal_zero:
            nvec = np.asarray(normal, dtype=float)
            nvec = nvec / np.linalg.norm(nvec)
            facets = self.facet_tags.find(tag)
            comp, xyz = [], []
            for i in range(gdim):
                Vi, _ = self.W.sub(0).sub(i).collapse()
                d = fem.locate_dofs_topological((self.W.sub(0).sub(i), Vi), fdim, facets)
                order = np.argsort(d[1])
                comp.append(np.asarray(d[0])[order])
                xyz.append(Vi.tabulate_dof_coordinates()[np.asarray(d[1])[order]])
            for i in range(1, gdim):  # the components' nodes must pair up one to one
                if len(comp[i]) != len(comp[0]) or not np.allclose(xyz[i], xyz[0], atol=1e-12):
                    raise RuntimeError("normal_zero: component nodes do not coincide")
            comp = np.array(comp)  # (gdim, nnodes): W indices of component i at node j
            for j in range(comp.shape[1]):
                entries = [(comp[i, j], nvec[i]) for i in range(gdim)
                           if abs(nvec[i]) > 1e-12 and not fixed[comp[i, j]]]
                if not entries:
                    continue
                for c, v in entries:
                    rows.append(nrow)
                    cols.append(c)
                    vals.append(v)
                nrow += 1
        return sp.csr_matrix((vals, (rows, cols)), shape=(nrow, self.ndofs))

    # -- state ------------------------------------------------------------------------------
    def set_time(self, t: float):
        """Move to time t: new inflow values written into the Dirichlet dofs of the iterate."""
        self.t = t
        if self.profile is not None:
            self.u_in.interpolate(lambda x: self.profile(x, t))
        for bc in self.bcs:
            bc.set(self.w.x.array)

    def advance(self):
        """Accept the current iterate as v^n (start of a new step)."""
        self.w_n.x.array[:] = self.w.x.array

    # -- post-processing (forms compiled on first use, then cached) ------------------------------
    def _form(self, key, make):
        if not hasattr(self, "_forms"):
            self._forms = {}
        if key not in self._forms:
            self._forms[key] = fem.form(make())
        return self._forms[key]

    def flux(self, tag) -> float:
        u, _ = ufl.split(self.w)
        n = ufl.FacetNormal(self.mesh)
        return float(fem.assemble_scalar(self._form(("flux", tag),
                                                    lambda: ufl.dot(u, n) * self.ds(tag))))

    def mean_pressure(self, tag) -> float:
        _, p = ufl.split(self.w)
        one = fem.assemble_scalar(self._form(("len", tag), lambda: 1.0 * self.ds(tag)))
        return float(fem.assemble_scalar(self._form(("p", tag), lambda: p * self.ds(tag)))) / float(one)
