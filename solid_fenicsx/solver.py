"""Layered-wall elastodynamics in dolfinx: the numerical core of the solid participant.

Equation of motion (seed 001, Eq. 24): M a_{n+1} + f_int(d_{n+1}) = f_ext_{n+1}, advanced with
Newmark (seed 001, Eqs. 22-23)

    d_{n+1} = d_n + dt v_n + dt^2 / 2 a_n + beta dt^2 (a_{n+1} - a_n)            (22)
    v_{n+1} = v_n + dt [(1 - gamma) a_n + gamma a_{n+1}]                         (23)

or the generalised-alpha method (Chung & Hulbert 1993, J. Appl. Mech. 60:371), which evaluates
inertia at t_{n+1-alpha_m} and internal/external forces at t_{n+1-alpha_f}; alpha_m = alpha_f = 0
is Newmark. The unknown is d_{n+1}; a_{n+1} is eliminated with Eq. (22). ``quasi_static`` drops
inertia.

Constitutive models (per cell tag = layer, E, nu, rho as DG0 fields): ``linear`` (small strain
Hooke), ``svk`` (St. Venant-Kirchhoff, S = lambda tr(E) I + 2 mu E, Green-Lagrange E), and
``neohookean`` (compressible, psi = mu/2 (I1 - 3) - mu ln J + lambda/2 (ln J)^2). 2-D is plane
strain.

Performance by construction: residual and Jacobian forms are compiled once; a linear model
assembles and LU-factorises (MUMPS, KSP preonly) its operator once and reuses the factors for
every solve until dt changes; loads change only through Function/Constant/Vec values. The
Newton loop of the nonlinear models reassembles the Jacobian per iteration.
"""

from __future__ import annotations

from dataclasses import dataclass

from .mpi import MPI

import numpy as np
import ufl
from petsc4py import PETSc
from dolfinx import default_scalar_type, fem, geometry
from dolfinx.fem import petsc as fpetsc

from .materials import Material
from .meshes import WallMesh, containing_cells

MODELS = ("linear", "svk", "neohookean")
SCHEMES = ("newmark", "generalized_alpha", "quasi_static")


@dataclass(frozen=True)
class TimeScheme:
    """Integration parameters. ``newmark``: beta, gamma (default 1/4, 1/2 = average
    acceleration, seed 001 Eqs. 22-23). ``generalized_alpha``: from the spectral radius at
    infinity rho_inf (Chung & Hulbert 1993, Eqs. 25-27)."""

    kind: str = "newmark"
    beta: float = 0.25
    gamma: float = 0.5
    alpha_m: float = 0.0
    alpha_f: float = 0.0

    @classmethod
    def make(cls, kind="newmark", beta=None, gamma=None, rho_inf=None) -> "TimeScheme":
        if kind not in SCHEMES:
            raise ValueError(f"time scheme {kind!r}: expected one of {SCHEMES}")
        if kind == "generalized_alpha":
            r = 0.8 if rho_inf is None else float(rho_inf)
            am = (2 * r - 1) / (r + 1)
            af = r / (r + 1)
            g = 0.5 - am + af
            b = 0.25 * (1 - am + af) ** 2
            return cls(kind, b if beta is None else beta, g if gamma is None else gamma, am, af)
        return cls(kind, 0.25 if beta is None else beta, 0.5 if gamma is None else gamma)


