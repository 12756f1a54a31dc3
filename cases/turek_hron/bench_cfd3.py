"""`make bench-cfd3`: Turek-Hron CFD3, FSI3's flow (U = 2 m/s, Re = 200) past the cylinder with
the flag rigid (cfd3.toml: the fluid alone). From rest through the 2 s inflow ramp to periodic
shedding; mean, amplitude and frequency of drag and lift (cylinder + flag) over the last
``--analyse`` seconds against Turek & Hron (docs/references.md section 1). It measures the
fluid's own error on the meshes and time steps FSI3 uses, with nothing coupled.
Writes build/bench/<name>.json and .csv (time, drag, lift)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from cases import bench_tools, runner
from coupler.series import periodic_stats

from .geometry import REFERENCE
from .sampling import P_SOLVERS, TABLE, Loads, against_reference, p_solver_table, table_row

HERE = Path(__file__).resolve().parent
REF = REFERENCE["CFD3"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--level", type=float, default=2.0)
    ap.add_argument("--boundary-layer", type=float, default=0.0, metavar="K",
                    help="first cell h0 / K on cylinder and flag (cases/turek_hron/mesh.py; 0: none)")
    ap.add_argument("--wake", type=float, default=0.0, metavar="W", help="h0 up to W m past the flag's tip")
    ap.add_argument("--dt", type=float, default=2e-3)
    ap.add_argument("--end", type=float, default=6.0)
    ap.add_argument("--analyse", type=float, default=1.0, help="seconds at the end analysed")
    ap.add_argument("--outer", type=int, default=2, help="PIMPLE outer correctors")
    ap.add_argument("--p-solver", choices=P_SOLVERS, default="PCG",
                    help="the pressure's linear solver, cfd3.toml's tolerances kept (sampling.p_solver_table)")
    ap.add_argument("--out", default=None, help="run directory (default build/runs/<name>)")
    ap.add_argument("--name", default="cfd3", help="build/bench/<name>.json and .csv")
    args = ap.parse_args(argv)
    out = Path(args.out or bench_tools.RUNS / args.name)
    params = {"variant": "FSI3", "level": args.level, "boundary_layer": args.boundary_layer, "wake": args.wake}
    case = bench_tools.scene(HERE / "cfd3.toml", out, {"participants": {"fluid": {
        "generator_params": params, "pimple": {"n_outer_correctors": args.outer},
        "solvers": {"p": p_solver_table(args.p_solver)}}}}, end=args.end, dt=args.dt)
    res = runner.run(case, observers=[bench_tools.Keep(Loads, path=out / "loads.csv")])
    return report(out, args, res)


def report(out: Path, args, res) -> int:
    """Statistics against the reference, the table, build/bench/<name>.json and .csv."""
    ld = np.genfromtxt(out / "loads.csv", delimiter=",", names=True)
    t = ld["time"]
    t_from = float(t[-1]) - args.analyse
    result, rows = {}, []
    for k in ("drag", "lift"):
        result[k] = against_reference(t, ld[k], t_from, REF[k])
        rows.append(table_row(k, result[k]))
    before = periodic_stats(t[t < t_from], ld["lift"][t < t_from], t_from - args.analyse)
    ncell = bench_tools.fluid_cells(out / "fluid")
    runner.print_table(rows, TABLE)
    print(f"CFD3 level {args.level:g}, boundary layer {args.boundary_layer:g}, wake {args.wake:g} ({ncell} cells), "
          f"dt {args.dt:g}, {args.outer} outer correctors, p {args.p_solver}: wall {res.wall_s:.0f} s")
    runner.write_csv(args.name, {"time": t, "drag": ld["drag"], "lift": ld["lift"]})
    p = runner.write_json(args.name, {
        **result, "level": args.level, "boundary_layer": args.boundary_layer, "wake": args.wake, "dt": args.dt,
        "outer": args.outer, "p_solver": args.p_solver, "end_time": args.end, "analysed_from": t_from, "cells": ncell,
        "lift_amplitude_previous_span": before.get("amplitude"), "wall_s": res.wall_s, "loop_s": res.loop_s})
    print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
