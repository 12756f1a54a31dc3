"""What the aortic-arch bench runs: the wall materials, the three couplings, each run's case
(case.toml with the run's overrides) and the list of runs of the coarse and the medium plan.

A run is (name, Re, wall, coupling, dt, end): the name says what it is for (``steady_*`` the
seed's steady cases, ``compare_*`` the steady coupling comparison, ``pulsatile_*`` the
pulsatile cases, ``pcompare_*`` the pulsatile coupling comparison)."""

from __future__ import annotations

from pathlib import Path

from cases import bench_tools, runner
from solid_fenicsx.materials import layer_moduli

from . import geometry as g
from .waveform import load_waveform, phases

HERE = Path(__file__).resolve().parent
ARCH = g.Arch()
NU_WALL, E_WALL, RHO_WALL = 0.45, 6.5e6, 1200.0

IQN = {"scheme": "serial-implicit", "max_iterations": 40, "on_max_iterations": "accept", "predictor": "linear",
       "convergence": [{"type": "relative", "data": "Displacement", "limit": 1e-4},
                       {"type": "relative", "data": "Force", "limit": 1e-4}],
       "acceleration": {"type": "iqn-ils", "initial_relaxation": 0.05, "reuse": 8, "filter": "QR2",
                        "filter_limit": 1e-2}}
AITKEN = dict(IQN, acceleration={"type": "aitken", "initial_relaxation": 0.05})
EXPLICIT = {"scheme": "serial-explicit"}
COUPLINGS = {"iqn-ils": IQN, "aitken": AITKEN, "explicit": EXPLICIT}


def materials(wall: str) -> dict:
    """One layer: E = 6.5 MPa, nu = 0.45 on all three cell tags; three layers: seed Eq. 35 with
    the lumen radius of geometry.Arch (0.010 m)."""
    if wall == "1layer":
        E = (E_WALL,) * 3
    else:
        E = layer_moduli(E_WALL, ARCH.h, ARCH.R)
    return {str(k): {"E": float(e), "nu": NU_WALL, "rho": RHO_WALL} for k, e in zip((1, 2, 3), E)}


def overrides(name: str, Re: float, wall: str, resolution: str, end: float, pulsatile: bool = False) -> dict:
    """Per-run overrides of case.toml. Pulsatile: the ADAN56 waveform (waveform.py) with Re
    at peak, and a dynamic wall (Newmark, average acceleration; seed Eqs. 22-24)."""
    fluid = {"generator_params": {"resolution": resolution, "Re": float(Re)}}
    solid = {"materials": materials(wall),
             "mesh": {"kind": "gmsh", "file": f"../../build/runs/aortic_arch/mesh/wall_{resolution}.msh", "gdim": 3}}
    if pulsatile:
        fluid["generator_params"].update(pulsatile=True, cycles=int(round(end)))
        solid["time"] = {"scheme": "newmark", "beta": 0.25, "gamma": 0.5}
    return {"title": name, "participants": {"fluid": fluid, "solid": solid}}


def load_case(name, Re, wall, coupling, resolution, dt, end, extra: dict | None = None, pulsatile: bool = False):
    """case.toml with the run's overrides, ``extra`` merged after them and its [coupling]
    table replaced by COUPLINGS[coupling] (validated like any case file). One directory per
    mesh: runs of two meshes may run at once."""
    out = bench_tools.RUNS / "aortic_arch" / resolution / name
    coupling_table = {"coupling": runner.Replace(dict(COUPLINGS[coupling], participants=["fluid", "solid"]))}
    return bench_tools.scene(HERE / "case.toml", out, overrides(name, Re, wall, resolution, end, pulsatile),
                             extra or {}, coupling_table, end=end, dt=dt)


def steady_steps(coarse: bool) -> dict[float, tuple[float, float]]:
    """Re -> (dt, end) of the steady runs: the end is about one flow-through of the centreline
    at U_mean (plus the 0.1 s ramp); the steadiness reached is reported (steady_change_*)."""
    return {1350.0: (0.02, 1.4), 4000.0: (0.0075, 0.6)} if coarse else {1350.0: (0.01, 1.4), 4000.0: (0.005, 0.6)}


def compare_windows(coarse: bool) -> int:
    """Windows of the steady coupling comparison."""
    return 12 if coarse else 30


def runs(coarse: bool, pulsatile: bool, compare_cycles: int) -> list[tuple]:
    """The plan: (name, Re, wall, coupling, dt, end) of every run, in the order they run."""
    steady = steady_steps(coarse)
    plan = [(f"steady_Re{Re:g}_{wall}", Re, wall, "iqn-ils", dt, end)
            for Re, (dt, end) in steady.items() for wall in ("3layer", "1layer")]
    n_cmp, dt_cmp = compare_windows(coarse), steady[1350.0][0]
    for cp in ("explicit", "aitken"):
        plan.append((f"compare_Re1350_3layer_{cp}", 1350.0, "3layer", cp, dt_cmp, n_cmp * dt_cmp))
    plan.append(("compare_Re1350_3layer_explicit_dt0.005", 1350.0, "3layer", "explicit", 0.005, 12 * 0.005))
    # the seed's loose coupling at a large step, to the steady state (is it stable there?)
    plan.append(("compare_Re1350_3layer_explicit_dt0.04_long", 1350.0, "3layer", "explicit", 0.04, steady[1350.0][1]))
    dt_p = 0.01 if coarse else 0.005
    if pulsatile or not coarse:
        plan.append(("pulsatile_Re4000_3layer", 4000.0, "3layer", "iqn-ils", dt_p, 3.0))
    if pulsatile:
        # one- vs three-layer at t1..t4 (Figs. 5-8), and the coupling comparison on the pulsatile
        # case: the seed's loose coupling and Aitken against the IQN-ILS run above (same dt)
        plan.append(("pulsatile_Re4000_1layer", 4000.0, "1layer", "iqn-ils", dt_p, 3.0))
        plan.append(("pcompare_Re4000_3layer_explicit", 4000.0, "3layer", "explicit", dt_p, float(compare_cycles)))
        plan.append(("pcompare_Re4000_3layer_aitken", 4000.0, "3layer", "aitken", dt_p, float(compare_cycles)))
        if coarse:
            # the time-step study on the coarse mesh: the medium plan's dt and half of it (is the
            # end-systolic pressure dip at t4 resolved in time?); make bench-arch-pulsatile runs the first
            # (the 2.5 ms run covers the first cycle only: its samples are at the first cycle's instants)
            for dt_chk, cycles in ((0.005, 3.0), (0.0025, 1.0)):
                plan.append((f"pulsatile_Re4000_3layer_dt{dt_chk:g}", 4000.0, "3layer", "iqn-ils", dt_chk, cycles))
    return plan


def is_pulsatile(name: str) -> bool:
    return name.startswith(("pulsatile", "pcompare"))


def sample_times(end: float) -> dict[str, float]:
    """t1..t4 (waveform.py) in the last cycle of a pulsatile run ending at ``end`` (the
    waveform's period is 1 s)."""
    last = end - 1.0
    return {k: last + v for k, v in phases(*load_waveform()).items()}


def averaged_fraction(name: str) -> float:
    """Part of a steady run at its end over which the stresses are averaged (0: none)."""
    return 0.25 if name.startswith("steady") or name.endswith("_long") else 0.0
