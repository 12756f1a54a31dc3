"""Run OpenFOAM's own ``moveMesh`` (no flow solve) on a case's mesh with a prescribed
cantilever-like wall displacement that grows with time, the mesh-quality function object
recording every step: the cheap way to find how far a motion setting can push a mesh.

The wall follows ``fsiBendingDisplacement`` (libfsiMeshMotion):
d = tip(t) * direction * clamp((p0 - origin) . axis / length, 0, 1)^exponent, tip(t) = step * t,
one unit of time per increment. ``fsiMeshQuality`` (abort on breach) stops moveMesh at the first
unacceptable mesh, so a run costs only the steps it survives.
"""

from __future__ import annotations

import shutil
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

from fluid_openfoam.case_setup import foam_env
from fluid_openfoam.foam_dict import Raw, write_dict

from .guard import breaches, read_quality
from .settings import MOTION_LIB, Quality, linear_solver, quality_function


@dataclass(frozen=True)
class Bending:
    patch: str
    step: float                       # tip displacement per increment (m)
    n_steps: int
    direction: tuple = (1.0, 0.0, 0.0)
    axis: tuple = (0.0, 1.0, 0.0)
    origin: tuple = (0.0, 0.0, 0.0)
    length: float = 1.0
    exponent: float = 2.0


def _vec(v) -> Raw:
    return Raw("(%r %r %r)" % tuple(float(x) for x in v))


def write_system(d: Path, motion: dict, quality: Quality, bending: Bending) -> None:
    """controlDict (one moveMesh step per unit of time, no time directory written, the
    aborting fsiMeshQuality function object), fvSchemes, fvSolution and dynamicMeshDict."""
    ls = linear_solver()
    write_dict(d / "system" / "controlDict", {
        "application": "moveMesh", "libs": [str(MOTION_LIB)], "startFrom": "startTime", "startTime": 0, "stopAt": "endTime",
        "endTime": float(bending.n_steps), "deltaT": 1.0, "writeControl": "timeStep",
        "writeInterval": 1000000, "writeFormat": "ascii", "writePrecision": 17,
        "timeFormat": "general", "timePrecision": 8, "runTimeModifiable": False,
        "functions": {"meshQuality": quality_function(quality, abort=True)},
    })
    write_dict(d / "system" / "fvSchemes", {
        "ddtSchemes": {"default": "Euler"}, "gradSchemes": {"default": Raw("Gauss linear")},
        "divSchemes": {"default": Raw("Gauss linear")},  # displacementSBRStress's explicit term
        "laplacianSchemes": {"default": Raw("Gauss linear corrected")},
        "interpolationSchemes": {"default": "linear"}, "snGradSchemes": {"default": "corrected"},
    })
    write_dict(d / "system" / "fvSolution", {"solvers": {"cellDisplacement": ls, "cellDisplacementFinal": ls}})
    write_dict(d / "constant" / "dynamicMeshDict", {"dynamicFvMesh": "dynamicMotionSolverFvMesh", **motion})


def write_point_displacement(d: Path, boundary: dict[str, str], bending: Bending) -> None:
    """``boundary``: patch -> 'fixed' | 'slip' | 'empty' | 'symmetry'; ``bending.patch`` moves."""
    bcs = {}
    for name, kind in boundary.items():
        if name == bending.patch:
            bcs[name] = {"type": "fsiBendingDisplacement",
                         "tipDisplacement": Raw(f"table ((0 0) ({float(bending.n_steps)!r} "
                                                f"{bending.step * bending.n_steps!r}))"),
                         "direction": _vec(bending.direction), "axis": _vec(bending.axis),
                         "origin": _vec(bending.origin), "length": float(bending.length),
                         "exponent": float(bending.exponent), "value": Raw("uniform (0 0 0)")}
        elif kind == "fixed":
            bcs[name] = {"type": "fixedValue", "value": Raw("uniform (0 0 0)")}
        elif kind in ("slip", "empty", "symmetry"):
            bcs[name] = {"type": kind}
        else:
            raise ValueError(f"patch {name!r}: unknown kind {kind!r} (fixed, slip, empty, symmetry)")
    if bending.patch not in boundary:
        raise ValueError(f"bending patch {bending.patch!r} is not among the patches {sorted(boundary)}")
    write_dict(d / "0" / "pointDisplacement", {"dimensions": Raw("[0 1 0 0 0 0 0]"),
                                               "internalField": Raw("uniform (0 0 0)"),
                                               "boundaryField": bcs},
               cls="pointVectorField", location="0")


@dataclass
class PushResult:
    rows: list[dict]              # one per motion (step k: tip = k * step)
    max_tip: float                # largest tip displacement with an acceptable mesh
    first_bad: dict | None        # the first unacceptable row (None: survived every step)
    reasons: list[str]
    wall_s: float


def push(mesh_dir: Path, work: Path, boundary: dict[str, str], motion: dict, quality: Quality,
         bending: Bending) -> PushResult:
    """Copy the mesh (``mesh_dir/constant/polyMesh``) into ``work``, push the wall step by step
    with moveMesh and return how far it got."""
    work = Path(work)
    if work.exists():
        shutil.rmtree(work)
    (work / "constant").mkdir(parents=True)
    shutil.copytree(Path(mesh_dir) / "constant" / "polyMesh", work / "constant" / "polyMesh")
    write_system(work, motion, quality, bending)
    write_point_displacement(work, boundary, bending)
    t0 = time.perf_counter()
    with open(work / "log.moveMesh", "w") as fh:
        r = subprocess.run(["moveMesh", "-case", str(work)], stdout=fh, stderr=subprocess.STDOUT,
                           env=foam_env())
    wall = time.perf_counter() - t0
    log = (work / "log.moveMesh").read_text()
    if "Unknown" in log and "diffusivity" in log or "Could not load" in log:
        raise RuntimeError(f"moveMesh in {work} could not load libfsiMeshMotion:\n{log[-2000:]}")
    rows = [row for row in read_quality(work) if row["event"] == "motion"]
    bad = next((row for row in rows if breaches(row, quality)), None)
    if r.returncode != 0 and bad is None:
        raise RuntimeError(f"moveMesh failed in {work} (exit {r.returncode}):\n{log[-2000:]}")
    good = [row for row in rows if row is not bad and (bad is None or row["time"] < bad["time"])]
    max_tip = bending.step * good[-1]["time"] if good else 0.0
    return PushResult(rows, max_tip, bad, breaches(bad, quality) if bad else [], wall)
