"""The cell and facet tags a wall mesh has, known before the mesh is built (no dolfinx, no
gmsh): ``python -m coupler validate`` checks the table's ``wet``, ``clamp``, ``fix`` and
``materials`` tags against them (solid_fenicsx/config.py).

Generated meshes (meshes.py) have the tags their parameters give; a gmsh file has the physical
groups listed in its ``$Entities`` section (MSH 4 ASCII, read up to the nodes). For other
formats (MSH 2, binary) the tags are checked when the mesh is built, in ``start()``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

# facet tags of the generated ring / tube meshes
INNER, OUTER, SYM_X, SYM_Y, INLET, OUTLET = 1, 2, 3, 4, 5, 6
INTERFACE0 = 10  # interfaces between layers: 10, 11, ...
# facet tags of generated rectangles
LEFT, RIGHT, BOTTOM, TOP = 1, 2, 3, 4


@dataclass(frozen=True)
class MeshTags:
    """Tags of one mesh: {tag: what it is} for cells (layers) and facets, and where from."""

    gdim: int
    cells: dict[int, str]
    facets: dict[int, str]
    source: str

    def listing(self, which: str) -> str:
        tags = self.cells if which == "cell" else self.facets
        return f"{self.source} has {which} tags " + ", ".join(
            f"{t} ({n})" if n else str(t) for t, n in sorted(tags.items()))


def ring_tags(radii: list, sector: str, length) -> MeshTags:
    """Tags of :func:`meshes.ring_mesh`: layers 1..N; the radii, symmetry planes, tube ends."""
    n = len(radii) - 1
    facets = {INNER: "inner", OUTER: "outer"}
    facets.update({INTERFACE0 + k: f"interface r{k + 1}" for k in range(n - 1)})
    if sector == "quarter":
        facets.update({SYM_X: "y = 0", SYM_Y: "x = 0"})
    if length is not None:
        facets.update({INLET: "z = 0", OUTLET: "z = L"})
    return MeshTags(2 if length is None else 3, {k + 1: f"layer {k + 1}" for k in range(n)}, facets,
                    "mesh.kind = 'ring'")


def rectangle_tags() -> MeshTags:
    return MeshTags(2, {1: "all cells"}, {LEFT: "left", RIGHT: "right", BOTTOM: "bottom", TOP: "top"},
                    "mesh.kind = 'rectangle'")


def gmsh_groups(path: Path) -> dict[tuple[int, int], str] | None:
    """{(dim, tag): name} of the physical groups of an MSH 4 ASCII file (names from
    ``$PhysicalNames``, "" if unnamed); None for other formats."""
    names: dict[tuple[int, int], str] = {}
    with open(path, "rb") as f:
        lines = iter(f)
        for raw in lines:
            line = raw.strip()
            if line == b"$MeshFormat":
                version, binary = next(lines).split()[:2]
                if not version.startswith(b"4") or binary != b"0":
                    return None
            elif line == b"$PhysicalNames":
                for _ in range(int(next(lines))):
                    dim, tag, name = next(lines).decode(errors="replace").split(maxsplit=2)
                    names[(int(dim), int(tag))] = name.strip().strip('"')
            elif line == b"$Entities":
                return _entity_groups(lines, names)
            elif line == b"$Nodes":
                break
    return None


def _entity_groups(lines, names: dict) -> dict[tuple[int, int], str]:
    """The physical tags of each entity of an ASCII ``$Entities`` section: a point line is
    ``tag x y z n_phys phys...``, a curve, surface or volume line ``tag box(6) n_phys phys...``."""
    groups = {}
    counts = [int(x) for x in next(lines).split()[:4]]
    for dim, n in enumerate(counts):
        k = 4 if dim == 0 else 7
        for _ in range(n):
            fields = next(lines).split()
            for tag in fields[k + 1:k + 1 + int(fields[k])]:
                key = (dim, abs(int(tag)))
                groups[key] = names.get(key, "")
    return groups


def gmsh_tags(path: Path, gdim: int) -> MeshTags | None:
    """Cells are the groups of the highest dimension, facets those one below (as dolfinx reads
    them); None when the file's format does not list its groups up front."""
    groups = gmsh_groups(path)
    if not groups:
        return None
    tdim = max(d for d, _ in groups)
    pick = lambda d: {t: n for (dd, t), n in groups.items() if dd == d}  # noqa: E731
    return MeshTags(gdim, pick(tdim), pick(tdim - 1), str(path))


def mesh_tags(mesh: dict, base: Path | None = None) -> MeshTags | None:
    """The tags of a checked ``mesh`` table; None for a gmsh file that does not exist yet (a
    case script may build it before the run) or whose format lists no groups up front.
    ``base``: the folder a relative ``file`` is taken from."""
    if mesh["kind"] == "ring":
        return ring_tags(mesh["radii"], mesh.get("sector", "quarter"), mesh.get("length"))
    if mesh["kind"] == "rectangle":
        return rectangle_tags()
    path = Path(mesh["file"])
    if base is not None and not path.is_absolute():
        path = base / path
    if not path.is_file():
        return None
    return gmsh_tags(path, int(mesh.get("gdim", 3)))
