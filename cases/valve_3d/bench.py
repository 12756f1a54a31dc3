"""1/6 stented aortic valve (seed 000, reduced geometry: params.py), monolithic path, one systole.

    python -m cases.valve_3d.bench                 # the seed's size (about 20k fluid dofs)
    python -m cases.valve_3d.bench --level fine    # the finer mesh
    python -m cases.valve_3d.bench --steps 10      # a short run
    python -m cases.valve_3d.bench --pressure sine --per-side 1 --tag sine_ps1   # the older setup
    python -m cases.valve_3d.bench --root straight --diastole-steps 0              # straight root

Defaults: the sinus root (params.py), the seed-shaped pressure stand-in with its decelerating
lobe recalibrated for the valve's resistance (params.dp_seed_rc; ``--pressure seed`` is the
uncalibrated one), 2 x 2
control points per leaflet face, and after the 100 systole steps up to 40 steps of early
diastole with the end-systolic pressure difference held (same dt), stopped as soon as the
orifice area stops falling and the backflow is steady (``--diastole-steps``; ``_settled``). The json's
``closed_valve`` block is the state at the end: orifice area, backflow, the part of it through
the leaflet, penetration.

Writes build/bench/valve3d.json (dofs, seconds_per_step, newton_iterations_per_step, orifice
area over time, flow rate) and build/bench/valve3d.png (orifice area and flow over systole).
The orifice area is the part of the valve's cross-section not covered by the xy-projection of
the deformed leaflets (times 6 for the whole valve).
"""

from __future__ import annotations

import argparse
import json
import time
from functools import partial
from pathlib import Path

import numpy as np

from solid_fenicsx.valve.coupling import (ComponentDofs, Coupling, PointLocator,
                                          control_points_on_quads, evaluation_matrix)
from solid_fenicsx.valve.fluid import FluidNS
from solid_fenicsx.valve.leaflet import Leaflets
from solid_fenicsx.valve.monolithic import MonolithicValve, NewtonOptions

from . import mesh as M
from . import params as P

OUT = Path(__file__).resolve().parents[2] / "build" / "bench"


# A control point may pass the contact plane by the contact penalty's penetration or, without
# contact, by the free edge's overshoot; within this distance of the fluid mesh (3 % of the seed
# level's h = 1.7 mm) it is evaluated in its closest cell (PointLocator), beyond it the step
# fails. With kappa = 1e9 Pa/m the free edge carries the diastolic load on a band about one
# leaflet thickness wide: a control point 11.7 um beyond the plane stopped a run at 1e-5.
FLUID_LOCATOR_TOLERANCE = 5e-5


def contact_planes(kappa: float):
    """Leaflet contact (Leaflets ``contact``) with the neighbouring leaflet's mirror image, the
    contact plane theta = 60 deg, and with the symmetry plane y = 0 (the leaflet's own mirror
    image); penalty kappa [Pa/m]. Empty for kappa = 0."""
    if not kappa:
        return ()
    return [((-np.sin(P.THETA_C), np.cos(P.THETA_C), 0.0), 0.0, kappa), ((0.0, -1.0, 0.0), 0.0, kappa)]


def build(level: str, dt: float, per_side: int = 1, pair: str = "taylor_hood",
          root: str = "sinus", max_it: int = 25, fixed: bool = False, rho_f: float = P.RHO,
          contact_kappa: float = 0.0):
    """The coupled 1/6 valve. ``fixed``: the leaflet held in its stress-free closed shape (every
    leaflet dof Dirichlet; the held-closed study, closed.py); ``rho_f = 0``: Stokes flow;
    ``contact_kappa`` > 0: leaflet-leaflet contact by a penalty (``contact_planes``)."""
    h_near, h_far, nr, nc, nt = P.LEVELS[level]
    fm, fft = M.fluid_mesh(h_near, h_far, root=root)
    fluid = FluidNS(fm, fft, rho=rho_f, mu=P.ETA, dt=dt, inlet=None,
                    walls=[P.TAG_WALL], outlet=P.TAG_OUTLET, inlet_traction=P.TAG_INLET,
                    extra_zero=[(1, P.TAG_SYM)],
                    normal_zero=[(P.TAG_CONTACT, (-np.sin(P.THETA_C), np.cos(P.THETA_C), 0.0))],
                    backflow_tags=[P.TAG_OUTLET, P.TAG_INLET], pair=pair)
    sm, sft, quads = M.leaflet_mesh(nr, nc, nt)
    leaf = Leaflets(sm, sft, clamped=P.TAG_CLAMP, dt=dt, model="incompressible", G=P.G,
                    rho=P.RHO, inertia=True, extra_zero=[(1, P.TAG_LSYM)],
                    quadrature_degree=4, fixed=fixed, contact=contact_planes(contact_kappa))
    X, w = control_points_on_quads(quads, per_side)
    cpl = Coupling(PointLocator(fm, FLUID_LOCATOR_TOLERANCE), ComponentDofs.mixed_velocity(fluid.W, 3),
                   PointLocator(sm), leaf.dofs, X, w)
    system = MonolithicValve(fluid, leaf, cpl, dt, NewtonOptions(max_it=max_it))
    verts = quads.reshape(-1, 3)
    Ev = evaluation_matrix(PointLocator(sm), leaf.dofs, verts, np.ones(len(verts)))
    return system, fluid, leaf, cpl, quads, Ev


