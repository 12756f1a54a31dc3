"""The flap's fluid solver settings against run time and error (issue 15, item 2): the case
file (case.toml) run for ``--end`` seconds (default 1 s = 100 windows) with each setting of
:data:`SETTINGS` in the fluid's ``solvers`` / ``pimple`` tables (fluid_openfoam/solver_settings.py),
one run after the other. The current default runs first and again last: the two show the
machine's noise in the timings.

Per setting: wall time of the run (set-up included) and of the window loop, the fluid's time
per window (history.h5, /windows/participant_time/fluid), the CPU time of the fluid's processes
(pimpleFoam and blockMesh, from getrusage of the finished children: less sensitive than wall
time to other jobs on a shared machine; the load average before and after is recorded), coupling
iterations (= fluid solves) per window, and the tip x history (watch_tip.csv) against the tight
reference: max and rms of the difference over the run, absolute (m) and relative to the
reference's range (max - min).

Writes build/bench/flap_solvers.json (rewritten after every run; ``--resume`` skips settings
already in it) and prints a table. A bench, not a test.

  python -m cases.perpendicular_flap.bench_solvers [--end 1.0] [--only a,b] [--resume]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
from pathlib import Path

import numpy as np

from cases import bench_tools, runner
from coupler import history

HERE = Path(__file__).resolve().parent
OUT = bench_tools.BENCH / "flap_solvers.json"

TIGHT = {"p": {"tolerance": 1e-12, "rel_tol": 0.0}, "U": {"tolerance": 1e-12, "rel_tol": 0.0},
         "cellDisplacement": {"tolerance": 1e-12, "rel_tol": 0.0}}
P_PCG = {"p": {"solver": "PCG", "preconditioner": "DIC", "tolerance": 1e-8, "rel_tol": 1e-3},
         "pFinal": {"rel_tol": 0.0}}
U_SMOOTH = {"U": {"solver": "smoothSolver", "smoother": "symGaussSeidel", "tolerance": 1e-6, "rel_tol": 1e-4},
            "UFinal": {"rel_tol": 0.0}}
MOTION_SMOOTH = {"cellDisplacement": {"solver": "smoothSolver", "smoother": "symGaussSeidel", "tolerance": 1e-6,
                                      "rel_tol": 1e-4, "min_iter": 2},
                 "cellDisplacementFinal": {"rel_tol": 0.0}}
TUTORIAL = {**P_PCG, **U_SMOOTH, **MOTION_SMOOTH}
MANY = "tight_nCorrectors_24"   # the second reference: pressure correctors near their limit

# name -> (solvers table, pimple table); "default" is the generator's fvSolution as it is
SETTINGS = {
    "default": ({}, {}),
    "tight": (TIGHT, {}),
    "tutorial_like": (TUTORIAL, {"consistent": True}),
    "tutorial_like_not_consistent": (TUTORIAL, {}),
    "tutorial_like_nCorrectors_3": (TUTORIAL, {"consistent": True, "n_correctors": 3}),
    "tutorial_like_nCorrectors_2": (TUTORIAL, {"consistent": True, "n_correctors": 2}),
    "p_relTol_1e-3": ({"p": {"rel_tol": 1e-3}, "pFinal": {"rel_tol": 0.0}}, {}),
    "p_PCG_relTol_1e-3": (P_PCG, {}),
    "U_smoothSolver": (U_SMOOTH, {}),
    "motion_minIter_20": ({"cellDisplacement": {"min_iter": 20}}, {}),
    "motion_minIter_2": ({"cellDisplacement": {"min_iter": 2}}, {}),
    "motion_smoothSolver": (MOTION_SMOOTH, {}),
    "consistent": ({}, {"consistent": True}),
    # consistent changes the pressure-velocity splitting, not a tolerance: both ways with many
    # correctors show how far each is from the converged splitting
    "tight_nCorrectors_12": (TIGHT, {"n_correctors": 12}),
    "tight_nCorrectors_12_consistent": (TIGHT, {"n_correctors": 12, "consistent": True}),
    "tight_nCorrectors_24": (TIGHT, {"n_correctors": 24}),
    "tight_nCorrectors_24_consistent": (TIGHT, {"n_correctors": 24, "consistent": True}),
    "default_again": ({}, {}),
}


def run_setting(name: str, end: float) -> dict:
    """One run of the case file with setting ``name``: timings, iterations, the tip history."""
    solvers, pimple = SETTINGS[name]
    out = bench_tools.RUNS / f"flap_solvers_{name}"
    over = {"participants": {"fluid": {"solvers": solvers, "pimple": pimple}}}
    case = bench_tools.scene(HERE / "case.toml", out, over, end=end)
    print(f"-- {name}: {case.run.windows} windows", flush=True)
    load0, cpu0 = os.getloadavg()[0], children_cpu_s()
    r = runner.run(case)
    fluid_cpu = children_cpu_s() - cpu0
    h = history.read(r.history)
    tip = runner.read_csv(bench_tools.ROOT / out / "watch_tip.csv")
    return {"name": name, "solvers": solvers, "pimple": pimple, "wall_s": r.wall_s, "loop_s": r.loop_s,
            "fluid_s_per_window": float(np.mean(h["windows"]["participant_time"]["fluid"])),
            "fluid_cpu_s_per_window": fluid_cpu / case.run.windows, "load_before": load0,
            "load_after": os.getloadavg()[0],
            "iters_mean": r.iters_mean, "iters_max": r.iters_max,
            "time": tip["time"].tolist(), "tip_x": tip["tip_x"].tolist()}


def children_cpu_s() -> float:
    """User + system CPU seconds of this process's finished (waited-for) children."""
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def tip_errors(row: dict, ref: dict, suffix: str = "") -> dict:
    """Max and rms of the tip x difference to ``ref``, in m and relative to ref's range."""
    a, b = np.asarray(row["tip_x"]), np.asarray(ref["tip_x"])
    span = float(b.max() - b.min())
    d = a - b if a.shape == b.shape else np.full(a.shape, np.nan)
    emax, erms = float(np.max(np.abs(d))), float(np.sqrt(np.mean(d ** 2)))
    return {f"tip_err_max_m{suffix}": emax, f"tip_err_rms_m{suffix}": erms, f"tip_err_max_rel{suffix}": emax / span,
            f"tip_err_rms_rel{suffix}": erms / span, f"tip_range_ref_m{suffix}": span}


