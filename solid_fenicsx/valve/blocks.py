"""One diagonal block of the monolithic valve system: the fluid (fluid.py) or the leaflets
(leaflet.py), each on its own space and without the multiplier terms (seed 000, Eqs. 6-7).

A block compiles its residual form R(z) and the Jacobian dR/dz once, keeps its Dirichlet
conditions and allocates its PETSc matrix and vector once (the sparsity never changes: the fluid
mesh does not move, the leaflets are written on their reference mesh). Per Newton iteration
:meth:`Block.assemble` returns the Jacobian as scipy CSR (Dirichlet rows identity, columns
zeroed) and the residual (zero on Dirichlet dofs); monolithic.py stacks them with the coupling
blocks of coupling.py.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import ufl
from petsc4py import PETSc
from dolfinx import fem
from dolfinx.fem import petsc as fpetsc


def petsc_to_csr(A: PETSc.Mat) -> sp.csr_matrix:
    ai, aj, av = A.getValuesCSR()
    return sp.csr_matrix((av.copy(), aj.copy(), ai.copy()), shape=A.getSize())


class Block:
    """Base of :class:`~solid_fenicsx.valve.fluid.FluidNS` and
    :class:`~solid_fenicsx.valve.leaflet.Leaflets`. A subclass sets ``W`` (its space) and
    ``bcs``, and calls :meth:`_compile` and then :meth:`_allocate` from its constructor."""

    W: fem.FunctionSpace
    bcs: list

    def _compile(self, residual, unknown: fem.Function) -> None:
        """The residual form and its Jacobian, compiled once."""
        self.F_form = fem.form(residual)
        self.J_form = fem.form(ufl.derivative(residual, unknown))

    def _allocate(self) -> None:
        """Dirichlet dofs, the mask of the free dofs, and the PETSc matrix and vector."""
        self.ndofs = self.W.dofmap.index_map.size_local * self.W.dofmap.index_map_bs
        self.bc_dofs = np.unique(np.concatenate([bc.dof_indices()[0] for bc in self.bcs]
                                                + [np.zeros(0, np.int32)]))
        self.free_mask = np.ones(self.ndofs)
        self.free_mask[self.bc_dofs] = 0.0
        self.K = fpetsc.create_matrix(self.J_form)
        self.r = fpetsc.create_vector(self.W)

    def assemble(self) -> tuple[sp.csr_matrix, np.ndarray]:
        """Jacobian (CSR, Dirichlet rows identity, columns zeroed) and residual (zero on the
        Dirichlet dofs ``bc_dofs``) at the current iterate, into the preallocated K and r."""
        K, r = self.K, self.r
        K.zeroEntries()
        fpetsc.assemble_matrix(K, self.J_form, bcs=self.bcs)
        K.assemble()
        with r.localForm() as rl:
            rl.set(0.0)
        fpetsc.assemble_vector(r, self.F_form)
        r.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        res = r.array.copy()
        res[self.bc_dofs] = 0.0
        return petsc_to_csr(K), res