def _sector_grid(n: int = 160):
    """Cell-centred sample points of the 1/6 cross-section (rho < r, 0 < theta < 60 deg)."""
    xs = (np.arange(n) + 0.5) / n * P.R
    X, Y = np.meshgrid(xs, xs)
    X, Y = X.ravel(), Y.ravel()
    th = np.arctan2(Y, X)
    inside = (np.hypot(X, Y) < P.R) & (th < P.THETA_C)
    return np.column_stack([X[inside], Y[inside]]), (P.R / n) ** 2


GRID, CELL_AREA = _sector_grid()


def _in_triangles(p, a, b, c):
    """Boolean (npts,) whether each point lies in any of the triangles (a, b, c: (nt, 2))."""
    hit = np.zeros(len(p), dtype=bool)
    for ai, bi, ci in zip(a, b, c):
        v0, v1 = bi - ai, ci - ai
        det = v0[0] * v1[1] - v0[1] * v1[0]
        if abs(det) < 1e-30:
            continue
        d = p - ai
        l1 = (d[:, 0] * v1[1] - d[:, 1] * v1[0]) / det
        l2 = (v0[0] * d[:, 1] - v0[1] * d[:, 0]) / det
        hit |= (l1 >= 0) & (l2 >= 0) & (l1 + l2 <= 1)
    return hit


def deformed_face(quads, Ev, z):
    return (quads.reshape(-1, 3) + (Ev @ z).reshape(-1, 3)).reshape(quads.shape)


def orifice_area(quads, Ev, z) -> float:
    """Part of the 1/6 cross-section not covered by the xy-projection of the deformed
    ventricular face (sampled on a 160 x 160 grid; folds and overlaps counted once)."""
    x = deformed_face(quads, Ev, z)[..., :2]
    a, b, c, d = x[:, 0], x[:, 1], x[:, 2], x[:, 3]
    covered = _in_triangles(GRID, np.vstack([a, a]), np.vstack([b, c]), np.vstack([c, d]))
    return float((~covered).sum() * CELL_AREA)


def contact_penetration(quads, Ev, z) -> float:
    """Largest distance by which the leaflet's face vertices pass the contact plane
    theta = 60 deg (into the neighbouring leaflet's sixth); 0 if none."""
    x = deformed_face(quads, Ev, z).reshape(-1, 3)
    n = np.array([-np.sin(P.THETA_C), np.cos(P.THETA_C)])
    return float(max(0.0, (x[:, :2] @ n).max()))


