"""Two leaflets in a channel, monolithic fictitious-domain path: tip displacement over 3 s.

    python -m cases.valve_2d.bench            # coarse level, dt = 0.02 and 0.01 (default)
    python -m cases.valve_2d.bench --full     # + the fine level at both time steps
    python -m cases.valve_2d.bench --full --reuse  # fine level added to an earlier default run
    python -m cases.valve_2d.bench --study    # control-point density studies only
    python -m cases.valve_2d.bench --full --reuse-only --no-study   # outputs from finished runs

Writes build/bench/valve2d.csv (time, tip_x, tip_y of the top leaflet's tip, cm; from the most
resolved run made), build/bench/valve2d.json (per run: extremes of tip_x, tip_y and their times
in each of the three periods, wall time, dofs, Newton iterations per step, leakage through the
leaflets, smallest gap between the leaflets), build/bench/valve2d.png (tip path), and per-run
time series in build/bench/valve2d_runs/. The density studies (``--study``, included by default
unless ``--no-study``) measure, for 1..4 control points per leaflet element side:
(a) the closed valve (leaflets of length H/2 held shut, pressure-driven Stokes flow): leakage
through it against the open-channel Poiseuille flux at the same pressure drop; (b) the held open
valve against a body-fitted reference (inlet pressure); (c) the moving valve over its first
0.5 s: leakage, gap, constraint violation, Newton iterations.
"""

from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path

import numpy as np

from cases import bench_tools

from . import model
from . import params as P

OUT = bench_tools.BENCH
DEFAULT_PER_SIDE = 2
DEFAULT_PAIR = "crouzeix_raviart"


