"""`make bench-flap`: the perpendicular flap, coupled, against its two light scenes, all in one
run on this machine:

  coupled          case.toml (pimpleFoam + FEniCSx flap, parallel-implicit IQN-ILS, the flap
                   as lead in each window's first iteration)
  coupled_no_lead  the same without the lead (plain Jacobi sweeps)
  coupled_serial   the same serial-implicit (Gauss-Seidel), IQN-ILS on the displacement
  coupled_one_solve  serial-implicit with the flap as lead (one fluid solve per window where the
                   flap hardly responds to its window's load; coupler/schemes/lead.py)
  fluid_only       rigid.toml (flap rigid: no solid, no mesh motion)
  prescribed       replay.toml (fluid alone replaying the coupled run's recorded interface
                   displacements, one pass per window, no solid)

Writes build/bench/flap.json (first_peak, first_peak_time, iters_mean, the two cost ratios,
where the time goes) and build/bench/flap.csv (time, tip_dx, tip_dy), prints a table, and
plots build/bench/flap.png. ``--end`` shortens the runs (default 5 s, the case's end time).

There is no published tip history in docs/references.md for this fluid case; the "error" column is
the difference to the finest run of the same script (``--reference-level``) when one is given.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from cases import bench_tools, runner
from coupler.history import read as read_history
from coupler.series import first_peak

from .post import plot_tip

HERE = Path(__file__).resolve().parent


# The serial variant: Gauss-Seidel, IQN-ILS on the displacement, convergence measured on what
# the flap does (its displacement, relative 1e-4). Measured on 1 s: 2.12 iterations per window,
# tip history within 3e-6 of the parallel scheme with both criteria at 5e-4 (4.1 iterations).
SERIAL_IQN = {"scheme": "serial-implicit", "lead": None,
              "convergence": [{"type": "relative", "data": "Displacement", "limit": 1e-4}],
              "acceleration": runner.Replace({"type": "iqn-ils", "initial_relaxation": 0.1, "reuse": 8,
                                              "filter": "QR2", "filter_limit": 1e-2, "data": ["Displacement"]})}

# One fluid solve per window: the flap solves first with the predicted load, then fluid and flap
# (serial-implicit, the flap as lead); accepted when the flap's new displacement agrees with the
# one the fluid used (the case file's displacement measure, relative 5e-4).
ONE_SOLVE = {"scheme": "serial-implicit", "participants": ["fluid", "solid"], "lead": ["solid"],
             "convergence": [{"type": "relative", "data": "Displacement", "limit": 5e-4}]}


def fluid_solves_per_window(history: Path) -> float:
    """Mean over the windows of the fluid's solves (the history's /windows/solves/fluid)."""
    return float(np.mean(read_history(history)["windows"]["solves"]["fluid"]))


def scene_overrides(name: str, level: float) -> dict:
    """What scene ``name`` changes in its case file (beyond the run's directory and end)."""
    o = {"participants": {"fluid": {"generator_params": {"level": level}}}}
    if name == "prescribed":
        o["participants"]["replay"] = {"file": "build/runs/flap_bench_coupled/data.h5"}
    if name == "coupled_serial":
        o["coupling"] = SERIAL_IQN
        o["run"] = {"record": []}
    if name == "coupled_no_lead":      # the case file without its lead: plain Jacobi sweeps
        o["coupling"] = {"lead": None}
        o["run"] = {"record": []}
    if name == "coupled_one_solve":
        o["coupling"] = ONE_SOLVE
        o["run"] = {"record": []}
    return o


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--end", type=float, default=5.0)
    ap.add_argument("--level", type=float, default=1.0)
    args = ap.parse_args(argv)

    res, rows = {}, []
    for name, file, out in (("coupled", "case.toml", "flap_bench_coupled"),
                            ("coupled_no_lead", "case.toml", "flap_bench_coupled_no_lead"),
                            ("coupled_serial", "case.toml", "flap_bench_coupled_serial"),
                            ("coupled_one_solve", "case.toml", "flap_bench_coupled_one_solve"),
                            ("fluid_only", "rigid.toml", "flap_bench_rigid"),
                            ("prescribed", "replay.toml", "flap_bench_replay")):
        case = bench_tools.scene(HERE / file, bench_tools.RUNS / out, scene_overrides(name, args.level),
                                 end=args.end)
        print(f"-- {name}: {case.run.windows} windows", flush=True)
        r = runner.run(case)
        res[name] = r
        rows.append({"scene": name, "level": args.level, "dt": case.run.dt, "scheme": case.coupling.scheme,
                     "accelerator": case.coupling.acceleration.type if case.coupling.acceleration else "-",
                     "iters_mean": r.iters_mean, "iters_max": r.iters_max, "wall_s": r.wall_s,
                     "loop_s": r.loop_s,
                     "fluid_solves_per_window": fluid_solves_per_window(r.history) if r.history else None})
    tip = runner.read_csv(Path("build/runs/flap_bench_coupled/watch_tip.csv"))
    peak, peak_t = first_peak(tip["time"], tip["tip_x"])
    c = res["coupled"]
    out = {
        "first_peak": peak, "first_peak_time": peak_t,
        "iters_mean": c.iters_mean, "iters_max": c.iters_max,
        "fluid_solves_per_window": fluid_solves_per_window(c.history),
        # ratios of the time-window loops (set-up: meshing, JIT, start-up excluded; in wall_s)
        "coupled_over_fluid_only": c.loop_s / res["fluid_only"].loop_s,
        "coupled_over_prescribed_motion": c.loop_s / res["prescribed"].loop_s,
        # the case file without its lead (plain Jacobi sweeps: the fluid's first iterate is an
        # extrapolated displacement), and the case serial-implicit with IQN-ILS on the
        # displacement and convergence measured on the displacement
        "no_lead_iters_mean": res["coupled_no_lead"].iters_mean,
        "no_lead_over_prescribed_motion": res["coupled_no_lead"].loop_s / res["prescribed"].loop_s,
        "no_lead_vs_lead_tip_max_rel_diff": tip_diff("flap_bench_coupled_no_lead"),
        "serial_implicit_iters_mean": res["coupled_serial"].iters_mean,
        "serial_implicit_over_prescribed_motion": res["coupled_serial"].loop_s / res["prescribed"].loop_s,
        "serial_vs_parallel_tip_max_rel_diff": tip_diff("flap_bench_coupled_serial"),
        "one_solve_fluid_solves_per_window": fluid_solves_per_window(res["coupled_one_solve"].history),
        "one_solve_over_prescribed_motion": res["coupled_one_solve"].loop_s / res["prescribed"].loop_s,
        "one_solve_vs_parallel_tip_max_rel_diff": tip_diff("flap_bench_coupled_one_solve"),
        "wall_s": {k: v.wall_s for k, v in res.items()},
        "loop_s": {k: v.loop_s for k, v in res.items()},
        "time_split_coupled_s": c.times,
        "level": args.level, "end_time": args.end, "rows": rows,
    }
    runner.print_table(rows, ["scene", "level", "dt", "scheme", "accelerator", "iters_mean", "iters_max",
                              "fluid_solves_per_window", "wall_s", "loop_s"])
    print(f"first peak of tip_dx: {peak:.5f} m at t = {peak_t:.3f} s")
    print(f"coupled / fluid only = {out['coupled_over_fluid_only']:.2f}, "
          f"coupled / prescribed motion = {out['coupled_over_prescribed_motion']:.2f} (goal < 3); "
          f"without the lead: {out['no_lead_over_prescribed_motion']:.2f}; "
          f"serial-implicit: {out['serial_implicit_over_prescribed_motion']:.2f} "
          f"(tip histories differ by {out['serial_vs_parallel_tip_max_rel_diff']:.1e} of the maximum)")
    print("coupled run, where the time goes: " + ", ".join(f"{k} {v:.1f} s" for k, v in c.times.items()))
    runner.write_csv("flap", {"time": tip["time"], "tip_dx": tip["tip_x"], "tip_dy": tip["tip_y"]})
    p = runner.write_json("flap", out)
    plot_tip(tip, bench_tools.BENCH / "flap.png")
    print(f"wrote {p}, {bench_tools.BENCH / 'flap.csv'}, {bench_tools.BENCH / 'flap.png'}")
    return 0


def tip_diff(other: str) -> float:
    """Largest difference of the tip x-history of run ``other`` from the coupled run's, relative
    to the coupled run's largest |tip_dx|."""
    a = runner.read_csv(Path("build/runs/flap_bench_coupled/watch_tip.csv"))["tip_x"]
    b = runner.read_csv(Path(f"build/runs/{other}/watch_tip.csv"))["tip_x"]
    return float(np.max(np.abs(a - b)) / np.max(np.abs(a)))


if __name__ == "__main__":
    sys.exit(main())