def coaptation(quads, Ev, z) -> dict:
    """Where the remaining orifice of a closing valve is (1/6 valve, m, m^2):
    ``tip_radius``, the smallest radius of the deformed ventricular face (0.6 mm for the
    stress-free leaflet, whose central hole it bounds); ``free_edge_gap``, the largest distance
    of the free edge (the face vertices in the contact plane theta = 60 deg of the reference)
    from that plane (0 where it touches or passes it: the neighbouring leaflet's mirror image);
    ``orifice_central_sixth``, the uncovered part of the cross-section within rho < R / 4."""
    ref = quads.reshape(-1, 3)
    x = deformed_face(quads, Ev, z).reshape(-1, 3)
    edge = np.abs(np.arctan2(ref[:, 1], ref[:, 0]) - P.THETA_C) < 1e-9
    n = np.array([-np.sin(P.THETA_C), np.cos(P.THETA_C)])
    xq = x.reshape(quads.shape)[..., :2]
    a, b, c, d = xq[:, 0], xq[:, 1], xq[:, 2], xq[:, 3]
    central = np.hypot(GRID[:, 0], GRID[:, 1]) < P.R / 4
    covered = _in_triangles(GRID[central], np.vstack([a, a]), np.vstack([b, c]), np.vstack([c, d]))
    return dict(tip_radius=float(np.hypot(x[:, 0], x[:, 1]).min()),
                free_edge_gap=float(max(0.0, -(x[edge, :2] @ n).min())),
                orifice_central_sixth=float((~covered).sum() * CELL_AREA))


class Leakage:
    """Flow through the leaflet: the relative velocity (v_f - v_s) . n over the ventricular face
    gamma^i, sampled at 3 x 3 Gauss points per quad (between and at the control points) on the
    start-of-step interface (where the step's constraint was enforced), with the deformed face's
    normal and area. ``abs`` is int |(v_f - v_s).n| dA, ``net`` int (v_f - v_s).n dA (n towards
    the aorta side; positive: fluid passing through the leaflet downstream), both for 1/6."""

    def __init__(self, quads, leaf, fluid, dt):
        g = (1 + np.array([-np.sqrt(3 / 5), 0.0, np.sqrt(3 / 5)])) / 2
        gw = np.array([5, 8, 5]) / 18
        U, V = np.meshgrid(g, g, indexing="ij")
        self.uv = np.column_stack([U.ravel(), V.ravel()])
        self.gw = np.outer(gw, gw).ravel()
        a, b, c, d = (quads[:, i, None, :] for i in range(4))
        u, v = self.uv[None, :, 0, None], self.uv[None, :, 1, None]
        X = (1 - u) * (1 - v) * a + u * (1 - v) * b + u * v * c + (1 - u) * v * d
        self.nq = len(quads)
        self.X = X.reshape(-1, 3)
        sl = PointLocator(leaf.mesh)
        self.Es = evaluation_matrix(sl, leaf.dofs, self.X, np.ones(len(self.X)))
        verts = quads.reshape(-1, 3)
        self.Ev = evaluation_matrix(sl, leaf.dofs, verts, np.ones(len(verts)))
        self.quads = quads
        self.fl = PointLocator(fluid.mesh)
        self.fdofs = ComponentDofs.mixed_velocity(fluid.W, 3)
        self.leaf, self.fluid, self.dt = leaf, fluid, dt

    def __call__(self, dt=None):
        dt = dt or self.dt
        z, zn = self.leaf.z.x.array, self.leaf.z_n.x.array
        xk = self.X + (self.Es @ zn).reshape(-1, 3)
        # sample points of a free edge that has passed the contact plane (the penetration
        # measured below, a fraction of a mm) are put back onto it: the fluid lives in the wedge
        nc = np.array([-np.sin(P.THETA_C), np.cos(P.THETA_C), 0.0])
        out = xk @ nc
        xk = xk - np.maximum(out, 0.0)[:, None] * nc[None, :]
        xk[:, 1] = np.maximum(xk[:, 1], 0.0)
        vs = (self.Es @ (z - zn)).reshape(-1, 3) / dt
        Ef = evaluation_matrix(self.fl, self.fdofs, xk, np.ones(len(xk)))
        vf = (Ef @ self.fluid.w.x.array).reshape(-1, 3)
        xq = (self.quads.reshape(-1, 3) + (self.Ev @ zn).reshape(-1, 3)).reshape(self.quads.shape)
        a, b, c, d = (xq[:, i, None, :] for i in range(4))
        u, v = self.uv[None, :, 0, None], self.uv[None, :, 1, None]
        xu = (1 - v) * (b - a) + v * (c - d)      # d x / d u of the bilinear face
        xv = (1 - u) * (d - a) + u * (c - b)
        nA = np.cross(xu, xv) * self.gw[None, :, None]   # area-weighted normal
        nA = nA.reshape(-1, 3)
        if nA[:, 2].sum() < 0:  # orient towards the aorta (+z for the closed leaflet)
            nA = -nA
        fl = np.sum((vf - vs) * nA, axis=1)
        return dict(abs=float(np.abs(fl).sum()), net=float(fl.sum()))


