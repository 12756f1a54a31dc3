"""One Newton system per time step on fluid, leaflet and multiplier unknowns together.

Seed 000, section 2: "the fluid unknowns, structural unknowns and Lagrange multipliers are solved
simultaneously" (the integrated method); a weakly coupled, staggered strategy "fails for stability
reasons" for leaflets with very low bending resistance (see docs/valve.md). With the fluid
residual R_f (Eq. 6 without the multiplier term), the leaflet residual R_s (Eq. 7 without it),
the coupling matrices C_f, C_s of ``coupling.py`` and v_s = (d - d^n)/dt (Eq. 4), the discrete
system of Eqs. (6)-(8) is

    R_f(v_f, p_f) + C_f^T lambda                        = 0     (6)
    R_s(d, p_s)   - C_s^T lambda                        = 0     (7)
    C_f v_f - C_s (d - d^n) / dt                        = 0     (8)

and Newton's Jacobian is the block matrix

    [ K_f    0          C_f^T ]
    [ 0      K_s       -C_s^T ]
    [ C_f   -C_s/dt     0     ]

C_f is built at the start of the step from the control-point positions then (the seed's choice,
which keeps Newton's convergence rate); C_s is constant. If the fluid carries constraint rows
``fluid.B`` (exact u.n = 0 on flat symmetry/contact planes, ``FluidNS(normal_zero=...)``), they
are appended below C_f with zero leaflet columns, B u_f = 0, and their multipliers (the normal
traction that holds the plane) are appended to lambda. Dirichlet dofs have zero increments, so
their columns of C_f, C_s (and rows of the transposes) are dropped.

Linear solver: ``mumps`` (LU, the default) or ``bcgs_ilu`` (BiCGStab with ILU(k) as in the seed;
the zero multiplier block needs a nonzero diagonal shift, so it is fragile and meant for
experiments). Reuse: the compiled forms and the PETSc matrices of the fluid and leaflet
Jacobians are created once (their sparsity never changes, the fluid mesh does not move); per step
only C_f is rebuilt; per Newton iteration the block matrix is stacked from the three blocks
(scipy CSR) and handed to PETSc as one AIJ matrix.

Newton convergence: as in seed 000 section 5, the norm of the change of the state variables
relative to the norm of the last solution, here per field (fluid velocity, leaflet
displacement), below ``rtol`` (1e-5, the seed's value), or an absolute residual below ``atol``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from petsc4py import PETSc

SOLVERS = ("mumps", "bcgs_ilu")


@dataclass
class StepInfo:
    t: float
    newton_iterations: int
    residual: float
    seconds: float
    seconds_linear: float
    converged: bool
    substeps: int = 1


@dataclass
class NewtonOptions:
    rtol: float = 1e-5
    predictor: bool = False
    atol: float = 1e-9
    max_it: int = 15
    solver: str = "mumps"
    ilu_levels: int = 2

    def __post_init__(self):
        if self.solver not in SOLVERS:
            raise ValueError(f"solver {self.solver!r}: expected one of {SOLVERS}")


class MonolithicValve:
    """The coupled fluid / leaflet / multiplier problem (seed 000, Eqs. 6-8)."""

    def __init__(self, fluid, leaflets, coupling, dt: float, options: NewtonOptions | None = None):
        self.fluid = fluid
        self.leaflets = leaflets
        self.coupling = coupling
        self.dt = dt
        self.opts = options or NewtonOptions()
        self.nf = fluid.ndofs
        self.ns = leaflets.ndofs
        B = getattr(fluid, "B", None)
        self.nb = 0 if B is None else B.shape[0]
        self.ncpl = coupling.nrows
        self.nl = self.ncpl + self.nb
        self.lam = np.zeros(self.nl)
        self._Df = sp.diags(fluid.free_mask)
        self._Ds = sp.diags(leaflets.free_mask * leaflets.disp_mask)
        self.C_s = (coupling.C_s @ self._Ds).tocsr()
        self._B = None
        if self.nb:
            self._B = (B @ self._Df).tocsr()
            self.C_s = sp.vstack([self.C_s, sp.csr_matrix((self.nb, self.ns))]).tocsr()
        self.C_f = None
        self.ksp = PETSc.KSP().create(PETSc.COMM_SELF)
        pc = self.ksp.getPC()
        if self.opts.solver == "mumps":
            self.ksp.setType("preonly")
            pc.setType("lu")
            pc.setFactorSolverType("mumps")
        else:
            self.ksp.setType("bcgs")
            pc.setType("ilu")
            pc.setFactorLevels(self.opts.ilu_levels)
            pc.setFactorShift(PETSc.Mat.FactorShiftType.NONZERO, 1e-10)
            self.ksp.setTolerances(rtol=1e-10, max_it=2000)

    @property
    def ndofs(self) -> int:
        return self.nf + self.ns + self.nl

    # -- one step ---------------------------------------------------------------------------
    def start_step(self, t_new: float):
        """Fix the control-point positions and the fluid block for the step to t_new."""
        self.fluid.advance()
        self.leaflets.advance()
        if self.opts.predictor:  # constant-velocity guess d = d^n + dt v^n
            self.leaflets.z.x.array[:] += self.dt * self.leaflets.v_n.x.array
        C_f = self.coupling.update(self.leaflets.z_n.x.array)
        self.C_f = (C_f @ self._Df).tocsr()
        if self.nb:
            self.C_f = sp.vstack([self.C_f, self._B]).tocsr()
        self.fluid.set_time(t_new)

    def residual_and_jacobian(self):
        dt = self.dt
        Kf, rf = self.fluid.assemble()
        Ks, rs = self.leaflets.assemble()
        uf = self.fluid.w.x.array
        z = self.leaflets.z.x.array
        zn = self.leaflets.z_n.x.array
        Cf, Cs = self.C_f, self.C_s
        R = np.concatenate([rf + Cf.T @ self.lam, rs - Cs.T @ self.lam,
                            Cf @ uf - Cs @ (z - zn) / dt])
        J = sp.bmat([[Kf, None, Cf.T], [None, Ks, -Cs.T], [Cf, -Cs / dt, None]], format="csr")
        return R, J

    def _solve(self, J: sp.csr_matrix, R: np.ndarray) -> np.ndarray:
        if self.opts.solver != "mumps":  # ILU needs every diagonal entry stored (zero or not)
            J = (J + sp.diags(np.full(J.shape[0], 1e-300))).tocsr()
        J.sort_indices()
        A = PETSc.Mat().createAIJ(size=J.shape, csr=(J.indptr.astype(PETSc.IntType),
                                                     J.indices.astype(PETSc.IntType), J.data),
                                  comm=PETSc.COMM_SELF)
        A.assemble()
        self.ksp.setOperators(A)
        if self.opts.solver == "mumps":
            self.ksp.getPC().setFactorSetUpSolverType()
            F = self.ksp.getPC().getFactorMatrix()
            F.setMumpsIcntl(14, 80)
        b = A.createVecLeft()
        b.array[:] = -R
        x = A.createVecRight()
        self.ksp.solve(b, x)
        if self.ksp.getConvergedReason() < 0:
            raise RuntimeError(f"linear solve failed: reason {self.ksp.getConvergedReason()}")
        dx = x.array.copy()
        A.destroy()
        return dx

    def step(self, t_new: float) -> StepInfo:
        t0 = time.perf_counter()
        self.start_step(t_new)
        nf, ns = self.nf, self.ns
        t_lin = 0.0
        converged = False
        res = np.inf
        log = []  # (|R|, |du|/|u|, |dd|/|d|) per iteration, reported if Newton fails
        for it in range(1, self.opts.max_it + 1):
            R, J = self.residual_and_jacobian()
            res = float(np.linalg.norm(R))
            if res < self.opts.atol:
                converged = True
                it -= 1
                break
            tl = time.perf_counter()
            dx = self._solve(J, R)
            t_lin += time.perf_counter() - tl
            self.fluid.w.x.array[:] += dx[:nf]
            self.leaflets.z.x.array[:] += dx[nf:nf + ns]
            self.lam += dx[nf + ns:]
            du = np.linalg.norm(dx[:nf]) / max(np.linalg.norm(self.fluid.w.x.array), 1e-30)
            dd = np.linalg.norm(dx[nf:nf + ns]) / max(np.linalg.norm(self.leaflets.z.x.array), 1e-30)
            if np.linalg.norm(dx[nf:nf + ns]) < 1e-14:
                dd = 0.0
            log.append((res, du, dd))
            if max(du, dd) < self.opts.rtol:
                converged = True
                break
        self.fluid.w.x.scatter_forward()
        self.leaflets.z.x.scatter_forward()
        info = StepInfo(t_new, it, res, time.perf_counter() - t0, t_lin, converged)
        if not converged:
            tail = "; ".join(f"{a:.2e}/{b:.1e}/{c:.1e}" for a, b, c in log[-6:])
            raise RuntimeError(f"Newton did not converge at t={t_new:.4g} (|R|={res:.3e}; "
                               f"last |R|/du/dd: {tail})")
        self.leaflets.accept(self.dt)
        return info

    def set_dt(self, dt: float):
        """Change the step (the compiled forms read dt from Constants; nothing is rebuilt)."""
        self.dt = dt
        self.fluid.dt.value = dt
        self.leaflets.dt.value = dt

    # the arrays of a snapshot, in order: fluid iterate and previous step, leaflet iterate,
    # previous step and velocity, multipliers (what --save-state / --resume write and read)
    STATE = ("w", "w_n", "z", "z_n", "v_n", "lam")

    def snapshot(self) -> list[np.ndarray]:
        """Copies of the whole state (``STATE``): enough to redo a step or to resume a run."""
        f, l = self.fluid, self.leaflets
        return [a.x.array.copy() for a in (f.w, f.w_n, l.z, l.z_n, l.v_n)] + [self.lam.copy()]

    def restore(self, snap):
        """Put back a :meth:`snapshot`."""
        f, l = self.fluid, self.leaflets
        for a, v in zip((f.w, f.w_n, l.z, l.z_n, l.v_n), snap[:5]):
            a.x.array[:] = v
        self.lam[:] = snap[5]

    def step_adaptive(self, t_new: float, t_old: float, max_halvings: int = 3) -> StepInfo:
        """One step t_old -> t_new; if Newton fails, the interval is redone from its start in
        2, 4, ... substeps (returns the summed info of the successful attempt)."""
        dt0 = t_new - t_old
        snap = self.snapshot()
        for h in range(max_halvings + 1):
            n = 2**h
            self.set_dt(dt0 / n)
            try:
                infos = [self.step(t_old + (k + 1) * dt0 / n) for k in range(n)]
                self.set_dt(dt0)
                return StepInfo(t_new, sum(i.newton_iterations for i in infos), infos[-1].residual,
                                sum(i.seconds for i in infos), sum(i.seconds_linear for i in infos),
                                True, n)
            except RuntimeError:
                self.restore(snap)
                if h == max_halvings:
                    self.set_dt(dt0)
                    raise
        raise AssertionError("unreachable")

    # -- diagnostics ------------------------------------------------------------------------
    def constraint_violation(self) -> float:
        """max_k |v_f(x_k) - v_s(X_k)| at the control points (weights divided out)."""
        uf = self.fluid.w.x.array
        z, zn = self.leaflets.z.x.array, self.leaflets.z_n.x.array
        g = (self.C_f @ uf - self.C_s @ (z - zn) / self.dt)[:self.ncpl]
        g = g / np.repeat(self.coupling.w, self.coupling.gdim)
        return float(np.max(np.abs(g))) if len(g) else 0.0

    def normal_constraint_violation(self) -> float:
        """max |u.n| at the velocity nodes of the ``normal_zero`` planes (0 if there are none)."""
        if not self.nb:
            return 0.0
        return float(np.max(np.abs(self._B @ self.fluid.w.x.array)))
