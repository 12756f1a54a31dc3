"""`make bench-arch` / `make bench-arch-coarse`: the aortic arch of seed 001, steady inflow at
Re = 1350 and 4000 with one- and three-layer walls (seed Figs. 3, 5-8), coupled with implicit
IQN-ILS; the seed's loose coupling (serial-explicit) and Aitken on the same case for the
coupling comparison; the seed's findings measured (``findings`` in build/bench/arch.json).

Writes build/bench/arch.json (and the same as arch_<resolution>.json), the CSV tables
build/bench/arch_<resolution>_{along,profiles}_<run>.csv and the figures
build/bench/arch_<resolution>_fig{3,5,6,7,8}_*.png, and prints a table with the wall time per
run. ``--coarse``: the CI mesh (a few thousand cells each side),
short comparisons; the default: the medium mesh. ``--pulsatile`` adds the pulsatile runs: the
three- and one-layer walls with IQN-ILS (Figs. 4-8 at t1..t4) and the pulsatile coupling
comparison (``pcompare_*``: loose and Aitken against IQN-ILS, ``--compare-cycles``); with
``--merge --only NAME...`` single runs are added to a saved arch_<resolution>.json.

The bench's parts: plan.py (the runs), sampling.py (what each window measures), findings.py
(the seed's claims), compare.py (the coupling, time-step and mesh comparisons), figures.py
(tables and figures). Nothing is tuned to the seed's claims: every finding is computed from
the runs, with the criterion stated next to it.
"""

from __future__ import annotations

import argparse
import json
import time
import traceback
from pathlib import Path

import numpy as np

from cases import bench_tools, runner
from solid_fenicsx.materials import layer_moduli

from . import compare, figures, fluid_case, plan
from . import mesh as M
from .findings import findings
from .sampling import ArchObserver


