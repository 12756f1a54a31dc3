"""The solid participant's case-file table (``type = "fenicsx-wall"``), declared once with the
coupler's schema (coupler/schema.py) and kept out of the solver classes.

This module imports no dolfinx: ``python -m coupler validate`` reads :data:`SCHEMA` through
``solid_fenicsx/participant_types.py`` and checks the table before anything starts. The window
size is the run's (``[run] dt``); the wall takes one time step per coupling window. See
docs/solid.md for the table.
"""

from __future__ import annotations

import math
from pathlib import Path

from coupler.schema import ConfigError, Key, OneOf, Table, Where

from .materials import Material
from .mesh_tags import MeshTags, mesh_tags

__all__ = ["ConfigError", "SCHEMA", "validate", "check_built", "check_mesh_file", "materials", "fixed",
           "wet_tags"]

MODELS = ("linear", "svk", "neohookean")          # solver.MODELS (kept free of dolfinx here)
SCHEMES = ("newmark", "generalized_alpha", "quasi_static")
LENGTHS = Key(kind=list, items=Key(unit="length"))
TAGS = Key([], items=Key(kind=int))


def _cell_tags(values: dict, where: Where) -> None:
    for tag in values:
        try:
            int(tag)
        except ValueError:
            raise where.at(str(tag)).err("must be an integer tag (a gmsh physical group)") from None


def _material(values: dict, where: Where) -> None:
    """Exactly one of E and mu; the constants of a real material (materials.Material)."""
    if (values.get("E") is None) == (values.get("mu") is None):
        raise where.err("give exactly one of E (Young's modulus) and mu (shear modulus), with nu")
    try:
        if values.get("mu") is not None:
            Material.from_mu(values["mu"], values["nu"], values["rho"])
        else:
            Material(values["E"], values["nu"], values["rho"])
    except ValueError as exc:
        raise where.err(str(exc)) from None


def _finite(values, where: Where) -> None:
    """No inf or nan anywhere in the table (TOML has both; a range check lets nan through)."""
    if isinstance(values, dict):
        for k, v in values.items():
            _finite(v, where.at(str(k)))
    elif isinstance(values, list):
        for i, v in enumerate(values):
            _finite(v, where.at(i))
    elif isinstance(values, float) and not math.isfinite(values):
        raise where.err(f"must be a finite number, got {values!r}")


def _ring(values: dict, where: Where) -> None:
    """0 < r_0 < ... < r_N, one n_rad per layer, a positive length."""
    radii = values["radii"]
    if len(radii) < 2 or radii[0] <= 0 or any(b <= a for a, b in zip(radii, radii[1:])):
        raise where.at("radii").err(f"must be at least two increasing positive radii, got {radii}")
    n_rad = values["n_rad"]
    if isinstance(n_rad, list) and len(n_rad) != len(radii) - 1:
        raise where.at("n_rad").err(f"one count per layer: {len(radii) - 1} layers, got {n_rad}")
    if values.get("length") is not None and not values["length"] > 0:
        raise where.at("length").err(f"must be > 0, got {values['length']!r}")


def _rectangle(values: dict, where: Where) -> None:
    """x0 and x1 are 2-D corners with x1 > x0 in both components."""
    x0, x1 = values["x0"], values["x1"]
    if len(x0) != 2 or len(x1) != 2 or not (x1[0] > x0[0] and x1[1] > x0[1]):
        raise where.at("x1").err(f"x0 and x1 must be 2-D corners with x1 > x0, got x0 = {x0}, x1 = {x1}")


MATERIAL = Table({
    "E": Key(None, unit="pressure"),
    "mu": Key(None, unit="pressure"),
    "nu": Key(kind=float),
    "rho": Key(0.0, unit="density"),
}, rules=(_material,))

MESH = OneOf("kind", {
    "ring": Table({
        "radii": Key(kind=list, items=Key(unit="length"), doc="r_0 < ... < r_N of the N layers"),
        "n_circ": Key(16, low=1), "n_rad": Key(2, kind=(int, list)),
        "sector": Key("quarter", choices=("quarter", "full")), "length": Key(None, unit="length"),
        "n_axial": Key(10, low=1), "order": Key(2, low=1), "quads": Key(False),
    }, rules=(_ring,)),
    "rectangle": Table({
        "x0": LENGTHS, "x1": LENGTHS, "nx": Key(kind=int, low=1), "ny": Key(kind=int, low=1),
        "quads": Key(False),
        "diagonal": Key("crossed", choices=("crossed", "left", "right", "left_right", "right_left")),
    }, rules=(_rectangle,)),
    "gmsh": Table({"file": Key(kind=str), "gdim": Key(3, choices=(2, 3))}),
})

def _case_folder(where: Where) -> Path | None:
    """The folder a relative ``mesh.file`` is taken from: the case file's (None: the working
    directory, as for a table the participant re-checks with the path already joined)."""
    path = Path(where.path)
    return path.parent if path.is_file() else None


def _tag_list(values: dict, key: str) -> list[tuple[str | int, int]]:
    """(position, tag) of ``wet`` or ``clamp``: an integer, or its index in an array."""
    given = values[key]
    return [("", given)] if isinstance(given, int) else list(enumerate(given))


