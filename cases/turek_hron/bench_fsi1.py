"""`make bench-fsi1`: Turek-Hron FSI1 to its steady state at three fluid resolutions, with ux
and uy of point A, drag and lift (cylinder + flag) and their errors against the reference, the
steady criterion, wall time and the time split. Writes build/bench/fsi1.json (``levels``,
coarse to fine), build/bench/fsi1.csv (time series of the finest level) and
build/bench/fsi1.png (error against wall time).

The steady path (default, cases/turek_hron/fsi1_steady.toml): pseudo-time marching with
windows of 0.1 s and a damped flag, stopped by coupler/steady.py's SteadyState when ux, uy,
drag and lift change by less than ``--limit`` (relative, per second) over the last ``--span``
seconds, the coupling limits tied to the steady residual. ``--march`` runs the previous
time-accurate path instead (cases/turek_hron/case.toml, dt 0.01 to a fixed end, 12 s).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from cases import bench_tools, runner
from coupler.steady import SteadyState, data_at_point, data_sum

from .geometry import REFERENCE
from .sampling import Loads

HERE = Path(__file__).resolve().parent
REF = REFERENCE["FSI1"]
POINT_A = (0.6, 0.2)


def steady_observer(args):
    """A factory f(run) -> SteadyState on ux, uy at A and drag, lift (cylinder + flag)."""
    def make(run):
        fluid, solid = run.participants["fluid"], run.participants["solid"]
        points = run.meshes["solid"][solid.writes["Displacement"]].points
        cyl = lambda c: (lambda scheme: data_sum("Force", c)(scheme) + float(fluid.monitor_forces["cylinder"][c]))
        q = {"ux": data_at_point("Displacement", points, POINT_A, 0),
             "uy": data_at_point("Displacement", points, POINT_A, 1), "drag": cyl(0), "lift": cyl(1)}
        return SteadyState(q, limit=args.limit, span=args.span, t_min=args.t_min, coupling_factor=args.factor,
                           coupling_min=args.coupling_min, coupling_max=args.coupling_max)
    return make


def run_level(level: float, args) -> dict:
    out = bench_tools.RUNS / f"fsi1_level{level:g}"
    over = {"participants": {"fluid": {"generator_params": {"level": level}}}}
    if args.march:
        case = bench_tools.scene(HERE / "case.toml", out, over, end=args.end or 12.0, dt=args.dt or 0.01)
        observers = [Loads]
    else:
        if args.generator_solvers:            # the generator's fvSolution (relTol 0, tight)
            over["participants"]["fluid"].update(solvers=None, pimple=None)
        if args.newmark:                      # the undamped flag of case.toml
            over["participants"]["solid"] = {"time": runner.Replace({"scheme": "newmark", "beta": 0.25, "gamma": 0.5})}
        if args.factor == 0.0:                # no tie: the coupling limits of fixed_coupling
            over["coupling"] = {"convergence": [{"type": "relative", "data": d, "limit": args.fixed_coupling}
                                                for d in ("Displacement", "Force")]}
        case = bench_tools.scene(HERE / "fsi1_steady.toml", out, over, end=args.end, dt=args.dt)
        observers = [Loads, bench_tools.Keep(steady_observer(args))]
    res = runner.run(case, observers=observers)
    t, drag, lift = np.array(res.observers[0].rows).T
    a = runner.read_csv(out / "watch_A.csv")
    ux, uy = a["A_x"] * 1e3, a["A_y"] * 1e3
    last = t > t[-1] - 1.0
    row = {"level": level, "cells": bench_tools.fluid_cells(out / "fluid"), "dt": case.run.dt,
           "path": "march" if args.march else "steady", "t_end": float(t[-1]), "windows": len(t),
           "ux_mm": float(ux[-1]), "uy_mm": float(uy[-1]), "drag": float(drag[-1]), "lift": float(lift[-1]),
           "change_last_1s": float(max(np.ptp(q[last]) / max(abs(q[-1]), 1e-12) for q in (ux, uy, drag, lift))),
           "iters_mean": res.iters_mean, "iters_max": res.iters_max, "wall_s": res.wall_s, "loop_s": res.loop_s,
           "time_split_s": res.times}
    if not args.march:
        st = res.observers[1]
        row.update(steady_reached=st.reached, steady_rates=st.rates, steady_limit=args.limit, steady_span=args.span,
                   coupling_limit_last=st.limits[-1] if st.limits else None)
    for k in ("ux_mm", "uy_mm", "drag", "lift"):
        row[f"err_{k}"] = abs(row[k] - REF[k]) / abs(REF[k])
    row["series"] = {"time": t, "ux_mm": ux, "uy_mm": uy, "drag": drag, "lift": lift}
    return row


def parse(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", type=float, nargs="+", default=[1.0, 2.0, 3.0])
    ap.add_argument("--march", action="store_true", help="the time-accurate path of case.toml instead")
    ap.add_argument("--end", type=float, default=None, help="end time (steady path: the cap, default the case's)")
    ap.add_argument("--dt", type=float, default=None, help="window size (default the case's)")
    ap.add_argument("--limit", type=float, default=1e-3, help="steady: relative change per second")
    ap.add_argument("--span", type=float, default=1.0, help="steady: seconds the change is measured over")
    ap.add_argument("--t-min", type=float, default=3.0, help="steady: no stop before (the ramp ends at 2 s)")
    ap.add_argument("--factor", type=float, default=0.1, help="coupling limit / relative change per window")
    ap.add_argument("--coupling-min", type=float, default=1e-5)
    ap.add_argument("--coupling-max", type=float, default=1e-3)
    ap.add_argument("--fixed-coupling", type=float, default=1e-4, help="--factor 0: this relative limit")
    ap.add_argument("--generator-solvers", action="store_true", help="steady: the generator's fluid solvers")
    ap.add_argument("--newmark", action="store_true", help="steady: Newmark average acceleration in the flag")
    ap.add_argument("--name", default="fsi1", help="build/bench/<name>.json")
    return ap.parse_args(argv)


def main(argv=None) -> int:
    args = parse(argv)
    rows = []
    for lev in args.levels:
        print(f"-- FSI1 level {lev:g}", flush=True)
        rows.append(run_level(lev, args))
    cols = ["level", "cells", "dt", "t_end", "steady_reached", "iters_mean", "iters_max", "wall_s", "ux_mm", "uy_mm",
            "drag", "lift", "err_ux_mm", "err_uy_mm", "err_drag", "err_lift", "change_last_1s"]
    runner.print_table(rows, cols)
    print("reference: ux %.5f mm, uy %.4f mm, drag %.3f, lift %.4f" % (REF["ux_mm"], REF["uy_mm"], REF["drag"], REF["lift"]))
    fine = rows[-1]["series"]
    runner.write_csv(args.name, fine)
    levels = [{k: v for k, v in r.items() if k != "series"} for r in rows]
    p = runner.write_json(args.name, {"reference": REF, "options": vars(args), "levels": levels})
    plot(levels, bench_tools.BENCH / f"{args.name}.png")
    print(f"wrote {p}, {bench_tools.BENCH / (args.name + '.csv')}, {bench_tools.BENCH / (args.name + '.png')}")
    return 0


def plot(levels: list[dict], path: Path) -> None:
    fig, ax = bench_tools.pyplot().subplots(figsize=(6, 4))
    w = [r["loop_s"] for r in levels]
    for k in ("err_ux_mm", "err_uy_mm", "err_drag", "err_lift"):
        ax.loglog(w, [max(r[k], 1e-6) for r in levels], "o-", label=k[4:])
    ax.set_xlabel("wall time of the time loop [s]")
    ax.set_ylabel("relative error vs Turek & Hron")
    ax.set_title("FSI1: error against run time (levels %s)" % ", ".join(f"{r['level']:g}" for r in levels))
    ax.legend()
    ax.grid(alpha=0.3, which="both")
    bench_tools.save_figure(fig, path)


if __name__ == "__main__":
    sys.exit(main())
