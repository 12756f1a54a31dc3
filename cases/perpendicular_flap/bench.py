"""`make bench-flap`: the perpendicular flap, coupled, against a tight reference and its two light
scenes, all in one run on this machine:

  coupled           case.toml: serial-implicit with the flap as lead (one fluid solve per window
                    where the flap allows it; coupler/schemes/lead.py), the fluid's measured
                    solver settings (case.toml's [participants.fluid.solvers] and pimple tables)
  coupled_parallel  the same fluid, parallel-implicit IQN-ILS with the flap as lead and both
                    measures (the coupling before the one-solve option)
  coupled_previous  the previous default: that coupling and the generator's fluid settings
  tight             the reference: every fluid field to 1e-12 (the case's 4 correctors with
                    consistent), coupling to 1e-7 (displacement) and 1e-6 (force)
  fluid_only        rigid.toml (flap rigid: no solid, no mesh motion), case.toml's fluid settings
  prescribed        replay.toml (the fluid alone replaying the coupled run's recorded interface
                    displacements, one pass per window, no solid), case.toml's fluid settings

Writes build/bench/flap.json (first peak, iterations and fluid solves per window, the tip's
largest distance from the tight run, the cost ratios, where the time goes, the wall time of
every scene) and build/bench/flap.csv (time, tip_dx, tip_dy, tight_dx), prints a table, and
plots build/bench/flap.png. ``--end`` shortens the runs (default 5 s, the case's end time).

There is no published tip history for this fluid case (docs/references.md section 4): the error
is measured against the tight run of the same script.
"""

from __future__ import annotations

import argparse
import sys
import tomllib
from pathlib import Path

import numpy as np

from cases import bench_tools, runner
from coupler.history import read as read_history
from coupler.series import first_peak

from .post import plot_tip

HERE = Path(__file__).resolve().parent


# The coupling before the one-solve option: parallel-implicit, the flap as lead in each
# window's first iteration, displacement and force relative 5e-4.
PARALLEL = {"scheme": "parallel-implicit", "lead": ["solid"],
            "convergence": [{"type": "relative", "data": "Displacement", "limit": 5e-4},
                            {"type": "relative", "data": "Force", "limit": 5e-4}]}
# tight tolerances, the case's discretisation (its PIMPLE table: 4 correctors, consistent); how
# far 4 correctors are from a converged pressure-velocity splitting (24) is the flap study's
# reference (cases/perpendicular_flap/studies/solvers.toml)
TIGHT_FLUID = {"solvers": runner.Replace({"p": {"tolerance": 1e-12, "rel_tol": 0.0},
                                          "U": {"tolerance": 1e-12, "rel_tol": 0.0},
                                          "cellDisplacement": {"tolerance": 1e-12, "rel_tol": 0.0}})}
TIGHT_COUPLING = {**PARALLEL, "convergence": [{"type": "relative", "data": "Displacement", "limit": 1e-7},
                                               {"type": "relative", "data": "Force", "limit": 1e-6}]}
COUPLED = ("coupled", "coupled_parallel", "coupled_previous", "tight")
SCENES = (("coupled", "case.toml"), ("coupled_parallel", "case.toml"), ("coupled_previous", "case.toml"),
          ("tight", "case.toml"), ("fluid_only", "rigid.toml"), ("prescribed", "replay.toml"))


def fluid_solves_per_window(history: Path) -> float:
    """Mean over the windows of the fluid's solves (the history's /windows/solves/fluid)."""
    return float(np.mean(read_history(history)["windows"]["solves"]["fluid"]))


def case_fluid_settings(static: bool = False) -> dict:
    """case.toml's fluid solver and PIMPLE tables (the light scenes run the same fluid; a static
    mesh has no cellDisplacement to solve)."""
    fluid = tomllib.loads((HERE / "case.toml").read_text())["participants"]["fluid"]
    solvers = {f: t for f, t in fluid.get("solvers", {}).items()
               if not (static and f.startswith("cellDisplacement"))}
    return {"solvers": runner.Replace(solvers), "pimple": runner.Replace(fluid.get("pimple", {}))}


def scene_overrides(name: str, level: float) -> dict:
    """What scene ``name`` changes in its case file (beyond the run's directory and end)."""
    fluid = {"generator_params": {"level": level}}
    o = {"participants": {"fluid": fluid}}
    if name in ("fluid_only", "prescribed"):
        fluid.update(case_fluid_settings(static=(name == "fluid_only")))
    if name == "prescribed":
        o["participants"]["replay"] = {"file": "build/runs/flap_bench_coupled/data.h5"}
    if name != "coupled":
        o["run"] = {"record": []}
    if name in ("coupled_parallel", "coupled_previous"):
        o["coupling"] = PARALLEL
    if name == "coupled_previous":
        fluid.update(solvers=None, pimple=None)
    if name == "tight":
        o["coupling"] = TIGHT_COUPLING
        fluid.update(TIGHT_FLUID)
    return o


