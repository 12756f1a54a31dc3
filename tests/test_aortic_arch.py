"""Aortic arch of seed 001 (cases/aortic_arch): geometry and meshes against analytic volumes
(cylinders plus half a torus, Pappus), layer thicknesses 1/6/3 and tags, the layer moduli of
Eqs. 33-35, the stress sampler on a Lame state, and a very short coupled run checked against
the thick-cylinder (Lame) radial displacement."""

from __future__ import annotations

import math

import numpy as np
import pytest

from cases.aortic_arch import geometry as g
from cases.aortic_arch import mesh as M
from cases.aortic_arch import post

ARCH = g.Arch()
COARSE = M.RESOLUTIONS["coarse"]


def test_layer_radii_and_analytic_volumes():
    r = np.array(ARCH.radii)
    assert np.allclose(np.diff(r), [0.0002, 0.0012, 0.0006], rtol=0, atol=1e-15)   # 1/6/3 of 2 mm
    assert r[0] == 0.010 and r[-1] == pytest.approx(0.012, abs=1e-15)              # 0.024 = outer diameter
    L = 0.04 + math.pi * 0.03 + 0.08
    assert ARCH.lumen_volume() == pytest.approx(math.pi * 1e-4 * L, rel=1e-14)
    assert sum(ARCH.layer_volume(k) for k in (1, 2, 3)) == pytest.approx(math.pi * (0.012**2 - 0.01**2) * L, rel=1e-14)


def test_frame_on_the_arch():
    a = 60.0
    x = ARCH.centre(a) + 0.011 * ARCH.normal(a)
    r, er, et, es = ARCH.frame(x[None])
    assert r[0] == pytest.approx(0.011, rel=1e-12)
    assert np.allclose(er[0], ARCH.normal(a)) and np.allclose(es[0], ARCH.tangent(a))
    assert np.allclose(np.abs(et[0]), [0, 1, 0])
    # ascending and descending straight parts
    r, er, _, es = ARCH.frame(np.array([[0.0, 0.011, 0.02], [0.06 - 0.011, 0.0, -0.03]]))
    assert np.allclose(r, 0.011) and np.allclose(es, [[0, 0, 1], [0, 0, -1]])


@pytest.mark.dolfinx
def test_wall_mesh_layers_tags_and_volumes(tmp_path):
    from mpi4py import MPI  # noqa: F401
    import ufl
    from dolfinx import fem
    from solid_fenicsx.meshes import gmsh_file_mesh

    p = M.write_wall_msh(tmp_path / "wall.msh", ARCH, COARSE)
    w = gmsh_file_mesh(str(p), 3)
    m = w.mesh
    assert m.topology.cell_name() == "hexahedron"
    assert m.topology.index_map(3).size_local == COARSE.wall_cells() == 2304
    assert sorted(np.unique(w.cell_tags.values)) == [1, 2, 3]
    assert sorted(np.unique(w.facet_tags.values)) == [g.WET, g.OUTER, g.INLET, g.OUTLET]
    dx = ufl.Measure("dx", m, subdomain_data=w.cell_tags)
    ds = ufl.Measure("ds", m, subdomain_data=w.facet_tags)
    one = fem.Constant(m, 1.0)
    for k in (1, 2, 3):   # curved (order-2) hexahedra: volumes within 1e-4 of the analytic ones
        V = fem.assemble_scalar(fem.form(one * dx(k)))
        assert V == pytest.approx(ARCH.layer_volume(k), rel=1e-4)
    L = ARCH.centreline_length
    assert fem.assemble_scalar(fem.form(one * ds(g.WET))) == pytest.approx(2 * math.pi * ARCH.R * L, rel=1e-4)
    ring = math.pi * (ARCH.radii[-1] ** 2 - ARCH.R**2)
    for t in (g.INLET, g.OUTLET):
        assert fem.assemble_scalar(fem.form(one * ds(t))) == pytest.approx(ring, rel=1e-4)
    # wet facets lie on r = R, outer facets on r = R + h (all their vertices)
    x = m.geometry.x
    for tag, rad in ((g.WET, ARCH.R), (g.OUTER, ARCH.radii[-1])):
        from dolfinx.mesh import entities_to_geometry
        m.topology.create_connectivity(2, 3)
        geo = entities_to_geometry(m, 2, w.facet_tags.find(tag).astype(np.int32)).reshape(-1)
        assert np.allclose(ARCH.distance_to_centreline(x[geo]), rad, rtol=0, atol=1e-9)


