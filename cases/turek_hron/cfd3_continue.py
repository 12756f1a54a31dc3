"""CFD3 continued from a settled flow: the cheap way to study the fluid's mesh, time step and
convection scheme on FSI3's flow.

``bench_cfd3`` starts from rest, and the shedding needs 8-14 s to start and settle (16 s of
physical time, about 17 min at level 2 on this machine). This starts from the flow of a run
that has settled: it writes a fresh case (``fluid_case.generate``, the flag rigid), maps the
source's velocity and pressure onto it (OpenFOAM ``mapFields -consistent``), and runs
pimpleFoam alone for ``--dur`` seconds, with OpenFOAM's ``forces`` function object on
cylinder + flag instead of the coupler (nothing is exchanged with a rigid flag). The last
``--analyse`` seconds are compared with Turek & Hron like ``bench_cfd3``. The end state is
written, so a run can be continued by the next (``--from`` its directory).

The mapped flow is the source mesh's: the first 0.5-1 s after the start carries the change of
mesh, so ``--dur`` should leave at least a second before the analysed span; the amplitude per
half second is printed so one can see that it has settled. ``--same-mesh`` keeps the source's
mesh and copies its fields (a time-step or scheme change, or a plain continuation: smooth from
a ``bench_cfd3`` case; from a case of this script the first steps carry a pressure transient,
docs/results/turek_hron.md).

Writes build/bench/<name>.json and .csv (time, drag, lift); the case is in build/runs/<name>.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import time
from pathlib import Path

import numpy as np

from cases import bench_tools, runner
from coupler.series import periodic_stats
from fluid_openfoam import config as fluid_config
from fluid_openfoam.case_setup import run_tool
from fluid_openfoam.foam_dict import Raw, write_dict
from fluid_openfoam.restart import time_names

from . import fluid_case, mesh
from .geometry import REFERENCE, RHO_F
from .sampling import P_SOLVERS, TABLE, against_reference, p_solver_table, table_row

DEPTH = mesh.DEPTH        # forces per metre of span: the one-cell-thick mesh's depth
BODY = ("cylinder", "flap")
HERE = Path(__file__).resolve().parent


def main(argv=None) -> int:
    args = parse(argv)
    src = Path(args.source)
    t0 = source_time(src, args.time)               # checked before anything is written
    out = Path(args.out or bench_tools.RUNS / args.name)
    write_continuation(out, src, t0, args)
    wall = run_pimple(out)
    return report(out, t0, wall, args)


def parse(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--from", dest="source", required=True, help="a settled fluid case (e.g. build/runs/cfd3/fluid)")
    ap.add_argument("--time", default=None, help="the source's time directory (default: its latest)")
    ap.add_argument("--level", type=float, default=2.0)
    ap.add_argument("--boundary-layer", type=float, default=0.0, metavar="K")
    ap.add_argument("--wake", type=float, default=0.0, metavar="W")
    ap.add_argument("--same-mesh", action="store_true", help="keep the source's mesh (mesh options unused)")
    ap.add_argument("--dt", type=float, default=2e-3)
    ap.add_argument("--outer", type=int, default=2, help="PIMPLE outer correctors")
    ap.add_argument("--convection", default=None, help="div(phi,U) (default: the generator's)")
    ap.add_argument("--p-solver", choices=P_SOLVERS, default="PCG",
                    help="the pressure's linear solver, cfd3.toml's tolerances kept (sampling.p_solver_table)")
    ap.add_argument("--consistent", choices=("yes", "no"), default=None, help="PIMPLE consistent (default: cfd3.toml's)")
    ap.add_argument("--p-rel-tol", type=float, default=None, help="p's relTol before the last corrector (cfd3.toml's)")
    ap.add_argument("--u-rel-tol", type=float, default=None, help="U's relTol before the last outer corrector")
    ap.add_argument("--u-tolerance", type=float, default=None, help="U's absolute tolerance")
    ap.add_argument("--dur", type=float, default=3.0, help="seconds run")
    ap.add_argument("--analyse", type=float, default=1.0, help="seconds at the end analysed")
    ap.add_argument("--out", default=None, help="case directory (default build/runs/<name>)")
    ap.add_argument("--name", default="cfd3_continued")
    args = ap.parse_args(argv)
    if args.dur < args.analyse + 0.5:
        ap.error(f"--dur {args.dur:g} must leave 0.5 s before the analysed {args.analyse:g} s")
    return args


def time_dirs(case: Path) -> dict[float, Path]:
    """The case's time directories after 0 that hold U, by their time."""
    return {t: case / name for name, t in time_names(case).items() if t > 0 and (case / name / "U").is_file()}