def run_scenes(end: float, level: float) -> tuple[dict, list[dict]]:
    """Every scene of :data:`SCENES`, one after another: results and table rows."""
    res, rows = {}, []
    for name, file in SCENES:
        case = bench_tools.scene(HERE / file, bench_tools.RUNS / f"flap_bench_{name}",
                                 scene_overrides(name, level), end=end)
        print(f"-- {name}: {case.run.windows} windows", flush=True)
        r = runner.run(case)
        res[name] = r
        rows.append({"scene": name, "level": level, "dt": case.run.dt, "scheme": case.coupling.scheme,
                     "accelerator": case.coupling.acceleration.type if case.coupling.acceleration else "-",
                     "iters_mean": r.iters_mean, "iters_max": r.iters_max, "wall_s": r.wall_s,
                     "loop_s": r.loop_s,
                     "fluid_solves_per_window": fluid_solves_per_window(r.history) if r.history else None})
    return res, rows


def summary(res: dict, rows: list[dict], end: float, level: float) -> dict:
    """flap.json: the coupled run against the tight one and against its light scenes."""
    tip = tip_history("coupled")
    peak, peak_t = first_peak(tip["time"], tip["tip_x"])
    c = res["coupled"]
    scenes = {name: {"iters_mean": r.iters_mean, "fluid_solves_per_window": row["fluid_solves_per_window"],
                     "wall_s": r.wall_s, "loop_s": r.loop_s}
              for (name, r), row in zip(res.items(), rows)}
    for name in COUPLED:
        scenes[name]["tip_error_vs_tight"] = tip_error(name)
    return {
        "first_peak": peak, "first_peak_time": peak_t,
        "iters_mean": c.iters_mean, "iters_max": c.iters_max,
        "fluid_solves_per_window": scenes["coupled"]["fluid_solves_per_window"],
        # max over the run of |tip x - tight tip x| (m), and relative to the tight run's range
        "tip_error_vs_tight": scenes["coupled"]["tip_error_vs_tight"],
        "tip_error_vs_tight_rel_range": scenes["coupled"]["tip_error_vs_tight"] / tip_range("tight"),
        # ratios of the time-window loops (set-up: meshing, JIT, start-up excluded; in wall_s)
        "coupled_over_fluid_only": c.loop_s / res["fluid_only"].loop_s,
        "coupled_over_prescribed_motion": c.loop_s / res["prescribed"].loop_s,
        "coupled_wall_s": c.wall_s, "coupled_loop_s": c.loop_s,
        "scenes": scenes,
        "time_split_coupled_s": c.times,
        "level": level, "end_time": end, "rows": rows,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--end", type=float, default=5.0)
    ap.add_argument("--level", type=float, default=1.0)
    args = ap.parse_args(argv)
    res, rows = run_scenes(args.end, args.level)
    out = summary(res, rows, args.end, args.level)
    runner.print_table(rows, ["scene", "level", "dt", "scheme", "accelerator", "iters_mean", "iters_max",
                              "fluid_solves_per_window", "wall_s", "loop_s"])
    print(f"first peak of tip_dx: {out['first_peak']:.5f} m at t = {out['first_peak_time']:.3f} s")
    print(f"fluid solves per window {out['fluid_solves_per_window']:.2f}; tip within "
          f"{out['tip_error_vs_tight']:.2e} m of the tight run ({out['tip_error_vs_tight_rel_range']:.1e} of its range); "
          f"coupled / prescribed motion = {out['coupled_over_prescribed_motion']:.2f}, "
          f"coupled / fluid only = {out['coupled_over_fluid_only']:.2f}; the coupled loop {out['coupled_loop_s']:.1f} s")
    print("coupled run, where the time goes: " + ", ".join(f"{k} {v:.1f} s" for k, v in res["coupled"].times.items()))
    tip, tight = tip_history("coupled"), tip_history("tight")
    runner.write_csv("flap", {"time": tip["time"], "tip_dx": tip["tip_x"], "tip_dy": tip["tip_y"],
                              "tight_dx": tight["tip_x"]})
    p = runner.write_json("flap", out)
    plot_tip(tip, bench_tools.BENCH / "flap.png")
    print(f"wrote {p}, {bench_tools.BENCH / 'flap.csv'}, {bench_tools.BENCH / 'flap.png'}")
    return 0


def tip_history(name: str) -> dict:
    return runner.read_csv(bench_tools.RUNS / f"flap_bench_{name}" / "watch_tip.csv")


def tip_range(name: str) -> float:
    x = tip_history(name)["tip_x"]
    return float(x.max() - x.min())


def tip_error(name: str) -> float:
    """Largest distance over the run of scene ``name``'s tip x from the tight run's (m)."""
    return float(np.max(np.abs(tip_history(name)["tip_x"] - tip_history("tight")["tip_x"])))


if __name__ == "__main__":
    sys.exit(main())
