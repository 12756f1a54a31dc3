"""Reference problems of the wall solver (used by checks.py and the tests).

- layered thick cylinder (plane strain Lame, docs/references.md section 5),
- Turek & Hron (2006) CSM1 (steady SVK under gravity) and CSM3 (dynamic SVK under gravity),
  docs/references.md section 1,
- cost of a time step and of a re-solve for the flap (section 4) and the 3-D tube (section 2).
"""

from __future__ import annotations

import time

from .mpi import MPI

import numpy as np
import ufl
from dolfinx import fem

from coupler.series import periodic_stats

from .lame import lame_layers
from .materials import Material, layer_moduli
from .meshes import INNER, INTERFACE0, LEFT, SYM_X, SYM_Y, ring_mesh, rectangle_mesh
from .solver import WallSolver

TWO_LAYER = {"radii": [5e-3, 5.5e-3, 6e-3], "E": [1e6, 0.3e6], "nu": [0.45, 0.3], "p": 1000.0,
             "ref": {"p_interface": 172.660, "sigma_theta_a": 8534.1, "u_a": 3.7292e-5}}


def seed_three_layer(lumen_radius: float = 0.010, p: float = 1000.0) -> dict:
    """Seed 001's three-layer wall (intima/media/adventitia 1/6/3 of 0.002 m, Eqs. 33-35)."""
    Ei, Em, Ea = layer_moduli(lumen_radius=lumen_radius)
    t = 0.002
    radii = np.cumsum([lumen_radius, t / 10, 6 * t / 10, 3 * t / 10]).tolist()
    return {"radii": radii, "E": [Ei, Em, Ea], "nu": [0.45] * 3, "p": p}


def fe_layered_cylinder(case: dict, n: int, degree: int = 2, n_circ: int | None = None) -> dict:
    """FE plane-strain quarter cylinder with ``n`` elements through the thinnest layer (others
    proportionally); returns u_r(a) and the interface pressures, the latter as variationally
    consistent reactions: q_k |Gamma_k| = int_{r > r_k} sigma : grad(w) dx with
    w = phi(r) e_r, phi = 1 at r_k and 0 at the outer radius."""
    radii = case["radii"]
    th = np.diff(radii)
    n_rad = [max(1, int(round(n * t / th.min()))) for t in th]
    if n_circ is None:
        n_circ = 8 * n
    wall = ring_mesh(radii, n_circ=n_circ, n_rad=n_rad, order=2 if degree > 1 else 1)
    mats = {k + 1: Material(E, nu) for k, (E, nu) in enumerate(zip(case["E"], case["nu"]))}
    s = WallSolver(wall, mats, model="linear", degree=degree, scheme={"kind": "quasi_static"},
                   fix={SYM_X: [1], SYM_Y: [0]}, pressure_tags=[INNER])
    s.pressure.value = case["p"]
    s.solve()
    u_a = s.eval_point(s.u, [radii[0], 0.0])[0]
    msh = wall.mesh
    dx = ufl.Measure("dx", domain=msh, subdomain_data=wall.cell_tags)
    ds = ufl.Measure("dS", domain=msh, subdomain_data=wall.facet_tags)
    sig = s.first_pk(s.u)
    q = []
    for k in range(1, len(radii) - 1):
        rk, rN = radii[k], radii[-1]
        w = fem.Function(s.V)
        w.interpolate(lambda x: (lambda r: np.vstack([np.clip((rN - r) / (rN - rk), 0, 1) * x[0] / r,
                                                      np.clip((rN - r) / (rN - rk), 0, 1) * x[1] / r]))(
                                                          np.sqrt(x[0] ** 2 + x[1] ** 2)))
        outer = tuple(range(k + 1, len(radii)))
        num = fem.assemble_scalar(fem.form(ufl.inner(sig, ufl.grad(w)) * dx(outer)))
        length = fem.assemble_scalar(fem.form(1.0 * ds(INTERFACE0 + k - 1)))
        num, length = (msh.comm.allreduce(v, op=MPI.SUM) for v in (num, length))
        q.append(num / length)
    ndofs = s.V.dofmap.index_map.size_global * s.V.dofmap.index_map_bs
    return {"u_a": float(u_a), "p_interface": q, "h": float(th.min() / n), "ndofs": int(ndofs)}