def run_case(name, Re, wall, coupling, resolution, dt, end, average: float = 0.25, sample_times=()) -> dict:
    """One run of the plan and its series; a run that stops (a diverging loose coupling ends in
    a fluid crash) is recorded with its error and the windows it finished."""
    case = plan.load_case(name, Re, wall, coupling, resolution, dt, end, pulsatile=bool(sample_times))
    keep = bench_tools.Keep(ArchObserver, end, average, sample_times)
    t0 = time.perf_counter()
    status, err = "ok", ""
    try:
        res = runner.run(case, observers=[keep])
        iters, wall_s, loop_s, split = res.iterations, res.wall_s, res.loop_s, res.times
    except Exception as exc:
        status, err = "diverged", f"{type(exc).__name__}: {str(exc).splitlines()[0][:200]}"
        o = keep.observer
        iters, wall_s, loop_s, split = [r[1] for r in o.rows] if o else [], time.perf_counter() - t0, None, {}
        traceback.print_exc(limit=1)
    o = keep.observer
    rows = np.array(o.rows) if o and o.rows else np.zeros((0, 5))
    out = {"name": name, "Re": Re, "wall": wall, "coupling": coupling, "resolution": resolution, "dt": dt,
           "end": end, "status": status, "error": err, "windows": len(rows),
           "iters_mean": float(np.mean(iters)) if len(iters) else None,
           "iters_max": int(max(iters)) if len(iters) else None, "wall_s": wall_s, "loop_s": loop_s,
           "time_split_s": split, "U_mean": fluid_case.mean_velocity(Re),
           "series": {"t": rows[:, 0].tolist(), "iterations": rows[:, 1].tolist(),
                      "u_max": rows[:, 2].tolist(), "p_asc": rows[:, 3].tolist(), "ur_asc": rows[:, 4].tolist()}}
    if len(rows) >= 8:
        # steadiness over the averaging part of the run: (max - min) / |mean|
        last = rows[-max(len(rows) // 4, 3):]
        for i, k in ((2, "u_max"), (3, "p_asc"), (4, "ur_asc")):
            out[f"steady_change_{k}"] = float(np.ptp(last[:, i]) / max(abs(last[:, i].mean()), 1e-300))
    if o is not None and status == "ok":
        out["samples"] = {"end": o.averaged(), **o.instants}
    if len(rows):
        out["p_asc"], out["u_max"], out["ur_asc"] = float(rows[-1, 3]), float(rows[-1, 2]), float(rows[-1, 4])
    return out


def _strip(r: dict) -> dict:
    """JSON-friendly copy (numpy arrays -> lists)."""
    def conv(x):
        if isinstance(x, dict):
            return {str(k): conv(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [conv(v) for v in x]
        if isinstance(x, np.ndarray):
            return x.tolist()
        if isinstance(x, np.generic):
            return x.item()
        return x
    return conv(r)


def resolution_study(paths: list[Path]) -> dict:
    """compare.resolution_study of saved arch_<resolution>.json files (coarsest first); writes
    build/bench/arch_study.json and arch_study_along.png."""
    data = [json.loads(Path(p).read_text()) for p in paths]
    out = compare.resolution_study(data)
    figures.study_figure(data, list(out["runs"]))
    runner.write_json("arch_study", _strip(out))
    return out


def _write(data: dict, tag: str) -> Path:
    """arch_<tag>.json and arch.json."""
    runner.write_json(f"arch_{tag}", _strip(data))
    return runner.write_json("arch", _strip(data))


def refind(path: Path) -> int:
    """Findings, comparisons, tables and figures recomputed from a saved arch JSON (no runs)."""
    data = json.loads(path.read_text())
    runs = data["runs"]
    data["compare"] = {**{k: v for k, v in data["compare"].items() if not k.startswith("pcompare")},
                       **compare.pulsatile_compare(runs)}
    data["findings"] = findings(runs, data["compare"])
    data["time_step_study"] = compare.time_step_study(runs)
    tag = data["resolution"]
    figures.write_tables(runs, tag)
    data["figures"] = [str(p) for p in figures.figures(runs, tag)]
    p = _write(data, tag)
    for f in data["findings"]:
        print(f"{f['verdict']:>14}  {f['claim']}")
    print(f"wrote {p}")
    return 0


def run_plan(args, res: str) -> dict[str, dict]:
    """Every run of the plan (or of ``--only``), in order, each printed when done."""
    runs = {}
    for name, Re, wall, cp, dt, end in plan.runs(args.coarse, args.pulsatile, args.compare_cycles):
        if args.only is not None and name not in args.only:
            continue
        print(f"-- {name}: Re {Re:g}, {wall}, {cp}, dt {dt:g}, to {end:g} s", flush=True)
        if plan.is_pulsatile(name):
            runs[name] = run_case(name, Re, wall, cp, res, dt, end, average=0.0, sample_times=plan.sample_times(end))
        else:
            runs[name] = run_case(name, Re, wall, cp, res, dt, end, average=plan.averaged_fraction(name))
        r = runs[name]
        print(f"   {r['status']}: {r['windows']} windows, {r['wall_s']:.1f} s, iterations mean {r['iters_mean']}", flush=True)
    return runs


def print_runs(runs: dict) -> list[dict]:
    """The table of the runs (printed), as rows."""
    table = []
    for key, r in runs.items():
        table.append({"run": key, "status": r["status"], "windows": r["windows"], "dt": r["dt"],
                      "iters_mean": r["iters_mean"], "iters_max": r["iters_max"], "wall_s": r["wall_s"],
                      "u_max_um": (r.get("u_max") or float("nan")) * 1e6, "p_asc_Pa": r.get("p_asc"),
                      "ur_asc_um": (r.get("ur_asc") or float("nan")) * 1e6,
                      "chg_p": r.get("steady_change_p_asc"), "chg_u": r.get("steady_change_u_max")})
    print()
    runner.print_table(table, ["run", "status", "windows", "dt", "iters_mean", "iters_max", "wall_s", "u_max_um",
                               "ur_asc_um", "p_asc_Pa", "chg_p", "chg_u"])
    return table


def report(runs: dict, res: str, n_cmp: int, t_all: float) -> int:
    """Comparisons, findings, tables, figures and build/bench/arch*.json of the runs."""
    cmp = {**compare.coupling_compare(runs, n_cmp), **compare.pulsatile_compare(runs)}
    table = print_runs(runs)
    F = findings(runs, cmp)
    figures.write_tables(runs, res)
    figs = figures.figures(runs, res)
    arch = plan.ARCH
    data = {"resolution": res, "cells": {"fluid": M.RESOLUTIONS[res].fluid_cells(), "wall": M.RESOLUTIONS[res].wall_cells()},
            "geometry": {"R_lumen": arch.R, "h": arch.h, "Rc": arch.Rc, "L_a": arch.L_a, "L_d": arch.L_d,
                         "reading": "0.024 m = outer diameter, lumen radius 0.010 m (the seed's Eq. 35 moduli)"},
            "layer_moduli_Pa": dict(zip(("E_i", "E_m", "E_a"), layer_moduli(plan.E_WALL, arch.h, arch.R))),
            "table": table, "findings": F, "compare": cmp, "time_step_study": compare.time_step_study(runs),
            "runs": {k: _strip({kk: vv for kk, vv in r.items()}) for k, r in runs.items()},
            "figures": [str(p) for p in figs], "total_wall_s": time.perf_counter() - t_all}
    p = _write(data, res)
    print()
    for f in F:
        print(f"{f['verdict']:>14}  {f['claim']}")
    print(f"\nwrote {p} ({data['total_wall_s']:.0f} s)")
    return 0


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--coarse", action="store_true", help="CI mesh and short runs (< 20 min)")
    ap.add_argument("--only", nargs="*", default=None, help="run only these runs (names in the table)")
    ap.add_argument("--pulsatile", action="store_true",
                    help="add the pulsatile runs (three cycles of the ADAN56 waveform): three- and one-layer "
                         "IQN-ILS, and the loose / Aitken comparison (pcompare_*); without it --coarse has none "
                         "and the medium plan only the three-layer IQN-ILS one")
    ap.add_argument("--compare-cycles", type=int, default=3,
                    help="with --pulsatile: cycles of the pulsatile loose / Aitken comparison runs (default 3)")
    ap.add_argument("--merge", action="store_true",
                    help="keep the runs of the saved arch_<resolution>.json that are not rerun")
    ap.add_argument("--refind", type=Path, default=None,
                    help="recompute findings, tables and figures from a saved arch JSON (no runs)")
    ap.add_argument("--study", type=Path, nargs="+", default=None,
                    help="compare saved arch_<resolution>.json files, coarsest first (no runs)")
    return ap


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    if args.study:
        for k, row in resolution_study(args.study)["runs"].items():
            print(k, {kk: vv for kk, vv in row.items()})
        return 0
    if args.refind is not None:
        return refind(args.refind)
    res = "coarse" if args.coarse else "medium"
    t_all = time.perf_counter()
    M.wall_mesh(res)
    runs = run_plan(args, res)
    if args.merge:
        old = bench_tools.BENCH / f"arch_{res}.json"
        if old.exists():
            runs = {**json.loads(old.read_text())["runs"], **runs}
    return report(runs, res, plan.compare_windows(args.coarse), t_all)


if __name__ == "__main__":
    raise SystemExit(main())
