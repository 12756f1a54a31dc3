"""The Turek-Hron fluid mesh's boundary layer (cases/turek_hron/mesh.py): exact properties of
the construction, checked on the gmsh mesh itself (level 1, under a second)."""

from contextlib import contextmanager

import numpy as np
import pytest

gmsh = pytest.importorskip("gmsh")

from cases.turek_hron import geometry as g
from cases.turek_hron import fluid_case, mesh


@contextmanager
def _opened(path):
    """The gmsh model of a written .msh file, open for the block."""
    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.open(str(path))
        yield gmsh.model
    finally:
        gmsh.finalize()


def _node_heights_above_flag(path) -> np.ndarray:
    """Distinct heights above the flag's top wall (y = FLAG_Y1) of the mesh nodes in the middle
    third of the flag, where the layers are straight."""
    with _opened(path) as model:
        _, xyz, _ = model.mesh.getNodes()
    x, y = xyz[0::3], xyz[1::3]
    mid = (x > 0.35) & (x < 0.5) & (y > g.FLAG_Y1 - 1e-12) & (y < g.FLAG_Y1 + 0.02)
    return np.unique(np.round(y[mid] - g.FLAG_Y1, 12))


def _cells(path) -> int:
    with _opened(path) as model:
        return sum(len(t) for t in model.mesh.getElements(3)[1])


def test_boundary_layer_cells_grow_geometrically_from_the_wall(tmp_path):
    """With boundary_layer = k the first cell on the flag is h0 / k thick and each next one
    BL_RATIO times the one below, up to the layer total h0: node heights above the wall are
    the partial sums h1 (1 + r + ... + r^j). gmsh places the layers by construction, so they
    agree to round-off (1e-9 of h0 allows for the node coordinates' printed digits)."""
    level, k = 1.0, 8.0
    h0 = mesh.body_cell_size(level)
    heights = _node_heights_above_flag(mesh.write_msh(tmp_path / "bl.msh", level, k))
    r, h1 = mesh.BL_RATIO, h0 / k
    n = int(np.log(1 + h0 * (r - 1) / h1) / np.log(r))       # layers whose top lies within h0
    expected = h1 * (r ** np.arange(1, n + 1) - 1) / (r - 1)
    assert heights[0] == pytest.approx(0.0, abs=1e-12)
    assert heights[1:n + 1] == pytest.approx(expected, abs=1e-9 * h0)


def test_boundary_layer_adds_cells_and_refuses_a_too_thick_first_cell(tmp_path):
    """The layers replace the first ring of isotropic cells by thinner ones, so the mesh gains
    cells; k <= 2 (a first cell thicker than half of h0) is refused by name before gmsh runs,
    and by the case generator before it writes the case folder."""
    plain = _cells(mesh.write_msh(tmp_path / "plain.msh", 1.0))
    layered = _cells(mesh.write_msh(tmp_path / "bl.msh", 1.0, 8.0))
    assert layered > plain
    with pytest.raises(ValueError, match="boundary_layer"):
        mesh.write_msh(tmp_path / "bad.msh", 1.0, 2.0)
    with pytest.raises(ValueError, match="boundary_layer"):
        fluid_case.generate(tmp_path / "fluid", dt=2e-3, variant="FSI3", level=1.0, boundary_layer=1.5)
    assert not (tmp_path / "fluid").exists()


def _spacing_behind_tip(path, x0: float, x1: float) -> np.ndarray:
    """Nearest-neighbour distances of the front plane's nodes in x0 < x < x1, |y - 0.2| < 0.05
    (the near wake behind the flag's tip)."""
    from scipy.spatial import cKDTree

    with _opened(path) as model:
        _, xyz, _ = model.mesh.getNodes()
    front = xyz[2::3] < 1e-9
    pts = np.c_[xyz[0::3][front], xyz[1::3][front]]
    dist = cKDTree(pts).query(pts, 2)[0][:, 1]
    sel = (pts[:, 0] > x0) & (pts[:, 0] < x1) & (np.abs(pts[:, 1] - 0.2) < 0.05)
    return dist[sel]


def test_wake_box_keeps_the_body_cell_size_behind_the_tip(tmp_path):
    """0.2-0.4 m past the tip the distance field asks for 2.4-4 h0 (h0 at 0.02 m off the body,
    4 h0 at 0.4 m); with wake = 0.4 the Box field asks for h0 there. gmsh accepts edges within
    [1/sqrt(2), sqrt(2)] of the size asked for, and a node's nearest neighbour is at most one
    edge away, so with the box 90 % of the spacings are below sqrt(2) h0 and without it the
    median is above 2.4 h0 / sqrt(2) = 1.7 h0. A negative wake or one past the channel's end is
    refused by name before the generator writes the case folder."""
    h0 = mesh.body_cell_size(1.0)
    plain = _spacing_behind_tip(mesh.write_msh(tmp_path / "plain.msh", 1.0), 0.8, 1.0)
    wake = _spacing_behind_tip(mesh.write_msh(tmp_path / "wake.msh", 1.0, wake=0.4), 0.8, 1.0)
    assert np.percentile(wake, 90) < np.sqrt(2) * h0
    assert np.median(plain) > 2.4 / np.sqrt(2) * h0
    for bad in (-0.1, g.L):
        with pytest.raises(ValueError, match="wake"):
            fluid_case.generate(tmp_path / "fluid", dt=2e-3, variant="FSI3", level=1.0, wake=bad)
    assert not (tmp_path / "fluid").exists()


def test_mesh_without_layers_is_the_same_at_every_call(tmp_path):
    """Without the boundary-layer field gmsh is deterministic: two calls with the same level and
    wake box write the same file byte for byte, so a study that changes one option on these
    meshes compares like with like. (With the layers gmsh 4.15.2 gives a different mesh at each
    call, measured in docs/results/turek_hron.md, "CFD3: ... the mesh's realisation".)"""
    a = mesh.write_msh(tmp_path / "a.msh", 1.0, wake=0.4).read_bytes()
    b = mesh.write_msh(tmp_path / "b.msh", 1.0, wake=0.4).read_bytes()
    assert a == b
