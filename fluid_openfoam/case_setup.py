"""Case-template helpers: a complete pimpleFoam (ALE) case from a few declarative choices.

The mesh comes from the case (a blockMeshDict or an imported gmsh mesh); everything else —
fields and their boundary conditions per patch role, schemes, solvers, motion settings, the
controlDict with the coupling function object — is written here, so every case gets settings
that are known to work with the adapter (writes only when the coupler says so; end time
handled by the coupler).

Patch roles (``FluidCase.patches``: name -> role):
  inlet       U fixed to ``inlet_velocity`` (or a parabolic profile given as codedless table), p zeroGradient
  inlet_p     p fixed to ``inlet_pressure`` (time table), U zeroGradient (pressure-driven inflow)
  outlet      U zeroGradient (inletOutlet), p = 0
  wall        no-slip, not moving
  coupled     the FSI interface: movingWallVelocity, pointDisplacement fixedValue (set by the coupler)
  slip        slip (and slip for the mesh motion)
  empty       front and back of a one-cell-thick 2-D mesh
  symmetry    symmetry plane
"""

from __future__ import annotations

import os
import shutil
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

from . import solver_settings
from .foam_dict import Raw, write_dict

ROLES = ("inlet", "inlet_p", "outlet", "wall", "coupled", "slip", "empty", "symmetry")
FOAM_ENV = {"WM_PROJECT_DIR": "/usr/share/openfoam"}


# OpenMPI for a parallel pimpleFoam on this machine, unless the environment says otherwise: ranks
# talk through shared memory (no TCP transport, which listens on every interface) and mpirun's
# own out-of-band channel names only the loopback interface. (OpenMPI 4.1 still binds that
# channel's listening socket to every address: no setting restricts it.) A waiting rank yields
# its core (mpi_yield_when_idle): while the master rank waits on the socket for the coupler, the
# other ranks wait in the interface gather, and a spinning rank takes a core from the coupler and
# the solid (measured on the flap with 2 ranks on this 2-core machine: 53 s against 10.5 s for
# 5 windows; docs/fluid.md, "Parallel").
OMPI_LOCAL = {"OMPI_MCA_btl": "self,vader", "OMPI_MCA_oob_tcp_if_include": "lo",
              "OMPI_MCA_mpi_yield_when_idle": "1"}


def foam_env() -> dict[str, str]:
    env = dict(os.environ)
    env.update(FOAM_ENV)
    env["OMPI_ALLOW_RUN_AS_ROOT"] = "1"
    env["OMPI_ALLOW_RUN_AS_ROOT_CONFIRM"] = "1"
    for key, value in OMPI_LOCAL.items():
        env.setdefault(key, value)
    # The venv's MPICH must not shadow Debian's OpenMPI for OpenFOAM (see docs/decisions.md).
    env["PATH"] = ":".join(p for p in env.get("PATH", "").split(":") if ".venv" not in p) or "/usr/bin:/bin"
    return env


