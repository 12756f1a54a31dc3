"""Leaflets of the fictitious-domain valve, written on their own (reference) mesh.

Seed 000, Eq. (2): incompressible neo-Hookean leaflets, Cauchy stress -p_s I + G (B - I) with
det F = 1, weak form Eq. (7). The seed uses an updated-Lagrange description with the
displacement increment per step as unknown (Eq. 3) and the first-order structural velocity
v_s = (x^{n+1} - x^n)/dt (Eq. 4). Here the same kinematics is written total-Lagrangian: the
unknown is the displacement d^{n+1} from the stress-free reference configuration, so
u = d^{n+1} - d^n is the seed's Eq. (3) increment and v_s = (d^{n+1} - d^n)/dt is Eq. (4)
exactly; the reference mesh never changes, so the leaflet-side coupling block is constant.

Models
- ``incompressible`` (seed 000 Eq. 2): first Piola stress P = G (F - F^{-T}) - p_s J F^{-T},
  constraint q (J - 1) = 0 (Eq. 7); mixed Q2 displacement / discontinuous P1 pressure (the seed's
  Crouzeix-Raviart pair; ``DPC`` in basix) on quadrilaterals/hexahedra.
- ``neohookean`` (compressible, for the 2-D check whose data are E and nu = 0.4):
  psi = mu/2 (I_C - d - 2 ln J) + lambda/2 (ln J)^2, plane strain in 2-D, Q2 displacement.

Contact (optional, not in the seed): seed 000 section 5 notes that contact between adjacent
leaflets "has not been implemented" and that the free edge penetrated the contact surface. In the
1/6 model the neighbouring leaflet is the mirror image across the contact plane, so
leaflet-leaflet contact is contact with that plane: a penalty on the positive part of the gap
function g = n . (X + d) - c (``contact``).

Inertia (optional, the seed neglects it): rho_s (v_s^{n+1} - v_s^n)/dt with the Eq. (4)
velocities, i.e. rho_s (d^{n+1} - d^n - dt v^n)/dt^2.

The coupling force enters as -int lambda . w_s over gamma^i (Eq. 7); it is added by the
monolithic system (``coupling.py``), not here. Forms and the matrix are built once (blocks.py).
"""

from __future__ import annotations

import numpy as np
import ufl
import basix.ufl
from dolfinx import fem, default_scalar_type

from .blocks import Block
from .coupling import ComponentDofs

MODELS = ("neohookean", "incompressible")