def lame_study(case: dict, ns=(2, 4, 8), degree: int = 2) -> dict:
    """Relative errors of u_r(a) and the interface pressures against the analytic N-layer Lame
    solution at three mesh sizes, and the observed order of the worst of them."""
    ref = lame_layers(case["radii"], case["E"], case["nu"], case["p"])
    rows = []
    for n in ns:
        fe = fe_layered_cylinder(case, n, degree)
        eu = abs(fe["u_a"] / ref.u_r(case["radii"][0]) - 1)
        ep = [abs(q / qr - 1) for q, qr in zip(fe["p_interface"], ref.interface_pressures)]
        rows.append({"n": n, "h": fe["h"], "ndofs": fe["ndofs"], "err_u_a": eu, "err_p_interface": ep,
                     "err": max([eu] + ep)})
    e = np.array([r["err"] for r in rows])
    h = np.array([r["h"] for r in rows])
    order = float(np.log(e[-2] / e[-1]) / np.log(h[-2] / h[-1]))
    return {"rows": rows, "order": order, "err": float(e[-1]),
            "analytic": {"u_a": float(ref.u_r(case["radii"][0])),
                         "p_interface": ref.interface_pressures.tolist(),
                         "sigma_theta_a": float(ref.sigma_theta(case["radii"][0]))}}


# -- Turek-Hron CSM ------------------------------------------------------------------------------
FLAG = {"x0": (0.24899, 0.19), "x1": (0.6, 0.21), "A": (0.6, 0.2), "mu": 0.5e6, "nu": 0.4, "rho": 1000.0,
        "g": 2.0}


def flag_solver(nx: int, ny: int, *, dynamic: bool, dt: float = 0.005, degree: int = 2,
                comm=MPI.COMM_WORLD) -> WallSolver:
    """The elastic flag alone, [0.24899, 0.6] x [0.19, 0.21], clamped on its left edge (the
    standard CSM modelling; the flag's root on the cylinder arc is replaced by the straight
    edge x = 0.24899), SVK, plane strain, gravity 2 m/s^2 downwards."""
    wall = rectangle_mesh(FLAG["x0"], FLAG["x1"], nx, ny, comm=comm)
    mat = Material.from_mu(FLAG["mu"], FLAG["nu"], FLAG["rho"])
    scheme = {"kind": "newmark", "beta": 0.25, "gamma": 0.5} if dynamic else {"kind": "quasi_static"}
    return WallSolver(wall, {1: mat}, model="svk", degree=degree, scheme=scheme, dt=dt,
                      clamp=[LEFT], gravity=[0.0, -FLAG["g"]], newton_rtol=1e-11)


def csm1(nx: int = 40, ny: int = 4, degree: int = 2, load_steps: int = 4) -> dict:
    s = flag_solver(nx, ny, dynamic=False, degree=degree)
    its = 0
    for k in range(1, load_steps + 1):
        s.gravity.value = np.array([0.0, -FLAG["g"] * k / load_steps])
        its += s.solve()
        s.accept()
    uA = s.eval_point(s.u, FLAG["A"]) * 1e3
    return {"ux_mm": float(uA[0]), "uy_mm": float(uA[1]), "newton_its": its,
            "ndofs": int(s.V.dofmap.index_map.size_global * 2)}


def period_stats(t, y) -> dict:
    """Mean, amplitude and frequency of y(t) over its last full period, refined extremes
    (:func:`coupler.series.periodic_stats`, docs/references.md section 1 convention); an error
    when the series has no full period."""
    st = periodic_stats(t, y, average=1, skip_first=False, refine=True)
    if st["frequency"] is None:
        raise ValueError("fewer than two upward mid-level crossings in the series")
    return st


