"""The blood of the aortic arch for pimpleFoam (seed 001, section 2.D): Newtonian, laminar,
rho = 1050 kg/m^3, mu = 0.0035 Pa s (nu = 3.333e-6 m^2/s).

Inflow: a flat (plug) profile, as the seed uses for its pulsatile case, along +z on the inlet
disk, with the mean velocity U = Re nu / D from the Reynolds number on the lumen diameter
D = 2 R (R = 0.010 m, see geometry.py). Steady cases start from rest with a smooth ramp
U(t) = U (1 - cos(pi t / t_ramp)) / 2 for t < t_ramp (an impulsive start of an incompressible
column would put a pressure spike of rho L dU/dt on the wall). The inlet condition is
OpenFOAM's ``uniformFixedValue`` with a sampled table (linear in time between samples); the
pulsatile case's table is the published ADAN56 aortic-root waveform (waveform.py) scaled to
U_peak = Re_peak nu / D, a flat profile as in the seed.
Outlet p = 0 (gauge), zero-gradient velocity (inletOutlet). The wall is the coupled patch.

Mesh motion: the seed's distortion-stiffened pseudo-elastic mesh (seed 001, Eqs. 26-32) with
n = 2 through ``mesh_motion.settings.from_section`` (the case file's
``[participants.fluid] mesh_motion = {method = "distortionStiffened", n = 2}``, also the default here).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from fluid_openfoam.case_setup import FluidCase, write_case
from fluid_openfoam.gmsh_import import import_msh
from fluid_openfoam.foam_dict import Raw
from fluid_openfoam.participant import ADAPTER_LIB
from mesh_motion import settings as motion_settings

from . import geometry as g
from .mesh import RESOLUTIONS, write_fluid_msh

RHO, MU = 1050.0, 0.0035
NU = MU / RHO
PATCH_TYPES = {"inlet": "patch", "outlet": "patch", "wall": "wall"}


def mean_velocity(Re: float, arch: g.Arch = g.Arch()) -> float:
    """U = Re nu / D with D = 2 R, the lumen diameter."""
    return Re * NU / (2.0 * arch.R)


def steady_table(U: float, t_ramp: float, n: int = 24) -> list[tuple[float, float]]:
    ts = np.linspace(0.0, t_ramp, n + 1)
    rows = [(float(t), float(U * 0.5 * (1.0 - math.cos(math.pi * t / t_ramp)))) for t in ts]
    return rows + [(1e3, float(U))]


def inlet_condition(rows: list[tuple[float, float]]) -> dict:
    table = " ".join(f"({t!r} (0 0 {u!r}))" for t, u in rows)
    return {"type": "uniformFixedValue", "uniformValue": Raw(f"table ({table})"),
            "value": Raw("uniform (0 0 0)")}


def write_mesh(case_dir: Path, resolution: str = "coarse", arch: g.Arch = g.Arch()) -> None:
    d = Path(case_dir)
    import_msh(d, write_fluid_msh(d / "arch_fluid.msh", arch, RESOLUTIONS[resolution]), PATCH_TYPES)


def generate(work_dir: Path, dt: float | None = None, n_procs: int = 1, moving: bool = True,
             resolution: str = "coarse", Re: float = 1350.0, t_ramp: float = 0.1,
             pulsatile: bool = False, cycles: int = 3, motion: dict | None = None, **kw) -> Path:
    """Case-file generator (``[participants.fluid] generator``): steady plug inflow at ``Re``
    after the ramp, or (``pulsatile``) the ADAN56 aortic-root waveform (waveform.py) over
    ``cycles`` periods with ``Re`` at peak; ``motion`` is the fluid's mesh-motion table
    (mesh_motion.settings), which the participant passes on."""
    if not dt:
        raise ValueError("the fluid table needs dt (the coupling window size)")
    if pulsatile:
        from .waveform import inlet_rows
        rows = inlet_rows(mean_velocity(Re), int(cycles))
    else:
        rows = steady_table(mean_velocity(Re), float(t_ramp))
    mm = motion_settings.from_section(dict(motion or {"method": "distortionStiffened", "n": 2}), "aortic_arch fluid") if moving else None
    opts = dict(convection="Gauss linearUpwind grad(U)", n_correctors=2, n_nonorth=1,
                p_tolerance=1e-8, u_tolerance=1e-10, p_solver="PCG", ddt="backward")
    opts.update(kw)
    case = FluidCase(patches=dict(g.FLUID_PATCHES), nu=NU, rho=RHO, dt=float(dt), end_time=1e3,
                     inlet_bc=inlet_condition(rows), motion=mm, n_procs=n_procs,
                     decomposition=(1, 1, 2), **opts)
    return write_case(case, Path(work_dir), lambda d: write_mesh(d, resolution), "unix:/tmp/unset.sock",
                      ADAPTER_LIB)
