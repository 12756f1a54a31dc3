"""The observed order in dt of the coupled flap (coarse mesh): ``python -m
cases.perpendicular_flap.time_order`` runs case.toml with the fluid on ``backward`` (BDF2) and
the flap on Newmark's average acceleration, tight tolerances (bench.py's TIGHT_FLUID: every
fluid field to 1e-12) and a tight coupling (parallel-implicit, the flap as lead, relative 1e-7
on the displacement, 1e-6 on the force) at dt, dt/2, dt/4, ... to a fixed ``--end``, and
reports the tip displacement there, the successive differences, the observed orders
p = log2(d_k / d_(k+1)) and the Richardson-extrapolated tip (coupler/reference/tube1d_order.py
has the formulas). Writes build/bench/flap_time_order_<ddt>_outer<N>.json.

The case's inflow starts impulsively (10 m/s at t = 0): the solution is not smooth at t = 0,
and an order measured at small t carries that start-up layer. ``--ramp T`` ramps the inflow
instead, 10 (1 - cos(pi t / T)) / 2 m/s for t < T (a uniformFixedValue table of 81 samples),
so that the start is smooth.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from cases import bench_tools, runner
from coupler.reference.tube1d_order import observed_orders, richardson
from fluid_openfoam.foam_dict import Raw

from .bench import TIGHT_COUPLING, TIGHT_FLUID

HERE = Path(__file__).resolve().parent


def ramped_inlet(t_ramp: float, u_in: float = 10.0, samples: int = 81) -> dict:
    """The inlet's U condition: u_in (1 - cos(pi t / t_ramp)) / 2 along x for t < t_ramp, then u_in."""
    ts = np.linspace(0.0, t_ramp, samples)
    rows = " ".join(f"({t:.8g} ({u_in * 0.5 * (1.0 - math.cos(math.pi * t / t_ramp)):.12g} 0 0))" for t in ts)
    return {"type": "uniformFixedValue", "uniformValue": Raw(f"table ({rows} (1e6 ({u_in:g} 0 0)))"),
            "value": Raw("uniform (0 0 0)")}


def tip_at_end(dt: float, end: float, level: float, ddt: str, outer: int, ramp: float = 0.0) -> dict:
    out = bench_tools.RUNS / f"flap_order_{ddt}_outer{outer}{f'_ramp{ramp:g}' if ramp else ''}_dt{dt:g}"
    params = {"level": level, "ddt": ddt, **({"inlet_bc": ramped_inlet(ramp)} if ramp else {})}
    fluid = {"generator_params": params, **TIGHT_FLUID}
    if outer > 1:              # PIMPLE outer correctors: the convecting flux iterated within the step
        fluid["pimple"] = {"n_outer_correctors": outer}
    over = {"participants": {"fluid": fluid,
                             "solid": {"time": runner.Replace({"scheme": "newmark", "beta": 0.25, "gamma": 0.5}),
                                       "output": None}},
            "coupling": TIGHT_COUPLING, "run": {"record": [], "write_interval": 100000}}
    case = bench_tools.scene(HERE / "case.toml", out, over, end=end, dt=dt)
    res = runner.run(case)
    tip = runner.read_csv(out / "watch_tip.csv")
    return {"dt": dt, "tip_x": float(tip["tip_x"][-1]), "tip_y": float(tip["tip_y"][-1]),
            "iters_mean": res.iters_mean, "wall_s": res.wall_s}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dt", type=float, nargs="+", default=[0.02, 0.01, 0.005, 0.0025])
    ap.add_argument("--end", type=float, default=0.4)
    ap.add_argument("--level", type=float, default=1)
    ap.add_argument("--ddt", default="backward", choices=("backward", "Euler"))
    ap.add_argument("--outer", type=int, default=1, help="PIMPLE outer correctors (1: the case's PISO mode)")
    ap.add_argument("--ramp", type=float, default=0.0,
                    help="ramp the inflow smoothly over this many seconds (0: the case's impulsive start)")
    a = ap.parse_args(argv)
    rows = [tip_at_end(dt, a.end, a.level, a.ddt, a.outer, a.ramp) for dt in a.dt]
    sols = [np.array([r["tip_x"]]) for r in rows]
    diffs, orders = observed_orders(sols)
    star = float(richardson(sols[-2], sols[-1], orders[-1])[0])
    for r in rows:
        r["error_vs_extrapolated"] = abs(r["tip_x"] - star)
    runner.print_table(rows, ["dt", "tip_x", "error_vs_extrapolated", "iters_mean", "wall_s"])
    print("differences", " ".join(f"{d:.3e}" for d in diffs), "; observed orders",
          " ".join(f"{p:.3f}" for p in orders), f"; extrapolated tip_x {star:.8e} m")
    name = f"flap_time_order_{a.ddt}_outer{a.outer}" + (f"_ramp{a.ramp:g}" if a.ramp else "")
    p = runner.write_json(name, {"end": a.end, "level": a.level, "ddt": a.ddt, "outer": a.outer, "ramp": a.ramp,
                                 "rows": rows, "differences": diffs, "orders": orders, "tip_x_extrapolated": star})
    print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