class WallSolver:
    """Elastodynamics of a (layered) wall.

    Parameters
    ----------
    wall : WallMesh (mesh, cell tags = layers, facet tags)
    materials : {cell tag: Material}
    model : "linear" | "svk" | "neohookean"
    degree : Lagrange degree of the displacement
    scheme : TimeScheme (or dict for TimeScheme.make)
    dt : time step (changeable with :meth:`set_dt`)
    clamp : facet tags with u = 0
    fix : {facet tag: [components]} with u_c = 0 (symmetry planes, sliding ends)
    traction_tags : facet tags where the traction function :attr:`traction` acts
    pressure_tags : facet tags where the (dead, reference-normal) pressure :attr:`pressure` acts
    gravity : body acceleration vector (times rho per layer)
    """

    def __init__(self, wall: WallMesh, materials: dict[int, Material], *, model: str = "linear",
                 degree: int = 2, scheme: TimeScheme | dict | None = None, dt: float = 1e-3,
                 clamp=(), fix: dict | None = None, traction_tags=(), pressure_tags=(),
                 gravity=None, newton_rtol: float = 1e-10, newton_atol: float = 1e-12,
                 newton_max_it: int = 30, warm_start: bool = True):
        if model not in MODELS:
            raise ValueError(f"model {model!r}: expected one of {MODELS}")
        self.wall, self.msh = wall, wall.mesh
        self.comm = self.msh.comm
        self.gdim = self.msh.geometry.dim
        self.model = model
        self.degree = degree
        self.scheme = scheme if isinstance(scheme, TimeScheme) else TimeScheme.make(**(scheme or {}))
        self.linear = model == "linear"
        self.fast_linear = self.linear   # residual from pre-assembled K, M (tests switch it off)
        self.rtol, self.atol, self.max_it = newton_rtol, newton_atol, newton_max_it
        self.stol = 1e-10  # increment tolerance relative to |u| (round-off floor of the residual)
        self.warm_start = warm_start
        self.traction_tags = tuple(int(t) for t in traction_tags)
        self.pressure_tags = tuple(int(t) for t in pressure_tags)
        self._materials(materials)
        self._state(dt, gravity)
        self._dirichlet(clamp, fix or {})
        self._forms()
        if self.linear:
            self._linear_operators()
        self._linear_algebra()

    def _materials(self, materials: dict[int, Material]) -> None:
        """mu, lambda and rho per layer (cell tag) as DG0 fields; every cell needs a material."""
        msh, tags = self.msh, self.wall.cell_tags
        Q = fem.functionspace(msh, ("DG", 0))
        self.mu, self.lmbda, self.rho = fem.Function(Q), fem.Function(Q), fem.Function(Q)
        cells_map = msh.topology.index_map(msh.topology.dim)
        seen = np.zeros(cells_map.size_local + cells_map.num_ghosts, dtype=bool)
        for tag, mat in materials.items():
            cells = tags.find(int(tag))
            dofs = Q.dofmap.list[cells, 0]
            self.mu.x.array[dofs] = mat.mu
            self.lmbda.x.array[dofs] = mat.lmbda
            self.rho.x.array[dofs] = mat.rho
            seen[cells] = True
        missing = self.comm.allreduce(int(np.count_nonzero(~seen[:cells_map.size_local])), op=MPI.SUM)
        if missing:
            without = sorted(set(np.unique(tags.values).tolist()) - set(map(int, materials)))
            raise ValueError(f"{missing} cells have no material (cell tags without material: {without})")
        for f in (self.mu, self.lmbda, self.rho):
            f.x.scatter_forward()

    def _state(self, dt: float, gravity) -> None:
        """Displacement space and the state d_{n+1}, d_n, v_n, a_n; loads at t_{n+1} and t_n."""
        msh, gdim = self.msh, self.gdim
        self.V = V = fem.functionspace(msh, ("Lagrange", self.degree, (gdim,)))
        self.u = fem.Function(V, name="displacement")        # unknown d_{n+1}
        self.u_n, self.v_n, self.a_n = (fem.Function(V, name=n) for n in ("u_n", "velocity", "a_n"))
        self.Vt = fem.functionspace(msh, ("Lagrange", 1, (gdim,)))
        self.traction = fem.Function(self.Vt, name="traction")   # t_{n+1}
        self.traction_old = fem.Function(self.Vt)
        self.pressure = fem.Constant(msh, default_scalar_type(0.0))
        self.pressure_old = fem.Constant(msh, default_scalar_type(0.0))
        g = np.zeros(gdim) if gravity is None else np.asarray(gravity, dtype=float)[:gdim]
        self.gravity = fem.Constant(msh, g.astype(default_scalar_type))
        self.dt = fem.Constant(msh, default_scalar_type(dt))

    def _dirichlet(self, clamp, fix: dict) -> None:
        """u = 0 on the ``clamp`` facets, u_c = 0 for the components ``fix[tag]``."""
        V, ft = self.V, self.wall.facet_tags
        fdim = self.msh.topology.dim - 1
        self.msh.topology.create_connectivity(fdim, fdim + 1)
        zero = np.zeros(self.gdim, dtype=default_scalar_type)
        self.bcs = []
        for tag in clamp:
            dofs = fem.locate_dofs_topological(V, fdim, ft.find(int(tag)))
            self.bcs.append(fem.dirichletbc(zero, dofs, V))
        for tag, comps in fix.items():
            for c in comps:
                Vc = V.sub(int(c))
                dofs = fem.locate_dofs_topological(Vc, fdim, ft.find(int(tag)))
                self.bcs.append(fem.dirichletbc(default_scalar_type(0.0), dofs, Vc))

    def _forms(self) -> None:
        """Residual of Eq. (24) at the generalised-alpha points, F(u) = 0 for u = d_{n+1}, and
        its Jacobian, compiled once."""
        w, du = ufl.TestFunction(self.V), ufl.TrialFunction(self.V)
        quadrature = 2 * self.degree + (0 if self.linear else 2)
        self.dx = ufl.Measure("dx", domain=self.msh, metadata={"quadrature_degree": quadrature})
        self.ds = ufl.Measure("ds", domain=self.msh, subdomain_data=self.wall.facet_tags)
        am, af = self.scheme.alpha_m, self.scheme.alpha_f
        u_f = (1 - af) * self.u + af * self.u_n
        F = ufl.inner(self.first_pk(u_f), ufl.grad(w)) * self.dx
        F -= self.rho * ufl.dot(self.gravity, w) * self.dx
        if self.traction_tags:
            F -= self._traction_work(w)
        if self.pressure_tags:
            F += self._pressure_work(w)
        self._F_static = F
        if self.scheme.kind != "quasi_static":
            a_m = (1 - am) * self._a_new(self.u) + am * self.a_n
            F = F + self.rho * ufl.dot(a_m, w) * self.dx
        self.F_form = fem.form(F)
        self.J_form = fem.form(ufl.derivative(F, self.u, du))
        self._energy_forms = None

    def _traction_work(self, w):
        """int t_f . w ds on the traction facets, t_f = (1 - alpha_f) t_{n+1} + alpha_f t_n."""
        af = self.scheme.alpha_f
        t_f = (1 - af) * self.traction + af * self.traction_old
        return ufl.dot(t_f, w) * self.ds(self.traction_tags)

    def _pressure_work(self, w):
        """int p_f N . w ds on the pressure facets (dead load on the reference normal N)."""
        af = self.scheme.alpha_f
        p_f = (1 - af) * self.pressure + af * self.pressure_old
        return p_f * ufl.dot(ufl.FacetNormal(self.msh), w) * self.ds(self.pressure_tags)

    def _linear_operators(self) -> None:
        """Linear model: K (generalised-alpha only) and M (dynamics only) assembled once, the
        body and boundary loads compiled once, for :meth:`_linear_residual`."""
        V = self.V
        w, du = ufl.TestFunction(V), ufl.TrialFunction(V)
        self._K = self._M = None
        if self.scheme.alpha_f:
            self._K = fpetsc.assemble_matrix(fem.form(ufl.inner(self.first_pk(du), ufl.grad(w)) * self.dx))
            self._K.assemble()
        if self.scheme.kind != "quasi_static":
            self._M = fpetsc.assemble_matrix(fem.form(self.rho * ufl.dot(du, w) * self.dx))
            self._M.assemble()
        self._fb_form = fem.form(-self.rho * ufl.dot(self.gravity, w) * self.dx)
        self._fb_vec = fpetsc.create_vector(V)
        self._fb_g = None
        bnd = None
        if self.traction_tags:
            bnd = -self._traction_work(w)
        if self.pressure_tags:
            term = self._pressure_work(w)
            bnd = term if bnd is None else bnd + term
        self._bnd_form = fem.form(bnd) if bnd is not None else None
        self._q = fem.Function(V)
        self._tmp = fpetsc.create_vector(V)

    def _linear_algebra(self) -> None:
        """Operator, vectors and the MUMPS LU solver, allocated once; the operator is assembled
        and factorised at the first solve (every solve for a nonlinear model, or after set_dt)."""
        V = self.V
        self.A = fpetsc.create_matrix(self.J_form)
        self.b = fpetsc.create_vector(V)
        self.dx_vec = fpetsc.create_vector(V)
        self.f_nodal = fpetsc.create_vector(V)        # nodal interface forces at t_{n+1}
        self.f_nodal_old = fpetsc.create_vector(V)
        for vec in (self.f_nodal, self.f_nodal_old):
            vec.set(0.0)
        self.ksp = PETSc.KSP().create(self.comm)
        self.ksp.setType("preonly")
        pc = self.ksp.getPC()
        pc.setType("lu")
        pc.setFactorSolverType("mumps")
        self.ksp.setOperators(self.A)
        self._operator_ok = False

    # ---------------------------------------------------------------------------------------
    def _a_new(self, u):
        """a_{n+1} from Eq. (22) solved for a_{n+1}."""
        b, dt = self.scheme.beta, self.dt
        return (u - self.u_n - dt * self.v_n) / (b * dt**2) - (1 - 2 * b) / (2 * b) * self.a_n

    def strain_energy_density(self, u):
        d = self.gdim
        I = ufl.Identity(d)
        if self.model == "linear":
            eps = ufl.sym(ufl.grad(u))
            return 0.5 * self.lmbda * ufl.tr(eps) ** 2 + self.mu * ufl.inner(eps, eps)
        F = I + ufl.grad(u)
        if self.model == "svk":
            E = 0.5 * (F.T * F - I)
            return 0.5 * self.lmbda * ufl.tr(E) ** 2 + self.mu * ufl.inner(E, E)
        J = ufl.det(F)
        I1 = ufl.tr(F.T * F) + (3 - d)       # plane strain: F_zz = 1
        return 0.5 * self.mu * (I1 - 3) - self.mu * ufl.ln(J) + 0.5 * self.lmbda * ufl.ln(J) ** 2

    def first_pk(self, u):
        """First Piola-Kirchhoff stress P(u) (Cauchy stress for ``linear``)."""
        d = self.gdim
        I = ufl.Identity(d)
        if self.model == "linear":
            eps = ufl.sym(ufl.grad(u))
            return self.lmbda * ufl.tr(eps) * I + 2 * self.mu * eps
        F = I + ufl.grad(u)
        if self.model == "svk":
            E = 0.5 * (F.T * F - I)
            return F * (self.lmbda * ufl.tr(E) * I + 2 * self.mu * E)
        J = ufl.det(F)
        Finv_T = ufl.inv(F).T
        return self.mu * (F - Finv_T) + self.lmbda * ufl.ln(J) * Finv_T

    def cauchy3(self, u):
        """Cauchy stress as a 3x3 UFL tensor (plane strain sigma_zz included in 2-D)."""
        d = self.gdim
        if self.model == "linear":
            s = self.first_pk(u)
            szz = self.lmbda * ufl.tr(ufl.sym(ufl.grad(u)))
            J = 1.0
        else:
            I = ufl.Identity(d)
            F = I + ufl.grad(u)
            J = ufl.det(F)
            s = self.first_pk(u) * F.T / J
            if self.model == "svk":
                E = 0.5 * (F.T * F - I)
                szz = self.lmbda * ufl.tr(E) / J
            else:
                szz = self.lmbda * ufl.ln(J) / J
        if d == 3:
            return s
        return ufl.as_matrix([[s[0, 0], s[0, 1], 0], [s[1, 0], s[1, 1], 0], [0, 0, szz]])

    # -- loads --------------------------------------------------------------------------------
    def set_dt(self, dt: float) -> None:
        if float(self.dt.value) != float(dt):
            self.dt.value = dt
            self._operator_ok = False

    def set_nodal_forces(self, block_dofs: np.ndarray, values: np.ndarray) -> None:
        """Nodal forces (conservative): ``values[k]`` (gdim) is added to the right-hand side at
        the owned block dof ``block_dofs[k]`` (the interface vertex); everything else zero."""
        bs = self.gdim
        with self.f_nodal.localForm() as loc:
            loc.set(0.0)
            arr = loc.array_w
            for c in range(bs):
                arr[block_dofs * bs + c] = values[:, c]

    # -- solve --------------------------------------------------------------------------------
    def _linear_residual(self) -> None:
        """Linear model, residual at the guess u = 0 (one matrix-vector product at most):
        F(0) = alpha_f K u_n + M q - f_body - f_boundary, with q = a_m(0) the (generalised-alpha)
        acceleration of Eq. (22) at d_{n+1} = 0; the solve then gives d_{n+1} = -J^{-1} F(0)."""
        b = self.b
        g = tuple(self.gravity.value)
        if g != self._fb_g:
            with self._fb_vec.localForm() as loc:
                loc.set(0.0)
            fpetsc.assemble_vector(self._fb_vec, self._fb_form)
            self._fb_vec.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
            self._fb_g = g
        sc = self.scheme
        if self._M is not None:
            dt, be, am = float(self.dt.value), sc.beta, sc.alpha_m
            c1 = (1 - 2 * be) / (2 * be)
            un, vn, an = self.u_n.x.array, self.v_n.x.array, self.a_n.x.array
            self._q.x.array[:] = (1 - am) * (-(un + dt * vn) / (be * dt * dt) - c1 * an) + am * an
            self._M.mult(self._q.x.petsc_vec, b)
        else:
            b.set(0.0)
        if sc.alpha_f:
            self._K.mult(self.u_n.x.petsc_vec, self._tmp)
            b.axpy(sc.alpha_f, self._tmp)
        b.axpy(1.0, self._fb_vec)
        if self._bnd_form is not None:
            with self._tmp.localForm() as loc:
                loc.set(0.0)
            fpetsc.assemble_vector(self._tmp, self._bnd_form)
            self._tmp.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
            b.axpy(1.0, self._tmp)

    def _assemble_residual(self) -> None:
        """Residual at the current iterate u. Dirichlet conditions are homogeneous and every
        iterate satisfies them, so no lifting is needed; constrained rows are set to zero."""
        b = self.b
        if self.fast_linear:
            self._linear_residual()
        else:
            with b.localForm() as loc:
                loc.set(0.0)
            fpetsc.assemble_vector(b, self.F_form)
            b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        af = self.scheme.alpha_f
        b.axpy(-(1.0 - af), self.f_nodal)
        if af:
            b.axpy(-af, self.f_nodal_old)
        fpetsc.set_bc(b, self.bcs, self.u.x.petsc_vec, -1.0)

    def _assemble_operator(self) -> None:
        self.A.zeroEntries()
        fpetsc.assemble_matrix(self.A, self.J_form, bcs=self.bcs)
        self.A.assemble()
        self._operator_ok = True

    def solve(self) -> int:
        """Solve for d_{n+1} with the current loads; returns the Newton iteration count.
        Linear: one back-substitution with the factors kept from the first solve.

        Nonlinear: full Newton from the warm start (the last iterate of the same window). If
        that fails, it is retried from d_n, then from d_n with a backtracking line search on |F|
        (damped Newton). In implicit coupling the last iterate may belong to the wild load of an
        early quasi-Newton iterate: on Turek-Hron FSI3 the warm-started SVK Newton stalled in
        window 3827. Full Newton stays the first try because a line search on |F| can stall
        where full Newton converges through large excursions (Turek-Hron CSM1 from rest)."""
        u = self.u
        if self.fast_linear:
            u.x.array[:] = 0.0
            return self._newton()
        if self.linear or not self.warm_start:
            u.x.array[:] = self.u_n.x.array
            if self.linear:
                return self._newton()
        failures = []
        starts = [(False, False), (True, False), (True, True)]   # (from d_n, line search)
        if np.array_equal(u.x.array, self.u_n.x.array):
            starts = starts[1:]
        for from_old, line_search in starts:
            if from_old:
                u.x.array[:] = self.u_n.x.array
            try:
                return self._newton(line_search)
            except RuntimeError as err:
                failures.append(f"{'from d_n' if from_old else 'warm start'}"
                                f"{', line search' if line_search else ''}: {err}")
        raise RuntimeError("Newton failed; " + "; ".join(failures))

    def _newton(self, line_search: bool = False) -> int:
        u = self.u
        its = 0
        r0 = None
        fresh = False          # True when self.b already holds F at the current u
        while True:
            if not fresh:
                self._assemble_residual()
            fresh = False
            rnorm = self.b.norm()
            if r0 is None:
                r0 = rnorm
            if not self.linear and its > 0 and (rnorm <= self.atol or rnorm <= self.rtol * r0):
                break
            if its >= self.max_it or not np.isfinite(rnorm):
                raise RuntimeError(f"Newton did not converge in {its} iterations (|F| = {rnorm:.3e}, |F0| = {r0:.3e})")
            if not self.linear or not self._operator_ok:
                self._assemble_operator()
            self.ksp.solve(self.b, self.dx_vec)
            self.dx_vec.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
            u.x.petsc_vec.axpy(-1.0, self.dx_vec)
            u.x.scatter_forward()
            its += 1
            if self.linear:
                break
            step = 1.0
            for _ in range(6 if line_search else 0):
                self._assemble_residual()
                trial = self.b.norm()
                if np.isfinite(trial) and (trial < rnorm or trial <= 10.0 * max(self.atol, self.rtol * r0)):
                    fresh = True
                    break
                step *= 0.5       # take back half of the remaining step: u = u_old - step dx
                u.x.petsc_vec.axpy(step, self.dx_vec)
                u.x.scatter_forward()
            if step * self.dx_vec.norm() <= self.stol * max(u.x.petsc_vec.norm(), 1e-300):
                break
        return its

    def accept(self) -> None:
        """Commit d_{n+1}: update a_{n+1}, v_{n+1} by Eqs. (22)-(23), shift the loads."""
        s = self.scheme
        if s.kind != "quasi_static":
            dt, b, g = float(self.dt.value), s.beta, s.gamma
            u, un, vn, an = self.u.x.array, self.u_n.x.array, self.v_n.x.array, self.a_n.x.array
            a_new = (u - un - dt * vn) / (b * dt * dt) - (1 - 2 * b) / (2 * b) * an
            vn += dt * ((1 - g) * an + g * a_new)
            an[:] = a_new
        self.u_n.x.array[:] = self.u.x.array
        self.traction_old.x.array[:] = self.traction.x.array
        self.pressure_old.value = self.pressure.value
        self.f_nodal.copy(self.f_nodal_old)

    def step(self) -> int:
        its = self.solve()
        self.accept()
        return its

    # -- state --------------------------------------------------------------------------------
    def get_state(self) -> dict:
        """Copies of everything a window depends on (u, v, a and the previous loads)."""
        return {"u_n": self.u_n.x.array.copy(), "v_n": self.v_n.x.array.copy(),
                "a_n": self.a_n.x.array.copy(), "t_old": self.traction_old.x.array.copy(),
                "p_old": float(self.pressure_old.value), "f_old": self.f_nodal_old.array.copy()}

    def set_state(self, st: dict) -> None:
        self.u_n.x.array[:] = st["u_n"]
        self.v_n.x.array[:] = st["v_n"]
        self.a_n.x.array[:] = st["a_n"]
        self.traction_old.x.array[:] = st["t_old"]
        self.pressure_old.value = st["p_old"]
        self.f_nodal_old.array[:] = st["f_old"]
        self.f_nodal_old.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        self.u.x.array[:] = st["u_n"]

    def initial_acceleration(self) -> None:
        """Consistent a_0 = M^{-1} (f_ext(0) - f_int(u_0)) (seed 001, Eq. 24 at t = 0)."""
        V = self.V
        w, du = ufl.TestFunction(V), ufl.TrialFunction(V)
        m = fem.form(self.rho * ufl.dot(du, w) * self.dx)
        L = fem.form(-ufl.replace(self._F_static, {self.u: self.u_n}))
        M = fpetsc.assemble_matrix(m, bcs=self.bcs)
        M.assemble()
        rhs = fpetsc.assemble_vector(L)
        fpetsc.apply_lifting(rhs, [m], [self.bcs])
        rhs.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        rhs.axpy(1.0, self.f_nodal)
        fpetsc.set_bc(rhs, self.bcs)
        ksp = PETSc.KSP().create(self.comm)
        ksp.setOperators(M)
        ksp.setType("preonly")
        ksp.getPC().setType("lu")
        ksp.getPC().setFactorSolverType("mumps")
        ksp.solve(rhs, self.a_n.x.petsc_vec)
        self.a_n.x.scatter_forward()
        ksp.destroy(); M.destroy(); rhs.destroy()

    # -- diagnostics --------------------------------------------------------------------------
    def energies(self) -> dict:
        """Kinetic, strain and gravity work of the accepted state (u_n, v_n)."""
        if self._energy_forms is None:
            self._energy_forms = {
                "kinetic": fem.form(0.5 * self.rho * ufl.dot(self.v_n, self.v_n) * self.dx),
                "strain": fem.form(self.strain_energy_density(self.u_n) * self.dx),
                "gravity_work": fem.form(self.rho * ufl.dot(self.gravity, self.u_n) * self.dx)}
        return {k: self.comm.allreduce(fem.assemble_scalar(f), op=MPI.SUM)
                for k, f in self._energy_forms.items()}

    def eval_point(self, func: fem.Function, point) -> np.ndarray:
        """Value of ``func`` at ``point`` (all ranks get it)."""
        p = np.zeros((1, 3))
        p[0, : len(point)] = point
        if not hasattr(self, "_bb"):
            self._bb = geometry.bb_tree(self.msh, self.msh.topology.dim)
        cell = containing_cells(self.msh, p, self._bb)
        val = None
        if cell[0] >= 0:
            val = func.eval(p, cell).reshape(-1)
        vals = [v for v in self.comm.allgather(val) if v is not None]
        if not vals:
            raise ValueError(f"point {point} is outside the mesh")
        return vals[0]