def _phases(rows, area):
    """Opening / closing summary of the orifice-area history (full valve)."""
    tt = np.array([r["time"] for r in rows])
    q = np.array([r["flow_rate_sixth"] for r in rows]) * 6
    i_max = int(np.argmax(area))
    a_max = area[i_max]
    out = dict(t_area_50pct_of_max_opening=None, t_area_50pct_of_max_closing=None,
               t_area_10pct_of_max_closing=None, t_flow_reversal=None,
               orifice_area_min_after_max_m2=float(area[i_max:].min()),
               t_orifice_min_after_max=float(tt[i_max + int(np.argmin(area[i_max:]))]))
    up = np.nonzero(area[:i_max + 1] >= 0.5 * a_max)[0]
    if len(up):
        out["t_area_50pct_of_max_opening"] = float(tt[up[0]])
    for frac, key in ((0.5, "t_area_50pct_of_max_closing"), (0.1, "t_area_10pct_of_max_closing")):
        dn = np.nonzero(area[i_max:] <= frac * a_max)[0]
        if len(dn):
            out[key] = float(tt[i_max + dn[0]])
    rev = np.nonzero((q[1:] < 0) & (q[:-1] >= 0))[0]
    if len(rev):
        out["t_flow_reversal"] = float(tt[rev[0] + 1])
    la = np.array([r["leakage_sixth"]["abs"] for r in rows]) * 6
    ln = np.array([r["leakage_sixth"]["net"] for r in rows]) * 6
    out["leakage_m3s"] = dict(abs_mean=float(la.mean()), abs_max=float(la.max()),
                              net_mean=float(ln.mean()), abs_end=float(la[-1]),
                              net_end=float(ln[-1]),
                              abs_over_mean_abs_flow=float(la.mean() / max(np.abs(q).mean(), 1e-30)))
    return out


SETTLE_STEPS = 5
SETTLE_FRACTION = 0.005
SETTLE_FLOW_FRACTION = 0.02


def _settled(area_full, flow_full, n_diastole: int) -> bool:
    """The closing has come to rest: over the last SETTLE_STEPS diastole steps the orifice area
    fell by less than SETTLE_FRACTION of the valve area (0.5 %: 2.3 mm^2 for the full valve) and
    the backflow changed by less than SETTLE_FLOW_FRACTION (2 %) of its value. (The area alone
    stopped a Crouzeix-Raviart run while its backflow was still falling by 9 % per step.)"""
    if n_diastole < SETTLE_STEPS:
        return False
    q0, q1 = flow_full[-1 - SETTLE_STEPS], flow_full[-1]
    return (area_full[-1 - SETTLE_STEPS] - area_full[-1] < SETTLE_FRACTION * np.pi * P.R**2
            and abs(q1 - q0) < SETTLE_FLOW_FRACTION * abs(q1))