@dataclass
class FluidCase:
    """Declarative description of a pimpleFoam case (all SI, kinematic viscosity nu)."""

    patches: dict[str, str]
    nu: float
    rho: float
    dt: float
    end_time: float
    inlet_velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inlet_profile: str | None = None          # Raw OpenFOAM value for U on the inlet (e.g. a table)
    inlet_bc: dict | None = None              # full U condition on inlets (e.g. boundary_data.write_vector_samples)
    inlet_pressure_table: list[tuple[float, float]] | None = None
    ddt: str = "Euler"                         # Euler | backward
    convection: str = "Gauss linearUpwind grad(U)"
    n_correctors: int = 2
    n_outer: int = 1
    n_nonorth: int = 0
    p_tolerance: float = 1e-8
    p_solver: str = "GAMG"                     # GAMG | PCG
    # GAMG's cached agglomeration makes a repeated window differ from a single pass at the
    # level of the solver tolerance (measured: 5e-6 N on the flap force at tolerance 1e-8);
    # without the cache repeats are bit-identical (make check-fluid), at the cost below.
    gamg_cache: bool = False
    u_tolerance: float = 1e-9
    motion: dict | None = None                 # None: static mesh; else dynamicMeshDict content
    motion_tolerance: float = 1e-9
    # the case file's [participants.<name>.solvers] table (fluid_openfoam/solver_settings.py):
    # per-field settings over the ones above; {} writes them unchanged
    solvers: dict = field(default_factory=dict)
    consistent: bool | None = None             # PIMPLE consistent (SIMPLEC); None: not written
    moving_patches_slip: tuple[str, ...] = ()  # walls whose mesh points may slide
    monitor_patches: tuple[str, ...] = ()      # rigid walls whose total force is reported
    # mesh-quality guard thresholds (mesh_motion/settings.py QUALITY_KEYS, e.g.
    # {"min_volume_ratio": 0.05}): the fsiMeshQuality function object checks every motion and
    # stops OpenFOAM before a flow solve on a bad mesh (its message names the worst cell)
    mesh_quality: dict | None = None
    write_format: str = "ascii"
    write_precision: int = 17                  # exact round trip of doubles in ascii
    n_procs: int = 1
    # the `simple` split (x, y, z); a product other than n_procs is scaled (split_for)
    decomposition: tuple[int, int, int] = (2, 1, 1)
    extra_functions: dict = field(default_factory=dict)

    def __post_init__(self):
        for name, role in self.patches.items():
            if role not in ROLES:
                raise ValueError(f"patch {name!r}: unknown role {role!r} (one of {', '.join(ROLES)})")
        if self.ddt not in ("Euler", "backward", "CrankNicolson 0.9"):
            raise ValueError(f"ddt: {self.ddt!r} is not Euler or backward")
        self.solvers = solver_settings.check(self.solvers)
        if not self.moving and any(f.startswith("cellDisplacement") for f in self.solvers):
            raise ValueError("solvers: cellDisplacement settings for a static mesh (motion is None)")
        if isinstance(self.n_procs, bool) or not isinstance(self.n_procs, int) or self.n_procs < 1:
            raise ValueError(f"n_procs: must be an integer >= 1, got {self.n_procs!r}")
        self.decomposition = split_for(self.n_procs, self.decomposition)

    @property
    def moving(self) -> bool:
        return self.motion is not None

    @property
    def coupled_patches(self) -> list[str]:
        return [n for n, r in self.patches.items() if r == "coupled"]


def split_for(n_procs: int, preferred: tuple[int, int, int]) -> tuple[int, int, int]:
    """The `simple` decomposition of ``n_procs`` subdomains: ``preferred`` when its product is
    ``n_procs``, else all of them along its direction of most subdomains (a generator's (1, 1, 2)
    says "split along z"; (1, 1, n) for n ranks)."""
    preferred = tuple(int(k) for k in preferred)
    if len(preferred) != 3 or min(preferred) < 1:
        raise ValueError(f"decomposition: three positive counts (x, y, z), got {preferred!r}")
    if preferred[0] * preferred[1] * preferred[2] == n_procs:
        return preferred
    axis = preferred.index(max(preferred))
    return tuple(n_procs if i == axis else 1 for i in range(3))


# -- fields --------------------------------------------------------------------------------
def _u_bc(case: FluidCase, role: str) -> dict:
    if role == "inlet":
        if case.inlet_bc is not None:
            return dict(case.inlet_bc)
        if case.inlet_profile is not None:
            return {"type": "fixedValue", "value": Raw(case.inlet_profile)}
        return {"type": "fixedValue", "value": Raw("uniform (%r %r %r)" % tuple(case.inlet_velocity))}
    if role == "inlet_p":
        return {"type": "pressureInletOutletVelocity", "value": Raw("uniform (0 0 0)")}
    if role == "outlet":
        return {"type": "inletOutlet", "inletValue": Raw("uniform (0 0 0)"), "value": Raw("uniform (0 0 0)")}
    if role == "wall":
        return {"type": "noSlip"}
    if role == "coupled":
        if case.moving:
            return {"type": "movingWallVelocity", "value": Raw("uniform (0 0 0)")}
        return {"type": "noSlip"}
    return {"type": role}  # slip, empty, symmetry


def _p_bc(case: FluidCase, role: str) -> dict:
    if role == "outlet":
        return {"type": "fixedValue", "value": Raw("uniform 0")}
    if role == "inlet_p":
        rows = " ".join(f"({t!r} {p!r})" for t, p in case.inlet_pressure_table)
        return {"type": "uniformFixedValue", "uniformValue": Raw(f"table ({rows})"), "value": Raw("uniform 0")}
    if role in ("empty", "symmetry"):
        return {"type": role}
    return {"type": "zeroGradient"}


def _d_bc(case: FluidCase, name: str, role: str) -> dict:
    if role in ("empty", "symmetry"):
        return {"type": role}
    if role == "slip" or name in case.moving_patches_slip:
        return {"type": "slip"}
    return {"type": "fixedValue", "value": Raw("uniform (0 0 0)")}


