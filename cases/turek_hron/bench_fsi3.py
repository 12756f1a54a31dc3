"""`make bench-fsi3` (long: hours on 2 cores): Turek-Hron FSI3, the strongest added mass of the
benchmark (U = 2 m/s, Re = 200, mu_s = 2e6, rho_s/rho_f = 1). Runs the case from rest through
the 2 s inflow ramp until the flag oscillates periodically, then finds mean, amplitude and
frequency of ux(A), uy(A), drag and lift by itself (coupler/series.py) over the last
``--analyse`` seconds and compares them with the reference (mean +- amplitude [Hz]).
Writes build/bench/fsi3.json and build/bench/fsi3.csv (time, ux_mm, uy_mm, drag, lift)."""

from __future__ import annotations

import argparse
import json
import sys
import tomllib
from functools import partial
from pathlib import Path

import h5py
import numpy as np

from cases import bench_tools, runner
from coupler.resume import load_point
from coupler.series import periodic_stats

from .geometry import REFERENCE
from .sampling import P_SOLVERS, TABLE, Loads, against_reference, p_solver_table, table_row

HERE = Path(__file__).resolve().parent
REF = REFERENCE["FSI3"]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--level", type=float, default=1.0)
    ap.add_argument("--dt", type=float, default=1e-3)
    ap.add_argument("--end", type=float, default=7.0)
    ap.add_argument("--analyse", type=float, default=1.0, help="seconds at the end analysed")
    ap.add_argument("--out", default="build/runs/fsi3", help="run directory")
    ap.add_argument("--rho-inf", type=float, default=0.8,
                    help="solid: generalised-alpha spectral radius at infinity (1: no numerical damping)")
    ap.add_argument("--name", default="fsi3", help="output names: build/bench/<name>.json and <name>.csv")
    ap.add_argument("--flap-solvers", action="store_true",
                    help="the fluid's solver and PIMPLE tables of fsi1_steady.toml (the flap's measured "
                         "settings) instead of the generator's (relTol 0)")
    ap.add_argument("--p-solver", choices=P_SOLVERS, default=None,
                    help="the pressure's linear solver with the chosen table's tolerances "
                         "(default: the table's; sampling.p_solver_table)")
    ap.add_argument("--outer", type=int, default=1,
                    help="PIMPLE outer correctors per fluid solve (1: PISO mode, the convecting flux of the step before)")
    ap.add_argument("--limits", type=float, nargs="+", metavar="LIMIT", default=None,
                    help="the coupling's relative limits on the displacement and the force (default: case.toml's "
                         "1e-4 and 1e-4); one value: the displacement alone")
    ap.add_argument("--scheme", default=None, choices=("parallel-implicit", "serial-implicit"),
                    help="the coupling scheme (default: case.toml's parallel-implicit; serial: the fluid first, "
                         "the displacement accelerated)")
    ap.add_argument("--boundary-layer", type=float, default=0.0, metavar="K",
                    help="the fluid mesh's boundary layer on the cylinder and flag, first cell h0 / K "
                         "(cases/turek_hron/mesh.py; 0: none)")
    ap.add_argument("--wake", type=float, default=0.0, metavar="W",
                    help="the fluid mesh keeps the body's cell size h0 in a box up to W metres past the flag's "
                         "tip (cases/turek_hron/mesh.py; 0: none)")
    ap.add_argument("--convection", default=None,
                    help="the fluid's div(phi,U) scheme (default: the generator's 'Gauss linearUpwind grad(U)')")
    ap.add_argument("--fluid-ranks", type=int, default=1, help="pimpleFoam's MPI ranks (the fluid table's n_procs)")
    ap.add_argument("--solid-cells", type=int, nargs=2, metavar=("NX", "NY"), default=None,
                    help="the flag's P2 mesh, cells along and across (default: case.toml's 20 x 2)")
    ap.add_argument("--resume", action="store_true",
                    help="continue the run in --out from its last written state (every 1000 windows and at "
                         "its end), e.g. with a later --end; the other options as in the run continued")
    ap.add_argument("--analyse-only", action="store_true",
                    help="no run: analyse what the run directory holds (a finished, stopped or killed run)")
    ap.add_argument("--collect", nargs="+", metavar="NAME",
                    help="no run: build/bench/fsi3.json from finished runs' <NAME>.json, coarse to fine "
                         "(top level: the finest; 'levels': all)")
    args = ap.parse_args(argv)
    if args.limits and len(args.limits) > 2:
        ap.error("--limits: one value (the displacement) or two (the displacement and the force)")
    if args.collect:
        return collect(args.collect)
    out = Path(args.out)
    dt = args.dt
    failure = None
    if not args.analyse_only:
        fluid = fluid_table(args)
        solid = {"materials": {"1": {"mu": 2.0e6, "nu": 0.4, "rho": 1000.0}},
                 "time": runner.Replace({"scheme": "generalized_alpha", "rho_inf": args.rho_inf})}
        if args.solid_cells:
            solid["mesh"] = {"nx": args.solid_cells[0], "ny": args.solid_cells[1]}
        case = bench_tools.scene(HERE / "case.toml", out, {
            "title": "Turek-Hron FSI3",
            "run": {"write_interval": 1000},
            "coupling": coupling_table(args),
            "participants": {"fluid": fluid, "solid": solid}},
            end=args.end, dt=dt)
        point = load_point(out) if args.resume else None
        try:                              # Loads writes loads.csv also when the run stops
            runner.run(case, observers=[partial(Loads, path=out / "loads.csv", resume_t=point and point.t)],
                       resume=point)
        except Exception as err:          # keep and analyse what was computed up to the stop
            failure = f"{type(err).__name__}: {err}"
            print(f"the run stopped: {failure}", file=sys.stderr)
    return analyse(out, args, failure)