def _closed_valve(rows):
    """State at the end of the run (diastole), full valve: orifice area, the backflow through
    the valve (minus the outlet flow rate, positive towards the ventricle), the part of it that
    passes through the leaflet (minus the net leakage; positive: towards the ventricle), the
    rest (through the orifice that is left: the central hole and any gaps), and the
    penetration; also averaged over the last SETTLE_STEPS steps."""
    dia = [r for r in rows if r["phase"] == "diastole"]
    if not dia:
        return None
    last = dia[-SETTLE_STEPS:]

    def summary(rs):
        q = -np.mean([r["flow_rate_sixth"] for r in rs]) * 6
        leak = -np.mean([r["leakage_sixth"]["net"] for r in rs]) * 6
        return dict(orifice_area_m2=float(np.mean([r["orifice_area_sixth"] for r in rs]) * 6),
                    backflow_m3s=float(q), backflow_through_leaflet_m3s=float(leak),
                    backflow_through_orifice_m3s=float(q - leak),
                    leakage_abs_m3s=float(np.mean([r["leakage_sixth"]["abs"] for r in rs]) * 6),
                    contact_penetration_m=float(np.mean([r["contact_penetration"] for r in rs])),
                    **{k: float(np.mean([r[k] for r in rs])) for k in ("tip_radius", "free_edge_gap")
                       if k in rs[-1]},
                    **({"orifice_central_m2": float(np.mean([r["orifice_central_sixth"] for r in rs]) * 6)}
                       if "orifice_central_sixth" in rs[-1] else {}))
    area = np.array([r["orifice_area_sixth"] for r in dia]) * 6
    area_all = np.array([r["orifice_area_sixth"] for r in rows]) * 6
    flow_all = np.array([r["flow_rate_sixth"] for r in rows]) * 6
    return dict(t_end=dia[-1]["time"], diastole_steps=len(dia), dp=dia[-1]["dp"],
                settled=bool(_settled(area_all, flow_all, len(dia))),
                orifice_area_min_in_diastole_m2=float(area.min()),
                max_contact_penetration_in_diastole_m=float(max(r["contact_penetration"] for r in dia)),
                end=summary(dia[-1:]), last_steps_mean=summary(last))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--level", default="seed", choices=sorted(P.LEVELS))
    ap.add_argument("--steps", type=int, default=P.STEPS)
    ap.add_argument("--per-side", type=int, default=2,
                    help="control points per face edge (2: 2 x 2 per face; 1 leaks, docs/valve.md)")
    ap.add_argument("--max-halvings", type=int, default=3,
                    help="step halvings tried when Newton fails (0: stop at the first failure)")
    ap.add_argument("--pair", default="taylor_hood", choices=("taylor_hood", "crouzeix_raviart"))
    ap.add_argument("--pressure", default="seed_rc", choices=sorted(P.PRESSURES),
                    help="p_lv - p_ao curve (params.py): the sine stand-in, the seed-shaped one (seed) or the "
                         "seed-shaped one recalibrated for the valve's resistance (seed_rc, default)")
    ap.add_argument("--root", default="sinus", choices=P.ROOTS,
                    help="fluid root: the Table 1 sinus bulge (params.py) or the straight cylinder")
    ap.add_argument("--diastole-steps", type=int, default=40,
                    help="at most this many steps after systole with dp held at its end-systolic "
                         "value, stopped when the orifice area stops falling (0: systole only)")
    ap.add_argument("--no-settle", action="store_true",
                    help="run all --diastole-steps (do not stop when the orifice area and the "
                         "backflow have settled)")
    ap.add_argument("--dp-close", type=float, default=P.DP_CLOSE,
                    help="closing ramp's end value [Pa] of the seed and seed_rc curves (held in "
                         "diastole); it acts only after T_REV = 0.185 s")
    ap.add_argument("--contact", type=float, default=0.0, metavar="KAPPA",
                    help="leaflet-leaflet contact (with the contact and symmetry planes) by a "
                         "penalty KAPPA [Pa/m], e.g. 1e9 (0: none, as in the seed)")
    ap.add_argument("--newton-max-it", type=int, default=25)
    ap.add_argument("--save-state", default="",
                    help="write the state after step --save-step (npz) for --resume")
    ap.add_argument("--save-step", type=int, default=0,
                    help="step after which --save-state writes (default: the last systole step)")
    ap.add_argument("--resume", default="",
                    help="start from a --save-state file (same level, root, per-side, pair, "
                         "pressure, and --dp-close unless it was saved before T_REV; its rows "
                         "are reused) and run on from the step after it")
    ap.add_argument("--tag", default="",
                    help="writes valve3d_<tag>.json/.png instead of valve3d.json/.png")
    args = ap.parse_args(argv)
    name = f"valve3d_{args.tag}" if args.tag else "valve3d"
    if args.pressure == "sine" and args.dp_close != P.DP_CLOSE:
        raise SystemExit("--dp-close: the sine curve has no closing ramp")
    dpf = P.PRESSURES[args.pressure]
    if args.pressure != "sine":
        dpf = partial(dpf, dp_close=args.dp_close)
    save_step = args.save_step or args.steps
    dt = P.T_SYS / P.STEPS
    t0 = time.perf_counter()
    system, fluid, leaf, cpl, quads, Ev = build(args.level, dt, args.per_side, args.pair, args.root,
                                                args.newton_max_it, contact_kappa=args.contact)
    t_build = time.perf_counter() - t0
    a0 = orifice_area(quads, Ev, leaf.z.x.array)
    leak = Leakage(quads, leaf, fluid, dt)
    rows = []
    failure = None
    area_hist, flow_hist = [], []
    n_start = 1
    if args.resume:
        st = np.load(args.resume, allow_pickle=False)
        meta = json.loads(str(st["meta"]))
        for k in ("level", "root", "per_side", "pair", "pressure", "steps", "contact"):
            saved = meta.get(k, 0.0 if k == "contact" else None)
            if saved != getattr(args, k):
                raise SystemExit(f"--resume: {k} is {saved!r} in {args.resume}")
        rows = meta["rows"]
        saved_close = meta.get("dp_close", P.DP_CLOSE)
        if saved_close != args.dp_close and rows[-1]["time"] > P.T_REV:
            raise SystemExit(f"--resume: dp_close is {saved_close} in {args.resume}, saved after "
                             f"T_REV = {P.T_REV} s, where the closing ramp already acted")
        system.restore([st[k] for k in system.STATE])
        area_hist = [r["orifice_area_sixth"] * 6 for r in rows]
        flow_hist = [r["flow_rate_sixth"] * 6 for r in rows]
        n_start = len(rows) + 1
    for n in range(n_start, args.steps + args.diastole_steps + 1):
        t = n * dt
        phase = "systole" if n <= args.steps else "diastole"
        # diastole: the end-systolic pressure difference is held
        dpn = dpf(t) if phase == "systole" else dpf(P.T_SYS)
        fluid.p_in.value = dpn  # (substeps, if any, see the end-of-step pressure)
        try:
            info = system.step_adaptive(t, t - dt, max_halvings=args.max_halvings)
        except RuntimeError as e:  # recorded, not hidden: the json says where the run stopped
            failure = dict(t=t, error=str(e))
            print(f"stopped: {e}", flush=True)
            break
        rows.append(dict(time=t, phase=phase, dp=dpn, orifice_area_sixth=orifice_area(quads, Ev, leaf.z.x.array),
                         flow_rate_sixth=fluid.flux(P.TAG_OUTLET),
                         inflow_rate_sixth=-fluid.flux(P.TAG_INLET),
                         contact_plane_flux_sixth=fluid.flux(P.TAG_CONTACT),
                         # the leaflet velocity of the last substep, if the step was split
                         leakage_sixth=leak(dt / info.substeps), substeps=info.substeps,
                         newton=info.newton_iterations,
                         contact_penetration=contact_penetration(quads, Ev, leaf.z.x.array),
                         **coaptation(quads, Ev, leaf.z.x.array),
                         seconds=info.seconds,
                         max_displacement=float(np.abs(leaf.z.x.array * leaf.disp_mask).max())))
        print(f"t={t:.4f} dp={dpn:7.1f} area={rows[-1]['orifice_area_sixth'] * 6e6:7.2f} mm^2 "
              f"Q={rows[-1]['flow_rate_sixth'] * 6e6:8.2f} ml/s "
              f"Qin={rows[-1]['inflow_rate_sixth'] * 6e6:8.2f} "
              f"Qc={rows[-1]['contact_plane_flux_sixth'] * 6e6:.1e} "
              f"leak={rows[-1]['leakage_sixth']['abs'] * 6e6:.2f}/{rows[-1]['leakage_sixth']['net'] * 6e6:.2f} "
              f"newton={info.newton_iterations} "
              f"{info.seconds:.1f}s dmax={rows[-1]['max_displacement'] * 1e3:.3f}mm "
              f"pen={rows[-1]['contact_penetration'] * 1e3:.3f}mm "
              f"tip={rows[-1]['tip_radius'] * 1e3:.2f}mm gap={rows[-1]['free_edge_gap'] * 1e3:.2f}mm",
              flush=True)
        area_hist.append(rows[-1]["orifice_area_sixth"] * 6)
        if n == save_step and args.save_state:
            snap = system.snapshot()
            meta = dict(level=args.level, root=args.root, per_side=args.per_side, pair=args.pair,
                        pressure=args.pressure, dp_close=args.dp_close, contact=args.contact,
                        steps=args.steps, rows=rows)
            np.savez(args.save_state, meta=json.dumps(meta),
                     **dict(zip(system.STATE, snap)))
        flow_hist.append(rows[-1]["flow_rate_sixth"] * 6)
        if phase == "diastole" and not args.no_settle and _settled(np.array(area_hist),
                                                                   np.array(flow_hist), n - args.steps):
            print(f"orifice area and backflow settled after {n - args.steps} diastole steps", flush=True)
            break
    if not rows:  # the first step failed: record the sizes and the failure, nothing else
        OUT.mkdir(parents=True, exist_ok=True)
        res = dict(level=args.level, root=args.root, fluid_pair=args.pair, per_side=args.per_side,
                   pressure=args.pressure, failure=failure, steps=0,
                   dofs=dict(fluid=fluid.ndofs, leaflet=leaf.ndofs, multipliers=cpl.nrows,
                             contact_plane_constraints=system.nb, total=system.ndofs))
        (OUT / f"{name}.json").write_text(json.dumps(res, indent=1))
        print(json.dumps(res))
        return
    sec = np.array([r["seconds"] for r in rows])
    its = np.array([r["newton"] for r in rows])
    area = np.array([r["orifice_area_sixth"] for r in rows]) * 6
    res = dict(
        case="1/6 stented aortic valve, seed 000 Table 1, reduced geometry (cases/valve_3d/params.py)",
        level=args.level, root=args.root, fluid_pair=args.pair, per_side=args.per_side,
        sinus=dict(depth_m=P.D_S, height_m=P.H_S, bulge_volume_sixth_m3=P.bulge_volume(),
                   formula="r + d_s cos^2(pi theta / (2 theta_c)) sin^2(pi (z - z_a) / (h_s - z_a))")
        if args.root == "sinus" else None,
        dofs=dict(fluid=fluid.ndofs, leaflet=leaf.ndofs, multipliers=cpl.nrows,
                  contact_plane_constraints=system.nb, total=system.ndofs),
        seed_dofs=dict(fluid=20000, structure=6500, seconds_per_step=35 * 60),
        dt=dt, steps=len(rows), steps_requested=args.steps, failure=failure,
        diastole_steps_max=args.diastole_steps,
        max_halvings=args.max_halvings,
        resumed_from=args.resume or None,
        cpu_seconds_per_step=time.process_time() / max(1, len(rows) - (n_start - 1)),
        build_seconds=t_build,
        seconds_per_step=float(sec.mean()), seconds_per_step_max=float(sec.max()),
        newton_iterations_per_step=dict(mean=float(its.mean()), max=int(its.max())),
        orifice_area_closed_m2=a0 * 6, orifice_area_max_m2=float(area.max()),
        t_orifice_max=float(rows[int(np.argmax(area))]["time"]),
        orifice_area_end_m2=float(area[-1]), valve_area_m2=np.pi * P.R**2,
        orifice_area_end_of_systole_m2=float(area[min(args.steps, len(rows)) - 1]),
        closed_valve=_closed_valve(rows),
        max_contact_penetration_m=float(max(r["contact_penetration"] for r in rows)),
        t_contact_penetration_max=float(rows[int(np.argmax([r["contact_penetration"] for r in rows]))]["time"]),
        max_contact_plane_flux_m3s=float(max(abs(r["contact_plane_flux_sixth"]) for r in rows) * 6),
        **_phases(rows, area),
        pressure=args.pressure, pressure_curve=P.PRESSURE_TEXT[args.pressure],
        dp_close=args.dp_close if args.pressure != "sine" else None,
        contact_kappa=args.contact,
        series=rows)
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / f"{name}.json").write_text(json.dumps(res, indent=1))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    tt = np.array([r["time"] for r in rows])
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    ax[0].plot(tt, area / (np.pi * P.R**2))
    ax[0].set_xlabel("t [s]")
    ax[0].set_ylabel("orifice area / valve area")
    ax[1].plot(tt, np.array([r["flow_rate_sixth"] for r in rows]) * 6e6, label="flow [ml/s]")
    ax[1].plot(tt, [r["dp"] for r in rows], label="p_lv - p_ao [Pa]")
    ax[1].set_xlabel("t [s]")
    ax[1].legend()
    for a in ax:
        a.grid(alpha=0.3)
        if len(rows) > args.steps:
            a.axvline(args.steps * dt, color="k", lw=0.8, ls="--")  # end of systole
    fig.tight_layout()
    fig.savefig(OUT / f"{name}.png", dpi=120)
    print(json.dumps({k: res[k] for k in ("dofs", "seconds_per_step", "newton_iterations_per_step",
                                          "orifice_area_max_m2", "t_orifice_max",
                                          "closed_valve")}))


if __name__ == "__main__":
    main()
