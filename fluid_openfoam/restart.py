"""Which time folders of a case are complete, and a case made ready to resume from one.

A time folder is complete when the adapter's marker ``<time>/.fsi-complete`` is in it (in every
``processorN/<time>`` of a parallel case): the adapter writes the marker after ``writeNow()``
returned, so a solver killed while writing leaves a folder without it
(fluid_openfoam/adapter/fsiCouplerSession.H). The participant marks the folder a fresh run
starts from (:func:`mark_start`) before it launches the solver.

:func:`prepare_resume` picks the complete folder of the coupler's resume time, removes the
folders after it (the resumed run writes them again) and the incomplete ones, checks the step
index OpenFOAM will continue from, and points the controlDict at that folder.

A resumed pimpleFoam starts on the moved mesh of that time, but the coupler's interface meshes
(its mappings, and the displacements, which are measured from the initial mesh) are those of
the first start: a fresh start keeps them in the case (:data:`INTERFACE`) and a resume reads
them back (:func:`save_interface`, :func:`load_interface`).
"""

from __future__ import annotations

import logging
import os
import re
import shutil
from pathlib import Path

import numpy as np

from .case_setup import set_start_time

MARKER = ".fsi-complete"
INTERFACE = ".fsi-interface.npz"   # the initial interface geometry, kept by a fresh start
log = logging.getLogger(__name__)


def roots(case_dir: Path, n_procs: int) -> list[Path]:
    """Where the time folders are: the case, or its processor folders."""
    case_dir = Path(case_dir)
    if n_procs == 1:
        return [case_dir]
    return [case_dir / f"processor{i}" for i in range(n_procs)]


def time_names(root: Path) -> dict[str, float]:
    """Time folder name -> time, for every folder of ``root`` whose name is a number."""
    out = {}
    for d in root.iterdir() if root.is_dir() else ():
        try:
            t = float(d.name)
        except ValueError:
            continue
        if d.is_dir():
            out[d.name] = t
    return out


def control_entry(case_dir: Path, key: str, default: str) -> str:
    """A top-level entry of the case's controlDict, as written."""
    text = (Path(case_dir) / "system" / "controlDict").read_text()
    m = re.search(rf"^{key}\s+([^;\s]+);", text, re.M)
    return m.group(1) if m else default


def start_name(case_dir: Path) -> str:
    """The controlDict's startTime: the folder a run starts from."""
    return control_entry(case_dir, "startTime", "0")


def mark_start(case_dir: Path, n_procs: int) -> None:
    """Mark the folder a fresh run starts from as complete (it was written before the run)."""
    name = start_name(case_dir)
    for r in roots(case_dir, n_procs):
        if (r / name).is_dir():
            (r / name / MARKER).write_text("initial\n")


def survey(case_dir: Path, n_procs: int) -> tuple[dict[str, float], list[str]]:
    """(complete time folders: name -> time, incomplete folder names) of the case."""
    rs = roots(case_dir, n_procs)
    names: dict[str, float] = {}
    for r in rs:
        names.update(time_names(r))
    complete = {n: t for n, t in names.items() if all((r / n / MARKER).is_file() for r in rs)}
    return complete, sorted((n for n in names if n not in complete), key=float)


def step_index(folder: Path) -> int | None:
    """The step index OpenFOAM continues from (``uniform/time``'s index), None if absent."""
    f = folder / "uniform" / "time"
    m = re.search(r"^index\s+(\d+);", f.read_text(), re.M) if f.is_file() else None
    return int(m.group(1)) if m else None


def prepare_resume(case_dir: Path, n_procs: int, t: float, index: int) -> str:
    """Point the case at its complete folder of time ``t`` (after window ``index``): returns its
    name; raises ValueError naming what is on disk when there is none, or when its step index
    is not ``index``. Later and incomplete folders are removed, each noted in the log."""
    dt = float(control_entry(case_dir, "deltaT", "1"))
    complete, incomplete = survey(case_dir, n_procs)
    hit = [n for n, tn in complete.items() if abs(tn - t) <= 1e-6 * dt]
    if not hit:
        raise ValueError(f"no complete time folder for t = {t:.12g} to resume from; complete: "
                         f"{', '.join(sorted(complete, key=float)) or 'none'}; incomplete (no {MARKER}): "
                         f"{', '.join(incomplete) or 'none'}")
    name = hit[0]
    first = roots(case_dir, n_procs)[0] / name
    found = step_index(first)
    if found is not None and found != index:
        raise ValueError(f"time folder {first} holds step {found}, the coupler resumes after window {index}")
    later = [n for n, tn in complete.items() if tn > complete[name] + 1e-6 * dt]
    for n in later + incomplete:
        why = "after the resume time" if n in later else f"incomplete (no {MARKER})"
        log.warning("fluid case %s: removing time folder %s (%s)", case_dir, n, why)
        for r in roots(case_dir, n_procs):
            shutil.rmtree(r / n, ignore_errors=True)
    set_start_time(case_dir, name)
    return name


def save_interface(case_dir: Path, centres: np.ndarray, areas: np.ndarray, points: np.ndarray) -> None:
    """Keep the initial interface geometry in the case (written under a temporary name and
    renamed: complete or absent)."""
    path = Path(case_dir) / INTERFACE
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(tmp, centres=centres, areas=areas, points=points)
    os.replace(tmp, path)


def load_interface(case_dir: Path, faces_shape: tuple, points_shape: tuple) -> tuple[np.ndarray, ...]:
    """(centres, areas, points) kept by the fresh start; ValueError when they are missing or
    do not fit the interface the adapter sent (its face and point counts)."""
    path = Path(case_dir) / INTERFACE
    if not path.is_file():
        raise ValueError(f"the initial interface geometry {path} is missing (written by a fresh start)")
    with np.load(path) as f:
        kept = f["centres"], f["areas"], f["points"]
    if kept[0].shape != tuple(faces_shape) or kept[2].shape != tuple(points_shape):
        raise ValueError(f"{path} holds {len(kept[0])} faces and {len(kept[2])} points, the mesh "
                         f"{faces_shape[0]} and {points_shape[0]}")
    return kept
