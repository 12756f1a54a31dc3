"""The sinus root of cases/valve_3d (seed 000 Table 1: r = 12 mm, d_s = 5.75 mm, h_s = 21 mm),
measured on the seed-level fluid mesh: depth and height of the bulge, its volume against the
closed-form integral, and that the facet tags still sit on the surfaces they name."""

import numpy as np
import pytest

pytest.importorskip("dolfinx_solver")
import ufl  # noqa: E402
from dolfinx import fem, mesh as dmesh  # noqa: E402

from cases.valve_3d import mesh as M  # noqa: E402
from cases.valve_3d import params as P  # noqa: E402

H_NEAR, H_FAR = P.LEVELS["paper_size"][:2]


@pytest.fixture(scope="module")
def meshes():
    return {root: M.fluid_mesh(H_NEAR, H_FAR, root=root) for root in ("straight", "sinus")}


def _volume(msh):
    return fem.assemble_scalar(fem.form(fem.Constant(msh, 1.0) * ufl.dx(domain=msh)))


def _area(msh, ft, tag):
    ds = ufl.Measure("ds", domain=msh, subdomain_data=ft)
    return fem.assemble_scalar(fem.form(fem.Constant(msh, 1.0) * ds(tag)))


def _tagged_vertices(msh, ft, tag):
    msh.topology.create_connectivity(2, 3)
    facets = ft.find(tag)
    geo = dmesh.entities_to_geometry(msh, 2, facets, False)
    return msh.geometry.x[np.unique(geo.ravel())]


def test_sinus_depth_and_height(meshes):
    msh, _ = meshes["sinus"]
    x = msh.geometry.x
    rho = np.hypot(x[:, 0], x[:, 1])
    th = np.arctan2(x[:, 1], x[:, 0])
    sym = np.abs(x[:, 1]) < 1e-12
    # the deepest point on the symmetry plane: the nearest vertex to z = h_s / 2 is at most
    # h / 2 away, where sin^2 has fallen by at most (pi h / (2 h_s))^2
    tol = P.D_S * (np.pi * H_NEAR / (2 * P.H_S)) ** 2
    depth = (rho[sym] - P.R).max()
    assert abs(depth - P.D_S) < tol, (depth, tol)
    assert depth <= P.D_S + 1e-12
    # axial extent of the bulge (vertices beyond r): from the valve base to h_s, to one cell
    out = rho > P.R + 1e-9
    z_lo, z_hi = x[out, 2].min(), x[out, 2].max()
    assert 0.0 < z_lo < H_NEAR and P.H_S - H_NEAR < z_hi < P.H_S, (z_lo, z_hi)
    assert abs((z_hi - z_lo) - P.H_S) < 2 * H_NEAR
    # nothing bulges at or below the attachment line (it stays on rho = r) or at the commissure
    assert np.all(rho[x[:, 2] <= P.z_attach(np.clip(th, 0, P.THETA_C))] <= P.R * (1 + 1e-12))
    near_contact = np.abs(th - P.THETA_C) < 1e-9
    assert np.all(rho[near_contact] <= P.R * (1 + 1e-12))


def test_sinus_volume(meshes):
    v_straight = _volume(meshes["straight"][0])
    v_sinus = _volume(meshes["sinus"][0])
    vb = P.bulge_volume()
    # the bulge is about 9 % of the straight wedge (404 of 4562 mm^3)
    assert 0.05 < vb / (np.pi * P.R**2 / 6 * (P.Z_OUT - P.Z_IN)) < 0.15
    assert abs((v_sinus - v_straight) - vb) < 0.03 * vb, (v_sinus - v_straight, vb)


def test_sinus_tags_on_their_surfaces(meshes):
    msh, ft = meshes["sinus"]
    nc = np.array([-np.sin(P.THETA_C), np.cos(P.THETA_C), 0.0])
    wall = _tagged_vertices(msh, ft, P.TAG_WALL)
    th = np.arctan2(wall[:, 1], wall[:, 0])
    r_wall = P.R + P.sinus_bulge(th, wall[:, 2])
    assert np.allclose(np.hypot(wall[:, 0], wall[:, 1]), r_wall, rtol=0, atol=1e-9)
    assert (r_wall > P.R + 1e-3).any()  # the wall tag covers the bulge
    contact = _tagged_vertices(msh, ft, P.TAG_CONTACT)
    assert np.abs(contact @ nc).max() < 1e-12  # exact plane: the u.n = 0 rows are right
    sym = _tagged_vertices(msh, ft, P.TAG_SYM)
    assert np.abs(sym[:, 1]).max() < 1e-12
    for tag, z in ((P.TAG_INLET, P.Z_IN), (P.TAG_OUTLET, P.Z_OUT)):
        assert np.abs(_tagged_vertices(msh, ft, tag)[:, 2] - z).max() < 1e-12
    # areas: the contact plane and the end discs are unchanged, the symmetry plane gains the
    # bulge's cross-section int_0^h_s b(0, z) dz = d_s h_s / 2
    length = P.Z_OUT - P.Z_IN
    straight_msh, straight_ft = meshes["straight"]
    assert abs(_area(msh, ft, P.TAG_CONTACT) - P.R * length) < 1e-12
    for tag in (P.TAG_INLET, P.TAG_OUTLET):
        assert abs(_area(msh, ft, tag) - _area(straight_msh, straight_ft, tag)) < 1e-15
    gain = _area(msh, ft, P.TAG_SYM) - P.R * length
    assert abs(gain - P.D_S * P.H_S / 2) < 0.02 * P.D_S * P.H_S / 2, gain
    # every boundary facet is tagged: the tagged areas add up to the whole boundary
    total = fem.assemble_scalar(fem.form(fem.Constant(msh, 1.0) * ufl.ds(domain=msh)))
    tagged = sum(_area(msh, ft, t) for t in (P.TAG_INLET, P.TAG_OUTLET, P.TAG_WALL,
                                             P.TAG_SYM, P.TAG_CONTACT))
    assert abs(total - tagged) < 1e-12 * total
