"""``python -m coupler.checks``: the coupler's measured evidence (table + build/checks/coupler.json).

Every number is computed here, now:

* iqnils_linear_n / iqnils_linear_iterations: x = A x + b, n = 20, A random with spectral radius
  > 1 (plain iteration diverges); IQN-ILS without filter and without reuse; iterations = number
  of quasi-Newton updates after which ||x_k - x*|| <= 1e-10 ||x*|| (theory: <= n + 1).
* 1-D tube (docs/references.md section 3, dynamic wall rho_s = 1200, dt = 1e-4, 100 windows, relative
  measures 1e-6 on displacement and pressure, linear predictor): serial-explicit divergence;
  constant relaxation with the largest stable omega of a scan; Aitken; IQN-ILS; mean
  iterations per window; a tolerance study (iterations and pressure error against a 1e-10
  reference for IQN-ILS); Aitken and IQN-ILS at dt = 1e-3 and 1e-5; and the quasi-static wall
  (rho_s = 0: many more unstable Gauss-Seidel modes) with Aitken and IQN-ILS (information).
* rbf_linear_err: max error of RBF (TPS, Wendland C2 and local RBF, with linear polynomial) on a
  linear field between non-matching clouds on a cylinder; rbf_order: observed order (TPS) on a
  smooth field as both clouds are refined; conservative_force_err: relative error of the total
  force through conservative mappings (NN, Wendland, TPS, local RBF).
* overhead_ms_1e4: coupler time (mapping + acceleration + convergence) per iteration of a
  serial-implicit IQN-ILS run with rbf-local mappings on 1e4 + 1e4 non-matching cylinder
  points; overhead_ms_1e4_wendland the same with Wendland C2 (information).
"""

from __future__ import annotations

import os

# the coupler's dense work is small: multi-threaded BLAS only adds thread contention with the
# participants (and with other jobs on the machine). Set before numpy is imported.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from . import config as cfg
from .case import build
from .observers import Observer, Timing
from .plugins import create
from .schemes.base import CouplingError

TUBE_CASE = """
title = "tube1d check"
[run]
windows = {windows}
dt = {dt}
history = false
progress = false
[coupling]
scheme = "{scheme}"
participants = ["fluid", "wall"]
max_iterations = {max_iterations}
on_max_iterations = "error"
predictor = "{predictor}"
{convergence}
{acceleration}
[participants.fluid]
type = "tube1d.fluid"
n_cells = {n_cells}
[participants.wall]
type = "tube1d.wall"
n_cells = {n_cells}
rho_s = {rho_s}
[[data]]
name = "pressure"
from = "fluid"
to = "wall"
[[data]]
name = "displacement"
from = "wall"
to = "fluid"
"""


def tube_case(scheme="serial-implicit", acceleration: dict | None = None, windows=100, dt=1e-4,
              tol=1e-6, max_iterations=100, predictor="linear", rho_s=1200.0, n_cells=100) -> cfg.CaseConfig:
    conv = "" if "explicit" in scheme else "\n".join(
        f'[[coupling.convergence]]\ntype = "relative"\ndata = "{d}"\nlimit = {tol}' for d in ("displacement", "pressure")
    )
    acc = ""
    if acceleration:
        acc = "[coupling.acceleration]\n" + "\n".join(f"{k} = {json.dumps(v)}" for k, v in acceleration.items())
    text = TUBE_CASE.format(windows=windows, dt=dt, scheme=scheme, max_iterations=max_iterations,
                            predictor=predictor, convergence=conv, acceleration=acc, rho_s=rho_s, n_cells=n_cells)
    return cfg.loads(text, "<tube1d check>")


def run_tube(**kw):
    run = build(tube_case(**kw))
    t0 = time.perf_counter()
    run.execute()
    return run, time.perf_counter() - t0


class Accepted(Observer):
    """``measure(scheme)`` after every accepted window, in ``values``."""

    def __init__(self, measure):
        self.measure, self.values = measure, []

    def window_accepted(self, scheme, window, record):
        self.values.append(self.measure(scheme))