def csm3(nx: int = 40, ny: int = 4, dt: float = 0.005, periods: float = 10.0, degree: int = 2) -> dict:
    """CSM3 from rest under suddenly applied gravity, average-acceleration Newmark; uy(A)
    statistics over the last full period and the relative drift of the total energy
    kinetic + strain - work of gravity, relative to the largest gravity work."""
    s = flag_solver(nx, ny, dynamic=True, dt=dt, degree=degree)
    s.initial_acceleration()
    T = periods / 1.0995 + 0.05
    n = int(np.ceil(T / dt))
    ts, ux, uy, etot, work = [0.0], [0.0], [0.0], [0.0], [0.0]
    t0 = time.perf_counter()
    its = 0
    for k in range(1, n + 1):
        its += s.step()
        e = s.energies()
        ts.append(k * dt)
        uA = s.eval_point(s.u_n, FLAG["A"]) * 1e3
        ux.append(uA[0])
        uy.append(uA[1])
        etot.append(e["kinetic"] + e["strain"] - e["gravity_work"])
        work.append(e["gravity_work"])
    wall = time.perf_counter() - t0
    ts, uy, etot = np.array(ts), np.array(uy), np.array(etot)
    st = period_stats(ts, uy)
    sx = period_stats(ts, np.array(ux))
    scale = max(abs(np.array(work)).max(), 1e-300)
    return {"uy_mean_mm": st["mean"], "uy_amp_mm": st["amplitude"], "freq_hz": st["frequency"],
            "ux_mean_mm": sx["mean"], "ux_amp_mm": sx["amplitude"], "ux_freq_hz": sx["frequency"],
            "energy_drift": float((etot[-1] - etot[0]) / scale),
            "energy_max_dev": float(np.abs(etot - etot[0]).max() / scale),
            "steps": n, "dt": dt, "newton_its_per_step": its / n, "wall_s": wall,
            "series": (ts, uy, etot)}


# -- cost ------------------------------------------------------------------------------------------
def cost(kind: str, n_rep: int = 20, comm=MPI.COMM_WORLD) -> dict:
    """Seconds per time step (new load, solve, accept) and per re-solve (restore, new load,
    solve) through the participant, for the linear flap (2-D) or the 3-D tube wall."""
    from coupler.participant import Window
    from .participant import FenicsxWallParticipant
    if kind == "flap":
        cfg = {"mesh": {"kind": "rectangle", "x0": [-0.05, 0.0], "x1": [0.05, 1.0], "nx": 6, "ny": 60},
               "materials": {"1": {"E": 4e6, "nu": 0.3, "rho": 3000.0}}, "wet": 2, "clamp": [3],
               "dt": 0.01, "degree": 2}
        # wet: the right side (tag 2); a flap's other sides would be added in a case's mesh
    else:
        cfg = {"mesh": {"kind": "ring", "radii": [0.005, 0.006], "n_circ": 8, "n_rad": 2, "sector": "full",
                        "length": 0.05, "n_axial": 40, "order": 2},
               "materials": {"1": {"E": 3e5, "nu": 0.3, "rho": 1200.0}}, "wet": 1, "clamp": [5, 6],
               "dt": 1e-4, "degree": 2}
    p = FenicsxWallParticipant.from_config(cfg)
    m = p.start()[p.mesh_name]
    rng = np.random.default_rng(0)
    n = m.size
    dt = cfg["dt"]
    # warm-up (first factorisation)
    f = rng.standard_normal((n, 3)) * 1e-3
    t_first = time.perf_counter()
    p.save_state(); p.solve(Window(1, 0.0, dt), {"Force": f}); p.accept(Window(1, 0.0, dt))
    t_first = time.perf_counter() - t_first
    comm.barrier()
    t0 = time.perf_counter()
    for k in range(n_rep):
        w = Window(k + 2, (k + 1) * dt, dt)
        p.save_state()
        p.solve(w, {"Force": rng.standard_normal((n, 3)) * 1e-3})
        p.accept(w)
    comm.barrier()
    step = (time.perf_counter() - t0) / n_rep
    w = Window(n_rep + 2, (n_rep + 1) * dt, dt)
    p.save_state()
    t0 = time.perf_counter()
    for k in range(n_rep):
        p.restore_state()
        p.solve(w, {"Force": rng.standard_normal((n, 3)) * 1e-3})
    comm.barrier()
    resolve = (time.perf_counter() - t0) / n_rep
    ndofs = p.solver.V.dofmap.index_map.size_global * p.solver.V.dofmap.index_map_bs
    p.finish()
    return {"step_s": step, "resolve_s": resolve, "first_step_s": t_first, "ndofs": int(ndofs),
            "n_interface": int(n), "ranks": comm.size}