def run(level: P.Level, dt: float, t_end: float, per_side: int, tag: str, log=print,
        pair: str = DEFAULT_PAIR) -> dict:
    t0 = time.perf_counter()
    case = model.build(level, dt, per_side=per_side, pair=pair)
    t_build = time.perf_counter() - t0
    nsteps = int(round(t_end / dt))
    rows = []
    t = 0.0
    t_loop = time.perf_counter()
    for n in range(1, nsteps + 1):
        t = n * dt
        info = case.system.step(t)
        tip = case.tips()
        rows.append(dict(time=t, tip_x=tip[0, 0], tip_y=tip[0, 1], bottom_x=tip[1, 0],
                         bottom_y=tip[1, 1], newton=info.newton_iterations,
                         seconds=info.seconds, leakage=case.leakage(), gap=case.min_gap(),
                         violation=case.system.constraint_violation(),
                         inflow=-case.fluid.flux(P.TAG_INLET)))
        if n % max(1, nsteps // 20) == 0:
            log(f"[{tag}] t={t:.3f} tip=({tip[0, 0]:.4f}, {tip[0, 1]:.4f}) newton="
                f"{info.newton_iterations} {info.seconds:.2f}s/step")
    wall = time.perf_counter() - t_loop
    runs_dir = OUT / "valve2d_runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    with open(runs_dir / f"{tag}.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    arr = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    newton = arr["newton"]
    summary = dict(
        tag=tag, level=level.name, fluid_pair=pair, h_near=level.h_near, h_far=level.h_far,
        leaflet_cells=[level.n_thick, level.n_len], dt=dt, t_end=t_end, steps=nsteps,
        per_side=per_side, control_points=case.coupling.N,
        dofs=dict(fluid=case.fluid.ndofs, leaflets=case.leaflets.ndofs,
                  multipliers=case.coupling.nrows, total=case.system.ndofs),
        wall_seconds=wall, build_seconds=t_build, seconds_per_step=wall / nsteps,
        newton_iterations_per_step=dict(mean=float(newton.mean()), max=int(newton.max()),
                                        min=int(newton.min())),
        extremes=extremes(arr),
        leakage=dict(max=float(arr["leakage"].max()), mean=float(arr["leakage"].mean()),
                     mean_relative_to_inflow=float(np.mean(arr["leakage"] / arr["inflow"]))),
        min_gap=float(arr["gap"].min()), max_constraint_violation=float(arr["violation"].max()),
    )
    with open(runs_dir / f"{tag}.json", "w") as fh:
        json.dump(summary, fh, indent=1)
    return summary


def extremes(arr: dict) -> dict:
    """Max/min of tip_x, tip_y and their times over each period [k, k+1) s and overall."""
    t = arr["time"]
    out = {}
    periods = [(k, min(k + P.PERIOD, t[-1] + 1e-12)) for k in np.arange(0.0, t[-1] - 1e-9, P.PERIOD)]
    for key in ("tip_x", "tip_y"):
        v = arr[key]
        per = []
        for a, b in periods:
            sel = (t > a + 1e-12) & (t <= b + 1e-12)
            if not sel.any():
                continue
            i_max = np.argmax(np.where(sel, v, -np.inf))
            i_min = np.argmin(np.where(sel, v, np.inf))
            per.append(dict(period=[float(a), float(b)], max=float(v[i_max]),
                            t_max=float(t[i_max]), min=float(v[i_min]), t_min=float(t[i_min])))
        out[key] = dict(periods=per, max=float(v.max()), t_max=float(t[np.argmax(v)]),
                        min=float(v.min()), t_min=float(t[np.argmin(v)]))
    return out


# -- control-point density studies ---------------------------------------------------------------
def closed_valve_leakage(level: P.Level, per_side: int, dp: float = 1000.0,
                         channel_length: float = 4.0, pair: str = DEFAULT_PAIR) -> dict:
    """Leaflets of length H/2 held shut across the channel, Stokes flow driven by an inlet
    pressure dp: every bit of outlet flux leaks through the point-wise no-slip constraint."""
    case = model.build(level, 1.0, per_side=per_side, fixed=True, rho_f=0.0,
                       channel_length=channel_length, leaflet_length=P.H / 2,
                       tip_in_interface=False, pressure_driven=True, pair=pair)
    case.fluid.p_in.value = dp
    case.system.step(1.0)
    q_leak = case.fluid.flux(P.TAG_OUTLET)
    q_open = dp * P.H**3 / (12.0 * P.MU_F * channel_length)  # Poiseuille, no valve
    return dict(pair=pair, per_side=per_side, control_points=case.coupling.N,
                spacing_over_h=float(np.mean(case.coupling.w)) / level.h_near,
                leak_flux=q_leak, open_flux=q_open, leak_fraction=q_leak / q_open,
                max_multiplier=float(np.abs(case.system.lam).max()))


def held_open_valve(level: P.Level, per_side_list, channel_length: float = 4.0,
                    pairs=("crouzeix_raviart", "taylor_hood")) -> dict:
    """Held straight leaflets, steady Stokes, against the body-fitted reference: inlet pressure
    and the fraction of the inflow crossing the vertical lines x = 1.9 and 2.1 below the bottom
    leaflet's tip (y < 0.7; fluid that passes through, not around, the leaflet raises both)."""
    def steady(x, t):
        ux = 5.0 * 1.1 * x[1] * (P.H - x[1])
        return np.vstack([ux, np.zeros_like(ux)])
    ref = model.body_fitted_reference(level, steady, channel_length=channel_length)
    p_ref = ref.mean_pressure(P.TAG_INLET)
    q = -ref.flux(P.TAG_INLET)
    lines = {x: model.line_flux(ref, x, 0.0, P.LEN) / q for x in (1.9, 2.1)}
    res = []
    for pair in pairs:
        for m in per_side_list:
            try:
                case = model.build(level, 1.0, per_side=m, fixed=True, rho_f=0.0, inflow=steady,
                                   channel_length=channel_length, pair=pair)
                case.system.step(1.0)
                p = case.fluid.mean_pressure(P.TAG_INLET)
                res.append(dict(pair=pair, per_side=m, fluid_dofs=case.fluid.ndofs,
                                inlet_pressure=p, rel_error=p / p_ref - 1.0,
                                line_flux_fraction={str(x): model.line_flux(case.fluid, x, 0.0, P.LEN) / q
                                                    for x in (1.9, 2.1)},
                                leakage_at_interface=case.leakage() / q,
                                max_multiplier=float(np.abs(case.system.lam).max())))
            except RuntimeError as e:
                res.append(dict(pair=pair, per_side=m, failed=str(e)))
    return dict(inlet_pressure_body_fitted=p_ref, body_fitted_dofs=ref.ndofs,
                line_flux_fraction_body_fitted={str(k): v for k, v in lines.items()}, runs=res)


def moving_valve_density(level: P.Level, dt: float, t_end: float, per_side_list, log=print,
                         pair: str = DEFAULT_PAIR):
    out = []
    for m in per_side_list:
        try:
            s = run(level, dt, t_end, m, f"density_{level.name}_dt{dt:g}_m{m}", log=log, pair=pair)
            out.append(dict(per_side=m, control_points=s["control_points"],
                            leakage=s["leakage"], min_gap=s["min_gap"],
                            newton=s["newton_iterations_per_step"],
                            max_constraint_violation=s["max_constraint_violation"],
                            seconds_per_step=s["seconds_per_step"],
                            tip_x_max=s["extremes"]["tip_x"]["max"]))
        except RuntimeError as e:
            out.append(dict(per_side=m, failed=str(e)))
    return out


def plot(runs: list[dict], path: Path):
    fig, ax = bench_tools.pyplot().subplots(1, 2, figsize=(11, 4.2))
    for s in runs:
        data = np.genfromtxt(OUT / "valve2d_runs" / f"{s['tag']}.csv", delimiter=",", names=True)
        lab = f"{s['level']} dt={s['dt']:g}"
        ax[0].plot(data["tip_x"], data["tip_y"], lw=1, label=lab)
        ax[1].plot(data["time"], data["tip_x"], lw=1, label=lab + " x")
        ax[1].plot(data["time"], data["tip_y"], lw=1, ls="--", label=lab + " y")
    ax[0].set_xlabel("tip displacement x [cm]")
    ax[0].set_ylabel("tip displacement y [cm]")
    ax[0].set_title("top leaflet tip path")
    ax[0].axis("equal")
    ax[1].set_xlabel("t [s]")
    ax[1].set_ylabel("tip displacement [cm]")
    for a in ax:
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    bench_tools.save_figure(fig, path, dpi=130)


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="also the fine level")
    ap.add_argument("--levels", default=None, help="comma list of levels (default: coarse)")
    ap.add_argument("--dts", default="0.02,0.01")
    ap.add_argument("--t-end", type=float, default=P.T_END)
    ap.add_argument("--per-side", type=int, default=DEFAULT_PER_SIDE)
    ap.add_argument("--pair", default=DEFAULT_PAIR, choices=("crouzeix_raviart", "taylor_hood"))
    ap.add_argument("--reuse", action="store_true",
                    help="take a run from build/bench/valve2d_runs if made with the same t_end, "
                         "per_side (to add the fine level to an earlier default run)")
    ap.add_argument("--reuse-only", action="store_true",
                    help="make no new runs: assemble the outputs from the finished runs in "
                         "build/bench/valve2d_runs (runs not made are listed as missing)")
    ap.add_argument("--runs-only", action="store_true",
                    help="only make the runs (per-run files), do not touch valve2d.*")
    ap.add_argument("--no-study", action="store_true", help="skip the density studies")
    ap.add_argument("--study", action="store_true", help="only the density studies")
    return ap


