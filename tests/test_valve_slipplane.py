"""Exact u.n = 0 on an inclined flat plane (``FluidNS(normal_zero=...)``), the condition of the
3-D valve's contact plane (seed 000, section 3: out-of-plane motion of the fluid suppressed there).

The earlier penalty version (gamma eta / h (u.n)(w.n)) let the pressure push fluid through the
plane, u.n ~ p h / (gamma eta): in the 3-D valve about as much flow left through the contact
plane as entered at the inlet (docs/valve.md). These tests pin the exact version:

- 2-D, a channel rotated by 30 degrees, slip plane on one side and no-slip wall on the other,
  pressure-driven Stokes: the solution is the half-Poiseuille profile
  u = G / (2 mu) (1 - s^2) (s the distance from the slip plane, G = dp / L), whose flux per unit
  depth is G / (3 mu); P2 velocity holds it exactly, so the discrete flux matches to round-off and
  the normal flux through the plane vanishes;
- 3-D, one monolithic step of a plate in a duct with one side of the duct a slip plane: the
  normal flux through it is zero to round-off while the tangential velocity on it is not.
"""

import numpy as np
import pytest

pytest.importorskip("dolfinx_solver")
from mpi4py import MPI  # noqa: E402

pytestmark = pytest.mark.dolfinx

import scipy.sparse as sp  # noqa: E402
import scipy.sparse.linalg as spla  # noqa: E402
from dolfinx import mesh as dmesh  # noqa: E402

from solid_fenicsx.meshes import tag_facets  # noqa: E402
from solid_fenicsx.valve.fluid import FluidNS  # noqa: E402

INLET, OUTLET, WALL, SLIP = 1, 2, 3, 4
ALPHA = np.pi / 6
L, H, MU, DP = 3.0, 1.0, 0.1, 2.0


def rotated_channel():
    m = dmesh.create_rectangle(MPI.COMM_SELF, [[0, 0], [L, H]], [12, 4],
                               dmesh.CellType.triangle)
    c, s = np.cos(ALPHA), np.sin(ALPHA)
    x = m.geometry.x
    x0, y0 = x[:, 0].copy(), x[:, 1].copy()
    x[:, 0], x[:, 1] = c * x0 - s * y0, s * x0 + c * y0

    def local(p):  # back to channel coordinates
        return c * p[0] + s * p[1], -s * p[0] + c * p[1]

    e = 1e-9
    return m, tag_facets(m, {INLET: lambda p: np.abs(local(p)[0]) < e,
                             OUTLET: lambda p: np.abs(local(p)[0] - L) < e,
                             SLIP: lambda p: np.abs(local(p)[1]) < e,
                             WALL: lambda p: np.abs(local(p)[1] - H) < e})


def test_half_poiseuille_with_exact_slip_plane():
    m, ft = rotated_channel()
    normal = (np.sin(ALPHA), -np.cos(ALPHA))       # outward normal of the slip side
    fluid = FluidNS(m, ft, rho=0.0, mu=MU, dt=1.0, inlet=None, walls=[WALL], outlet=OUTLET,
                    inlet_traction=INLET, normal_zero=[(SLIP, normal)], backflow=0.0)
    fluid.p_in.value = DP
    fluid.set_time(1.0)
    K, r = fluid.assemble()                        # Stokes: linear, one solve from zero
    B = fluid.B @ sp.diags(fluid.free_mask)
    assert B.shape[0] > 0
    A = sp.bmat([[K, B.T], [B, None]], format="csc")
    x = spla.spsolve(A, -np.concatenate([r, np.zeros(B.shape[0])]))
    fluid.w.x.array[:] = x[:fluid.ndofs]
    q_exact = DP / L / (3 * MU) * H**3              # G / (3 mu) H^3 (per unit depth)
    assert abs(fluid.flux(OUTLET) - q_exact) < 1e-10 * q_exact
    assert abs(fluid.flux(INLET) + q_exact) < 1e-10 * q_exact
    assert abs(fluid.flux(SLIP)) < 1e-12 * q_exact
    assert np.max(np.abs(fluid.B @ fluid.w.x.array)) < 1e-12
    # the penalty alternative leaks through the plane (the bug this replaces)
    pen = FluidNS(m, ft, rho=0.0, mu=MU, dt=1.0, inlet=None, walls=[WALL], outlet=OUTLET,
                  inlet_traction=INLET, slip=[(SLIP, 10.0)], backflow=0.0)
    pen.p_in.value = DP
    pen.set_time(1.0)
    K, r = pen.assemble()
    pen.w.x.array[:] = spla.spsolve(K.tocsc(), -r)
    assert abs(pen.flux(SLIP)) > 1e-3 * q_exact


@pytest.mark.slow
def test_slip_plane_in_monolithic_step():
    from tests.test_valve_3d import (CLAMP, INLET as IN3, OUTLET as OUT3, WALL as WALL3, duct,
                                     face_quads, inflow, plate)
    from solid_fenicsx.valve.coupling import (ComponentDofs, Coupling, PointLocator,
                                              control_points_on_quads)
    from solid_fenicsx.valve.leaflet import Leaflets
    from solid_fenicsx.valve.monolithic import MonolithicValve, NewtonOptions

    fm, fft = duct()
    # re-tag the y = 0 side of the duct as a slip plane (normal -y), the rest stays a wall
    fdim = 2
    side = dmesh.locate_entities_boundary(fm, fdim, lambda x: x[1] < 1e-9)
    vals = fft.values.copy()
    vals[np.isin(fft.indices, side)] = SLIP
    ft = dmesh.meshtags(fm, fdim, fft.indices, vals)
    fluid = FluidNS(fm, ft, rho=1.0, mu=0.05, dt=0.05, inlet=(IN3, inflow), walls=[WALL3],
                    outlet=OUT3, pair="crouzeix_raviart", normal_zero=[(SLIP, (0.0, -1.0, 0.0))])
    sm, sft = plate()
    leaf = Leaflets(sm, sft, clamped=CLAMP, dt=0.05, model="incompressible", G=200.0, rho=1.0)
    X, w = control_points_on_quads(face_quads(sm, sft), per_side=2)
    cpl = Coupling(PointLocator(fm), ComponentDofs.mixed_velocity(fluid.W, 3),
                   PointLocator(sm), leaf.dofs, X, w)
    mono = MonolithicValve(fluid, leaf, cpl, 0.05, NewtonOptions())
    assert mono.nb == fluid.B.shape[0] > 0 and mono.ndofs == fluid.ndofs + leaf.ndofs + cpl.nrows + mono.nb
    info = mono.step(0.05)
    assert info.converged
    assert mono.constraint_violation() < 1e-9
    assert mono.normal_constraint_violation() < 1e-12
    q_in = -fluid.flux(IN3)
    assert abs(fluid.flux(SLIP)) < 1e-12 * q_in
    # slip, not no-slip: the fluid moves along the plane (mean u_x over it well above zero)
    import ufl
    from dolfinx import fem
    u, _ = ufl.split(fluid.w)
    ds = ufl.Measure("ds", domain=fm, subdomain_data=ft)
    ux_mean = fem.assemble_scalar(fem.form(u[0] * ds(SLIP))) / 3.0
    assert ux_mean > 0.05
