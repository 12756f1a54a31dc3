"""The flap's fluid case (docs/references.md section 4) as a :class:`FluidCase`: rho = 1, nu = 1,
10 m/s uniform inflow, Euler, upwind, PIMPLE with 4 correctors, displacementLaplacian with
quadratic inverseDistance diffusivity from the flap (or a static mesh for the rigid scene)."""

from __future__ import annotations

from pathlib import Path

from fluid_openfoam.case_setup import FluidCase, run_tool, write_case
from fluid_openfoam.foam_dict import Raw
from fluid_openfoam.participant import ADAPTER_LIB

from . import mesh

RHO, NU, U_IN = 1.0, 1.0, 10.0


def motion_settings(diffusivity: str = "quadratic inverseDistance (flap)") -> dict:
    return {"motionSolverLibs": ["libfvMotionSolvers.so"], "solver": "displacementLaplacian",
            "displacementLaplacianCoeffs": {"diffusivity": Raw(diffusivity)}}


def flap_fluid_case(dt: float = 0.01, end_time: float = 5.0, moving: bool = True, ddt: str = "Euler",
                    n_procs: int = 1, tight: bool = False, motion: dict | None = None, **kw) -> FluidCase:
    opts = dict(convection="Gauss upwind", n_correctors=4, n_nonorth=1)
    if tight:
        opts.update(p_tolerance=1e-12, u_tolerance=1e-13, motion_tolerance=1e-12)
    opts.update(kw)
    return FluidCase(patches=dict(mesh.PATCHES), nu=NU, rho=RHO, dt=dt, end_time=end_time,
                     inlet_velocity=(U_IN, 0.0, 0.0), ddt=ddt,
                     motion=(motion or motion_settings()) if moving else None,
                     n_procs=n_procs, **opts)


def write_flap_fluid(case: FluidCase, case_dir: Path, level: float = 1) -> Path:
    def write_mesh(d: Path) -> None:
        mesh.write_block_mesh(d, level)
        run_tool(d, "blockMesh")
    return write_case(case, Path(case_dir), write_mesh, "unix:/tmp/unset.sock", ADAPTER_LIB)


def generate(work_dir: Path, dt: float | None = None, n_procs: int = 1, moving: bool = True,
             level: float = 1, ddt: str = "Euler", diffusivity: str = "quadratic inverseDistance (flap)",
             **kw) -> Path:
    """Case-file generator (``[participants.fluid] generator``): write the flap's fluid case
    into ``work_dir``. The end time is the coupler's business (the adapter extends it)."""
    if not dt:
        raise ValueError("the fluid table needs dt (the coupling window size)")
    case = flap_fluid_case(dt=float(dt), end_time=1e3, moving=moving, ddt=ddt, n_procs=n_procs,
                           motion=motion_settings(diffusivity) if moving else None, **kw)
    return write_flap_fluid(case, Path(work_dir), level)