def level_runs(args, levels: list[str], dts: list[float], result: dict) -> None:
    """The runs of every level and dt into ``result["runs"]`` (a finished run with the same
    settings reused with ``--reuse`` / ``--reuse-only``; missing ones listed with the latter)."""
    for lev in levels:
        for dt in dts:
            tag = f"{lev}_dt{dt:g}"
            old = OUT / "valve2d_runs" / f"{tag}.json"
            s = json.loads(old.read_text()) if ((args.reuse or args.reuse_only) and old.exists()) else None
            if s is None or s["t_end"] != args.t_end or s["per_side"] != args.per_side \
                    or s["h_near"] != P.LEVELS[lev].h_near or s.get("fluid_pair") != args.pair:
                if args.reuse_only:
                    result.setdefault("missing_runs", []).append(tag)
                    continue
                s = run(P.LEVELS[lev], dt, args.t_end, args.per_side, tag, pair=args.pair)
            else:
                s["reused"] = True
            result["runs"].append(s)
            print(json.dumps({k: s[k] for k in ("tag", "wall_seconds", "dofs",
                                                 "newton_iterations_per_step")}))


def write_tip_csv(tag: str) -> None:
    """build/bench/valve2d.csv: time, tip_x, tip_y of run ``tag``."""
    data = np.genfromtxt(OUT / "valve2d_runs" / f"{tag}.csv", delimiter=",", names=True)
    with open(OUT / "valve2d.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time", "tip_x", "tip_y"])
        for r in data:
            w.writerow([f"{r['time']:.6g}", f"{r['tip_x']:.8g}", f"{r['tip_y']:.8g}"])


def density_study() -> dict:
    """The three control-point density studies on the coarse level (module docstring)."""
    lev = P.LEVELS["coarse"]
    return dict(
        closed_valve=[closed_valve_leakage(lev, m, pair=pr) for pr in ("crouzeix_raviart", "taylor_hood")
                      for m in (1, 2, 3)],
        held_open_valve=held_open_valve(lev, (1, 2, 3)),
        moving_valve_first_0p4s=moving_valve_density(lev, 0.02, 0.4, (1, 2, 3)),
    )


def main(argv=None):
    args = parser().parse_args(argv)
    OUT.mkdir(parents=True, exist_ok=True)
    levels = args.levels.split(",") if args.levels else (["coarse", "fine"] if args.full else ["coarse"])
    dts = [float(d) for d in args.dts.split(",")]
    result = dict(case="two leaflets in a channel (docs/references.md section 7), CGS units",
                  method="monolithic Lagrange-multiplier fictitious domain (seed 000)",
                  leaflet_model="compressible neo-Hookean, plane strain, with inertia",
                  fluid=f"{args.pair} (P2+bubble / discontinuous P1, or Taylor-Hood P2-P1), "
                        "backward Euler, Newton", linear_solver="MUMPS LU",
                  tip="centre of the top leaflet's free end, reference (1.9894, 0.91)",
                  runs=[])
    if not args.study:
        level_runs(args, levels, dts, result)
        if args.runs_only:
            return
        result["csv_from"] = result["runs"][-1]["tag"]
        write_tip_csv(result["csv_from"])
        plot(result["runs"], OUT / "valve2d.png")
    if (args.study or not args.no_study) and not args.reuse_only:
        result["density_study"] = density_study()
    elif (OUT / "valve2d.json").exists():  # keep an earlier study when only runs are (re)made
        prev = json.loads((OUT / "valve2d.json").read_text())
        if "density_study" in prev:
            result["density_study"] = prev["density_study"]
            result["density_study_from_earlier_invocation"] = True
    path = OUT / ("valve2d_study.json" if args.study else "valve2d.json")
    with open(path, "w") as fh:
        json.dump(result, fh, indent=1)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
