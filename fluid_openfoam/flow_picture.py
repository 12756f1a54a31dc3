"""A picture of a 2-D (one cell thick) OpenFOAM case's flow at a written time: the velocity
magnitude |U| of every cell, drawn as the cell's face on the back plane (the smallest z) of the
mesh at that time (the moved points of ``<time>/polyMesh/points`` when the mesh moves, else
``constant/polyMesh/points``), with matplotlib. Fields and mesh are read with foamlib
(docs/decisions.md: foamlib reads; the case files the solver reads are still written by
foam_dict.py / foam_fields.py). Used by ``make run`` (cases/perpendicular_flap/post.py), which
draws the deformed flap in.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .restart import MARKER


def written_times(case_dir: Path) -> list[tuple[float, Path]]:
    """(time, folder) of every time folder with a velocity field, sorted by time; a folder
    the adapter marked complete (``.fsi-complete``) is preferred when some are."""
    out = []
    for d in Path(case_dir).iterdir():
        try:
            t = float(d.name)
        except ValueError:
            continue
        if d.is_dir() and (d / "U").is_file():
            out.append((t, d))
    complete = [x for x in out if (x[1] / MARKER).is_file()]
    return sorted(complete or out, key=lambda x: x[0])


def back_faces(case_dir: Path, time_dir: Path | None = None) -> tuple[list[np.ndarray], np.ndarray]:
    """(polygons (m, 2) in x, y, owner cell of each) of the faces on the back plane of a
    one-cell-thick mesh: every cell owns exactly one of them."""
    from foamlib import FoamFile

    case_dir = Path(case_dir)
    moved = time_dir / "polyMesh" / "points" if time_dir is not None else None
    points = np.asarray(FoamFile(moved if moved is not None and moved.is_file()
                                 else case_dir / "constant" / "polyMesh" / "points")[None], float)
    mesh = case_dir / "constant" / "polyMesh"
    faces = FoamFile(mesh / "faces")[None]
    owner = np.asarray(FoamFile(mesh / "owner")[None], int)
    boundary = dict(FoamFile(mesh / "boundary")[None])
    z0 = points[:, 2].min()
    tol = 1e-9 * max(np.ptp(points[:, 0]), np.ptp(points[:, 1]))
    polys, cells = [], []
    for patch in boundary.values():
        if patch.get("type") != "empty":
            continue
        start = int(patch["startFace"])
        for i in range(start, start + int(patch["nFaces"])):
            f = np.asarray(faces[i], int)
            if np.all(np.abs(points[f, 2] - z0) <= tol):
                polys.append(points[f, :2])
                cells.append(owner[i])
    if not polys:
        raise ValueError(f"{mesh}: no empty patch on the back plane: not a one-cell-thick 2-D mesh")
    return polys, np.asarray(cells)


def velocity_magnitude(time_dir: Path, n_cells: int) -> np.ndarray:
    """|U| per cell of ``<time>/U`` (a uniform field broadcast)."""
    from foamlib import FoamFieldFile

    u = np.asarray(FoamFieldFile(Path(time_dir) / "U").internal_field, float)
    u = np.broadcast_to(u, (n_cells, 3)) if u.ndim == 1 else u
    return np.linalg.norm(u, axis=1)


def draw(case_dir: Path, path: Path, outlines=(), title: str = "", time: float | None = None) -> Path:
    """The picture at the last written time (or ``time``): |U| on the cells in m/s, and every
    outline ``(xy (m, 2), label, style dict)`` drawn over it (closed polygons)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    times = written_times(case_dir)
    if not times:
        raise FileNotFoundError(f"{case_dir}: no time folder with a velocity field U")
    t, folder = times[-1] if time is None else min(times, key=lambda x: abs(x[0] - time))
    polys, cells = back_faces(case_dir, folder)
    mag = velocity_magnitude(folder, int(cells.max()) + 1)[cells]
    fig, ax = plt.subplots(figsize=(8.5, 4.6))
    pc = PolyCollection(polys, array=mag, cmap="viridis", edgecolors="face", linewidths=0.2)
    ax.add_collection(pc)
    fig.colorbar(pc, ax=ax, label="velocity magnitude |U| [m/s]", shrink=0.9)
    for xy, label, style in outlines:
        xy = np.vstack([xy, xy[:1]])
        ax.fill(xy[:, 0], xy[:, 1], label=label, **style)
    ax.autoscale_view()
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{title + ': ' if title else ''}t = {t:g} s")
    if outlines:
        ax.legend(loc="upper left", fontsize=8, framealpha=0.9)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return Path(path)
