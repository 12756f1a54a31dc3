"""1/6 stented aortic valve (seed 000, reduced geometry: params.py), monolithic path, one systole.

    python -m cases.valve_3d.bench                 # the paper's size (about 20k fluid dofs)
    python -m cases.valve_3d.bench --level fine    # the finer mesh
    python -m cases.valve_3d.bench --steps 10      # a short run
    python -m cases.valve_3d.bench --pressure sine --per-side 1 --tag sine_ps1   # the older setup
    python -m cases.valve_3d.bench --root straight --diastole-steps 0              # straight root

Defaults: the sinus root (params.py), the three-lobe pressure stand-in with its decelerating
lobe recalibrated for the valve's resistance (params.dp_three_lobe_fitted; ``--pressure
three_lobe`` is the uncalibrated one), 2 x 2
control points per leaflet face, and after the 100 systole steps up to 40 steps of early
diastole with the end-systolic pressure difference held (same dt), stopped as soon as the
orifice area stops falling and the backflow is steady (``--diastole-steps``; findings.settled).
The json's ``closed_valve`` block is the state at the end: orifice area, backflow, the part of
it through the leaflet, penetration.

Writes build/bench/valve3d.json (dofs, seconds_per_step, newton_iterations_per_step, orifice
area over time, flow rate) and build/bench/valve3d.png (orifice area and flow over systole).
The orifice area is the part of the valve's cross-section not covered by the xy-projection of
the deformed leaflets (times 6 for the whole valve).

The bench's parts: plan.py (the options), model.py (the coupled valve), sampling.py (what each
step measures), findings.py (what the run shows), figures.py.
"""

from __future__ import annotations

import json
import time

import numpy as np

from cases import bench_tools, runner

from . import figures, findings, model, plan
from . import params as P
from .sampling import Leakage, orifice_area, print_row, step_row


def march(args, valve, leak: Leakage, rows: list[dict], dpf, dt: float):
    """Systole, then up to ``--diastole-steps`` with the end-systolic dp held, from the step
    after ``rows``; each step's row is appended to ``rows``. Returns the failure (or None)."""
    system, fluid, leaf, cpl, quads, Ev = valve
    save_step = args.save_step or args.steps
    for n in range(len(rows) + 1, args.steps + args.diastole_steps + 1):
        t = n * dt
        phase = "systole" if n <= args.steps else "diastole"
        dpn = dpf(t) if phase == "systole" else dpf(P.T_SYS)
        fluid.p_in.value = dpn  # (substeps, if any, see the end-of-step pressure)
        try:
            info = system.step_adaptive(t, t - dt, max_halvings=args.max_halvings)
        except RuntimeError as e:  # recorded, not hidden: the json says where the run stopped
            print(f"stopped: {e}", flush=True)
            return dict(t=t, error=str(e))
        rows.append(step_row(t, phase, dpn, info, fluid, leaf, quads, Ev, leak, dt))
        print_row(rows[-1])
        if n == save_step and args.save_state:
            np.savez(args.save_state, meta=plan.state_meta(args, rows), **dict(zip(system.STATE, system.snapshot())))
        area = np.array([r["orifice_area_sixth"] * 6 for r in rows])
        flow = np.array([r["flow_rate_sixth"] * 6 for r in rows])
        if phase == "diastole" and not args.no_settle and findings.settled(area, flow, n - args.steps):
            print(f"orifice area and backflow settled after {n - args.steps} diastole steps", flush=True)
            return None
    return None


def sizes(valve) -> dict:
    system, fluid, leaf, cpl, _, _ = valve
    return dict(fluid=fluid.ndofs, leaflet=leaf.ndofs, multipliers=cpl.nrows,
                contact_plane_constraints=system.nb, total=system.ndofs)


def result(args, valve, rows, failure, dt, a0, n_start: int, t_build: float) -> dict:
    """The run's JSON: the case and its sizes, the cost, the measures (findings.summary), the
    options and the step rows."""
    sec = np.array([r["seconds"] for r in rows])
    its = np.array([r["newton"] for r in rows])
    return dict(
        case="1/6 stented aortic valve, seed 000 Table 1, reduced geometry (cases/valve_3d/params.py)",
        level=args.level, root=args.root, fluid_pair=args.pair, per_side=args.per_side,
        sinus=dict(depth_m=P.D_S, height_m=P.H_S, bulge_volume_sixth_m3=P.bulge_volume(),
                   formula="r + d_s cos^2(pi theta / (2 theta_c)) sin^2(pi (z - z_a) / (h_s - z_a))")
        if args.root == "sinus" else None,
        dofs=sizes(valve),
        paper_dofs=dict(fluid=20000, structure=6500, seconds_per_step=35 * 60),
        dt=dt, steps=len(rows), steps_requested=args.steps, failure=failure,
        diastole_steps_max=args.diastole_steps,
        max_halvings=args.max_halvings,
        resumed_from=args.resume or None,
        cpu_seconds_per_step=time.process_time() / max(1, len(rows) - (n_start - 1)),
        build_seconds=t_build,
        seconds_per_step=float(sec.mean()), seconds_per_step_max=float(sec.max()),
        newton_iterations_per_step=dict(mean=float(its.mean()), max=int(its.max())),
        **findings.summary(rows, args.steps, a0),
        pressure=args.pressure, pressure_curve=P.PRESSURE_TEXT[args.pressure],
        dp_close=args.dp_close if args.pressure != "sine" else None,
        contact_kappa=args.contact,
        series=rows)


def main(argv=None):
    args = plan.parser(__doc__).parse_args(argv)
    name = f"valve3d_{args.tag}" if args.tag else "valve3d"
    dpf = plan.pressure_curve(args)
    dt = P.T_SYS / P.STEPS
    t0 = time.perf_counter()
    valve = model.build(args.level, dt, args.per_side, args.pair, args.root, args.newton_max_it,
                        contact_kappa=args.contact)
    t_build = time.perf_counter() - t0
    system, fluid, leaf, _, quads, Ev = valve
    a0 = orifice_area(quads, Ev, leaf.z.x.array)
    leak = Leakage(quads, leaf, fluid, dt)
    rows = plan.resumed_rows(args, system) if args.resume else []
    n_start = len(rows) + 1
    failure = march(args, valve, leak, rows, dpf, dt)
    if not rows:  # the first step failed: record the sizes and the failure, nothing else
        res = dict(level=args.level, root=args.root, fluid_pair=args.pair, per_side=args.per_side,
                   pressure=args.pressure, failure=failure, steps=0, dofs=sizes(valve))
        runner.write_json(name, res)
        print(json.dumps(res))
        return
    res = result(args, valve, rows, failure, dt, a0, n_start, t_build)
    runner.write_json(name, res)
    figures.plot(rows, args.steps, dt, bench_tools.BENCH / f"{name}.png")
    print(json.dumps({k: res[k] for k in ("dofs", "seconds_per_step", "newton_iterations_per_step",
                                          "orifice_area_max_m2", "t_orifice_max",
                                          "closed_valve")}))


if __name__ == "__main__":
    main()
