"""The valve path's 3-D code (tetrahedral P2+bubble / P1disc fluid, hexahedral Q2 / DPC1
incompressible leaflet, control points on quadrilateral faces): a rigid-motion check of the
coupling operator and two coupled steps of a flat leaflet in a duct. A smoke test of the 3-D
machinery; the reduced trileaflet case is cases/valve_3d, run by its bench (docs/valve.md)."""

import numpy as np
import pytest

pytest.importorskip("dolfinx_solver")
from mpi4py import MPI  # noqa: E402

pytestmark = pytest.mark.dolfinx

from dolfinx import fem, mesh as dmesh  # noqa: E402

from solid_fenicsx.valve.coupling import (ComponentDofs, Coupling, PointLocator,  # noqa: E402
                                          control_points_on_quads)
from solid_fenicsx.valve.fluid import FluidNS  # noqa: E402
from solid_fenicsx.valve.leaflet import Leaflets  # noqa: E402
from solid_fenicsx.valve.monolithic import MonolithicValve, NewtonOptions  # noqa: E402

INLET, OUTLET, WALL = 1, 2, 3
CLAMP, IFACE = 1, 2
X0, T = 1.0, 0.05          # upstream face and thickness of the plate


def duct():
    m = dmesh.create_box(MPI.COMM_SELF, [[0, 0, 0], [3, 1, 1]], [6, 2, 2],
                         dmesh.CellType.tetrahedron)
    fdim = 2
    m.topology.create_connectivity(fdim, 3)
    e = 1e-9
    groups = [(INLET, lambda x: x[0] < e), (OUTLET, lambda x: x[0] > 3 - e),
              (WALL, lambda x: (x[1] < e) | (x[1] > 1 - e) | (x[2] < e) | (x[2] > 1 - e))]
    ents, vals = [], []
    for tag, f in groups:
        f_ = dmesh.locate_entities_boundary(m, fdim, f)
        ents.append(f_)
        vals.append(np.full(len(f_), tag))
    ents, vals = np.concatenate(ents), np.concatenate(vals)
    ents, idx = np.unique(ents, return_index=True)
    return m, dmesh.meshtags(m, fdim, ents.astype(np.int32), vals[idx].astype(np.int32))


def plate():
    m = dmesh.create_box(MPI.COMM_SELF, [[X0, 0, 0.25], [X0 + T, 0.5, 0.75]], [1, 3, 3],
                         dmesh.CellType.hexahedron)
    m.topology.create_connectivity(2, 3)
    e = 1e-9
    cl = dmesh.locate_entities_boundary(m, 2, lambda x: x[1] < e)
    fa = dmesh.locate_entities_boundary(m, 2, lambda x: np.abs(x[0] - X0) < e)
    ents = np.concatenate([cl, fa])
    vals = np.concatenate([np.full(len(cl), CLAMP), np.full(len(fa), IFACE)])
    o = np.argsort(ents)
    return m, dmesh.meshtags(m, 2, ents[o].astype(np.int32), vals[o].astype(np.int32))


def face_quads(m, ft):
    g = dmesh.entities_to_geometry(m, 2, ft.find(IFACE))
    return m.geometry.x[g][:, [0, 1, 3, 2], :]   # tensor-product -> cyclic vertex order


def inflow(x, t):
    u = 16.0 * x[1] * (1 - x[1]) * x[2] * (1 - x[2])
    return np.vstack([u, 0 * u, 0 * u])


@pytest.fixture(scope="module")
def system():
    fm, fft = duct()
    fluid = FluidNS(fm, fft, rho=1.0, mu=0.05, dt=0.05, inlet=(INLET, inflow), walls=[WALL],
                    outlet=OUTLET, pair="crouzeix_raviart")
    sm, sft = plate()
    leaf = Leaflets(sm, sft, clamped=CLAMP, dt=0.05, model="incompressible", G=200.0, rho=1.0)
    X, w = control_points_on_quads(face_quads(sm, sft), per_side=2)
    cpl = Coupling(PointLocator(fm), ComponentDofs.mixed_velocity(fluid.W, 3),
                   PointLocator(sm), leaf.dofs, X, w)
    return fluid, leaf, cpl


def test_quad_control_points(system):
    _, _, cpl = system
    assert cpl.N == 9 * 4
    assert np.isclose(cpl.w.sum(), 0.5 * 0.5, rtol=0, atol=1e-14)
    assert np.allclose(cpl.X[:, 0], X0)


def test_rigid_motion_3d(system):
    fluid, leaf, cpl = system
    a, om, c = np.array([0.3, -0.2, 0.5]), np.array([0.4, -1.1, 0.7]), np.array([1.0, 0.5, 0.5])

    def rig(x):
        r = x.T - c
        return (a + np.cross(om, r)).T

    uf = fem.Function(fluid.W)
    uf.sub(0).interpolate(rig)
    leaf.z.sub(0).interpolate(lambda x: 0.01 * rig(x))
    Cf = cpl.update(np.zeros(leaf.ndofs))
    got = (Cf @ uf.x.array).reshape(-1, 3) / cpl.w[:, None]
    assert np.max(np.abs(got - rig(cpl.X.T).T)) < 1e-12
    g = Cf @ uf.x.array - cpl.C_s @ leaf.z.x.array / 0.01
    assert np.max(np.abs(g)) < 1e-11
    leaf.z.x.array[:] = 0.0


@pytest.mark.slow
def test_two_coupled_steps_3d(system):
    fluid, leaf, cpl = system
    mono = MonolithicValve(fluid, leaf, cpl, 0.05, NewtonOptions())
    for n in (1, 2):
        info = mono.step(0.05 * n)
        assert info.converged and info.newton_iterations <= 10
    assert mono.constraint_violation() < 1e-9
    tip = cpl.positions(leaf.z.x.array) - cpl.X
    assert tip[:, 0].max() > 1e-3          # the plate is pushed downstream
    # Eq. (2) det F = 1, held cell by cell by the DPC1 pressure (q = 1 in each cell)
    import ufl
    d = ufl.split(leaf.z)[0]
    J = ufl.det(ufl.Identity(3) + ufl.grad(d))
    q = ufl.TestFunction(fem.functionspace(leaf.mesh, ("DG", 0)))
    dv = fem.assemble_vector(fem.form((J - 1.0) * q * ufl.dx)).array
    vol = fem.assemble_vector(fem.form(q * ufl.dx)).array
    assert np.max(np.abs(dv / vol)) < 1e-9
