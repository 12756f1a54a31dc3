"""Finite-element wall solver and its participant (real dolfinx solves on small meshes)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("dolfinx_solver")
from mpi4py import MPI  # noqa: E402

pytestmark = pytest.mark.dolfinx

import ufl  # noqa: E402
from dolfinx import fem  # noqa: E402
from dolfinx.fem import petsc as fpetsc  # noqa: E402

from coupler.participant import Window  # noqa: E402
from solid_fenicsx import benchmarks as bm  # noqa: E402
from solid_fenicsx.config import ConfigError  # noqa: E402
from solid_fenicsx.lame import lame_layers  # noqa: E402
from solid_fenicsx.participant import FenicsxWallParticipant  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

FLAP = {"mesh": {"kind": "rectangle", "x0": [-0.05, 0.0], "x1": [0.05, 1.0], "nx": 2, "ny": 16},
        "materials": {"1": {"E": 4e6, "nu": 0.3, "rho": 3000.0}}, "wet": 2, "clamp": [3],
        "dt": 0.01, "degree": 2}


def test_fe_layered_cylinder_matches_lame():
    """Two-layer check case (docs/references.md section 5), P2, 2 elements per 0.5 mm layer:
    u_r(a) within 1e-3 and the interface pressure within 1e-5 of the analytic solution."""
    case = {k: v for k, v in bm.TWO_LAYER.items() if k != "ref"}
    ref = lame_layers(case["radii"], case["E"], case["nu"], case["p"])
    fe = bm.fe_layered_cylinder(case, 2)
    assert fe["u_a"] == pytest.approx(ref.u_r(5e-3), rel=1e-3)
    assert fe["p_interface"][0] == pytest.approx(ref.interface_pressures[0], rel=1e-5)


def test_csm1_coarse():
    """Turek-Hron CSM1 on a coarse P2 flag (20 x 2 cells): within 1.5 % of -7.187 / -66.10 mm."""
    r = bm.csm1(20, 2)
    assert r["ux_mm"] == pytest.approx(-7.187, rel=0.015)
    assert r["uy_mm"] == pytest.approx(-66.10, rel=0.015)


def test_newton_recovers_from_a_wild_warm_start():
    """A warm start far from the solution (what an early quasi-Newton iterate leaves behind in
    implicit coupling) must not stop the SVK solve: the solver falls back to d_n (then damped
    Newton) and lands on the same CSM1 equilibrium as the clean solve, to Newton tolerance."""
    clean = bm.flag_solver(20, 2, dynamic=False)
    clean.gravity.value = np.array([0.0, -bm.FLAG["g"]])
    clean.solve()
    ref = clean.u.x.array.copy()
    s = bm.flag_solver(20, 2, dynamic=False)
    s.gravity.value = np.array([0.0, -bm.FLAG["g"]])
    rng = np.random.default_rng(3)
    s.u.x.array[:] = 0.5 * rng.standard_normal(s.u.x.array.size)   # 0.5 m noise on a 0.35 m flag
    s.solve()
    assert np.max(np.abs(s.u.x.array - ref)) < 1e-8 * np.max(np.abs(ref))


@pytest.mark.parametrize("model", ["linear", "svk"])
def test_save_restore_bit_identical(model):
    p = FenicsxWallParticipant.from_config(dict(FLAP, model=model))
    m = p.start()[p.mesh_name]
    f = np.zeros((m.size, 3))
    f[:, 0] = 50.0 / m.size
    w1 = Window(1, 0.0, 0.01)
    p.save_state(); p.solve(w1, {"Force": f}); p.accept(w1)
    w2 = Window(2, 0.01, 0.01)
    p.save_state()
    d1 = p.solve(w2, {"Force": 2 * f})["Displacement"]
    p.solve(w2, {"Force": 0.5 * f})          # another coupling iterate
    p.restore_state()
    d2 = p.solve(w2, {"Force": 2 * f})["Displacement"]
    assert np.abs(d1).max() > 0
    assert np.array_equal(d1, d2)


def test_nodal_forces_conservative():
    """Reactions at the clamp balance the total applied nodal force (static, linear), with
    forces put on the vertex dofs (force_spread = false)."""
    cfg = dict(FLAP, time={"scheme": "quasi_static"}, force_spread=False)
    p = FenicsxWallParticipant.from_config(cfg)
    m = p.start()[p.mesh_name]
    rng = np.random.default_rng(1)
    f = rng.standard_normal((m.size, 3)); f[:, 2] = 0.0
    p.solve(Window(1, 0.0, 0.01), {"Force": f})
    s = p.solver
    w = ufl.TestFunction(s.V)
    R = fpetsc.assemble_vector(fem.form(ufl.inner(s.first_pk(s.u), ufl.grad(w)) * s.dx))
    R.ghostUpdate(addv=2, mode=1)  # ADD, REVERSE
    R.axpy(-1.0, s.f_nodal)        # R - f = reaction (zero at free dofs)
    # dof_indices of a blocked space are unrolled (block * bs + component), owned first
    clamped = np.unique(np.concatenate([bc.dof_indices()[0] for bc in s.bcs]))
    r = R.array
    free = np.setdiff1d(np.arange(len(r)), clamped)
    assert np.abs(r[free]).max() < 1e-9 * np.abs(f).max()
    total_reaction = r.reshape(-1, 2).sum(axis=0)
    assert np.allclose(total_reaction, -f[:, :2].sum(axis=0), rtol=1e-10, atol=1e-10)


def test_spread_forces_keep_the_total_exactly():
    """Quadratic elements spread vertex forces as the P1 traction F_k / A_k: the assembled load
    vector sums to the applied total force (conservative) to round-off."""
    cfg = dict(FLAP, time={"scheme": "quasi_static"})
    p = FenicsxWallParticipant.from_config(cfg)
    m = p.start()[p.mesh_name]
    rng = np.random.default_rng(2)
    f = rng.standard_normal((m.size, 3)); f[:, 2] = 0.0
    p.solve(Window(1, 0.0, 0.01), {"Force": f})
    s = p.solver
    w = ufl.TestFunction(s.V)
    b = fpetsc.assemble_vector(fem.form(ufl.dot(s.traction, w) * s.ds(tuple(p.iface.tags))))
    b.ghostUpdate(addv=2, mode=1)
    total = b.array.reshape(-1, 2).sum(axis=0)
    assert np.allclose(total, f[:, :2].sum(axis=0), rtol=1e-12, atol=1e-12)


def test_tractions_uniform_equal_total_force():
    """A uniform traction t on the wet side gives the same tip displacement as the equivalent
    consistent load: compare with a pressure-free static solve via nodal forces of the same
    total (P1-lumped); both are within 2 % on this mesh."""
    cfg = dict(FLAP, time={"scheme": "quasi_static"}, load="traction")
    p = FenicsxWallParticipant.from_config(cfg)
    m = p.start()[p.mesh_name]
    t = np.zeros((m.size, 3)); t[:, 0] = 100.0
    dt_ = p.solve(Window(1, 0.0, 0.01), {"Traction": t})["Displacement"]
    q = FenicsxWallParticipant.from_config(dict(FLAP, time={"scheme": "quasi_static"}))
    mq = q.start()[q.mesh_name]
    y = mq.points[:, 1]
    order = np.argsort(y)
    wts = np.zeros(mq.size)
    dy = np.diff(y[order])
    wts[order[:-1]] += dy / 2; wts[order[1:]] += dy / 2
    f = np.zeros((mq.size, 3)); f[:, 0] = 100.0 * wts
    df = q.solve(Window(1, 0.0, 0.01), {"Force": f})["Displacement"]
    tip = np.argmax(y)
    assert df[tip, 0] == pytest.approx(dt_[tip, 0], rel=0.02)


def test_config_rejects_unknown_key():
    with pytest.raises(ConfigError, match="bogus"):
        FenicsxWallParticipant.from_config(dict(FLAP, bogus=1), source="case.toml")
    with pytest.raises(ConfigError, match="case.toml"):
        FenicsxWallParticipant.from_config({k: v for k, v in FLAP.items() if k != "wet"}, source="case.toml")


def test_linear_wall_assembles_its_operator_once():
    """A linear wall assembles (and MUMPS factorises) its operator in the first solve only:
    every later iteration, re-solve and window is one back-substitution. SVK reassembles it
    in every Newton iteration (at least one per solve, 3 windows x 2 iterations here)."""
    counts = {}
    for model in ("linear", "svk"):
        p = FenicsxWallParticipant.from_config(dict(FLAP, model=model))
        m = p.start()[p.mesh_name]
        calls, assemble = [], p.solver._assemble_operator
        p.solver._assemble_operator = lambda: (calls.append(1), assemble())
        f = np.zeros((m.size, 3)); f[:, 0] = 1e-2
        for k in range(1, 4):
            w = Window(k, (k - 1) * 0.01, 0.01)
            p.save_state()
            for _ in range(2):
                p.restore_state()
                p.solve(w, {"Force": f * k})
            p.accept(w)
        counts[model] = len(calls)
    assert counts["linear"] == 1
    assert counts["svk"] >= 6


SCRIPT = r"""
import json, sys
from mpi4py import MPI
import numpy as np
from coupler.participant import Window
from solid_fenicsx.participant import FenicsxWallParticipant
cfg = json.loads(sys.argv[1])
p = FenicsxWallParticipant.from_config(cfg)
m = p.start()[p.mesh_name]
f = np.zeros((m.size, 3)); f[:, 0] = 20.0 / m.size; f[:, 1] = np.linspace(-1, 1, m.size)
out = []
for k in range(1, 4):
    w = Window(k, (k - 1) * 0.01, 0.01)
    p.save_state()
    p.solve(w, {"Force": 0.5 * f})
    p.restore_state()
    d = p.solve(w, {"Force": f * k})["Displacement"]
    p.accept(w)
    out.append(d.tolist())
