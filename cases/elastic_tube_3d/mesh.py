"""Fluid mesh of the 3-D flexible tube (docs/references.md section 2): an O-grid blockMesh of a
cylinder of radius 0.005 and length 0.05 along z (a square core and four curved blocks).

Patches: inlet (z = 0), outlet (z = L), wall (r = R, the coupled patch).
``level`` scales the cell counts: level 1 = 6 x 6 core, 4 radial, 40 axial cells (5280 cells).
"""

from __future__ import annotations

import math
from pathlib import Path

from fluid_openfoam.foam_dict import Raw, write_dict

R, LENGTH = 0.005, 0.05
PATCHES = {"inlet": "inlet_p", "outlet": "outlet", "wall": "coupled"}


def counts(level: float = 1.0) -> tuple[int, int, int]:
    r = lambda n: max(1, int(round(n * level)))
    return r(6), r(4), r(40)


def cell_count(level: float = 1.0) -> int:
    n, nr, nz = counts(level)
    return (n * n + 4 * n * nr) * nz


def write_block_mesh(case_dir: Path, level: float = 1.0) -> Path:
    n, nr, nz = counts(level)
    a = 0.45 * R / math.sqrt(2.0) * math.sqrt(2.0) * 0.8   # half side of the core square
    c = R / math.sqrt(2.0)
    plane = [(-a, -a), (a, -a), (a, a), (-a, a), (-c, -c), (c, -c), (c, c), (-c, c)]
    verts = [Raw(f"({x!r} {y!r} {z!r})") for z in (0.0, LENGTH) for x, y in plane]

    def hexa(ids, nx, ny):
        top = [i + 8 for i in ids]
        return Raw("hex (%s) (%d %d %d) simpleGrading (1 1 1)" % (" ".join(map(str, ids + top)), nx, ny, nz))

    blocks = [hexa([0, 1, 2, 3], n, n), hexa([4, 5, 1, 0], n, nr), hexa([5, 6, 2, 1], n, nr),
              hexa([6, 7, 3, 2], n, nr), hexa([7, 4, 0, 3], n, nr)]
    mids = {(4, 5): (0.0, -R), (5, 6): (R, 0.0), (6, 7): (0.0, R), (7, 4): (-R, 0.0)}
    edges = [Raw(f"arc {i + k} {j + k} ({x!r} {y!r} {z!r})")
             for k, z in ((0, 0.0), (8, LENGTH)) for (i, j), (x, y) in mids.items()]

    def faces(quads, shift=0):
        return " ".join("(%s)" % " ".join(str(v + shift) for v in q) for q in quads)

    cap = [[0, 3, 2, 1], [4, 0, 1, 5], [5, 1, 2, 6], [6, 2, 3, 7], [7, 3, 0, 4]]
    cap_top = [[v + 8 for v in reversed(q)] for q in cap]
    side = [[4, 5, 13, 12], [5, 6, 14, 13], [6, 7, 15, 14], [7, 4, 12, 15]]
    boundary = {"inlet": ("patch", faces(cap)), "outlet": ("patch", faces(cap_top)),
                "wall": ("wall", faces(side))}
    text = "(\n" + "".join(f"    {name}\n    {{\n        type {t};\n        faces ({f});\n    }}\n"
                           for name, (t, f) in boundary.items()) + ")"
    return write_dict(Path(case_dir) / "system" / "blockMeshDict", {
        "scale": 1, "vertices": verts, "blocks": blocks, "edges": edges,
        "boundary": Raw(text), "mergePatchPairs": []}, location="system")
