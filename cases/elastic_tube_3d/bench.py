"""`make bench-tube`: the pressure wave in the 3-D flexible tube (docs/references.md section 2)
with the case file's defaults (acceleration, coupling tolerance, fluid settings, time schemes).

Runs case.toml once (level 1, 100 windows of 1e-4 s) and measures the IQN iterations per window
(goal of issue 15: at most 4.5 at a relative tolerance of 1e-5), the peak of u_r at mid-length,
its time and the wave speed (cases/elastic_tube_3d/wall_measures.py). The time-step study
(`make bench-tube-dt`, cases/elastic_tube_3d/bench_dt.py, build/bench/tube_dt.json) gives the
Richardson-extrapolated values and observed orders; this bench reads them and states how far the
default run's values are from them (goal of issue 16: within 3 %). Without tube_dt.json those
fields are null and the bench says so.

Writes build/bench/tube.json, build/bench/tube.csv (time, ur_mid) and build/bench/tube.png.
"""

from __future__ import annotations

import argparse
import json
import sys
import tomllib

from cases import bench_tools, runner

from .bench_dt import QUANTITIES, WITHIN
from .wall_measures import C_MK, HERE, UR_STATIC, run_case

GOAL_ITERS = 4.5


def defaults() -> dict:
    """What the default run uses: the coupling's acceleration, measures and predictor, the fluid's
    solvers / pimple tables and generator parameters, the solid's time scheme."""
    raw = tomllib.loads((HERE / "case.toml").read_text())
    c, f = raw["coupling"], raw["participants"]["fluid"]
    return {"acceleration": c.get("acceleration"), "convergence": c.get("convergence"),
            "predictor": c.get("predictor"), "fluid_solvers": f.get("solvers", {}), "fluid_pimple": f.get("pimple", {}),
            "fluid_generator_params": f.get("generator_params", {}),
            "solid_time": raw["participants"]["solid"].get("time")}


def against_dt_study(row: dict) -> dict:
    """The dt study's extrapolations and this run's errors against them (None without it)."""
    path = bench_tools.BENCH / "tube_dt.json"
    if not path.is_file():
        print(f"no {path}: run `make bench-tube-dt` for the extrapolated values", flush=True)
        return {"peak_ur_mid_extrapolated": None, "observed_order_dt": None}
    dt = json.loads(path.read_text())
    out = {k: dt[k] for k in dt if k.endswith("_extrapolated") or k.startswith("observed_order")}
    out.update(dt_study=str(path), dt_study_cheapest_dt=dt["cheapest_dt_within_3pct"],
               dt_study_cheapest_wall_s=dt["cheapest_wall_s"])
    for q in QUANTITIES:
        ref = dt[f"{q}_extrapolated"]
        err = abs(row[q] - ref) / abs(ref) if ref else None
        out[f"err_{q}_vs_extrapolated"] = err
        out[f"{q}_within_3pct"] = err is not None and err <= WITHIN
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--windows", type=int, default=100)
    args = ap.parse_args(argv)
    dt = 1e-4
    print(f"-- case.toml, level 1, {args.windows} windows of {dt:g} s", flush=True)
    row = run_case("tube_default", dt, args.windows * dt)
    cols = ["dt", "windows", "iters_mean", "iters_max", "wall_s", "loop_s", "peak_ur_mid", "peak_time", "wave_speed"]
    runner.print_table([row], cols)
    out = {"iters_per_window": row["iters_mean"], "iters_max": row["iters_max"],
           "iters_goal": GOAL_ITERS, "iters_goal_met": row["iters_mean"] <= GOAL_ITERS,
           "wall_s": row["wall_s"], "loop_s": row["loop_s"], "time_split_s": row["time_split_s"],
           "peak_ur_mid": row["peak_ur_mid"], "peak_time": row["peak_time"], "wave_speed": row["wave_speed"],
           "moens_korteweg": C_MK, "static_lame": UR_STATIC, "defaults": defaults()}
    out.update(against_dt_study(row))
    for k in sorted(out):
        if k.startswith("err_") or k.endswith("_extrapolated") or k.startswith("observed_order"):
            print(f"{k}: {out[k]}")
    print(f"IQN iterations per window {row['iters_mean']:.2f} (goal <= {GOAL_ITERS}); "
          f"Moens-Korteweg c0 = {C_MK:.3f} m/s; static Lame u_r = {UR_STATIC * 1e3:.4f} mm")
    runner.write_csv("tube", row["series"])
    p = runner.write_json("tube", out)
    plot(row, bench_tools.BENCH / "tube.png")
    print(f"wrote {p}, {bench_tools.BENCH / 'tube.csv'}, {bench_tools.BENCH / 'tube.png'}")
    return 0


def plot(row: dict, path) -> None:
    fig, a = bench_tools.pyplot().subplots(1, 1, figsize=(6, 4))
    a.plot(row["series"]["time"] * 1e3, row["series"]["ur_mid"] * 1e3, label="case.toml")
    a.axhline(UR_STATIC * 1e3, color="k", lw=0.5, ls="--", label="static Lame")
    a.set_xlabel("t [ms]")
    a.set_ylabel("u_r at mid-length [mm]")
    a.legend(fontsize=7)
    bench_tools.save_figure(fig, path)


if __name__ == "__main__":
    sys.exit(main())