# -- individual checks ----------------------------------------------------------------------------
def iqnils_linear(n=20, seed=1):
    rng = np.random.default_rng(seed)
    A = 2.0 * rng.standard_normal((n, n)) / math.sqrt(n)
    b = rng.standard_normal(n)
    rho = float(np.abs(np.linalg.eigvals(A)).max())
    x_star = np.linalg.solve(np.eye(n) - A, b)
    acc = create("acceleration", "iqn-ils", initial_relaxation=0.1, reuse=0, filter="none", max_columns=10 * n)
    acc.new_window()
    x = np.zeros(n)
    for k in range(0, 5 * n):
        if np.linalg.norm(x - x_star) <= 1e-10 * np.linalg.norm(x_star):
            return {"n": n, "iterations": k, "spectral_radius": rho}
        r = (A @ x + b) - x
        x = x + acc.update(r, x)
    return {"n": n, "iterations": None, "spectral_radius": rho}


def tube_tolerance_study(tols=(1e-2, 1e-3, 1e-4, 1e-6), ref_tol=1e-10):
    """Cost against error: IQN-ILS on the tube at several relative tolerances; error = max over
    windows of the mid-tube pressure difference to a run converged to ``ref_tol``, relative to
    the pulse amplitude."""
    def series(tol):
        run = build(tube_case(acceleration={"type": "iqn-ils", "initial_relaxation": 0.02}, tol=tol))
        pressure = Accepted(lambda scheme: scheme.participants["fluid"].p_old.copy())
        run.scheme.observers.append(pressure)
        t0 = time.perf_counter()
        run.execute()
        return np.array(pressure.values), float(np.mean(run.timing.iterations)), time.perf_counter() - t0

    ref, _, _ = series(ref_tol)
    rows = []
    for tol in tols:
        p, it, wall = series(tol)
        rows.append({"tol": tol, "iters": it, "wall_s": wall, "p_err": float(np.abs(p - ref).max() / 1333.2)})
    return rows


def tube_explicit():
    """Serial-explicit (loose) coupling of the tube: record max |displacement| per accepted
    window until it breaks down (a participant fails) or the 100 windows end."""
    run = build(tube_case(scheme="serial-explicit"))
    wall = run.participants["wall"]
    accepted = Accepted(lambda scheme: float(np.abs(wall.r - wall.r0).max()))
    run.scheme.observers.append(accepted)
    growth = accepted.values
    static = 0.005 * 1333.2 / (2 * 1000 * 30.0)  # quasi-static displacement under the pulse
    try:
        run.execute()
        failed = None
    except CouplingError as exc:
        failed = str(exc)[:160]
    grew = failed is not None or (not np.all(np.isfinite(growth))) or max(growth) > 10 * static
    return {"diverged": bool(grew), "failure": failed, "windows_accepted": len(growth),
            "max_disp_per_window": growth, "static_disp": static}


def tube_constant(omegas=(0.1, 0.08, 0.07, 0.06, 0.055, 0.05, 0.045, 0.04, 0.03, 0.02, 0.01), scan_windows=5):
    tried = {}
    for om in omegas:
        try:
            run_tube(acceleration={"type": "constant", "omega": om}, windows=scan_windows, max_iterations=3000)
        except CouplingError as exc:
            tried[om] = "unstable"
            continue
        try:
            run, wall = run_tube(acceleration={"type": "constant", "omega": om}, max_iterations=3000)
        except CouplingError:
            tried[om] = "unstable later"
            continue
        tried[om] = "stable"
        return {"omega": om, "iters": float(np.mean(run.timing.iterations)), "wall_s": wall, "scan": tried}
    return {"omega": None, "iters": None, "scan": tried}


def tube_accelerated(acc: dict):
    run, wall = run_tube(acceleration=acc)
    fl = run.participants["fluid"]
    return {"iters": float(np.mean(run.timing.iterations)), "wall_s": wall, "fluid_solves": fl.solves}


def _cylinders():
    from .reference.synthetic import cylinder_cloud

    s, _ = cylinder_cloud(24, 30, shift=0.0)
    t, _ = cylinder_cloud(31, 23, shift=0.37)
    return s, t