def test_sampler_finds_the_layer_of_every_point(tmp_path):
    """StressSampler.cells_of: every along-arch Gauss point and every profile point lies in a
    cell of its own layer (cell tag). compute_colliding_cells alone (convex hull of the curved
    cell's nodes) gave the neighbour in the other layer for 40 of the 333 along-arch points."""
    from types import SimpleNamespace

    from dolfinx import geometry
    from solid_fenicsx.meshes import gmsh_file_mesh

    w = gmsh_file_mesh(str(M.write_wall_msh(tmp_path / "wall.msh", ARCH, COARSE)), 3)
    m = w.mesh
    tag = np.zeros(m.topology.index_map(3).size_local, dtype=int)
    tag[w.cell_tags.indices] = w.cell_tags.values
    s = post.StressSampler.__new__(post.StressSampler)
    s.solver, s.arch, s._geometry = SimpleNamespace(msh=m), ARCH, geometry
    s._bb, s._cells = geometry.bb_tree(m, 3), {}
    rg, _ = post.gauss_through_wall(ARCH)
    alphas = np.arange(0.0, 180.01, 5.0)
    x = np.concatenate([post.wall_points(ARCH, a, rg) for a in alphas])
    c = s.cells_of(x)
    assert np.all(c >= 0)
    assert np.array_equal(tag[c], np.tile(np.repeat([1, 2, 3], 3), len(alphas)))
    r, lay = post.profile_radii(ARCH)
    for a in post.ALPHAS_PROFILE:
        c = s.cells_of(np.ascontiguousarray(post.wall_points(ARCH, a, r)))
        assert np.array_equal(tag[c], lay)


def test_fluid_mesh_volume_and_patches(tmp_path):
    """The O-grid's polygon of 4 n_q sides: volume = (polygon area / pi R^2) x analytic; the
    arch is swept in straight steps of pi / (2 n_arc), which scales its part by sin(x)/x."""
    import meshio

    p = M.write_fluid_msh(tmp_path / "fluid.msh", ARCH, COARSE)
    msh = meshio.read(p)
    hexes = msh.cells_dict["hexahedron"]
    assert len(hexes) == COARSE.fluid_cells() == 2304
    # volume of the hexahedra (6 tetrahedra each; faces are planar up to round-off here)
    x = msh.points
    vol = 0.0
    c = x[hexes].mean(axis=1)
    vol = np.zeros(len(hexes))
    # divergence theorem with the hex's faces split in two triangles each
    faces = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
    for f in faces:
        for tri in ((f[0], f[1], f[2]), (f[0], f[2], f[3])):
            a, b, d = (x[hexes[:, i]] - c for i in tri)
            vol += np.einsum("ij,ij->i", a, np.cross(b, d)) / 6.0
    n = 4 * COARSE.n_q
    polygon = 0.5 * n * math.sin(2 * math.pi / n) / math.pi
    assert np.all(vol > 0) or np.all(vol < 0)
    dth = (math.pi / 2) / COARSE.n_arc                 # the arch is swept in straight (chord) steps
    chord = (ARCH.L_a + ARCH.L_d + math.pi * ARCH.Rc * math.sin(dth) / dth) / ARCH.centreline_length
    assert np.abs(vol).sum() == pytest.approx(ARCH.lumen_volume() * polygon * chord, rel=2e-4)
    assert {"inlet", "outlet", "wall"} <= set(msh.field_data)


def test_layer_moduli_seed_eq35():
    from solid_fenicsx.materials import layer_moduli
    from cases.aortic_arch.plan import materials

    Ei, Em, Ea = layer_moduli(6.5e6, ARCH.h, ARCH.R)
    assert Ei == pytest.approx(2.984140e6, abs=1.0) and Em == pytest.approx(8.952421e6, abs=1.0) and Ea == Ei
    # Eq. 33: the area-weighted modulus is the one-layer modulus
    r = ARCH.radii
    A = [math.pi * (r[k + 1] ** 2 - r[k] ** 2) for k in range(3)]
    assert (Ei * A[0] + Em * A[1] + Ea * A[2]) / sum(A) == pytest.approx(6.5e6, rel=1e-12)
    m3, m1 = materials("3layer"), materials("1layer")
    assert [m3[k]["E"] for k in "123"] == [Ei, Em, Ea]
    assert all(m1[k]["E"] == 6.5e6 and m1[k]["nu"] == 0.45 for k in "123")