def tube_static(n_circ: int = 4, n_rad: int = 2, n_axial: int = 10, degree: int = 2) -> dict:
    """3-D quarter tube wall (docs/references.md section 2: r 0.005, wall 0.001, E 3e5, nu 0.3)
    under the 1333.2 Pa inner pressure with axially fixed ends (plane strain): inner radial
    displacement against the Lame value 0.1208 mm."""
    from .meshes import INLET, OUTLET
    a, b, L, p = 0.005, 0.006, 0.05, 1333.2
    wall = ring_mesh([a, b], n_circ=n_circ, n_rad=n_rad, sector="quarter", length=L, n_axial=n_axial,
                     order=2 if degree > 1 else 1)
    s = WallSolver(wall, {1: Material(3e5, 0.3, 1200.0)}, model="linear", degree=degree,
                   scheme={"kind": "quasi_static"}, fix={SYM_X: [1], SYM_Y: [0], INLET: [2], OUTLET: [2]},
                   pressure_tags=[INNER])
    s.pressure.value = p
    s.solve()
    ur = float(s.eval_point(s.u, [a, 0.0, L / 2])[0])
    ref = float(lame_layers([a, b], [3e5], [0.3], p).u_r(a))
    return {"ur_mm": ur * 1e3, "ref_mm": ref * 1e3, "rel_err": abs(ur / ref - 1),
            "ndofs": int(s.V.dofmap.index_map.size_global * 3)}


def flap_frequency(scheme: dict | None = None, nx: int = 6, ny: int = 60, dt: float = 0.01,
                   periods: float = 3.2) -> dict:
    """First bending frequency of the perpendicular flap (docs/references.md section 4: 0.1 x 1,
    E 4e6, nu 0.3, rho 3000, clamped at its foot), linear, from the free oscillation of the tip
    after a suddenly applied uniform sideways body load. Reference: Euler-Bernoulli cantilever
    with the plane-strain modulus, f1 = 1.8751^2 / (2 pi) sqrt(E' I / (rho A L^4)) (shear and
    rotary inertia lower the true value by about 1 % at t / L = 0.1)."""
    from .meshes import BOTTOM
    E, nu, rho, t, L = 4e6, 0.3, 3000.0, 0.1, 1.0
    wall = rectangle_mesh((-t / 2, 0.0), (t / 2, L), nx, ny)
    s = WallSolver(wall, {1: Material(E, nu, rho)}, model="linear", degree=2,
                   scheme=scheme or {"kind": "newmark"}, dt=dt, clamp=[BOTTOM], gravity=[1.0, 0.0])
    s.initial_acceleration()
    n = int(np.ceil(periods / 0.618 / dt))
    ts, ux = [0.0], [0.0]
    for k in range(1, n + 1):
        s.step()
        ts.append(k * dt)
        ux.append(s.eval_point(s.u_n, (0.0, L))[0])
    st = period_stats(np.array(ts), np.array(ux))
    Ep = E / (1 - nu**2)
    f_eb = 1.8751**2 / (2 * np.pi) * np.sqrt(Ep * t**3 / 12 / (rho * t * L**4))
    return {"f1_hz": st["frequency"], "f1_euler_bernoulli_hz": float(f_eb), "rel_diff": st["frequency"] / f_eb - 1}
