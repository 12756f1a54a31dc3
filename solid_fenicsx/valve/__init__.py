"""Monolithic Lagrange-multiplier fictitious-domain valve path (seed 000; docs/valve.md).

fluid.py: Navier-Stokes on a fixed background mesh (seed 000 Eqs. 1, 6, 9); leaflet.py: leaflets
on their own reference mesh (Eqs. 2-4, 7); coupling.py: control points and coupling blocks
(Eqs. 5, 8, Fig. 2); blocks.py: the assembly both fields share (compiled forms, Dirichlet dofs,
CSR Jacobian and residual of one block); monolithic.py: one Newton system per step on all
unknowns.
"""

from mpi4py import MPI  # noqa: F401 - MPI ahead of the dolfinx / petsc4py bindings