if MPI.COMM_WORLD.rank == 0:
    print("RESULT" + json.dumps({"points": m.points.tolist(), "d": out}))
"""


def _run(n, cfg, tmp_path):
    script = tmp_path / "run_solid.py"
    script.write_text(SCRIPT)
    venv = ROOT / ".venv" / "bin"
    cmd = [str(venv / "python"), str(script), json.dumps(cfg)]
    if n > 1:
        cmd = [str(venv / "mpiexec"), "-n", str(n)] + cmd
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
    line = [ln for ln in r.stdout.splitlines() if ln.startswith("RESULT")][0]
    return json.loads(line[len("RESULT"):])


@pytest.mark.parametrize("model", ["linear", "svk"])
def test_two_ranks_agree_with_serial(model, tmp_path):
    cfg = dict(FLAP, model=model)
    cfg["mesh"] = dict(FLAP["mesh"], ny=24)
    s = _run(1, cfg, tmp_path)
    p = _run(2, cfg, tmp_path)
    assert np.array_equal(np.array(s["points"]), np.array(p["points"]))
    ds, dp = np.array(s["d"]), np.array(p["d"])
    assert np.abs(ds).max() > 0
    assert np.allclose(ds, dp, rtol=1e-9, atol=1e-12 * np.abs(ds).max())


@pytest.mark.parametrize("scheme", ["newmark", "generalized_alpha"])
def test_linear_fast_path_equals_form_residual(scheme):
    """The linear residual from pre-assembled K, M equals the assembled residual form."""
    cfg = dict(FLAP, load="traction", gravity=[3.0, -9.81], time={"scheme": scheme})
    out = []
    for fast in (True, False):
        p = FenicsxWallParticipant.from_config(cfg)
        m = p.start()[p.mesh_name]
        p.solver.fast_linear = fast
        t = np.zeros((m.size, 3)); t[:, 0] = 300.0 * m.points[:, 1]
        for k in range(1, 4):
            w = Window(k, (k - 1) * 0.01, 0.01)
            d = p.solve(w, {"Traction": t * k})["Displacement"]
            p.accept(w)
        out.append(d)
    assert np.abs(out[0]).max() > 0
    assert np.allclose(out[0], out[1], rtol=1e-10, atol=1e-12 * np.abs(out[0]).max())


def test_tube_3d_static_matches_lame():
    """3-D quarter tube, axially fixed ends, 1333.2 Pa: u_r = 0.1208 mm (docs/references.md s. 2)."""
    r = bm.tube_static(n_circ=3, n_rad=1, n_axial=4)
    assert r["ref_mm"] == pytest.approx(0.1208, abs=5e-5)
    assert r["ur_mm"] == pytest.approx(r["ref_mm"], rel=5e-3)


def test_cylindrical_stress_output_matches_lame(tmp_path):
    """Stress post-processing: sigma_rr, sigma_tt, sigma_zz (plane strain) in the cylindrical
    frame of the z axis against the two-layer Lame solution inside both layers; VTX files are
    written."""
    from solid_fenicsx.meshes import INNER, SYM_X, SYM_Y, ring_mesh
    from solid_fenicsx.materials import Material
    from solid_fenicsx.output import WallOutput
    from solid_fenicsx.solver import WallSolver
    case = {k: v for k, v in bm.TWO_LAYER.items() if k != "ref"}
    ref = lame_layers(case["radii"], case["E"], case["nu"], case["p"])
    wall = ring_mesh(case["radii"], n_circ=16, n_rad=4, order=2)
    s = WallSolver(wall, {1: Material(1e6, 0.45), 2: Material(0.3e6, 0.3)}, degree=2,
                   scheme={"kind": "quasi_static"}, fix={SYM_X: [1], SYM_Y: [0]}, pressure_tags=[INNER])
    s.pressure.value = case["p"]
    s.step()
    out = WallOutput(s, tmp_path / "out", axis={"point": (0, 0, 0), "direction": (0, 0, 1)})
    out.write(0.0)
    out.close()
    assert (tmp_path / "out" / "displacement.bp").is_dir()
    cyl = out.stress.cyl
    for r in (5.2e-3, 5.8e-3):
        th = 0.6
        v = s.eval_point(cyl, [r * np.cos(th), r * np.sin(th)])
        scale = case["p"]
        assert v[0] == pytest.approx(ref.sigma_r(r), abs=0.01 * scale)
        assert v[1] == pytest.approx(ref.sigma_theta(r), rel=0.01)
        assert v[2] == pytest.approx(ref.sigma_z(r), rel=0.01)
        assert abs(v[3]) < 0.01 * scale
    pr = s.eval_point(out.stress.principal, [5.2e-3 * np.cos(0.6), 5.2e-3 * np.sin(0.6)])
    assert pr[0] == pytest.approx(ref.sigma_theta(5.2e-3), rel=0.01)


@pytest.mark.parametrize("model", ["svk", "neohookean"])
def test_hyperelastic_small_load_matches_linear(model):
    """At a tiny load the large-deformation models reduce to linear elasticity."""
    res = {}
    for mdl in ("linear", model):
        p = FenicsxWallParticipant.from_config(dict(FLAP, model=mdl, time={"scheme": "quasi_static"}))
        m = p.start()[p.mesh_name]
        f = np.zeros((m.size, 3)); f[:, 0] = 1e-3 / m.size
        res[mdl] = p.solve(Window(1, 0.0, 0.01), {"Force": f})["Displacement"]
    assert np.allclose(res[model], res["linear"], rtol=1e-4, atol=1e-6 * np.abs(res["linear"]).max())


def test_generalized_alpha_parameters():
    from solid_fenicsx.solver import TimeScheme
    s = TimeScheme.make("generalized_alpha", rho_inf=0.5)
    # Chung & Hulbert (1993): alpha_m = (2r-1)/(r+1), alpha_f = r/(r+1), gamma, beta
    assert s.alpha_m == pytest.approx(0.0) and s.alpha_f == pytest.approx(1 / 3)
    assert s.gamma == pytest.approx(0.5 - s.alpha_m + s.alpha_f)
    assert s.beta == pytest.approx(0.25 * (1 - s.alpha_m + s.alpha_f) ** 2)


def test_average_acceleration_conserves_energy_linear():
    """Average-acceleration Newmark (seed 001 Eqs. 22-24, beta 1/4, gamma 1/2) conserves the
    discrete energy E = kinetic + strain - gravity work of a linear wall under constant
    gravity, starting from rest with the consistent initial acceleration.

    The bound follows from the method. With r_n = M a_n + K u_n - f, the residual of the
    equation of motion (Eq. 24) that step n leaves, Eqs. (22)-(23) with beta 1/4, gamma 1/2
    give exactly E_{n+1} - E_n = 1/2 (u_{n+1} - u_n) . (r_n + r_{n+1}): no method error, only
    what the solve leaves. The step is one LU back-substitution with A = K + M / (beta dt^2),
    backward stable, so |r_n| <~ eps |A| |u_n|; evaluating E has the same floor, because the
    strain energy of a bending flag is small against |K| |u|^2. Hence
    |E_n - E_0| <~ eps |A|_inf max|u|_2 (sum |u_{n+1} - u_n|_2 + max|u|_2): round-off that
    grows like |u|^2, not with the step count. The old bound, 1e-9 times the largest gravity
    work (7.1e-10 J/m here), grows only like |u| and failed at 1.08e-9 J/m. Measured: drift
    1.08e-9 J/m against a bound of 4.2e-8 J/m; a method error is far above it (no consistent
    a_0: 3.0e-4 J/m, gamma = 0.501: 5.2e-5 J/m)."""
    from petsc4py import PETSc
    from solid_fenicsx.meshes import LEFT, rectangle_mesh
    from solid_fenicsx.materials import Material
    from solid_fenicsx.solver import WallSolver
    wall = rectangle_mesh((0.0, 0.0), (0.35, 0.02), 12, 2)
    s = WallSolver(wall, {1: Material.from_mu(0.5e6, 0.4, 1000.0)}, model="linear", degree=2,
                   dt=0.01, clamp=[LEFT], gravity=[0.0, -2.0])
    s.initial_acceleration()
    e, work, u_norm, du_norm = [], [], [], []
    for _ in range(40):
        u_old = s.u_n.x.array.copy()
        s.step()
        en = s.energies()
        e.append(en["kinetic"] + en["strain"] - en["gravity_work"])
        work.append(en["gravity_work"])
        u_norm.append(np.linalg.norm(s.u_n.x.array))
        du_norm.append(np.linalg.norm(s.u_n.x.array - u_old))
    bound = (np.finfo(float).eps * s.A.norm(PETSc.NormType.INFINITY) * max(u_norm)
             * (sum(du_norm) + max(u_norm)))
    assert np.abs(work).max() > 0.5                      # J: the flag really swings
    assert np.abs(e).max() < bound < 1e-6 * np.abs(work).max()


@pytest.mark.parametrize("scheme", [{"kind": "newmark"}, {"kind": "generalized_alpha", "rho_inf": 0.8}])
def test_flap_first_frequency(scheme):
    """Flap (docs/references.md s. 4) first bending frequency within 2 % of Euler-Bernoulli."""
    r = bm.flap_frequency(scheme, nx=2, ny=20, periods=2.2)
    assert r["f1_hz"] == pytest.approx(r["f1_euler_bernoulli_hz"], rel=0.02)


def test_gmsh_file_layers_uniaxial(tmp_path):
    """Materials per gmsh physical group: a two-layer bar [0,1]x[0,0.2] (x < 0.4: E1, else E2)
    on rollers (u_x = 0 at x = 0, u_y = 0 at y = 0), uniform traction t on x = 1, nu = 0 (so
    the layers in series stay compatible under a uniform stress): u_x(1) = t (0.4/E1 + 0.6/E2),
    exactly, at every wet vertex."""
    import gmsh
    path = tmp_path / "bar.msh"
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add("bar")
    occ = gmsh.model.occ
    r1 = occ.addRectangle(0, 0, 0, 0.4, 0.2)
    r2 = occ.addRectangle(0.4, 0, 0, 0.6, 0.2)
    occ.fragment([(2, r1)], [(2, r2)])
    occ.synchronize()
    surfs = gmsh.model.getEntities(2)
    left = [s[1] for s in surfs if gmsh.model.occ.getCenterOfMass(2, s[1])[0] < 0.4]
    right = [s[1] for s in surfs if gmsh.model.occ.getCenterOfMass(2, s[1])[0] > 0.4]
    gmsh.model.addPhysicalGroup(2, left, tag=1)
    gmsh.model.addPhysicalGroup(2, right, tag=2)
    curves = {"x0": [], "x1": [], "y0": []}
    for _, c in gmsh.model.getEntities(1):
        x, y, _ = gmsh.model.occ.getCenterOfMass(1, c)
        if abs(x) < 1e-9:
            curves["x0"].append(c)
        elif abs(x - 1) < 1e-9:
            curves["x1"].append(c)
        elif abs(y) < 1e-9:
            curves["y0"].append(c)
    gmsh.model.addPhysicalGroup(1, curves["x0"], tag=11)
    gmsh.model.addPhysicalGroup(1, curves["x1"], tag=12)
    gmsh.model.addPhysicalGroup(1, curves["y0"], tag=13)
    gmsh.option.setNumber("Mesh.CharacteristicLengthMax", 0.1)
    gmsh.model.mesh.generate(2)
    gmsh.write(str(path))
    gmsh.finalize()
    E1, E2, nu, t = 2e6, 5e5, 0.0, 1e3
    cfg = {"mesh": {"kind": "gmsh", "file": str(path), "gdim": 2},
           "materials": {"1": {"E": E1, "nu": nu}, "2": {"E": E2, "nu": nu}}, "wet": 12,
           "fix": {"11": [0], "13": [1]}, "load": "traction", "time": {"scheme": "quasi_static"}, "dt": 1.0}
    p = FenicsxWallParticipant.from_config(cfg)
    m = p.start()[p.mesh_name]
    tr = np.zeros((m.size, 3)); tr[:, 0] = t
    d = p.solve(Window(1, 0.0, 1.0), {"Traction": tr})["Displacement"]
    exact = t * (0.4 / E1 + 0.6 / E2)
    assert np.allclose(d[:, 0], exact, rtol=1e-9)


def test_case_runner_construction(tmp_path):
    """The coupler's case runner resolves ``type = "fenicsx-wall"`` and calls
    ``from_config(name, params, case_dir)``; relative output dirs are taken from the case dir."""
    from coupler import plugins
    cls = plugins.participant_class("fenicsx-wall")
    assert cls is FenicsxWallParticipant
    params = dict(FLAP, output={"dir": "out"})
    p = cls.from_config("wall", params, tmp_path)
    assert p.name == "wall" and p.reads == {"Force": "solid_wet"} and p.writes == {"Displacement": "solid_wet"}
    m = p.start()["solid_wet"]
    assert p.initial_data()["Displacement"].shape == (m.size, 3)
    w = Window(1, 0.0, 0.01, write=True)
    p.save_state(); p.solve(w, {"Force": np.ones((m.size, 3))}); p.accept(w); p.finish()
    assert (tmp_path / "out" / "displacement.bp").is_dir()
    with pytest.raises(ConfigError, match="participants.wall"):
        cls.from_config("wall", dict(FLAP, bogus=1), tmp_path)


def test_wet_list_of_tags_total_force():
    """Several wet facet tags (the three wet sides of a flap): shared corner vertices appear
    once, and the reactions balance the total nodal force."""
    cfg = dict(FLAP, wet=[1, 2, 4], time={"scheme": "quasi_static"})
    p = FenicsxWallParticipant.from_config(cfg)
    m = p.start()[p.mesh_name]
    assert len(np.unique(np.round(m.points, 12), axis=0)) == m.size
    ny, nx = FLAP["mesh"]["ny"], FLAP["mesh"]["nx"]
    assert m.size == 2 * (ny + 1) + (nx + 1) - 2  # left + right sides + top, corners once
    f = np.zeros((m.size, 3)); f[:, 0] = 1.0
    d = p.solve(Window(1, 0.0, 0.01), {"Force": f})["Displacement"]
    assert d[:, 0].max() > 0
    with pytest.raises(ConfigError, match="wet"):
        FenicsxWallParticipant.from_config(dict(FLAP, wet=[1, "x"]))
