"""Leaflet contact with a plane (solid_fenicsx/valve/leaflet.py ``contact``): the penalty
traction kappa <g>_+ n on the leaflet surface, checked on a rigidly translated box, where its
resultant has a closed form; and the fluid point locator's tolerance for points just outside."""

import numpy as np
import pytest

pytest.importorskip("dolfinx_solver")
from mpi4py import MPI  # noqa: E402

pytestmark = pytest.mark.dolfinx

from dolfinx import mesh as dmesh  # noqa: E402

from solid_fenicsx.valve.coupling import PointLocator  # noqa: E402
from solid_fenicsx.valve.leaflet import Leaflets  # noqa: E402

X0, T, W = 1.0, 0.05, 0.5        # box [X0, X0 + T] x [0, W] x [0, W]
KAPPA = 1e6


def _box():
    m = dmesh.create_box(MPI.COMM_SELF, [[X0, 0, 0], [X0 + T, W, W]], [1, 3, 3],
                         dmesh.CellType.hexahedron)
    m.topology.create_connectivity(2, 3)
    return m, dmesh.meshtags(m, 2, np.zeros(0, np.int32), np.zeros(0, np.int32))


@pytest.mark.parametrize("model", ["neohookean", "incompressible"])
def test_contact_resultant_of_a_translated_box(model):
    """Plane x = c with c = X0 + T (the box's downstream face). The box translated by s > T
    along x lies wholly beyond it, g = x + s - c, and the contact force along x is
    kappa int g dA = kappa [W^2 (s - T) + W^2 s + 4 W (s T - T^2 / 2)] (front, back, four sides);
    a rigid translation has no elastic stress, so this is the whole residual. Translated
    backwards (g < 0 everywhere) the residual is zero."""
    m, ft = _box()
    kw = dict(E=1e3, nu=0.3) if model == "neohookean" else dict(G=1e3)
    leaf = Leaflets(m, ft, clamped=[], dt=1.0, model=model, rho=0.0, quadrature_degree=4,
                    contact=[((1.0, 0.0, 0.0), X0 + T, KAPPA)], **kw)
    xdofs = np.unique(leaf.dofs.arrays[0])
    for s, expected in ((1.5 * T, W**2 * (1.5 * T - T) + W**2 * 1.5 * T + 4 * W * (1.5 * T * T - T**2 / 2)),
                        (-0.5 * T, 0.0)):
        leaf.z.x.array[:] = 0.0
        leaf.z.x.array[xdofs] = s
        _, r = leaf.assemble()
        assert r[xdofs].sum() == pytest.approx(KAPPA * expected, rel=1e-10, abs=1e-9)
        others = np.setdiff1d(np.arange(len(r)), xdofs)
        assert np.abs(r[others]).max() < 1e-9 * max(1.0, KAPPA * abs(expected))


def test_locator_tolerance():
    """A point 1e-6 outside the unit cube is found in its closest cell with a tolerance of 1e-5,
    with reference coordinates just beyond the cell (the x-coordinate maps back exactly), and
    refused without the tolerance or beyond it."""
    m = dmesh.create_unit_cube(MPI.COMM_SELF, 2, 2, 2, dmesh.CellType.tetrahedron)
    p = np.array([[1.0 + 1e-6, 0.3, 0.6]])
    with pytest.raises(RuntimeError, match="outside"):
        PointLocator(m).locate(p)
    with pytest.raises(RuntimeError, match="outside"):
        PointLocator(m, 1e-7).locate(p)
    cells, ref = PointLocator(m, 1e-5).locate(p)
    loc = PointLocator(m)
    cg = loc.x[loc.gdofs[cells[0]], :3]
    back = loc.cmap.push_forward(ref, cg)
    assert np.allclose(back, p, atol=1e-14)
