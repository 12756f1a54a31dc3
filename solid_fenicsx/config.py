"""The solid participant's case-file table (``type = "fenicsx-wall"``), declared once with the
coupler's schema (coupler/schema.py) and kept out of the solver classes.

This module imports no dolfinx: ``python -m coupler validate`` reads :data:`SCHEMA` through
``solid_fenicsx/participant_types.py`` and checks the table before anything starts. The window
size is the run's (``[run] dt``); the wall takes one time step per coupling window. See
docs/solid.md for the table.
"""

from __future__ import annotations

from coupler.schema import ConfigError, Key, OneOf, Table, Where

from .materials import Material

__all__ = ["ConfigError", "SCHEMA", "validate", "materials", "fixed", "wet_tags"]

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
    }),
    "rectangle": Table({
        "x0": LENGTHS, "x1": LENGTHS, "nx": Key(kind=int, low=1), "ny": Key(kind=int, low=1),
        "quads": Key(False),
        "diagonal": Key("crossed", choices=("crossed", "left", "right", "left_right", "right_left")),
    }),
    "gmsh": Table({"file": Key(kind=str), "gdim": Key(3, choices=(2, 3))}),
})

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
        "scheme": Key("newmark", choices=SCHEMES), "beta": Key(None, kind=float),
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
}, title="participant type 'fenicsx-wall'")


def validate(cfg: dict, source: str = "<case>", key: str = "") -> dict:
    """The checked table (defaults filled in, numbers of a unit in SI) or a ConfigError naming
    ``source`` and the key (below ``key``, e.g. ``participants.solid``)."""
    return SCHEMA.check(dict(cfg), Where(source, key))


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
