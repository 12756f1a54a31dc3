"""Fluid mesh of the perpendicular flap (docs/references.md section 4): five hexahedral blocks, one
cell thick (depth 1), x breaks -3 / -0.05 / 0.05 / 3, y breaks 0 / 1 / 4.

At ``level`` 1 it is the commonly used 2790-cell mesh: 30 cells in x left (graded 0.5, finer
towards the flap) and right (graded 2) of the flap, 3 cells above it, 15 cells in y up to the
tip and 30 above it (graded 2). ``level`` multiplies every cell count (grading kept).
"""

from __future__ import annotations

from pathlib import Path

from fluid_openfoam.foam_dict import Raw, write_dict

XB = (-3.0, -0.05, 0.05, 3.0)
YB = (0.0, 1.0, 4.0)
DEPTH = 1.0
PATCHES = {"inlet": "inlet", "outlet": "outlet", "flap": "coupled", "upperWall": "wall",
           "lowerWall": "wall", "frontAndBack": "empty"}


def cell_count(level: float = 1) -> int:
    nx_side, nx_mid, ny_low, ny_high = _counts(level)
    return 2 * nx_side * ny_low + (2 * nx_side + nx_mid) * ny_high


def _counts(level: float):
    r = lambda n: max(1, int(round(n * level)))
    return r(30), r(3), r(15), r(30)


def _v(i: int, j: int, k: int) -> int:
    return k * 12 + j * 4 + i


def write_block_mesh(case_dir: Path, level: float = 1) -> Path:
    nx_side, nx_mid, ny_low, ny_high = _counts(level)
    verts = [Raw(f"({x!r} {y!r} {z!r})") for z in (0.0, DEPTH) for y in YB for x in XB]
    nx = (nx_side, nx_mid, nx_side)
    gx = (0.5, 1.0, 2.0)
    ny = (ny_low, ny_high)
    gy = (1.0, 2.0)
    blocks = []
    for j in range(2):
        for i in range(3):
            if i == 1 and j == 0:
                continue  # the flap
            ids = [_v(i, j, 0), _v(i + 1, j, 0), _v(i + 1, j + 1, 0), _v(i, j + 1, 0),
                   _v(i, j, 1), _v(i + 1, j, 1), _v(i + 1, j + 1, 1), _v(i, j + 1, 1)]
            blocks.append(Raw("hex (%s) (%d %d 1) simpleGrading (%r %r 1)"
                              % (" ".join(map(str, ids)), nx[i], ny[j], gx[i], gy[j])))

    def vface(i, j):  # x = XB[i], y from YB[j] to YB[j+1]
        return Raw("(%d %d %d %d)" % (_v(i, j, 0), _v(i, j, 1), _v(i, j + 1, 1), _v(i, j + 1, 0)))

    def hface(i, j):  # y = YB[j], x from XB[i] to XB[i+1]
        return Raw("(%d %d %d %d)" % (_v(i, j, 0), _v(i + 1, j, 0), _v(i + 1, j, 1), _v(i, j, 1)))

    front_back = []
    for j in range(2):
        for i in range(3):
            if i == 1 and j == 0:
                continue
            front_back.append(Raw("(%d %d %d %d)" % (_v(i, j, 0), _v(i, j + 1, 0), _v(i + 1, j + 1, 0), _v(i + 1, j, 0))))
            front_back.append(Raw("(%d %d %d %d)" % (_v(i, j, 1), _v(i + 1, j, 1), _v(i + 1, j + 1, 1), _v(i, j + 1, 1))))
    boundary = {
        "inlet": {"type": "patch", "faces": [vface(0, 0), vface(0, 1)]},
        "outlet": {"type": "patch", "faces": [vface(3, 0), vface(3, 1)]},
        "flap": {"type": "wall", "faces": [vface(1, 0), vface(2, 0), hface(1, 1)]},
        "upperWall": {"type": "wall", "faces": [hface(0, 2), hface(1, 2), hface(2, 2)]},
        "lowerWall": {"type": "wall", "faces": [hface(0, 0), hface(2, 0)]},
        "frontAndBack": {"type": "empty", "faces": front_back},
    }
    return write_dict(Path(case_dir) / "system" / "blockMeshDict", {
        "scale": 1, "vertices": verts, "blocks": blocks, "edges": [],
        "boundary": Raw("(\n" + "".join(f"    {n}\n    {{\n        type {b['type']};\n        faces\n        (\n"
                                        + "".join(f"            {f}\n" for f in b["faces"]) + "        );\n    }\n"
                                        for n, b in boundary.items()) + ")"),
        "mergePatchPairs": [],
    }, location="system")