def save(rows: dict, end: float) -> None:
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps({"end_time": end, "case": "cases/perpendicular_flap/case.toml",
                               "runs": list(rows.values())}, indent=1))


def load_previous(end: float) -> dict:
    if not OUT.exists():
        return {}
    data = json.loads(OUT.read_text())
    return {r["name"]: r for r in data["runs"]} if data.get("end_time") == end else {}


def report(rows: dict) -> None:
    ref, many = rows.get("tight"), rows.get(MANY)
    table = []
    for r in rows.values():
        if ref is not None:
            r.update(tip_errors(r, ref))
        if many is not None:     # against the pressure-velocity splitting with many correctors
            r.update(tip_errors(r, many, "_vs_nCorrectors_24"))
        table.append({k: v for k, v in r.items() if k not in ("time", "tip_x", "solvers", "pimple")})
    runner.print_table(table, ["name", "wall_s", "loop_s", "fluid_s_per_window", "fluid_cpu_s_per_window",
                               "iters_mean", "iters_max", "tip_err_max_m", "tip_err_max_rel", "tip_err_rms_rel",
                               "tip_err_max_rel_vs_nCorrectors_24", "load_before"])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--end", type=float, default=1.0)
    ap.add_argument("--only", default="", help="comma-separated setting names (default: all)")
    ap.add_argument("--resume", action="store_true", help="keep the runs already in the JSON")
    args = ap.parse_args(argv)
    names = [n for n in args.only.split(",") if n] or list(SETTINGS)
    unknown = [n for n in names if n not in SETTINGS]
    if unknown:
        ap.error(f"unknown setting(s) {', '.join(unknown)}; known: {', '.join(SETTINGS)}")
    rows = load_previous(args.end) if args.resume else {}
    for name in names:
        if name not in rows:
            rows[name] = run_setting(name, args.end)
            save(rows, args.end)
    report(rows)
    save(rows, args.end)
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
