"""Is the dt study's scatter at the finest dt the fluid's solver tolerances? case.toml at one dt
(default 5e-5, 10 ms) with every fluid field solved to 1e-11 (relTol 0), measured as the dt
study measures (cases/elastic_tube_3d/wall_measures.py); compare with build/bench/tube_dt/<dt>.json.

Run:  python -m cases.elastic_tube_3d.check_tolerance [--dt 5e-5]
"""

from __future__ import annotations

import argparse
import json
import sys

from cases import bench_tools, runner

from .wall_measures import run_case

TIGHT = {"p": {"solver": "PCG", "preconditioner": "DIC", "tolerance": 1e-11, "rel_tol": 0.0},
         "U": {"solver": "smoothSolver", "smoother": "symGaussSeidel", "tolerance": 1e-11, "rel_tol": 0.0},
         "cellDisplacement": {"solver": "PCG", "preconditioner": "DIC", "tolerance": 1e-11, "rel_tol": 0.0,
                              "min_iter": 20}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dt", type=float, default=5e-5)
    args = ap.parse_args(argv)
    over = {"participants": {"fluid": {"solvers": runner.Replace(TIGHT)}}}
    row = run_case(f"tube_dt{args.dt:g}_tight", args.dt, 0.01, over)
    out = {k: v for k, v in row.items() if k != "series"}
    cached = bench_tools.BENCH / "tube_dt" / f"{args.dt:g}.json"
    if cached.is_file():
        base = json.loads(cached.read_text())
        for q in ("peak_ur_mid", "peak_time", "wave_speed"):
            out[f"rel_change_{q}"] = (row[q] - base[q]) / base[q]
    for k in sorted(out):
        print(f"{k}: {out[k]}")
    runner.write_json(f"tube_tolerance_dt{args.dt:g}", out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