def rbf_linear():
    s, t = _cylinders()
    f = lambda p: 1.0 + 200.0 * p[:, 0] - 300.0 * p[:, 1] + 50.0 * p[:, 2]
    errs = {}
    for typ, kw in (("rbf-thin-plate-spline", {}), ("rbf-wendland-c2", {"support_radius": 0.006}), ("rbf-local", {})):
        m = create("mapping", typ, **kw).build(s, t, "consistent")
        errs[typ] = float(np.abs(m.map(f(s)) - f(t)).max() / np.abs(f(t)).max())
    return errs


def rbf_order(ns=(10, 20, 40), seed=3, typ="rbf-thin-plate-spline"):
    """Max error on the targets in the interior [0.25, 0.75]^2 (boundary effects of RBF
    interpolation lower the order near the edge of the cloud; the full-cloud error is
    reported as well)."""
    rng = np.random.default_rng(seed)
    f = lambda p: np.sin(2.0 * p[:, 0]) * np.cos(3.0 * p[:, 1]) + p[:, 0] ** 2
    hs, es, ef = [], [], []
    for n in ns:
        g = (np.arange(n) + 0.5) / n
        X, Y = np.meshgrid(g, g, indexing="ij")
        src = np.column_stack([X.ravel(), Y.ravel(), np.zeros(n * n)])
        src[:, :2] += (rng.random((n * n, 2)) - 0.5) * 0.3 / n
        m_t = int(round(1.3 * n))
        gt = (np.arange(m_t) + 0.5) / m_t
        Xt, Yt = np.meshgrid(gt, gt, indexing="ij")
        tgt = np.column_stack([Xt.ravel(), Yt.ravel(), np.zeros(m_t * m_t)])
        m = create("mapping", typ).build(src, tgt, "consistent")
        e = np.abs(m.map(f(src)) - f(tgt))
        inner = np.all((tgt[:, :2] >= 0.25) & (tgt[:, :2] <= 0.75), axis=1)
        es.append(float(e[inner].max()))
        ef.append(float(e.max()))
        hs.append(1.0 / n)
    order = lambda err: [math.log(err[i] / err[i + 1]) / math.log(hs[i] / hs[i + 1]) for i in range(len(err) - 1)]
    return {"type": typ, "h": hs, "err_interior": es, "err_full": ef, "orders": order(es), "orders_full": order(ef)}


def conservative():
    s, t = _cylinders()
    rng = np.random.default_rng(5)
    F = rng.standard_normal((len(s), 3)) + np.array([1.0, -2.0, 0.5])
    errs = {}
    for typ, kw in (("nearest-neighbour", {}), ("rbf-wendland-c2", {"support_radius": 0.006}),
                    ("rbf-thin-plate-spline", {}), ("rbf-local", {})):
        m = create("mapping", typ, **kw).build(s, t, "conservative")
        out = m.map(F)
        errs[typ] = float(np.abs(out.sum(axis=0) - F.sum(axis=0)).max() / np.abs(F.sum(axis=0)).max())
    return errs


def overhead_1e4(windows=10, mapping="rbf-local"):
    from .acceleration.wrapper import AcceleratedData
    from .convergence.criteria import Criteria
    from .reference.synthetic import SyntheticFluid, SyntheticSolid, cylinder_cloud
    from .schemes.base import CoupledData
    from .schemes.serial_implicit import SerialImplicit

    pf, af = cylinder_cloud(100, 100)             # 1e4 fluid faces
    ps, as_ = cylinder_cloud(80, 125, shift=0.3)  # 1e4 solid nodes, non-matching
    fluid = SyntheticFluid(pf, af, f0=1.0, added_mass=4.0)
    solid = SyntheticSolid(ps, as_, compliance=1.0)
    parts = {"fluid": fluid, "solid": solid}
    meshes = {k: p.start() for k, p in parts.items()}
    t0 = time.perf_counter()
    kw = {"support_radius": 3.5 * 2 * np.pi * 0.005 / 80} if mapping == "rbf-wendland-c2" else {}
    m_d = create("mapping", mapping, **kw).build(meshes["solid"]["nodes"], meshes["fluid"]["faces"], "consistent")
    m_f = create("mapping", mapping, **kw).build(meshes["fluid"]["faces"], meshes["solid"]["nodes"], "conservative")
    t_build = time.perf_counter() - t0
    data = [CoupledData("force", "fluid", "solid", m_f, (len(pf), 3)),
            CoupledData("displacement", "solid", "fluid", m_d, (len(ps), 3))]
    acc = AcceleratedData(create("acceleration", "iqn-ils", initial_relaxation=0.1, reuse=8), ["displacement"],
                          {"displacement": (len(ps), 3)}, "none")
    crit = Criteria([create("convergence", "relative", data="displacement", limit=1e-8)])
    sch = SerialImplicit(parts, data, order=["fluid", "solid"], criteria=crit, accelerator=acc,
                         predictor=create("predictors", "linear"), max_iterations=100, observers=[Timing()])
    timing, = sch.run(windows, 1e-3)
    d = sch.data["displacement"].value
    n_it = timing.total_iterations
    return {
        "mapping": mapping,
        "ms_per_iteration": 1e3 * timing.coupler / n_it,
        "mapping_ms": 1e3 * timing.mapping / n_it,
        "acceleration_ms": 1e3 * timing.acceleration / n_it,
        "build_s": t_build,
        "iterations": n_it / windows,
        "fixed_point_err": float(np.abs(d - 1.0 / 5.0).max() / 0.2),
    }


