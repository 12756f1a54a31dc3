"""The observed order in dt of the coupled 1-D tube (coupler/reference/tube1d.py), and its
Richardson extrapolation: ``python -m coupler.reference.tube1d_order`` prints the table and
writes build/bench/tube1d_order.json.

The coupled solution u(dt) at a fixed time T is computed at dt, dt/2, dt/4 (and finer), each
window converged to a tight absolute tolerance, so that the difference between two runs is the
time-discretisation error. If u(dt) = u* + C dt^p + O(dt^(p+1)), the successive differences
d_k = |u(dt_k) - u(dt_k / 2)| (max norm over the cells) satisfy d_k / d_(k+1) -> 2^p, so

    p_k = log2(d_k / d_(k+1)),    C = d_k / (dt_k^p (1 - 2^-p)),
    u* ~ u(dt/2) + (u(dt/2) - u(dt)) / (2^p - 1)            (Richardson, L. F. Richardson,
                                                             Phil. Trans. R. Soc. A 210 (1911) 307)

(Roache, Verification and Validation in Computational Science and Engineering, 1998, ch. 5).
The pulse is the smooth sin^2 one and the pressure stabilisation uses a fixed dt_s, so that the
equations are the same at every dt (tube1d.py's docstring says why).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from .. import config as cfg
from ..case import build

CASE = """
title = "tube1d time order"
[run]
windows = {windows}
dt = {dt}
history = false
progress = false
[coupling]
scheme = "serial-implicit"
participants = ["fluid", "wall"]
max_iterations = 200
on_max_iterations = "error"
predictor = "{predictor}"
[[coupling.convergence]]
type = "absolute"
data = "displacement"
limit = {disp_limit}
[[coupling.convergence]]
type = "absolute"
data = "pressure"
limit = {p_limit}
[coupling.acceleration]
type = "iqn-ils"
initial_relaxation = 0.02
reuse = 8
[participants.fluid]
type = "tube1d.fluid"
n_cells = {n_cells}
time_scheme = "{fluid}"
pulse_shape = "sine2"
stabilisation_dt = {stab_dt}
[participants.wall]
type = "tube1d.wall"
n_cells = {n_cells}
rho_s = 1200.0
time_scheme = "{wall}"
[[data]]
name = "pressure"
from = "fluid"
to = "wall"
[[data]]
name = "displacement"
from = "wall"
to = "fluid"
"""

# Absolute coupling limits on the norms over the cells: the displacement is ~1e-4 m and the
# pressure ~1e3 Pa per cell, so these are ~1e-10 of the solution, 1e-4 of the smallest
# difference between two time steps measured here (~1e-6 m).
DISP_LIMIT, P_LIMIT = 1e-13, 1e-6


def tube_case(dt: float, end: float, fluid: str = "bdf2", wall: str = "newmark", n_cells: int = 100,
              stab_dt: float = 1e-4, predictor: str = "linear") -> cfg.CaseConfig:
    """The coupled tube at window size ``dt`` to ``end`` (a whole number of windows)."""
    windows = int(round(end / dt))
    if abs(windows * dt - end) > 1e-9 * end:
        raise ValueError(f"end = {end} is not a whole number of windows of {dt}")
    text = CASE.format(windows=windows, dt=repr(dt), n_cells=n_cells, fluid=fluid, wall=wall,
                       stab_dt=repr(stab_dt), disp_limit=DISP_LIMIT, p_limit=P_LIMIT,
                       predictor=predictor)
    return cfg.loads(text, "<tube1d time order>")


def displacement_at_end(dt: float, end: float, **kw) -> tuple[np.ndarray, float, float]:
    """The wall's radial displacement (m) per cell at ``end``, the iterations per window and
    the run's seconds."""
    run = build(tube_case(dt, end, **kw))
    t0 = time.perf_counter()
    run.execute()
    wall = run.participants["wall"]
    return wall.r_old - wall.r0, run.timing.total_iterations / len(run.timing.iterations), time.perf_counter() - t0


def observed_orders(solutions: list[np.ndarray]) -> tuple[list[float], list[float]]:
    """Successive differences d_k = max |u_k - u_(k+1)| of solutions at dt halved each time,
    and the observed orders p_k = log2(d_k / d_(k+1))."""
    diffs = [float(np.abs(a - b).max()) for a, b in zip(solutions[:-1], solutions[1:])]
    orders = [math.log2(a / b) for a, b in zip(diffs[:-1], diffs[1:])]
    return diffs, orders


def richardson(coarse: np.ndarray, fine: np.ndarray, p: float) -> np.ndarray:
    """u* ~ u(dt/2) + (u(dt/2) - u(dt)) / (2^p - 1)."""
    return fine + (fine - coarse) / (2.0**p - 1.0)


def study(dts: list[float], end: float, **kw) -> dict:
    """The solutions at every dt (halving), their differences, orders, the error constant C of
    the finest pair and the Richardson-extrapolated peak displacement."""
    sols, rows = [], []
    for dt in dts:
        u, iters, secs = displacement_at_end(dt, end, **kw)
        sols.append(u)
        rows.append({"dt": dt, "max_displacement": float(u.max()), "iters_per_window": iters, "seconds": secs})
    diffs, orders = observed_orders(sols)
    p = orders[-1]
    star = richardson(sols[-2], sols[-1], p)
    c = diffs[-1] / (dts[-2] ** p * (1.0 - 2.0**-p))
    for row, u in zip(rows, sols):
        row["error_vs_extrapolated"] = float(np.abs(u - star).max())
    return {"end": end, **kw, "rows": rows, "differences": diffs, "orders": orders, "order": p,
            "constant": c, "max_displacement_extrapolated": float(star.max())}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dt", type=float, nargs="+", default=[2e-4, 1e-4, 5e-5, 2.5e-5])
    ap.add_argument("--end", type=float, default=6e-3)
    ap.add_argument("--fluid", default="bdf2")
    ap.add_argument("--wall", default="newmark")
    ap.add_argument("--stab-dt", type=float, default=1e-4, help="0: the window size (dt-dependent)")
    ap.add_argument("--predictor", default="linear", choices=("constant", "linear", "quadratic"))
    ap.add_argument("--out", default="build/bench/tube1d_order.json")
    a = ap.parse_args(argv)
    res = study(a.dt, a.end, fluid=a.fluid, wall=a.wall, stab_dt=a.stab_dt, predictor=a.predictor)
    print(f"fluid {a.fluid}, wall {a.wall}, stabilisation_dt {a.stab_dt:g}, predictor {a.predictor}, "
          f"displacement at t = {a.end:g} s")
    print(f"{'dt':>10} {'max d [m]':>14} {'|d - d*|max':>12} {'it/window':>9} {'s':>6}")
    for r in res["rows"]:
        print(f"{r['dt']:10.3e} {r['max_displacement']:14.8e} {r['error_vs_extrapolated']:12.3e} "
              f"{r['iters_per_window']:9.2f} {r['seconds']:6.2f}")
    print("differences", " ".join(f"{d:.3e}" for d in res["differences"]))
    print("observed orders", " ".join(f"{p:.3f}" for p in res["orders"]),
          f"; C = {res['constant']:.4g} m/s^p; extrapolated max d {res['max_displacement_extrapolated']:.8e} m")
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(res, indent=2))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
