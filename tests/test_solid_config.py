"""The solid's case-file checks before anything starts (issue 17 item 4): wet, clamp and fix tags
against the mesh where the mesh is known without building it (generated meshes from their
parameters, a gmsh MSH 4 file from its $Entities), materials per cell tag, finite numbers.
Every error is a ConfigError naming the file and the key. No dolfinx needed (except the last test)."""

import subprocess
import sys
from pathlib import Path

import pytest

from solid_fenicsx import config as solid
from solid_fenicsx.config import ConfigError
from solid_fenicsx.mesh_tags import gmsh_tags

ROOT = Path(__file__).resolve().parents[1]
FLAP = (ROOT / "cases/perpendicular_flap/case.toml").read_text()

RECTANGLE = {"mesh": {"kind": "rectangle", "x0": [-0.05, 0.0], "x1": [0.05, 1.0], "nx": 2, "ny": 8},
             "materials": {"1": {"E": 4e6, "nu": 0.3, "rho": 3000.0}}, "wet": [1, 2, 4], "clamp": [3], "dt": 0.01}
RING = {"mesh": {"kind": "ring", "radii": [0.005, 0.0055, 0.006], "sector": "quarter"},
        "materials": {"1": {"E": 3e5, "nu": 0.3, "rho": 1200.0}, "2": {"E": 9e5, "nu": 0.3, "rho": 1200.0}},
        "wet": 1, "fix": {"3": [1], "4": [0]}, "dt": 0.01}

# A wall of three layers (volume groups 1-3) with facet groups 1 wet, 2 outer, 5 inlet, 6 outlet,
# as the $Entities section of an MSH 4.1 ASCII file lists them (read up to $Nodes; no mesh needed).
MSH = """$MeshFormat
4.1 0 8
$EndMeshFormat
$PhysicalNames
4
2 1 "wet"
2 2 "outer"
3 1 "intima"
3 3 "adventitia"
$EndPhysicalNames
$Entities
1 0 5 3
1 0 0 0 0
1 0 0 0 1 1 1 1 1 2 -1 1
2 0 0 0 1 1 1 1 2 0
3 0 0 0 1 1 1 1 5 0
4 0 0 0 1 1 1 1 6 0
5 0 0 0 1 1 1 0 0
1 0 0 0 1 1 1 1 1 0
2 0 0 0 1 1 1 1 2 0
3 0 0 0 1 1 1 1 3 0
$EndEntities
$Nodes
"""


def check(table, source="case.toml", **changes):
    return solid.validate({**table, **changes}, str(source), "participants.solid")


def error(table, source="case.toml", **changes) -> str:
    with pytest.raises(ConfigError) as exc:
        check(table, source, **changes)
    return str(exc.value)


def test_a_wrong_tag_in_a_list_is_caught():
    check(RECTANGLE)
    msg = error(RECTANGLE, wet=[1, 2, 7])
    assert msg == ("case.toml: participants.solid.wet[2]: facet tag 7 is not in the mesh: mesh.kind = "
                   "'rectangle' has facet tags 1 (left), 2 (right), 3 (bottom), 4 (top)"), msg
    assert "participants.solid.wet: facet tag 5 is not in" in error(RECTANGLE, wet=5)
    assert "participants.solid.clamp[1]: facet tag 9 is not in" in error(RECTANGLE, clamp=[3, 9])
    assert "participants.solid.fix.8: facet tag 8 is not in" in error(RECTANGLE, fix={"8": [0]})
    msg = error(RECTANGLE, fix={"3": [2]})
    assert "participants.solid.fix.3[0]: component 2 of a 2-D displacement (0 .. 1)" in msg, msg
    assert "participants.solid.gravity: needs 2 components" in error(RECTANGLE, gravity=[0.0])


def test_generated_ring_tags_follow_its_parameters():
    check(RING, wet=[1, 10])                                  # 10: the interface between the layers
    assert "wet[1]: facet tag 11 is not in the mesh: mesh.kind = 'ring' has facet tags 1 (inner), " \
           "2 (outer), 3 (y = 0), 4 (x = 0), 10 (interface r1)" in error(RING, wet=[1, 11])
    full = dict(RING, mesh=dict(RING["mesh"], sector="full"))
    assert "participants.solid.fix.3: facet tag 3 is not in" in error(full)     # no symmetry planes
    tube = dict(RING, mesh=dict(RING["mesh"], length=0.05), fix={}, clamp=[5, 6])
    check(tube)
    assert "participants.solid.clamp[0]: facet tag 5 is not in" in error(RING, fix={}, clamp=[5, 6])
    msg = error(RING, materials={"1": RING["materials"]["1"]})
    assert "participants.solid.materials: no material for cell tag(s) [2]: mesh.kind = 'ring' has cell " \
           "tags 1 (layer 1), 2 (layer 2)" in msg, msg
    msg = error(RING, materials={**RING["materials"], "3": RING["materials"]["1"]})
    assert "participants.solid.materials.3: cell tag 3 is not in the mesh" in msg, msg