# -- the table ----------------------------------------------------------------------------------
class Table:
    """The printed table: one row per measured value, its goal, ok or FAIL."""

    def __init__(self):
        self.rows = []

    def row(self, name, value, goal, ok) -> None:
        self.rows.append((name, value, goal, "ok" if ok else "FAIL"))
        print(f"  {name:28s} {str(value):>28s}   {goal:24s} {'ok' if ok else 'FAIL'}", flush=True)

    @property
    def all_ok(self) -> bool:
        return all(r[3] == "ok" for r in self.rows)


def check_iqnils_linear(res: dict, row) -> None:
    lin = iqnils_linear()
    res["iqnils_linear_n"] = lin["n"]
    res["iqnils_linear_iterations"] = lin["iterations"]
    res["iqnils_linear_spectral_radius"] = lin["spectral_radius"]
    row("iqnils_linear_iterations", f"{lin['iterations']} (n={lin['n']}, rho={lin['spectral_radius']:.2f})",
        f"<= n+1 = {lin['n'] + 1}", lin["iterations"] is not None and lin["iterations"] <= lin["n"] + 1)


def check_tube_accelerators(res: dict, row) -> None:
    """Explicit coupling diverges; Aitken, IQN-ILS and IQN-IMVJ on the tube."""
    ex = tube_explicit()
    res["explicit_diverged"] = ex["diverged"]
    res["explicit_detail"] = ex
    row("explicit_diverged", str(ex["diverged"]), "true", ex["diverged"])

    ait = tube_accelerated({"type": "aitken", "initial_relaxation": 0.02})
    res["tube1d_iters_aitken"] = ait["iters"]
    row("tube1d_iters_aitken", f"{ait['iters']:.2f}", "converges", True)

    iqn = tube_accelerated({"type": "iqn-ils", "initial_relaxation": 0.02, "reuse": 8, "filter": "QR2", "filter_limit": 1e-2})
    res["tube1d_iters_iqnils"] = iqn["iters"]
    row("tube1d_iters_iqnils", f"{iqn['iters']:.2f}", f"<= aitken/3 = {ait['iters'] / 3:.2f}", iqn["iters"] <= ait["iters"] / 3)

    imvj = tube_accelerated({"type": "iqn-imvj", "initial_relaxation": 0.02, "filter": "QR2", "filter_limit": 1e-2})
    res["tube1d_iters_iqnimvj"] = imvj["iters"]
    row("tube1d_iters_iqnimvj", f"{imvj['iters']:.2f}", "(information)", True)


def check_tube_conditions(res: dict, row) -> None:
    """Aitken and IQN-ILS on the quasi-static wall and at other window sizes (information)."""
    qs = {}
    for name, acc in (("aitken", {"type": "aitken", "initial_relaxation": 0.001}),
                      ("iqnils", {"type": "iqn-ils", "initial_relaxation": 0.001})):
        run, _ = run_tube(acceleration=acc, rho_s=0.0, max_iterations=500)
        qs[name] = float(np.mean(run.timing.iterations))
    res["tube1d_quasistatic_wall"] = qs
    row("quasi-static wall aitken/iqn", f"{qs['aitken']:.2f} / {qs['iqnils']:.2f}", "(information)", True)

    sweep = []
    for dt in (1e-3, 1e-5):
        entry = {"dt": dt}
        for name, acc in (("aitken", {"type": "aitken", "initial_relaxation": 0.02}),
                          ("iqnils", {"type": "iqn-ils", "initial_relaxation": 0.02})):
            run, _ = run_tube(acceleration=acc, dt=dt, max_iterations=500)
            entry[name] = float(np.mean(run.timing.iterations))
        sweep.append(entry)
        row(f"dt {dt:.0e}: aitken / iqn", f"{entry['aitken']:.2f} / {entry['iqnils']:.2f}", "(information)", True)
    res["tube1d_dt_sweep"] = sweep