def coupling_table(args) -> dict:
    """The coupling table's overrides: 50 iterations at most, the scheme and the limits asked for."""
    over = {"max_iterations": 50}
    if args.limits:
        over["convergence"] = [{"type": "relative", "data": d, "limit": v}
                               for d, v in zip(("Displacement", "Force"), args.limits)]
    if args.scheme:
        over["scheme"] = args.scheme
    return over


def fluid_table(args) -> dict:
    """The fluid table's overrides: FSI3 at the level, the solver settings, ranks and outer
    correctors asked for."""
    fluid = {"generator_params": {"variant": "FSI3", "level": args.level, "boundary_layer": args.boundary_layer,
                                  "wake": args.wake},
             **(flap_solvers() if args.flap_solvers else {})}
    if args.convection:
        fluid["generator_params"]["convection"] = args.convection
    if args.p_solver:
        p_table = {"p": p_solver_table(args.p_solver)}
        fluid["solvers"] = runner.Replace(runner.merge(dict(fluid["solvers"]), p_table)) if "solvers" in fluid else p_table
    if args.fluid_ranks > 1:
        fluid["n_procs"] = args.fluid_ranks
    if args.outer > 1:
        pimple = dict(fluid.get("pimple", {}))
        fluid["pimple"] = runner.Replace({**pimple, "n_outer_correctors": args.outer})
    return fluid


def flap_solvers() -> dict:
    """The fluid's [solvers] and [pimple] tables of fsi1_steady.toml (the flap's measured ones)."""
    fluid = tomllib.loads((HERE / "fsi1_steady.toml").read_text())["participants"]["fluid"]
    return {"solvers": runner.Replace(fluid["solvers"]), "pimple": runner.Replace(fluid["pimple"])}


def collect(names: list[str]) -> int:
    """fsi3.json from per-level results: the finest level's statistics at the top, every level
    (coarse to fine) under 'levels', and the table of all of them."""
    levels = [json.loads((bench_tools.BENCH / f"{n}.json").read_text()) for n in names]
    rows = []
    for lv in levels:
        row = {"level": lv["level"], "cells": lv["cells"], "iters_mean": lv["iters_mean"], "wall_s": lv["wall_s"]}
        for k in ("ux_mm", "uy_mm", "drag", "lift"):
            row[k] = f"{lv[k]['mean']:.4g} +- {lv[k]['amplitude']:.4g} [{lv[k]['frequency']:.4g}]"
        rows.append(row)
    runner.print_table(rows, ["level", "cells", "iters_mean", "wall_s", "ux_mm", "uy_mm", "drag", "lift"])
    p = runner.write_json("fsi3", {**levels[-1], "levels": levels})
    print(f"wrote {p} (top level: level {levels[-1]['level']:g})")
    return 0


