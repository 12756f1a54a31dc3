"""Space- and time-varying inlet values without coded boundary conditions (which OpenFOAM
refuses to compile when running as root): ``timeVaryingMappedFixedValue`` reading
constant/boundaryData/<patch>/points and constant/boundaryData/<patch>/<time>/<field>.

The points are the patch's face centres (read from the ascii polyMesh) and the mapping is
``nearest``, so each face takes exactly its own sample; time is interpolated linearly between
the sample times, so a ramp is sampled finely enough to make that error negligible.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np

from .foam_dict import Raw


def patch_face_centres(case_dir: Path, patch: str) -> np.ndarray:
    """Face centres (vertex averages) of ``patch`` from constant/polyMesh (read with foamlib,
    ascii or binary; docs/decisions.md)."""
    from foamlib import FoamFile

    mesh = Path(case_dir) / "constant" / "polyMesh"
    boundary = dict(FoamFile(mesh / "boundary")[None])
    if patch not in boundary:
        raise KeyError(f"{mesh / 'boundary'}: no patch {patch!r}")
    n, start = int(boundary[patch]["nFaces"]), int(boundary[patch]["startFace"])
    pts = np.asarray(FoamFile(mesh / "points")[None], float)
    faces = FoamFile(mesh / "faces")[None][start:start + n]
    return np.array([pts[np.asarray(f, int)].mean(axis=0) for f in faces])


def _vector_list(a: np.ndarray) -> str:
    return "%d\n(\n%s)\n" % (len(a), "".join("(%r %r %r)\n" % tuple(map(float, v)) for v in a))


def write_vector_samples(case_dir: Path, patch: str, field: str, times,
                         value: Callable[[np.ndarray, float], np.ndarray]) -> dict:
    """Write points and samples ``value(face_centres, t)`` (n x 3) at ``times``; return the
    boundary-condition dict for the field file."""
    c = patch_face_centres(case_dir, patch)
    root = Path(case_dir) / "constant" / "boundaryData" / patch
    root.mkdir(parents=True, exist_ok=True)
    (root / "points").write_text(_vector_list(c))
    for t in times:
        d = root / repr(float(t))
        d.mkdir(exist_ok=True)
        (d / field).write_text(_vector_list(np.asarray(value(c, float(t)), float).reshape(-1, 3)))
    return {"type": "timeVaryingMappedFixedValue", "setAverage": False, "offset": Raw("(0 0 0)"),
            "mapMethod": "nearest", "value": Raw("uniform (0 0 0)")}