def check_tube_cost(res: dict, row) -> None:
    """Cost against error (tolerance study) and the largest stable constant relaxation."""
    study = tube_tolerance_study()
    res["tube1d_tolerance_study"] = study
    for r in study:
        row(f"tol {r['tol']:.0e}: iters / p err", f"{r['iters']:.2f} / {r['p_err']:.1e}", "(cost vs error)", True)

    const = tube_constant()
    res["tube1d_omega_constant"] = const["omega"]
    res["tube1d_iters_constant"] = const["iters"]
    res["tube1d_constant_scan"] = {str(k): v for k, v in const["scan"].items()}
    row("tube1d_iters_constant", f"{const['iters']:.1f} (omega={const['omega']})" if const["iters"] else "none stable",
        "largest stable omega", const["iters"] is not None)


def check_mappings(res: dict, row) -> None:
    lerr = rbf_linear()
    res["rbf_linear_err"] = max(lerr.values())
    res["rbf_linear_err_by_type"] = lerr
    row("rbf_linear_err", f"{res['rbf_linear_err']:.2e}", "<= 1e-10", res["rbf_linear_err"] <= 1e-10)

    order = rbf_order()
    res["rbf_order"] = order["orders"][-1]
    res["rbf_order_detail"] = order
    row("rbf_order (TPS, interior)", f"{res['rbf_order']:.2f}", "observed (>= 1.5)", res["rbf_order"] >= 1.5)
    order_l = rbf_order(typ="rbf-local")
    res["rbf_order_local"] = order_l["orders"][-1]
    res["rbf_order_local_detail"] = order_l
    row("rbf_order (local TPS)", f"{res['rbf_order_local']:.2f}", "observed", True)

    cons = conservative()
    res["conservative_force_err"] = max(cons.values())
    res["conservative_force_err_by_type"] = cons
    row("conservative_force_err", f"{res['conservative_force_err']:.2e}", "<= 1e-12", res["conservative_force_err"] <= 1e-12)


def check_overhead(res: dict, row) -> None:
    ov = overhead_1e4()
    res["overhead_ms_1e4"] = ov["ms_per_iteration"]
    res["overhead_detail_1e4"] = ov
    row("overhead_ms_1e4 (rbf-local)", f"{ov['ms_per_iteration']:.2f} ms", "goal < 10 ms", ov["ms_per_iteration"] < 10.0)
    ovw = overhead_1e4(mapping="rbf-wendland-c2")
    res["overhead_ms_1e4_wendland"] = ovw["ms_per_iteration"]
    res["overhead_detail_1e4_wendland"] = ovw
    row("overhead_ms_1e4 (wendland)", f"{ovw['ms_per_iteration']:.2f} ms", "(information)", True)


CHECKS = (check_iqnils_linear, check_tube_accelerators, check_tube_conditions, check_tube_cost,
          check_mappings, check_overhead)


def main(argv=None) -> int:
    out_dir = Path(__file__).resolve().parents[1] / "build" / "checks"  # the repository's build/
    out_dir.mkdir(parents=True, exist_ok=True)
    t_all = time.perf_counter()
    res: dict = {}
    table = Table()
    print("coupler checks (measured now)")
    for check in CHECKS:
        check(res, table.row)
    res["wall_time_s"] = time.perf_counter() - t_all
    res["all_ok"] = table.all_ok
    (out_dir / "coupler.json").write_text(json.dumps(res, indent=2, default=float))
    print(f"wrote {out_dir / 'coupler.json'} ({res['wall_time_s']:.1f} s)")
    return 0 if res["all_ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
