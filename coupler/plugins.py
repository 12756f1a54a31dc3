"""Plugin resolution: a config ``type`` string -> a class, with no registry to edit by hand.

Two kinds of plugins:

* **Algorithms of the coupler** (accelerators, convergence measures, predictors, mappings,
  schemes) live one per module in a sub-package named after the kind. The module is named after
  the ``type`` string with ``-`` replaced by ``_`` and exposes its class as ``PLUGIN``:
  ``[coupling.acceleration] type = "iqn-ils"`` -> ``coupler.acceleration.iqn_ils.PLUGIN``.
  Adding an algorithm is adding a file.

* **Participants** are written by other rooms. A participant ``type`` string is resolved, in
  this order, by

  1. an explicit import path ``"package.module:ClassName"`` (always works, nothing to register);
  2. the ``PARTICIPANT_TYPES`` dict (short name -> ``"module:Class"``, strings only, so that
     reading it imports nothing heavy) of a ``participant_types`` module in any of the project
     rooms listed in :data:`PROVIDER_PACKAGES` (e.g. ``solid_fenicsx/participant_types.py``),
     or of any package declared under the ``fsi_coupler.participants`` entry-point group;
  3. the coupler's own built-ins (:data:`BUILTIN_PARTICIPANTS`, the 1-D tube pair).

  A name defined twice by different providers is an error naming both.

Every plugin class declares its case-file table (coupler/schema.py): ``DEFAULTS`` (a dict of
parameter -> default value, built on its parent's) with ``UNITS``, or a ``SCHEMA``; a participant
type may name its schema in its provider's ``PARTICIPANT_SCHEMAS`` so that validating needs no
import of the solver. :func:`check_params` rejects unknown keys. Configuration *parsing* stays
in :mod:`coupler.config`; algorithms only receive validated keyword arguments.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import importlib.util

KINDS = ("acceleration", "convergence", "predictors", "mapping", "schemes")

BUILTIN_PARTICIPANTS = {
    "tube1d.fluid": "coupler.reference.tube1d:TubeFluid",
    "tube1d.wall": "coupler.reference.tube1d:TubeWall",
    "replay": "coupler.reference.replay:ReplayParticipant",
}

# Rooms of the project that may declare participant types in a ``participant_types`` module.
PROVIDER_PACKAGES = ("fluid_openfoam", "solid_fenicsx", "mesh_motion", "cases")
ENTRY_POINT_GROUP = "fsi_coupler.participants"


class PluginError(LookupError):
    """A type string names no known plugin (the message lists what is available)."""


def module_name(type_name: str) -> str:
    return type_name.strip().lower().replace("-", "_")


def available(kind: str) -> list[str]:
    """Type strings available for ``kind`` (file names of its sub-package)."""
    import pkgutil

    pkg = importlib.import_module(f"coupler.{kind}")
    names = []
    for info in pkgutil.iter_modules(pkg.__path__):
        if info.name.startswith("_"):
            continue
        if getattr(importlib.import_module(f"coupler.{kind}.{info.name}"), "PLUGIN", None) is not None:
            names.append(info.name.replace("_", "-"))
    return sorted(names)


def plugin_class(kind: str, type_name: str):
    """The class implementing ``type_name`` of ``kind`` (e.g. ``("acceleration", "aitken")``)."""
    if kind not in KINDS:
        raise PluginError(f"unknown plugin kind {kind!r}")
    mod_name = f"coupler.{kind}.{module_name(type_name)}"
    if not type_name or importlib.util.find_spec(mod_name) is None:
        raise PluginError(f"unknown {kind} type {type_name!r}; available: {', '.join(available(kind))}")
    mod = importlib.import_module(mod_name)
    cls = getattr(mod, "PLUGIN", None)
    if cls is None:
        raise PluginError(f"{type_name!r} is not a {kind} type; available: {', '.join(available(kind))}")
    return cls


def check_params(cls, params: dict, where: str = "") -> dict:
    """Merge ``params`` over ``cls.DEFAULTS``; an unknown key raises ``KeyError`` naming it."""
    defaults = dict(getattr(cls, "DEFAULTS", {}))
    unknown = sorted(set(params) - set(defaults))
    if unknown:
        raise KeyError(
            f"{where}unknown parameter(s) {', '.join(map(repr, unknown))} for {cls.__name__}; "
            f"known: {', '.join(sorted(defaults)) or '(none)'}"
        )
    defaults.update(params)
    return defaults


def create(kind: str, type_name: str, **params):
    """Create the plugin ``type_name`` of ``kind`` with validated parameters."""
    cls = plugin_class(kind, type_name)
    return cls(**check_params(cls, params))


# -- participants -------------------------------------------------------------------------------
def _import_path(path: str):
    mod_name, _, attr = path.partition(":")
    if not mod_name or not attr:
        raise PluginError(f"participant import path {path!r} must look like 'package.module:Class'")
    try:
        mod = importlib.import_module(mod_name)
    except ImportError as exc:
        raise PluginError(f"cannot import module {mod_name!r} for participant type {path!r}: {exc}") from exc
    try:
        obj = mod
        for part in attr.split("."):
            obj = getattr(obj, part)
    except AttributeError:
        raise PluginError(f"module {mod_name!r} has no attribute {attr!r}") from None
    return obj


def _providers() -> list[tuple[str, object]]:
    """The ``participant_types`` modules of the project rooms and the entry-point packages."""
    providers = []
    for pkg in PROVIDER_PACKAGES:
        name = f"{pkg}.participant_types"
        try:
            if importlib.util.find_spec(pkg) is not None and importlib.util.find_spec(name) is not None:
                providers.append((name, importlib.import_module(name)))
        except ImportError:
            continue
    for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        try:
            providers.append((f"entry point {ep.name}", ep.load()))
        except Exception:  # a broken third-party plugin must not break the coupler
            continue
    return providers


def participant_types() -> dict[str, str]:
    """All short participant type names known to this installation -> import path."""
    table: dict[str, tuple[str, str]] = {k: (v, "coupler (built-in)") for k, v in BUILTIN_PARTICIPANTS.items()}
    for origin, mod in _providers():
        types = getattr(mod, "PARTICIPANT_TYPES", mod if isinstance(mod, dict) else {})
        for short, path in dict(types).items():
            if short in table and table[short][0] != path:
                raise PluginError(
                    f"participant type {short!r} is defined twice: by {table[short][1]} and by {origin}"
                )
            table[short] = (path, origin)
    return {k: v[0] for k, v in table.items()}


def _class_path(type_name: str) -> str:
    if ":" in type_name:
        return type_name
    table = participant_types()
    if type_name not in table:
        raise PluginError(
            f"unknown participant type {type_name!r}; known: {', '.join(sorted(table))} "
            f"(or give an import path 'package.module:Class')"
        )
    return table[type_name]


def participant_class(type_name: str):
    """Resolve a participant ``type`` string to its class (see the module docstring)."""
    from .participant import Participant

    cls = _import_path(_class_path(type_name))
    if not (isinstance(cls, type) and issubclass(cls, Participant)):
        raise PluginError(f"participant type {type_name!r} resolves to {cls!r}, not a Participant subclass")
    return cls


def participant_schema(type_name: str):
    """The declared case-file table of a participant type (coupler/schema.py), or None if the
    type declares none. A provider that names the schema in ``PARTICIPANT_SCHEMAS`` (short name
    -> "module:attribute") spares importing the class: validating a case file then starts and
    imports no solver (no dolfinx for the FEniCSx wall)."""
    from .schema import schema_of

    _class_path(type_name)   # an unknown type is an error here already
    title = f"participant type {type_name!r}"
    if ":" not in type_name:
        for _, mod in _providers():
            path = getattr(mod, "PARTICIPANT_SCHEMAS", {}).get(type_name)
            if path:
                return _import_path(path).extend(title=title)
    return schema_of(participant_class(type_name), title)
