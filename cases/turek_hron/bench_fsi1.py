"""`make bench-fsi1`: Turek-Hron FSI1 to steady state at three fluid resolutions, with ux and
uy of point A, drag and lift (cylinder + flag) and their errors against the reference, wall
time, and the time split. Writes build/bench/fsi1.json (``levels``, coarse to fine),
build/bench/fsi1.csv (time series of the finest level) and build/bench/fsi1.png (error
against wall time)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from cases import bench_tools, runner

from .geometry import REFERENCE
from .sampling import Loads

HERE = Path(__file__).resolve().parent
REF = REFERENCE["FSI1"]


def run_level(level: float, end: float, dt: float) -> dict:
    out = bench_tools.RUNS / f"fsi1_level{level:g}"
    case = bench_tools.scene(HERE / "case.toml", out, {"participants": {"fluid": {"generator_params": {"level": level}}}},
                             end=end, dt=dt)
    res = runner.run(case, observers=[Loads])
    t, drag, lift = np.array(res.observers[0].rows).T
    a = runner.read_csv(out / "watch_A.csv")
    ux, uy = a["A_x"] * 1e3, a["A_y"] * 1e3
    last = t > t[-1] - 1.0
    row = {"level": level, "cells": bench_tools.fluid_cells(out / "fluid"), "dt": dt,
           "ux_mm": float(ux[-1]), "uy_mm": float(uy[-1]), "drag": float(drag[-1]), "lift": float(lift[-1]),
           "steady_change_last_1s": float(max(np.ptp(uy[last]) / max(abs(uy[-1]), 1e-12),
                                              np.ptp(lift[last]) / max(abs(lift[-1]), 1e-12))),
           "iters_mean": res.iters_mean, "iters_max": res.iters_max, "wall_s": res.wall_s, "loop_s": res.loop_s,
           "time_split_s": res.times}
    for k in ("ux_mm", "uy_mm", "drag", "lift"):
        row[f"err_{k}"] = abs(row[k] - REF[k]) / abs(REF[k])
    row["series"] = {"time": t, "ux_mm": ux, "uy_mm": uy, "drag": drag, "lift": lift}
    return row


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", type=float, nargs="+", default=[1.0, 2.0, 3.0])
    ap.add_argument("--end", type=float, default=12.0)
    ap.add_argument("--dt", type=float, default=0.01)
    args = ap.parse_args(argv)
    rows = []
    for lev in args.levels:
        print(f"-- FSI1 level {lev:g}", flush=True)
        rows.append(run_level(lev, args.end, args.dt))
    cols = ["level", "cells", "dt", "iters_mean", "iters_max", "wall_s", "ux_mm", "uy_mm", "drag", "lift",
            "err_ux_mm", "err_uy_mm", "err_drag", "err_lift"]
    runner.print_table(rows, cols)
    print("reference: ux %.5f mm, uy %.4f mm, drag %.3f, lift %.4f" % (REF["ux_mm"], REF["uy_mm"], REF["drag"], REF["lift"]))
    fine = rows[-1]["series"]
    runner.write_csv("fsi1", fine)
    levels = [{k: v for k, v in r.items() if k != "series"} for r in rows]
    p = runner.write_json("fsi1", {"reference": REF, "end_time": args.end, "levels": levels})
    plot(levels, bench_tools.BENCH / "fsi1.png")
    print(f"wrote {p}, {bench_tools.BENCH / 'fsi1.csv'}, {bench_tools.BENCH / 'fsi1.png'}")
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