def _facet_tags(values: dict, where: Where, tags: MeshTags) -> None:
    """Every wet, clamped and fixed facet tag is one of the mesh's; fixed components < gdim."""
    for key in ("wet", "clamp"):
        for pos, tag in _tag_list(values, key):
            if tag not in tags.facets:
                at = where.at(key).at(pos) if pos != "" else where.at(key)
                raise at.err(f"facet tag {tag} is not in the mesh: {tags.listing('facet')}")
    for tag, comps in values["fix"].items():
        if int(tag) not in tags.facets:
            raise where.at("fix").at(str(tag)).err(f"facet tag {tag} is not in the mesh: {tags.listing('facet')}")
        for i, c in enumerate(comps):
            if not 0 <= c < tags.gdim:
                raise where.at("fix").at(str(tag)).at(i).err(
                    f"component {c} of a {tags.gdim}-D displacement (0 .. {tags.gdim - 1})")


def _cell_materials(values: dict, where: Where, tags: MeshTags) -> None:
    """One material per cell tag of the mesh, and none for a tag the mesh does not have."""
    given = {int(t): t for t in values["materials"]}
    for tag, key in given.items():
        if tag not in tags.cells:
            raise where.at("materials").at(str(key)).err(f"cell tag {tag} is not in the mesh: {tags.listing('cell')}")
    missing = sorted(set(tags.cells) - set(given))
    if missing:
        raise where.at("materials").err(f"no material for cell tag(s) {missing}: {tags.listing('cell')}")


def _against_mesh(values: dict, where: Where) -> None:
    """Tags and dimensions against the mesh, where the mesh is known before it is built
    (mesh_tags.py); the participant checks the built mesh again in ``start()``."""
    tags = mesh_tags(values["mesh"], _case_folder(where))
    if tags is None:
        return
    _facet_tags(values, where, tags)
    _cell_materials(values, where, tags)
    gravity = values.get("gravity")
    if gravity is not None and len(gravity) < tags.gdim:
        raise where.at("gravity").err(f"needs {tags.gdim} components (a {tags.gdim}-D mesh), got {gravity}")


SCHEMA = Table({
    "name": Key(None, kind=str),
    "mesh": Key(table=MESH),
    "materials": Key(table=Table(values=Key(table=MATERIAL), rules=(_cell_tags,)),
                     doc="cell tag -> { E or mu, nu, rho }"),
    "model": Key("linear", choices=MODELS),
    "degree": Key(2, low=1),
    "dt": Key(kind=float, unit="time", above=0.0, run="dt",
              doc="the time step; a case file gives it once, as [run] dt"),
    "time": Key({}, table=Table({
        "scheme": Key("newmark", choices=SCHEMES), "beta": Key(None, kind=float, above=0.0),
        "gamma": Key(None, kind=float), "rho_inf": Key(None, kind=float, low=0.0, high=1.0)})),
    "wet": Key(kind=(int, list), items=Key(kind=int), doc="the wet facet tag(s)"),
    "clamp": TAGS,
    "fix": Key({}, table=Table(values=TAGS, rules=(_cell_tags,)),
               doc="facet tag -> fixed displacement components"),
    "load": Key("force", choices=("force", "traction")),
    "gravity": Key(None, kind=list, items=Key(kind=float)),
    "mesh_name": Key("solid_wet"),
    "read_data": Key(None, kind=str),
    "write_data": Key("Displacement"),
    "output": Key(None, table=Table({"dir": Key(kind=str), "stress": Key(True), "axis": Key(None, kind=dict)})),
    "newton": Key({}, table=Table({"rtol": Key(1e-10, above=0.0), "atol": Key(1e-12, low=0.0),
                                   "max_it": Key(30, low=1), "warm_start": Key(True)})),
    "force_spread": Key(True, doc="degree > 1: spread vertex forces as the conservative P1 traction"),
    "n_procs": Key(1, kind=int, low=1, doc="ranks of the wall (> 1: its own processes, solid_fenicsx/ranks.py)"),
}, title="participant type 'fenicsx-wall'", rules=(_finite, _against_mesh))


def validate(cfg: dict, source: str = "<case>", key: str = "") -> dict:
    """The checked table (defaults filled in, numbers of a unit in SI) or a ConfigError naming
    ``source`` and the key (below ``key``, e.g. ``participants.solid``)."""
    return SCHEMA.check(dict(cfg), Where(source, key))


def check_built(values: dict, facets: set, cells: set, gdim: int, source: str = "<case>", key: str = "") -> None:
    """The table's tags against the tags of the built mesh (every format; validate checks
    them earlier where the mesh is known before it is built)."""
    tags = MeshTags(gdim, dict.fromkeys(cells, ""), dict.fromkeys(facets, ""), "the mesh")
    where = Where(source, key)
    _facet_tags(values, where, tags)
    _cell_materials(values, where, tags)


def check_mesh_file(values: dict, source: str = "<case>", key: str = "") -> None:
    """A gmsh mesh file must exist when the wall is built (validate lets a missing file
    pass: a case script may write it before the run)."""
    mesh = values["mesh"]
    if mesh["kind"] == "gmsh" and not Path(mesh["file"]).is_file():
        raise Where(source, key).at("mesh").at("file").err(f"no such mesh file: {mesh['file']}")


def materials(table: dict) -> dict[int, Material]:
    """{cell tag: Material} of a checked ``materials`` table."""
    out = {}
    for tag, m in table.items():
        if m.get("mu") is not None:
            out[int(tag)] = Material.from_mu(float(m["mu"]), float(m["nu"]), float(m["rho"]))
        else:
            out[int(tag)] = Material(float(m["E"]), float(m["nu"]), float(m["rho"]))
    return out


def fixed(table: dict) -> dict[int, list[int]]:
    """{facet tag: [components]} of a checked ``fix`` table."""
    return {int(k): [int(c) for c in v] for k, v in table.items()}


def wet_tags(wet) -> list[int]:
    return [int(t) for t in wet] if isinstance(wet, list) else [int(wet)]