def test_through_wall_quadrature():
    r, w = post.gauss_through_wall(ARCH, 3)
    assert w.sum() == pytest.approx(1.0, rel=1e-14)
    # exact for the Lame hoop stress's mean: (1/h) int (A + B/r^2) dr = p R / h
    p, a, b = 1000.0, ARCH.R, ARCH.radii[-1]
    A, B = p * a**2 / (b**2 - a**2), p * a**2 * b**2 / (b**2 - a**2)
    assert (w * (A + B / r**2)).sum() == pytest.approx(post.lame_mean_hoop(p), rel=1e-6)


@pytest.mark.openfoam
@pytest.mark.dolfinx
def test_coupled_smoke_lame_displacement(tmp_path):
    """Two implicit windows (IQN-ILS) of the steady Re 1350 one-layer case on the coarse
    meshes, during the inflow ramp: the wall of the mid ascending aorta moves outward, by the
    thick-cylinder (Lame, plane strain) amount for the local wall pressure (measured: p = 704 Pa,
    ring-mean u_r / Lame = 1.035; the clamped inlet 2 cm away and the axial load keep it from
    being exact, so the bound is 15 % / 20 %)."""
    from fluid_openfoam.participant import ADAPTER_LIB
    from cases import runner
    from cases.aortic_arch import plan
    from coupler.observers import Observer

    if not ADAPTER_LIB.exists():
        pytest.skip("adapter not built: run make setup")
    M.wall_mesh("coarse")
    dt = 0.02
    case = plan.load_case("smoke", 1350.0, "1layer", "iqn-ils", "coarse", dt, 2 * dt, extra={
        "run": {"output_dir": str(tmp_path), "history": False},
        "participants": {"fluid": {"work_dir": str(tmp_path / "fluid")}}})
    class Cap(Observer):
        def __init__(self, run):
            self.run, self.F, self.u = run, None, None

        def window_accepted(self, scheme, window, record):
            self.F = scheme.data["Force"].value.copy()
            self.u = scheme.data["Displacement"].value.copy()

    res = runner.run(case, observers=[Cap])
    c = res.observers[0]
    fpts = c.run.meshes["fluid"][c.run.participants["fluid"].writes["Force"]].points
    spts = c.run.meshes["solid"]["solid_wet"].points
    band = lambda x: (x[:, 0] < 0.03) & (x[:, 2] > 0.015) & (x[:, 2] < 0.025)
    fb, sb = band(fpts), band(spts)
    _, er_f, _, _ = ARCH.frame(fpts[fb])
    p = (c.F[fb] * er_f).sum() / (2 * math.pi * ARCH.R * 0.01)     # mean wall pressure of the band
    _, er_s, _, _ = ARCH.frame(spts[sb])
    ur = (c.u[sb] * er_s).sum(axis=1).mean()                       # ring mean: no bending part
    a, b, E, nu = ARCH.R, ARCH.radii[-1], 6.5e6, 0.45
    A, B = p * a**2 / (b**2 - a**2), p * a**2 * b**2 / (b**2 - a**2)
    lame = (1 + nu) / E * ((1 - 2 * nu) * A * a + B / a)
    print(f"p = {p:.1f} Pa, ring-mean u_r = {ur:.4g} m, Lame {lame:.4g} m, ratio {ur / lame:.3f}")
    assert p > 50.0                      # the ramp's acceleration pressure pushes on the wall
    assert ur > 0
    assert 0.85 < ur / lame < 1.2, (ur, lame, p)
    assert res.iters_max <= 40


def test_waveform_phases_and_scaling():
    """The ADAN56 aortic-root waveform (Boileau et al. 2015): t1 < t2 < t3 < t4 with Q(t1) =
    Q(t3) = Q_peak / 2 on the piecewise-linear data, t4 the backflow minimum; the inlet table
    peaks at U_peak = Re nu / D and repeats with the 1 s period."""
    from cases.aortic_arch import fluid_case, waveform

    t, q = waveform.load_waveform()
    assert t[0] == 0.0 and t[-1] == 1.0 and len(t) == 22
    ph = waveform.phases(t, q)
    assert ph["t1"] < ph["t2"] < ph["t3"] < ph["t4"]
    for k in ("t1", "t3"):
        assert np.interp(ph[k], t, q) == pytest.approx(0.5 * q.max(), rel=1e-12)
    assert ph["t2"] == pytest.approx(0.128492) and ph["t4"] == pytest.approx(0.415117)
    U = fluid_case.mean_velocity(4000.0)
    assert U == pytest.approx(4000 * 0.0035 / 1050 / 0.020, rel=1e-14)
    rows = np.array(waveform.inlet_rows(U, 3))
    assert rows[:, 1].max() == pytest.approx(U, rel=1e-14)
    tt, uu = rows[:-1, 0], rows[:-1, 1]
    for c in (1, 2):
        assert np.interp(c + ph["t2"], tt, uu) == pytest.approx(U, rel=1e-12)


