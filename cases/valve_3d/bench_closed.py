"""Flow through the closed 3-D valve, measured with the leaflet held shut.

    python -m cases.valve_3d.bench_closed            # Stokes density study + Navier-Stokes at -400 Pa
    python -m cases.valve_3d.bench_closed --per-side 1 2   # fewer densities

The moving valve of bench.py, with Taylor-Hood, never seals (docs/valve.md): its orifice stops
at 3-4 % of the valve area with a large backflow. This study measures the leak of the
fictitious-domain method itself, with the leaflet held shut, against the control-point density
and the fluid pair. The leaflet is held in its stress-free closed configuration (params.py: the
cone whose free edge lies in the contact plane; the whole cross-section is covered except the
central hole rho < 0.05 r, 1.13 mm^2 or 0.25 % of the valve area), every leaflet dof is
Dirichlet (v_s = 0), and the reversed diastolic pressure
difference drives the fluid. Then every bit of backflow either passes the hole or slips
*through* the leaflet between the control points (seed 000, section 2: the multiplier spacing
against the fluid mesh size), and the second part is what a denser set of control points closes.
This is the 3-D counterpart of the 2-D closed-valve study (cases/valve_2d/bench.py,
``closed_valve_leakage``).

Two measurements, both on the paper_size sinus mesh of the bench:
- Stokes (rho_f = 0), dp = -400 Pa, per density and fluid pair: the backflow as a fraction of
  the Stokes backflow through the same wedge without a leaflet (``open_wedge_backflow``), and
  its split into the part through the leaflet (int v_f . n over the ventricular face, 3 x 3 Gauss
  points per face, as sampling.Leakage), the part through the hole (HoleFlux) and what the two
  surface integrals leave unaccounted. Stokes is linear, so these
  fractions do not depend on dp.
- Navier-Stokes (rho_f = 1000) under the held dp = -400 Pa (the bench's end-systolic value),
  to the steady state (``navier_stokes_held``): the physical backflow through the shut valve,
  against the moving valve's (Taylor-Hood 127 ml/s; Crouzeix-Raviart 20 ml/s at its closest).

Writes build/bench/valve3d_closed.json.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from cases import runner
from solid_fenicsx.valve.coupling import ComponentDofs, PointLocator, evaluation_matrix

from . import params as P
from .model import build
from .sampling import Leakage

DP_HELD = -P.DP_CLOSE   # p_lv - p_ao in early diastole (the three-lobe curves' end-systolic value)


class HoleFlux:
    """Flux through the central hole, int u . n dA over the continuation of the leaflet's
    ventricular face z = z_mid(rho, theta) - t/2 into rho < RHO0 r (n towards the aorta),
    by the midpoint rule on an n x n polar grid (1/6 valve)."""

    def __init__(self, fluid, n: int = 12):
        rho = (np.arange(n) + 0.5) / n * P.RHO0 * P.R
        th = (np.arange(n) + 0.5) / n * P.THETA_C
        Rg, Tg = np.meshgrid(rho, th, indexing="ij")
        x, y = Rg * np.cos(Tg), Rg * np.sin(Tg)
        z = P.z_mid(Rg, Tg) - 0.5 * P.T_LEAF
        # surface z = f(x, y): area-weighted normal (-f_x, -f_y, 1) dx dy, dx dy = rho drho dtheta
        e = 1e-7
        f = lambda xx, yy: P.z_mid(np.hypot(xx, yy), np.arctan2(yy, xx))
        fx = (f(x + e, y) - f(x - e, y)) / (2 * e)
        fy = (f(x, y + e) - f(x, y - e)) / (2 * e)
        dA = Rg * (P.RHO0 * P.R / n) * (P.THETA_C / n)
        self.nA = np.column_stack([-fx.ravel(), -fy.ravel(), np.ones(x.size)]) * dA.ravel()[:, None]
        pts = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
        self.E = evaluation_matrix(PointLocator(fluid.mesh), ComponentDofs.mixed_velocity(fluid.W, 3),
                                   pts, np.ones(len(pts)))
        self.fluid = fluid

    def __call__(self) -> float:
        u = (self.E @ self.fluid.w.x.array).reshape(-1, 3)
        return float(np.sum(u * self.nA))


def _split(fluid, leak, hole):
    """Backflow (full valve, m^3/s, positive towards the ventricle), the part of it through the
    leaflet (sampling.Leakage), the part through the central hole (HoleFlux), and what the two
    leave: backflow - leaflet - hole, the error of the two surface quadratures and of the
    velocity's mass balance (a Taylor-Hood velocity is only weakly divergence-free)."""
    back = -fluid.flux(P.TAG_OUTLET) * 6
    lk = leak()
    through = -lk["net"] * 6
    h = -hole() * 6
    return dict(backflow=back, through_leaflet=through, through_hole=h,
                unaccounted=back - through - h, through_leaflet_abs=lk["abs"] * 6)


def open_wedge_backflow(fluid, dp: float) -> float:
    """Stokes backflow (full valve, m^3/s) through the same wedge without a leaflet: the fluid
    block and the contact plane's u.n = 0 rows, one linear solve (the fluid is at rest, so the
    residual is the inlet traction alone)."""
    fluid.p_in.value = dp
    fluid.w.x.array[:] = 0.0
    fluid.set_time(0.0)
    K, r = fluid.assemble()
    B = (fluid.B @ sp.diags(fluid.free_mask)).tocsr()
    A = sp.bmat([[K, B.T], [B, None]], format="csc")
    x = spla.spsolve(A, -np.concatenate([r, np.zeros(B.shape[0])]))
    fluid.w.x.array[:] = x[:fluid.ndofs]
    q = -fluid.flux(P.TAG_OUTLET) * 6
    fluid.w.x.array[:] = 0.0
    return q


