"""The fluid of the 3-D flexible tube (docs/references.md section 2) for pimpleFoam: at rest,
rho 1000, mu 0.003 (nu 3e-6), inlet pressure 1333.2 Pa for 3 ms then 0 (0.1 ms linear drop),
outlet p = 0, the wall coupled. pimpleFoam's pressure is kinematic: the table is p / rho."""

from __future__ import annotations

from pathlib import Path

from fluid_openfoam.case_setup import FluidCase, run_tool, write_case
from fluid_openfoam.foam_dict import Raw
from fluid_openfoam.participant import ADAPTER_LIB

from . import mesh

RHO, MU = 1000.0, 0.003
P_IN, T_PULSE, T_DROP = 1333.2, 3e-3, 1e-4


def pressure_table() -> list[tuple[float, float]]:
    p = P_IN / RHO
    return [(0.0, p), (T_PULSE, p), (T_PULSE + T_DROP, 0.0), (1e3, 0.0)]


def generate(work_dir: Path, dt: float | None = None, n_procs: int = 1, moving: bool = True,
             level: float = 1.0, ddt: str = "Euler", diffusivity: str = "uniform", **kw) -> Path:
    if not dt:
        raise ValueError("the fluid table needs dt (the coupling window size)")
    motion = {"motionSolverLibs": ["libfvMotionSolvers.so"], "solver": "displacementLaplacian",
              "displacementLaplacianCoeffs": {"diffusivity": Raw(diffusivity)}} if moving else None
    opts = dict(convection="Gauss linearUpwind grad(U)", n_correctors=3, n_nonorth=0,
                p_tolerance=1e-9, u_tolerance=1e-11, p_solver="PCG")  # GAMG: FPE in its scaling here
    opts.update(kw)
    case = FluidCase(patches=dict(mesh.PATCHES), nu=MU / RHO, rho=RHO, dt=float(dt), end_time=1e3,
                     inlet_pressure_table=pressure_table(), ddt=ddt, motion=motion, n_procs=n_procs,
                     decomposition=(1, 1, 2), **opts)

    def write_mesh(d: Path) -> None:
        mesh.write_block_mesh(d, level)
        run_tool(d, "blockMesh")
    return write_case(case, Path(work_dir), write_mesh, "unix:/tmp/unset.sock", ADAPTER_LIB)