def source_time(src: Path, name: str | None) -> str:
    """The source's time directory to start from, by name; a clear error when there is none."""
    if not (src / "constant" / "polyMesh").is_dir():
        raise SystemExit(f"--from {src}: not an OpenFOAM case (no constant/polyMesh)")
    times = time_dirs(src)
    if name is None:
        if not times:
            raise SystemExit(f"--from {src}: no time directory with U after 0")
        return times[max(times)].name
    if not (src / name / "U").is_file():
        raise SystemExit(f"--time {name}: {src / name} has no U (times: {', '.join(times[t].name for t in sorted(times))})")
    return name


def write_continuation(out: Path, src: Path, t0: str, args) -> None:
    """The case at ``out``: cfd3.toml's fluid (its solver and PIMPLE tables, as bench_cfd3 runs
    it) on the chosen mesh and settings, started at ``t0`` from the source's flow (mapped onto
    a new mesh; copied with ``--same-mesh``), with the forces function object on the body."""
    fluid_case.generate(out, **generator_arguments(args, out))
    if args.same_mesh:
        shutil.rmtree(out / "constant" / "polyMesh")
        shutil.copytree(src / "constant" / "polyMesh", out / "constant" / "polyMesh")
        shutil.rmtree(out / "0")
        shutil.copytree(src / t0, out / t0)
    else:
        (out / "0").rename(out / t0)
    write_control(out, float(t0), args)
    if not args.same_mesh:
        run_tool(out, "mapFields", str(src.resolve()), "-sourceTime", t0, "-consistent")


def generator_arguments(args, out: Path) -> dict:
    """The generator's arguments for cfd3.toml with this run's mesh, dt, outer correctors and
    convection, through the case-file checks (the same path as the participant's)."""
    params = {"variant": "FSI3", "level": args.level, "boundary_layer": args.boundary_layer, "wake": args.wake}
    if args.convection:
        params["convection"] = args.convection
    case = bench_tools.scene(HERE / "cfd3.toml", out.parent, {"participants": {"fluid": {
        "generator_params": params, "pimple": pimple_table(args), "solvers": solvers_table(args)}}}, dt=args.dt)
    pc = case.participants["fluid"]
    return fluid_config.generator_arguments(fluid_config.validate(pc.params, str(case.path), "participants.fluid"))


def pimple_table(args) -> dict:
    """Overrides of cfd3.toml's pimple table: the outer correctors, and consistent if given."""
    out = {"n_outer_correctors": args.outer}
    if args.consistent:
        out["consistent"] = args.consistent == "yes"
    return out


def solvers_table(args) -> dict:
    """Overrides of cfd3.toml's solvers table: the pressure's solver, and the tolerances given."""
    p = p_solver_table(args.p_solver)
    if args.p_rel_tol is not None:
        p["rel_tol"] = args.p_rel_tol
    u = {k: v for k, v in (("rel_tol", args.u_rel_tol), ("tolerance", args.u_tolerance)) if v is not None}
    return {"p": p, **({"U": u} if u else {})}