def analyse(out: Path, args, failure: str | None) -> int:
    """Statistics, table, build/bench/fsi3.json and fsi3.csv from the run directory's files
    (watch_A.csv, loads.csv, history.h5): the same path for a finished and a stopped run."""
    ld = np.genfromtxt(out / "loads.csv", delimiter=",", names=True)
    a = runner.read_csv(out / "watch_A.csv")
    n = min(len(ld["time"]), len(a["time"]))
    t = ld["time"][:n]
    series = {"time": t, "ux_mm": a["A_x"][:n] * 1e3, "uy_mm": a["A_y"][:n] * 1e3,
              "drag": ld["drag"][:n], "lift": ld["lift"][:n]}
    with h5py.File(out / "history.h5", "r") as h:
        w = h["windows"]
        iters = w["iterations"][:]
        scheme, accel = str(h.attrs.get("scheme", "?")), str(h.attrs.get("accelerator", "?"))
        wall = float(w["wall_time"][:].sum())
        split = {k: float(w[f"participant_time/{k}"][:].sum()) for k in w["participant_time"]}
        split.update(coupler=float(w["coupler_time"][:].sum()), mapping=float(w["mapping_time"][:].sum()),
                     acceleration=float(w["acceleration_time"][:].sum()))
        if failure is None and "warnings" in h:
            failure = "; ".join(x.decode() if isinstance(x, bytes) else str(x) for x in h["warnings"][:]) or None
    t_end = float(t[-1])
    t_from = t_end - args.analyse
    result, rows = {}, []
    for k in ("ux_mm", "uy_mm", "drag", "lift"):
        s = against_reference(t, series[k], t_from, REF[k])
        s["step_noise"] = step_noise(series[k][t >= t_from])
        result[k] = s
        rows.append(table_row(k, s))
    # is the analysed span periodic already? the same statistics over the span before it
    before = t < t_from
    prev = periodic_stats(t[before], series["uy_mm"][before], t_from - args.analyse)
    runner.print_table(rows, TABLE)
    ncell = bench_tools.fluid_cells(out / "fluid")
    print(f"level {args.level:g}{f' boundary layer h0/{args.boundary_layer:g}' if args.boundary_layer else ''}{f' wake {args.wake:g} m' if args.wake else ''} ({ncell} cells), dt {args.dt:g}, {scheme} {accel}, t = {t_end:.3f} s of {args.end:g}: "
          f"{iters.mean():.2f} iterations per window (max {iters.max()}), wall {wall:.0f} s"
          + (f"; STOPPED: {failure}" if failure else ""))
    runner.write_csv(args.name, series)
    p = runner.write_json(args.name, {
        **result, "level": args.level, "dt": args.dt, "end_time": args.end, "reached_time": t_end,
        "analysed_from": t_from, "failure": failure, "cells": ncell, "rho_inf": args.rho_inf,
        "limits": args.limits, "outer": args.outer, "boundary_layer": args.boundary_layer, "wake": args.wake,
        "convection": args.convection, "p_solver": args.p_solver, "fluid_ranks": args.fluid_ranks,
        "solid_cells": args.solid_cells,
        "scheme": scheme, "accelerator": accel,
        "uy_amplitude_previous_span": (prev or {}).get("amplitude"),
        "iters_mean": float(iters.mean()), "iters_max": int(iters.max()), "wall_s": wall, "time_split_s": split})
    plot(series, t_from, bench_tools.BENCH / f"{args.name}.png", f"Turek-Hron FSI3, level {args.level:g} ({ncell} cells)")
    print(f"wrote {p}, {bench_tools.BENCH / (args.name + '.csv')}, {bench_tools.BENCH / (args.name + '.png')}")
    return 0 if failure is None else 1


def step_noise(y: np.ndarray) -> float:
    """Standard deviation (rms about its mean, which is about 0 over whole periods) of the second
    difference y[i+1] - 2 y[i] + y[i-1] over the analysed span. A smooth
    sinusoid of amplitude A and frequency f leaves A (2 pi f dt)^2 / sqrt(2): at dt 2e-3, 0.3 %
    of A at 5.3 Hz (lift) and 1.3 % at 10.9 Hz (drag); a larger value is window-to-window noise,
    e.g. the scatter of a load that the coupling limit leaves unconverged."""
    return float(np.diff(y, 2).std()) if y.size > 2 else float("nan")


def plot(series: dict, t_from: float, path: Path, title: str) -> None:
    """uy(A) and lift over the whole run, the analysed span shaded, the reference band dashed."""
    fig, axes = bench_tools.pyplot().subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for ax, key, label in ((axes[0], "uy_mm", "uy(A) [mm]"), (axes[1], "lift", "lift [N/m]")):
        mean, amp, _ = REF[key]
        ax.plot(series["time"], series[key], lw=0.6)
        for y in (mean - amp, mean + amp):
            ax.axhline(y, color="k", ls="--", lw=0.7)
        ax.axvspan(t_from, series["time"][-1], color="0.9")
        ax.set_ylabel(label)
    axes[0].set_title(title + ": reference mean +- amplitude dashed, analysed span shaded")
    axes[1].set_xlabel("t [s]")
    bench_tools.save_figure(fig, path, dpi=110)


if __name__ == "__main__":
    sys.exit(main())