def test_gmsh_file_tags_are_read_from_its_entities(tmp_path):
    msh = tmp_path / "mesh" / "wall.msh"
    msh.parent.mkdir()
    msh.write_text(MSH)
    tags = gmsh_tags(msh, 3)
    assert tags.facets == {1: "wet", 2: "outer", 5: "", 6: ""}
    assert tags.cells == {1: "intima", 2: "", 3: "adventitia"} and tags.gdim == 3
    case = tmp_path / "case.toml"
    case.write_text("")                        # a relative mesh.file is taken from the case file's folder
    mat = {"E": 3e6, "nu": 0.45, "rho": 1200.0}
    table = {"mesh": {"kind": "gmsh", "file": "mesh/wall.msh"}, "materials": {"1": mat, "2": mat, "3": mat},
             "wet": 1, "clamp": [5], "fix": {"6": [2]}, "dt": 0.01}
    check(table, case)
    msg = error(table, case, wet=[1, 3])
    assert msg.startswith(f"{case}: participants.solid.wet[1]: facet tag 3 is not in the mesh: {msh} has "
                          "facet tags 1 (wet), 2 (outer), 5, 6"), msg
    assert "participants.solid.materials: no material for cell tag(s) [2]" in \
        error(table, case, materials={"1": mat, "3": mat})
    # a mesh file a case script has not written yet is checked when the wall is built
    check(table, case, mesh={"kind": "gmsh", "file": "mesh/later.msh"})
    # other formats (MSH 2, binary) list no groups up front: checked when the mesh is built
    msh.write_text(MSH.replace("4.1 0 8", "2.2 0 8"))
    assert gmsh_tags(msh, 3) is None
    check(table, case, wet=[1, 3])


@pytest.mark.parametrize("material, key", [
    ({"E": float("inf"), "nu": 0.3, "rho": 1.0}, "materials.1: invalid material E=inf"),
    ({"E": float("nan"), "nu": 0.3, "rho": 1.0}, "materials.1: invalid material E=nan"),
    ({"E": 1e6, "nu": 0.5, "rho": 1.0}, "materials.1: invalid material"),
    ({"E": 1e6, "nu": -1.0, "rho": 1.0}, "materials.1: invalid material"),
    ({"E": 1e6, "nu": float("nan"), "rho": 1.0}, "materials.1: invalid material"),
    ({"E": 1e6, "nu": 0.3, "rho": -1.0}, "materials.1: invalid material"),
    ({"E": 1e6, "nu": 0.3, "rho": float("inf")}, "materials.1: invalid material"),
    ({"mu": float("inf"), "nu": 0.3, "rho": 1.0}, "materials.1: invalid material"),
    ({"E": -1e6, "nu": 0.3, "rho": 1.0}, "materials.1: invalid material"),
    ({"E": "4e6", "nu": 0.3, "rho": 1.0}, "materials.1.E: '4e6' is a string without a unit"),
])
def test_material_numbers_finite_and_in_range(material, key):
    msg = error(RECTANGLE, materials={"1": material})
    assert f"case.toml: participants.solid.{key}" in msg, msg


def test_every_number_finite_and_meshes_well_formed():
    assert "participants.solid.gravity[1]: must be a finite number, got inf" in \
        error(RECTANGLE, gravity=[0.0, float("inf")])
    assert "participants.solid.newton.rtol: must be > 0.0, got nan" in \
        error(RECTANGLE, newton={"rtol": float("nan")})
    assert "participants.solid.time.beta: must be > 0.0" in error(RECTANGLE, time={"beta": 0.0})
    assert "participants.solid.mesh.x1: x0 and x1 must be 2-D corners with x1 > x0" in \
        error(RECTANGLE, mesh=dict(RECTANGLE["mesh"], x1=[-0.06, 1.0]))
    assert "participants.solid.mesh.radii: must be at least two increasing positive radii" in \
        error(RING, mesh=dict(RING["mesh"], radii=[0.006, 0.005]))
    assert "participants.solid.mesh.n_rad: one count per layer: 2 layers, got [2]" in \
        error(RING, mesh=dict(RING["mesh"], n_rad=[2]))
    assert "participants.solid.mesh.radii[1]: must be a finite number, got nan" in \
        error(RING, mesh=dict(RING["mesh"], radii=[0.005, float("nan"), 0.006]))


def test_validate_names_the_file_and_key_of_a_wrong_tag(tmp_path):
    bad = tmp_path / "case.toml"
    bad.write_text(FLAP.replace("wet = [1, 2, 4]", "wet = [1, 2, 5]"))
    out = subprocess.run([sys.executable, "-m", "coupler", "validate", str(bad)], capture_output=True, text=True,
                         cwd=ROOT, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert out.returncode == 2, out.stderr
    assert f"{bad}: participants.solid.wet[2]: facet tag 5 is not in the mesh" in out.stderr, out.stderr


def test_a_missing_mesh_file_stops_the_wall_before_it_is_built(tmp_path):
    pytest.importorskip("dolfinx_solver")
    from solid_fenicsx.participant import FenicsxWallParticipant

    table = {"mesh": {"kind": "gmsh", "file": "wall.msh"}, "materials": {"1": RECTANGLE["materials"]["1"]},
             "wet": 1, "dt": 0.01}
    with pytest.raises(ConfigError, match=r"participants.solid.mesh.file: no such mesh file: .*wall.msh"):
        FenicsxWallParticipant.from_config("solid", table, tmp_path)