def write_control(out: Path, t0: float, args) -> None:
    """controlDict: from t0 for args.dur at args.dt, written at the end, forces every step."""
    forces = {"type": "forces", "libs": [Raw('"libforces.so"')], "writeControl": "timeStep",
              "writeInterval": 1, "patches": Raw("(" + " ".join(BODY) + ")"), "rho": "rhoInf",
              "rhoInf": RHO_F, "CofR": Raw("(0 0 0)"), "log": False}
    write_dict(out / "system" / "controlDict", {
        "application": "pimpleFoam", "startFrom": "startTime", "startTime": t0, "stopAt": "endTime",
        "endTime": t0 + args.dur, "deltaT": args.dt, "writeControl": "runTime", "writeInterval": args.dur,
        "purgeWrite": 0, "writeFormat": "ascii", "writePrecision": 17, "writeCompression": "off",
        "timeFormat": "general", "timePrecision": 12, "runTimeModifiable": False, "adjustTimeStep": False,
        "functions": {"forces": forces}})


def run_pimple(out: Path) -> float:
    """pimpleFoam in ``out`` (its log in log.pimpleFoam); the wall time."""
    w0 = time.perf_counter()
    run_tool(out, "pimpleFoam")
    return time.perf_counter() - w0


def read_forces(out: Path) -> np.ndarray:
    """(time, drag, lift) per step from the forces function object, per metre of span."""
    rows = []
    for f in sorted((out / "postProcessing" / "forces").glob("*/force.dat")):
        for line in f.read_text().splitlines():
            if line.startswith("#") or not line.strip():
                continue
            v = line.replace("(", " ").replace(")", " ").split()
            rows.append((float(v[0]), float(v[1]) / DEPTH, float(v[2]) / DEPTH))
    return np.array(rows)


def mesh_options(args) -> dict:
    """The mesh options of a new mesh; None with ``--same-mesh`` (the source's mesh, whatever made it)."""
    return {k: None if args.same_mesh else getattr(args, k) for k in ("level", "boundary_layer", "wake")}


def mesh_note(args) -> str:
    """The mesh, for the summary line."""
    if args.same_mesh:
        return "the source's mesh"
    return f"level {args.level:g}, boundary layer {args.boundary_layer:g}, wake {args.wake:g}"


def settings_note(args) -> str:
    """The solver options given, for the summary line."""
    given = [(k, getattr(args, k)) for k in ("consistent", "p_rel_tol", "u_rel_tol", "u_tolerance")]
    return "".join(f", {k} {v}" for k, v in given if v is not None)


def report(out: Path, t0: str, wall: float, args) -> int:
    """The half-second amplitudes, the table against CFD3, build/bench/<name>.json and .csv."""
    d = read_forces(out)
    t, drag, lift = d.T
    for s in np.arange(float(t0), t[-1] - 1e-9, 0.5):
        m = (t >= s) & (t < s + 0.5)
        print(f"  {s:6.2f}-{s + 0.5:<6.2f} drag {drag[m].mean():8.2f} +- {np.ptp(drag[m]) / 2:6.2f}"
              f"   lift {lift[m].mean():8.2f} +- {np.ptp(lift[m]) / 2:7.2f}")
    t_from = float(t[-1]) - args.analyse
    result = {k: against_reference(t, x, t_from, REFERENCE["CFD3"][k]) for k, x in (("drag", drag), ("lift", lift))}
    before = periodic_stats(t[t < t_from], lift[t < t_from], t_from - args.analyse)
    runner.print_table([table_row(k, result[k]) for k in result], TABLE)
    ncell = bench_tools.fluid_cells(out)
    print(f"CFD3 from {args.source} at {t0}: {mesh_note(args)} ({ncell} cells), dt {args.dt:g}, "
          f"{args.outer} outer correctors, p {args.p_solver}{settings_note(args)}: {args.dur:g} s in {wall:.0f} s")
    runner.write_csv(args.name, {"time": t, "drag": drag, "lift": lift})
    p = runner.write_json(args.name, {
        **result, "source": str(args.source), "source_time": float(t0), **mesh_options(args),
        "same_mesh": args.same_mesh, "dt": args.dt,
        "outer": args.outer, "p_solver": args.p_solver, "consistent": args.consistent, "p_rel_tol": args.p_rel_tol,
        "u_rel_tol": args.u_rel_tol, "u_tolerance": args.u_tolerance, "convection": args.convection, "duration": args.dur, "analysed_from": t_from,
        "cells": ncell, "lift_amplitude_previous_span": before.get("amplitude"), "wall_s": wall})
    print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
