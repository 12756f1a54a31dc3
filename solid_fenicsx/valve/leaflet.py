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
monolithic system (``coupling.py``), not here. Forms and the matrix are built once.
"""

from __future__ import annotations

import numpy as np
import ufl
import basix.ufl
from petsc4py import PETSc
from dolfinx import fem, default_scalar_type
from dolfinx.fem import petsc as fpetsc

from .coupling import ComponentDofs
from .fluid import assemble_block

MODELS = ("neohookean", "incompressible")


class Leaflets:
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
        self.gdim = gdim = mesh.geometry.dim
        cell = mesh.basix_cell()
        Q2 = basix.ufl.element("Lagrange", cell, 2, shape=(gdim,))
        if model == "incompressible":
            P1d = basix.ufl.element("DPC", cell, 1, discontinuous=True)
            self.W = fem.functionspace(mesh, basix.ufl.mixed_element([Q2, P1d]))
            self.Vd = self.W.sub(0)
            self.dofs = ComponentDofs.mixed_velocity(self.W, gdim)
        else:
            self.W = fem.functionspace(mesh, Q2)
            self.Vd = self.W
            self.dofs = ComponentDofs.blocked(self.W)
        self.z = fem.Function(self.W)      # iterate (d^{n+1} [, p_s])
        self.z_n = fem.Function(self.W)    # d^n
        self.v_n = fem.Function(self.W)    # v_s^n (Eq. 4), displacement part used
        self.dt = fem.Constant(mesh, default_scalar_type(dt))
        self.rho = fem.Constant(mesh, default_scalar_type(rho))

        if model == "incompressible":
            d, ps = ufl.split(self.z)
            w, q = ufl.TestFunctions(self.W)
            d_n, _ = ufl.split(self.z_n)
            v_n, _ = ufl.split(self.v_n)
            if G is None:
                G = E / (2.0 * (1.0 + nu))
            self.G = fem.Constant(mesh, default_scalar_type(G))
        else:
            d = self.z
            w = ufl.TestFunction(self.W)
            d_n, v_n = self.z_n, self.v_n
            self.mu = fem.Constant(mesh, default_scalar_type(E / (2 * (1 + nu))))
            self.lmbda = fem.Constant(mesh, default_scalar_type(E * nu / ((1 + nu) * (1 - 2 * nu))))
        md = {"quadrature_degree": quadrature_degree} if quadrature_degree else {}
        dx = ufl.Measure("dx", domain=mesh, metadata=md)
        I = ufl.Identity(gdim)
        F = I + ufl.grad(d)
        J = ufl.det(F)
        if model == "incompressible":
            Finv_T = ufl.inv(F).T
            P = self.G * (F - Finv_T) - ps * J * Finv_T
            R = ufl.inner(P, ufl.grad(w)) * dx + q * (J - 1.0) * dx
        else:
            Fv = ufl.variable(F)
            Jv = ufl.det(Fv)
            psi = (self.mu / 2 * (ufl.tr(Fv.T * Fv) - gdim - 2 * ufl.ln(Jv))
                   + self.lmbda / 2 * ufl.ln(Jv) ** 2)
            P = ufl.diff(psi, Fv)
            R = ufl.inner(P, ufl.grad(w)) * dx
        self.inertia = bool(inertia and rho > 0)
        if self.inertia:
            R += self.rho / self.dt**2 * ufl.dot(d - d_n - self.dt * v_n, w) * dx
        # contact with flat planes (a neighbouring leaflet's mirror image, see the docstring):
        # penalty traction -kappa <g>_+ n on the whole leaflet surface, g = n . (X + d) - c
        ds = ufl.Measure("ds", domain=mesh, metadata=md)
        X = ufl.SpatialCoordinate(mesh)
        for normal, offset, kappa in contact:
            unit = np.asarray(normal, float) / np.linalg.norm(normal)
            nc = ufl.as_vector([float(v) for v in unit])
            g = ufl.dot(nc, X + d) - float(offset)
            R += float(kappa) * ufl.max_value(g, 0.0) * ufl.dot(nc, w) * ds
        self.F_form = fem.form(R)
        self.J_form = fem.form(ufl.derivative(R, self.z))
        self.P_expr = P

        fdim = mesh.topology.dim - 1
        mesh.topology.create_connectivity(fdim, mesh.topology.dim)
        mixed = model == "incompressible"
        Vc = self.Vd.collapse()[0] if mixed else self.Vd

        def bc_on(sub, Vsub, dofs_of):
            z0 = fem.Function(Vsub)
            if mixed or sub is not self.Vd:
                dofs = dofs_of((sub, Vsub))
                return fem.dirichletbc(z0, dofs, sub)
            return fem.dirichletbc(z0, dofs_of(sub))

        self.bcs = []
        if fixed:  # every dof, the pressure of the mixed model included (its block would be 0)
            nblocks = self.W.dofmap.index_map.size_local   # dirichletbc takes block indices
            self.bcs.append(fem.dirichletbc(fem.Function(self.W), np.arange(nblocks, dtype=np.int32)))
        else:
            tags = clamped if isinstance(clamped, (list, tuple)) else [clamped]
            for tag in tags:
                facets = facet_tags.find(tag)
                self.bcs.append(bc_on(self.Vd, Vc, lambda V: fem.locate_dofs_topological(
                    V, fdim, facets)))
            for i, tag in extra_zero:
                Vi, _ = self.Vd.sub(i).collapse()
                facets = facet_tags.find(tag)
                self.bcs.append(bc_on(self.Vd.sub(i), Vi, lambda V: fem.locate_dofs_topological(
                    V, fdim, facets)))
        self.ndofs = self.W.dofmap.index_map.size_local * self.W.dofmap.index_map_bs
        self.bc_dofs = np.unique(np.concatenate([bc.dof_indices()[0] for bc in self.bcs]
                                                + [np.zeros(0, np.int32)]))
        self.free_mask = np.ones(self.ndofs)
        self.free_mask[self.bc_dofs] = 0.0
        # displacement-dof mask: the (mixed) pressure does not enter v_s
        self.disp_mask = np.zeros(self.ndofs)
        for arr in self.dofs.arrays:
            self.disp_mask[np.unique(arr)] = 1.0
        self.K = fpetsc.create_matrix(self.J_form)
        self.r = fpetsc.create_vector(self.W)

    def advance(self):
        """Start a step: d^n <- d, v^n <- (d - d^n_old)/dt is set by :meth:`accept`."""
        self.z_n.x.array[:] = self.z.x.array

    def accept(self, dt: float):
        """After a converged step: v_s^{n+1} = (d^{n+1} - d^n)/dt (Eq. 4)."""
        self.v_n.x.array[:] = (self.z.x.array - self.z_n.x.array) / dt * self.disp_mask

    def assemble(self):
        return assemble_block(self.K, self.r, self.J_form, self.F_form, self.bcs, self.bc_dofs)

    def volume_change_rms(self) -> float:
        """RMS of det F - 1 over the leaflets (zero for the incompressible model, Eq. 2)."""
        d = ufl.split(self.z)[0] if self.model == "incompressible" else self.z
        J = ufl.det(ufl.Identity(self.gdim) + ufl.grad(d))
        one = fem.assemble_scalar(fem.form(1.0 * ufl.dx(domain=self.mesh)))
        dev = fem.assemble_scalar(fem.form((J - 1.0) ** 2 * ufl.dx))
        return float(np.sqrt(dev / one))