def write_fields(case: FluidCase, d: Path) -> None:
    zero = d / "0"
    zero.mkdir(parents=True, exist_ok=True)
    write_dict(zero / "U", {"dimensions": Raw("[0 1 -1 0 0 0 0]"), "internalField": Raw("uniform (0 0 0)"),
                            "boundaryField": {n: _u_bc(case, r) for n, r in case.patches.items()}},
               cls="volVectorField", location="0")
    write_dict(zero / "p", {"dimensions": Raw("[0 2 -2 0 0 0 0]"), "internalField": Raw("uniform 0"),
                            "boundaryField": {n: _p_bc(case, r) for n, r in case.patches.items()}},
               cls="volScalarField", location="0")
    if case.moving:
        write_dict(zero / "pointDisplacement",
                   {"dimensions": Raw("[0 1 0 0 0 0 0]"), "internalField": Raw("uniform (0 0 0)"),
                    "boundaryField": {n: _d_bc(case, n, r) for n, r in case.patches.items()}},
                   cls="pointVectorField", location="0")


# -- system and constant ---------------------------------------------------------------------
def coupler_function(address: str, case: FluidCase, adapter_lib: Path) -> dict:
    return {
        "type": "fsiSocketCoupler",
        "libs": [str(adapter_lib)],
        "address": address,
        "patches": case.coupled_patches,
        "monitorPatches": list(case.monitor_patches),
        "rho": float(case.rho),
        "timeout": 3600.0,
        "connectTimeout": 60.0,
    }


def default_solvers(case: FluidCase) -> dict:
    """The generator's linear solvers of p, U and (a moving mesh) cellDisplacement."""
    psolver = ({"solver": "GAMG", "smoother": "DIC", "cacheAgglomeration": case.gamg_cache} if case.p_solver == "GAMG"
               else {"solver": "PCG", "preconditioner": "DIC"})
    out = {"p": {**psolver, "tolerance": case.p_tolerance, "relTol": 0.0},
           "U": {"solver": "PBiCGStab", "preconditioner": "DILU", "tolerance": case.u_tolerance, "relTol": 0.0}}
    if case.moving:
        # minIter: with inverseDistance the first residual is normalised by huge wall
        # coefficients and PCG would stop after one sweep (docs/decisions.md). Measured on the
        # flap mesh (docs/mesh_motion.md, "Linear solver"): minIter 3 leaves 0.12 m error in the
        # points at 0.3 m tip deflection, 50 leave 1e-8 m, 100 and more match a 4000-sweep
        # reference exactly. 200 here (mesh_motion.settings.linear_solver is the same).
        out["cellDisplacement"] = {"solver": "PCG", "preconditioner": "DIC",
                                   "tolerance": case.motion_tolerance, "relTol": 0.0,
                                   "minIter": 200, "maxIter": 5000}
    return out


def fv_solvers(case: FluidCase) -> dict:
    """fvSolution's ``solvers``: the defaults with the case's ``solvers`` table applied
    (fluid_openfoam/solver_settings.py: which dictionary pimpleFoam reads when)."""
    return solver_settings.fv_solvers(default_solvers(case), case.solvers, case.gamg_cache)


def pimple(case: FluidCase) -> dict:
    out = {"nOuterCorrectors": case.n_outer, "nCorrectors": case.n_correctors,
           "nNonOrthogonalCorrectors": case.n_nonorth, "correctPhi": case.moving,
           "moveMeshOuterCorrectors": False, "momentumPredictor": True}
    if case.consistent is not None:
        out["consistent"] = case.consistent
    return out


def write_system(case: FluidCase, d: Path, functions: dict) -> None:
    sysd = d / "system"
    write_dict(sysd / "controlDict", {
        "application": "pimpleFoam", "startFrom": "startTime", "startTime": 0, "stopAt": "endTime",
        "endTime": float(case.end_time), "deltaT": float(case.dt),
        # The coupler decides every write (after a window converged): never write by schedule.
        "writeControl": "timeStep", "writeInterval": 1000000000,
        "purgeWrite": 0, "writeFormat": case.write_format, "writePrecision": case.write_precision,
        "writeCompression": "off", "timeFormat": "general", "timePrecision": 12,
        "runTimeModifiable": False, "adjustTimeStep": False,
        "functions": {**functions, **case.extra_functions},
    })
    write_dict(sysd / "fvSchemes", {
        "ddtSchemes": {"default": Raw(case.ddt)},
        "gradSchemes": {"default": Raw("Gauss linear")},
        "divSchemes": {"default": "none", "div(phi,U)": Raw(case.convection),
                       "div((nuEff*dev2(T(grad(U)))))": Raw("Gauss linear")},
        "laplacianSchemes": {"default": Raw("Gauss linear corrected")},
        "interpolationSchemes": {"default": "linear"},
        "snGradSchemes": {"default": "corrected"},
    })
    write_dict(sysd / "fvSolution", {"solvers": fv_solvers(case), "PIMPLE": pimple(case)})
    if case.n_procs > 1:
        write_dict(sysd / "decomposeParDict", {
            "numberOfSubdomains": case.n_procs, "method": "simple",
            "coeffs": {"n": Raw("(%d %d %d)" % case.decomposition)},
        })


