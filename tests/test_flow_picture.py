"""The flow picture's reading (fluid_openfoam/flow_picture.py): a 3 x 2 cell one-cell-thick mesh
made by blockMesh (v1912) and a velocity field written by the project's own writer
(foam_dict.py); foamlib reads them. Exact properties: every cell owns one back face, each
face is its cell's square on z = 0, and |U| per cell is the written vector's norm."""

import shutil

import numpy as np
import pytest

from fluid_openfoam.case_setup import run_tool
from fluid_openfoam.flow_picture import back_faces, draw, velocity_magnitude, written_times
from fluid_openfoam.foam_dict import Raw, write_dict

pytestmark = pytest.mark.skipif(shutil.which("blockMesh") is None, reason="OpenFOAM's blockMesh not found")


def write_mesh(d):
    """x in [0, 3], y in [0, 2], z in [0, 0.5]: 3 x 2 x 1 unit cells, front and back empty."""
    v = [Raw(f"({x} {y} {z})") for x, y, z in
         [(0, 0, 0), (3, 0, 0), (3, 2, 0), (0, 2, 0), (0, 0, 0.5), (3, 0, 0.5), (3, 2, 0.5), (0, 2, 0.5)]]
    boundary = Raw("(\n    walls { type wall; faces ((0 4 7 3) (1 2 6 5) (0 1 5 4) (3 7 6 2)); }\n"
                   "    frontAndBack { type empty; faces ((0 3 2 1) (4 5 6 7)); }\n)")
    write_dict(d / "system" / "blockMeshDict", {
        "scale": 1, "vertices": v, "blocks": [Raw("hex (0 1 2 3 4 5 6 7) (3 2 1) simpleGrading (1 1 1)")],
        "edges": [], "boundary": boundary, "mergePatchPairs": []}, location="system")
    write_dict(d / "system" / "controlDict", {"application": "pimpleFoam", "startTime": 0.0, "endTime": 1.0,
                                              "deltaT": 1.0, "writeControl": "timeStep", "writeInterval": 1},
               location="system")
    run_tool(d, "blockMesh")


def test_back_faces_and_speed(tmp_path):
    write_mesh(tmp_path)
    u = np.array([[3.0, 4.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.5, 0.5, 0.0], [6.0, 8.0, 0.0],
                  [0.0, 0.0, 0.0]])
    field = Raw("nonuniform List<vector> 6\n(\n" + "".join("(%r %r %r)\n" % tuple(map(float, r)) for r in u) + ")")
    write_dict(tmp_path / "0.5" / "U", {"dimensions": Raw("[0 1 -1 0 0 0 0]"), "internalField": field,
                                        "boundaryField": {"walls": {"type": "noSlip"},
                                                          "frontAndBack": {"type": "empty"}}},
               cls="volVectorField", location="0.5")
    (t, folder), = written_times(tmp_path)
    assert t == 0.5
    polys, cells = back_faces(tmp_path, folder)
    assert sorted(cells.tolist()) == list(range(6))
    for poly in polys:                     # a unit square on the back plane
        assert poly.shape == (4, 2)
        assert np.ptp(poly[:, 0]) == 1.0 and np.ptp(poly[:, 1]) == 1.0
    # blockMesh numbers the cells x fastest: cell i has its lower left corner at (i % 3, i // 3)
    for poly, c in zip(polys, cells):
        assert tuple(poly.min(axis=0)) == (c % 3, c // 3)
    np.testing.assert_array_equal(velocity_magnitude(folder, 6), np.linalg.norm(u, axis=1))
    png = draw(tmp_path, tmp_path / "flow.png", [(np.array([[1.0, 0.0], [1.2, 0.0], [1.2, 1.0]]), "flap", {})])
    assert png.stat().st_size > 5000