def stokes_study(per_side_list, pairs, level="paper_size", root="sinus"):
    rows, q_open = [], {}
    for pair in pairs:
        for m in per_side_list:
            t0 = time.perf_counter()
            system, fluid, leaf, cpl, quads, _ = build(level, 1.0, m, pair, root, fixed=True,
                                                       rho_f=0.0)
            if pair not in q_open:
                q_open[pair] = open_wedge_backflow(fluid, DP_HELD)
            fluid.p_in.value = DP_HELD
            row = dict(pair=pair, per_side=m, control_points=cpl.N, fluid_dofs=fluid.ndofs,
                       open_backflow=q_open[pair])
            try:
                system.step(1.0)
            except RuntimeError as e:
                rows.append(dict(row, failure=str(e)))
                print(f"stokes {pair} m={m}: failed ({e})", flush=True)
                continue
            s = _split(fluid, Leakage(quads, leaf, fluid, 1.0), HoleFlux(fluid))
            row.update(s, backflow_fraction=s["backflow"] / q_open[pair],
                       through_leaflet_fraction=s["through_leaflet"] / q_open[pair],
                       through_hole_fraction=s["through_hole"] / q_open[pair],
                       unaccounted_fraction=s["unaccounted"] / q_open[pair],
                       max_multiplier=float(np.abs(system.lam[:system.ncpl]).max()),
                       seconds=time.perf_counter() - t0)
            rows.append(row)
            print(f"stokes {pair} m={m}: backflow {s['backflow'] * 1e6:.3f} ml/s "
                  f"({row['backflow_fraction']:.4%} of open {q_open[pair] * 1e6:.1f}), through leaflet "
                  f"{s['through_leaflet'] * 1e6:.3f}, hole {s['through_hole'] * 1e6:.3f}, "
                  f"unaccounted {s['unaccounted'] * 1e6:.3f}", flush=True)
    return rows


def navier_stokes_held(per_side: int, pair="taylor_hood", level="paper_size", root="sinus",
                       max_steps: int = 80, tol: float = 1e-3, dt_max: float = 0.012):
    """Backflow through the held shut valve under dp = DP_HELD, Navier-Stokes, to the steady
    state. From rest with the bench's dt = 3 ms, then the step doubles up to dt_max (the steady
    state does not depend on the steps, and the time constant L / R of a leaking valve, up to a
    second, would take hundreds of 3 ms steps; with dt = 48 ms Newton stagnated, TH m = 1);
    steady when the backflow changes by less than ``tol`` over one step. A Newton failure is
    recorded with the last converged state."""
    dt0 = P.T_SYS / P.STEPS
    system, fluid, leaf, cpl, quads, _ = build(level, dt0, per_side, pair, root, fixed=True)
    leak, hole = Leakage(quads, leaf, fluid, dt0), HoleFlux(fluid)
    fluid.p_in.value = DP_HELD
    hist, q_prev, t, dt, t0 = [], None, 0.0, dt0, time.perf_counter()
    failure = None
    for n in range(1, max_steps + 1):
        try:
            info = system.step_adaptive(t + dt, t)
        except RuntimeError as e:
            failure = dict(t=t + dt, error=str(e))
            print(f"NS {pair} m={per_side}: stopped ({e})", flush=True)
            break
        t += dt
        s = _split(fluid, leak, hole)
        hist.append(dict(time=t, dt=dt, newton=info.newton_iterations, **s))
        print(f"NS {pair} m={per_side} t={t:.3f} dt={dt:.3f}: backflow {s['backflow'] * 1e6:.2f} ml/s, "
              f"through leaflet {s['through_leaflet'] * 1e6:.3f}, hole {s['through_hole'] * 1e6:.3f}, "
              f"newton {info.newton_iterations}", flush=True)
        if q_prev is not None and abs(s["backflow"] - q_prev) < tol * abs(s["backflow"]):
            break
        q_prev = s["backflow"]
        dt = min(2 * dt, dt_max)
    return dict(pair=pair, per_side=per_side, control_points=cpl.N, fluid_dofs=fluid.ndofs,
                dp=DP_HELD, steps=len(hist), failure=failure,
                steady=failure is None and len(hist) < max_steps,
                seconds=time.perf_counter() - t0,
                **({k: hist[-1][k] for k in ("backflow", "through_leaflet", "through_hole",
                                             "unaccounted", "through_leaflet_abs")} if hist else {}),
                series=hist)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--per-side", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--pairs", nargs="+", default=["taylor_hood", "crouzeix_raviart"])
    ap.add_argument("--ns-per-side", type=int, nargs="*", default=[2],
                    help="densities of the Navier-Stokes runs (none: skip them)")
    ap.add_argument("--ns-pairs", nargs="*", default=["taylor_hood", "crouzeix_raviart"])
    args = ap.parse_args(argv)
    res = dict(case="1/6 valve (paper_size level, sinus root) held shut in its stress-free closed shape",
               dp=DP_HELD, hole_area_m2=6 * 0.5 * P.THETA_C * (P.RHO0 * P.R) ** 2,
               valve_area_m2=np.pi * P.R**2,
               stokes=stokes_study(args.per_side, args.pairs),
               navier_stokes=[navier_stokes_held(m, pair) for pair in args.ns_pairs
                              for m in args.ns_per_side])
    runner.write_json("valve3d_closed", res)
    print(json.dumps({k: v for k, v in res.items() if k != "navier_stokes"}, indent=1))


if __name__ == "__main__":
    main()