class Leaflets(Block):
    """All leaflets of a case on one (possibly disconnected) reference mesh.

    ``clamped``: facet tag(s) where the leaflet is fixed to the wall (d = 0); ``fixed=True`` holds
    the whole leaflet in place (every dof Dirichlet: the held-leaflet checks). ``contact``:
    (normal, c, kappa) triples, flat planes n . x = c that the leaflet surface must not pass
    (n points out of the allowed side), enforced by a penalty traction kappa <g>_+ [Pa/m] on
    every boundary facet; penetration under a contact pressure p is p / kappa."""

    def __init__(self, mesh, facet_tags, clamped, dt: float, model: str = "neohookean",
                 E: float | None = None, nu: float | None = None, G: float | None = None,
                 rho: float = 0.0, inertia: bool = True, fixed: bool = False,
                 extra_zero=(), quadrature_degree: int | None = None, contact=()):
        if model not in MODELS:
            raise ValueError(f"leaflet model {model!r}: expected one of {MODELS}")
        self.mesh = mesh
        self.model = model
        self.gdim = mesh.geometry.dim
        self._spaces()
        self.z = fem.Function(self.W)      # iterate (d^{n+1} [, p_s])
        self.z_n = fem.Function(self.W)    # d^n
        self.v_n = fem.Function(self.W)    # v_s^n (Eq. 4), displacement part used
        self.dt = fem.Constant(mesh, default_scalar_type(dt))
        self.rho = fem.Constant(mesh, default_scalar_type(rho))
        md = {"quadrature_degree": quadrature_degree} if quadrature_degree else {}
        dx = ufl.Measure("dx", domain=mesh, metadata=md)
        d, w, d_n, v_n = self._displacements()
        if model == "incompressible":
            R = self._incompressible(d, w, dx, E / (2.0 * (1.0 + nu)) if G is None else G)
        else:
            R = self._neohookean(d, w, dx, E, nu)
        self.inertia = bool(inertia and rho > 0)
        if self.inertia:
            R += self.rho / self.dt**2 * ufl.dot(d - d_n - self.dt * v_n, w) * dx
        for term in self._contact(d, w, contact, ufl.Measure("ds", domain=mesh, metadata=md)):
            R += term
        self._compile(R, self.z)
        self._dirichlet(facet_tags, clamped, fixed, extra_zero)
        self._allocate()
        # displacement-dof mask: the (mixed) pressure does not enter v_s
        self.disp_mask = np.zeros(self.ndofs)
        for arr in self.dofs.arrays:
            self.disp_mask[np.unique(arr)] = 1.0

    def _spaces(self) -> None:
        """Q2 displacement, with a discontinuous P1 pressure for the incompressible model."""
        cell = self.mesh.basix_cell()
        Q2 = basix.ufl.element("Lagrange", cell, 2, shape=(self.gdim,))
        if self.model == "incompressible":
            P1d = basix.ufl.element("DPC", cell, 1, discontinuous=True)
            self.W = fem.functionspace(self.mesh, basix.ufl.mixed_element([Q2, P1d]))
            self.Vd = self.W.sub(0)
            self.dofs = ComponentDofs.mixed_velocity(self.W, self.gdim)
        else:
            self.W = fem.functionspace(self.mesh, Q2)
            self.Vd = self.W
            self.dofs = ComponentDofs.blocked(self.W)

    def _displacements(self):
        """(d^{n+1}, its test function, d^n, v_s^n): the displacement parts of the unknowns."""
        if self.model == "incompressible":
            return (ufl.split(self.z)[0], ufl.TestFunctions(self.W)[0], ufl.split(self.z_n)[0],
                    ufl.split(self.v_n)[0])
        return self.z, ufl.TestFunction(self.W), self.z_n, self.v_n

    def _incompressible(self, d, w, dx, G: float):
        """Eq. (7) with P = G (F - F^{-T}) - p_s J F^{-T} and the constraint q (J - 1) = 0."""
        self.G = fem.Constant(self.mesh, default_scalar_type(G))
        ps, q = ufl.split(self.z)[1], ufl.TestFunctions(self.W)[1]
        F = ufl.Identity(self.gdim) + ufl.grad(d)
        J = ufl.det(F)
        Finv_T = ufl.inv(F).T
        P = self.G * (F - Finv_T) - ps * J * Finv_T
        return ufl.inner(P, ufl.grad(w)) * dx + q * (J - 1.0) * dx

    def _neohookean(self, d, w, dx, E: float, nu: float):
        """Compressible neo-Hookean, psi = mu/2 (I_C - d - 2 ln J) + lambda/2 (ln J)^2."""
        self.mu = fem.Constant(self.mesh, default_scalar_type(E / (2 * (1 + nu))))
        self.lmbda = fem.Constant(self.mesh, default_scalar_type(E * nu / ((1 + nu) * (1 - 2 * nu))))
        Fv = ufl.variable(ufl.Identity(self.gdim) + ufl.grad(d))
        Jv = ufl.det(Fv)
        psi = (self.mu / 2 * (ufl.tr(Fv.T * Fv) - self.gdim - 2 * ufl.ln(Jv))
               + self.lmbda / 2 * ufl.ln(Jv) ** 2)
        return ufl.inner(ufl.diff(psi, Fv), ufl.grad(w)) * dx

    def _contact(self, d, w, contact, ds) -> list:
        """Contact with flat planes (a neighbouring leaflet's mirror image, see the module
        docstring): penalty traction -kappa <g>_+ n on the whole surface, g = n . (X + d) - c."""
        X = ufl.SpatialCoordinate(self.mesh)
        terms = []
        for normal, offset, kappa in contact:
            unit = np.asarray(normal, float) / np.linalg.norm(normal)
            nc = ufl.as_vector([float(v) for v in unit])
            g = ufl.dot(nc, X + d) - float(offset)
            terms.append(float(kappa) * ufl.max_value(g, 0.0) * ufl.dot(nc, w) * ds)
        return terms

    def _dirichlet(self, facet_tags, clamped, fixed: bool, extra_zero) -> None:
        """d = 0 on the clamped facets (and per component on ``extra_zero``), or everywhere."""
        self.mesh.topology.create_connectivity(self.mesh.topology.dim - 1, self.mesh.topology.dim)
        if fixed:  # every dof, the pressure of the mixed model included (its block would be 0)
            nblocks = self.W.dofmap.index_map.size_local   # dirichletbc takes block indices
            self.bcs = [fem.dirichletbc(fem.Function(self.W), np.arange(nblocks, dtype=np.int32))]
            return
        Vc = self.Vd.collapse()[0] if self.model == "incompressible" else self.Vd
        self.bcs = [self._zero_on(self.Vd, Vc, facet_tags.find(tag))
                    for tag in (clamped if isinstance(clamped, (list, tuple)) else [clamped])]
        for i, tag in extra_zero:
            sub = self.Vd.sub(i)
            self.bcs.append(self._zero_on(sub, sub.collapse()[0], facet_tags.find(tag)))

    def _zero_on(self, sub, Vsub, facets) -> fem.DirichletBC:
        """Zero Dirichlet condition on ``facets`` for the (sub)space ``sub`` (collapsed: Vsub)."""
        fdim = self.mesh.topology.dim - 1
        z0 = fem.Function(Vsub)
        if self.model == "incompressible" or sub is not self.Vd:
            return fem.dirichletbc(z0, fem.locate_dofs_topological((sub, Vsub), fdim, facets), sub)
        return fem.dirichletbc(z0, fem.locate_dofs_topological(sub, fdim, facets))

    def advance(self):
        """Start a step: d^n <- d, v^n <- (d - d^n_old)/dt is set by :meth:`accept`."""
        self.z_n.x.array[:] = self.z.x.array

    def accept(self, dt: float):
        """After a converged step: v_s^{n+1} = (d^{n+1} - d^n)/dt (Eq. 4)."""
        self.v_n.x.array[:] = (self.z.x.array - self.z_n.x.array) / dt * self.disp_mask