def test_pulsatile_compare_on_hand_made_series():
    """compare.pulsatile_compare on made-up series (no solver): a loose run whose largest
    displacement doubles every window from window 3 is flagged at the first window above twice
    the implicit one, with growth 2.0; the pressure distance is relative to the implicit peak;
    per-cycle means use the windows (c, c + 1]."""
    from cases.aortic_arch import compare

    dt, n = 0.25, 8                               # two "cycles" of 4 windows
    t = [dt * (i + 1) for i in range(n)]
    u = [1.0] * n
    p = [10.0, -5.0, 2.0, 0.0] * 2

    def run(coupling, uu, pp, it):
        return {"coupling": coupling, "dt": dt, "status": "ok", "windows": len(uu), "end": 2.0, "iters_mean": float(np.mean(it)),
                "iters_max": max(it), "wall_s": 8.0, "loop_s": 8.0, "time_split_s": {},
                "series": {"t": t[:len(uu)], "u_max": uu, "p_asc": pp, "iterations": it}}

    loose_u = [1.0, 1.0, 4.0, 8.0, 16.0, 32.0]
    runs = {"pulsatile_Re4000_3layer": run("iqn-ils", u, p, [4, 5, 4, 5, 4, 4, 4, 4]),
            "pcompare_Re4000_3layer_explicit": run("explicit", loose_u, [10.0, -5.0, 3.0, 0.0, 0.0, 0.0], [1] * 6)}
    out = compare.pulsatile_compare(runs)["pcompare_Re4000_3layer_explicit"]
    assert out["first_window_over_2x_iqn"] == 3 and out["t_first_over_2x_iqn"] == pytest.approx(0.75)
    assert out["growth_per_window_last3"] == pytest.approx([2.0, 2.0, 2.0])
    assert out["diff_p_asc_vs_iqn_over_peak"][2] == pytest.approx(0.1)
    assert out["status"].startswith("diverging")
    assert out["per_cycle"]["1"]["iters_mean_iqn"] == pytest.approx(4.5)
    assert out["per_cycle"]["2"]["windows"] == 2 and out["per_cycle"]["2"]["rel_diff_u_max_max"] == pytest.approx(31.0)
    assert out["ref_wall_s_pro_rata"] == pytest.approx(6.0)


def test_instants_are_interpolated_between_their_two_windows():
    """The t1..t4 samples do not depend on the window grid: an instant between two windows is
    served by exactly those two (lower, then upper) and the interpolated snapshot of a field
    linear in time equals the field at the instant; an instant on the grid is taken as is."""
    from cases.aortic_arch import sampling

    dt, times = 0.01, {"a": 0.0437, "b": 0.05}
    pending, roles = {}, []
    for i in range(1, 8):
        exact, lower, upper = sampling.instant_roles(times, i * dt, dt, pending)
        roles.append((round(i * dt, 6), exact, lower, upper))
        pending.update({k: None for k in lower})
    assert [r for r in roles if any(r[1:])] == [(0.04, [], ["a"], []), (0.05, ["b"], [], ["a"])]

    def snap(t):  # sigma(alpha, t) = (1 + alpha) t, profiles 3 - t
        alpha = np.array([0.0, 90.0, 180.0])
        return {"t": t, "p_asc": 100.0 * t, "along": {"alpha": alpha, "tt": (1 + alpha) * t},
                "profiles": {"r": np.array([0.01, 0.011]), "layer": np.array([1, 2]), "alphas": [22.5],
                             "22.5": {"rr": np.array([3.0 - t, 3.0 - t])}}}

    s = sampling.interpolate_snapshot(snap(0.04), snap(0.05), 0.0437)
    ref = snap(0.0437)
    assert s["t"] == 0.0437 and s["bracket"] == [0.04, 0.05]
    assert np.allclose(s["along"]["tt"], ref["along"]["tt"], rtol=1e-13)
    assert np.allclose(s["along"]["alpha"], ref["along"]["alpha"], rtol=0, atol=0)
    assert np.allclose(s["profiles"]["22.5"]["rr"], ref["profiles"]["22.5"]["rr"], rtol=1e-13)
    assert s["p_asc"] == pytest.approx(4.37, rel=1e-13)
    assert list(s["profiles"]["layer"]) == [1, 2]
