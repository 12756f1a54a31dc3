"""The backflow term of ``FluidNS`` (-beta rho/2 min(u.n, 0) u.w on the chosen boundaries), which
the 3-D valve relies on at its outlet once the flow reverses. Checked against closed-form
values, no solve: the difference of the residuals with and without the term, applied to the
state itself, is the term's energy contribution -rho/2 int min(u.n, 0) |u|^2 ds."""

import numpy as np
import pytest

pytest.importorskip("dolfinx_solver")
from mpi4py import MPI  # noqa: E402

pytestmark = pytest.mark.dolfinx

from dolfinx import mesh as dmesh  # noqa: E402

from solid_fenicsx.meshes import tag_facets  # noqa: E402
from solid_fenicsx.valve.fluid import FluidNS  # noqa: E402

INLET, OUTLET, WALL = 1, 2, 3
RHO = 3.0


def square():
    m = dmesh.create_unit_square(MPI.COMM_SELF, 4, 4)   # a vertex row at y = 0.5
    e = 1e-9
    return m, tag_facets(m, {INLET: lambda x: x[0] < e, OUTLET: lambda x: x[0] > 1 - e,
                             WALL: lambda x: (x[1] < e) | (x[1] > 1 - e)})


def energy_of_term(profile):
    """sum_j r_j w_j of (residual with the term) - (residual without it): the term with w = u."""
    m, ft = square()
    out = []
    for beta in (1.0, 0.0):
        f = FluidNS(m, ft, rho=RHO, mu=0.1, dt=0.1, inlet=None, walls=[], outlet=OUTLET,
                    backflow=beta, backflow_tags=[OUTLET])
        f.w.sub(0).interpolate(profile)
        f.w_n.x.array[:] = f.w.x.array
        f.bc_dofs = np.zeros(0, dtype=np.int32)   # keep every row (no Dirichlet here anyway)
        _, r = f.assemble()
        out.append((r, f.w.x.array.copy()))
    (r1, w), (r0, _) = out
    return float((r1 - r0) @ w), np.abs(r1 - r0).max()


def test_backflow_term_vanishes_for_outflow():
    e, rmax = energy_of_term(lambda x: np.vstack([1.0 + x[1], 0.0 * x[1]]))
    assert e == 0.0 and rmax == 0.0


def test_backflow_term_energy_for_partial_inflow():
    # u = (y - 1/2, 0): inflow through x = 1 for y < 1/2. The term's energy is
    # -rho/2 int_0^{1/2} (y - 1/2)^3 dy = rho / 128 >= 0: it removes the kinetic energy
    # that the inflow brings in through the convective term's boundary part.
    e, _ = energy_of_term(lambda x: np.vstack([x[1] - 0.5, 0.0 * x[1]]))
    assert abs(e - RHO / 128) < 1e-12