def write_constant(case: FluidCase, d: Path) -> None:
    const = d / "constant"
    write_dict(const / "transportProperties", {"transportModel": "Newtonian",
                                               "nu": float(case.nu)})
    write_dict(const / "turbulenceProperties", {"simulationType": "laminar"})
    if case.moving:
        write_dict(const / "dynamicMeshDict", {"dynamicFvMesh": "dynamicMotionSolverFvMesh",
                                               **case.motion})
    elif (const / "dynamicMeshDict").exists():
        (const / "dynamicMeshDict").unlink()


def run_tool(d: Path, *args: str, log: str | None = None) -> None:
    """Run an OpenFOAM utility in the case; raise with the log tail on failure."""
    logf = d / (log or f"log.{args[0]}")
    with open(logf, "w") as fh:
        r = subprocess.run(list(args) + ["-case", str(d)], stdout=fh, stderr=subprocess.STDOUT, env=foam_env())
    text = logf.read_text()
    if r.returncode != 0 or "FOAM FATAL" in text:
        tail = "\n".join(text.splitlines()[-25:])
        raise RuntimeError(f"{args[0]} failed in {d} (exit {r.returncode}):\n{tail}")


def write_case(case: FluidCase, d: Path, mesh_writer, address: str, adapter_lib: Path) -> Path:
    """Write the whole case into ``d`` (mesh via ``mesh_writer(d)``), run blockMesh or the
    mesh import it asks for, and decompose for parallel runs. Returns ``d``."""
    d = Path(d)
    if d.exists():
        shutil.rmtree(d)
    d.mkdir(parents=True)
    functions = {"fsiCoupler": coupler_function(address, case, adapter_lib)}
    if case.mesh_quality is not None and case.moving:
        from mesh_motion.settings import parse_quality, quality_function
        functions["fsiMeshQuality"] = quality_function(parse_quality(case.mesh_quality, "mesh_quality"))
    write_system(case, d, functions)
    write_constant(case, d)
    mesh_writer(d)
    write_fields(case, d)
    if case.n_procs > 1:
        run_tool(d, "decomposePar", "-force")
    return d


def coupler_block(lines: list[str]) -> tuple[int, int]:
    """Line indices of the opening and closing brace of the fsiSocketCoupler dictionary."""
    at = next((i for i, ln in enumerate(lines) if ln.split()[:2] == ["type", "fsiSocketCoupler;"]), None)
    if at is None:
        raise ValueError("the controlDict has no fsiSocketCoupler function object")
    start = max(i for i in range(at) if lines[i].strip() == "{")
    depth, end = 0, start
    for end in range(start, len(lines)):
        depth += lines[end].count("{") - lines[end].count("}")
        if depth == 0:
            break
    return start, end


def set_link(d: Path, **entries: str) -> None:
    """Set entries of the case's fsiSocketCoupler dictionary (values as OpenFOAM text, e.g.
    ``address='"unix:/x"'``), replacing or adding them: the participant writes the run's
    address, token and connect timeout into the case before every start."""
    cd = Path(d) / "system" / "controlDict"
    lines = cd.read_text().splitlines()
    start, end = coupler_block(lines)
    for key, value in entries.items():
        line = f"        {key:<15s} {value};"
        hit = [i for i in range(start + 1, end) if lines[i].split()[:1] == [key]]
        if hit:
            lines[hit[0]] = line
        else:
            lines.insert(end, line)
            end += 1
    cd.write_text("\n".join(lines) + "\n")


def set_start_time(d: Path, name: str) -> None:
    """controlDict: start from the time folder ``name`` (startFrom startTime)."""
    cd = Path(d) / "system" / "controlDict"
    keys = {"startFrom": "startTime", "startTime": name}
    lines = cd.read_text().splitlines()
    for i, ln in enumerate(lines):
        word = ln.split()[:1]
        if word and word[0] in keys and not ln[0].isspace():    # top level, not in a dictionary
            lines[i] = f"{word[0]:<16s}{keys[word[0]]};"
    cd.write_text("\n".join(lines) + "\n")
