"""Declared case-file tables: one mechanism for the coupler's own tables, its plugins and every
participant type.

A table is declared once as a :class:`Table` of :class:`Key` entries; each key states its type,
unit (coupler/units.py), default (or that it is required) and, where it has them, its choices,
its range, the table it holds or the kind of its array elements. :meth:`Table.check` validates a
TOML table against the declaration and returns a new dict: numbers of a unit in SI, defaults
filled in. It runs before anything is constructed or started, and every error is a
:class:`ConfigError` reading ``<file>: <dotted key>: <message>``.

A participant type declares its table as ``SCHEMA = Table(...)``; a flat table of plain
parameters (the coupler's plugins, the 1-D tube) may give the shorthand ``DEFAULTS`` (key ->
default, whose type is the key's type) and ``UNITS`` (key -> dimension) instead, read by
:func:`from_defaults`. A key the run provides (``Key(run="dt")``: the window size) is taken from
``[run]``; writing it in the participant's table is an error naming ``[run] dt``. Renamed keys
stay declared (``renamed={"old": "new"}``) so that the old name is an error naming the new one.

Designs considered: pydantic models give typed trees and report all errors at once, but their
messages name neither the file nor the known keys of a table, accept ``E = "4e6"`` unless every
model is strict, and units need a validator per field anyway; see docs/decisions.md,
"Case-file schema".
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path

from .units import UnitError, quantity


class ConfigError(ValueError):
    """An invalid case file; the message names the file and the key."""


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


REQUIRED = _Required()

TYPE_NAMES = {int: "an integer", float: "a number", str: "a string", bool: "a boolean",
              list: "an array", dict: "a table"}


@dataclass(frozen=True)
class Where:
    """Where a value sits: the case file and the dotted key of the value."""

    path: Path | str
    key: str = ""

    def at(self, sub: str | int) -> "Where":
        if isinstance(sub, int):
            return Where(self.path, f"{self.key}[{sub}]")
        return Where(self.path, f"{self.key}.{sub}" if self.key else sub)

    def err(self, msg: str) -> ConfigError:
        return ConfigError(f"{self.path}: {self.key}: {msg}" if self.key else f"{self.path}: {msg}")

    @property
    def table_name(self) -> str:
        return f"[{self.key}]" if self.key else "the case file"


@dataclass(frozen=True)
class Key:
    """One declared key. ``kind`` None: the type of ``default`` (any type for a None default).
    ``unit``: a dimension of coupler/units.py (a number in SI or "<number> <unit>").
    ``table``: the key holds a table of that declaration; ``items``: the key holds an array
    whose elements are checked as that key. ``run``: the value comes from ``[run] <run>``."""

    default: object = REQUIRED
    kind: type | tuple | None = None
    unit: str | None = None
    choices: tuple = ()
    renamed: tuple = ()            # (old, new) value pairs: an old value is an error naming the new
    low: float | None = None       # value >= low
    above: float | None = None     # value > above
    high: float | None = None      # value <= high
    table: "Table | OneOf | None" = None
    items: "Key | None" = None
    run: str | None = None
    doc: str = ""

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    def types(self) -> tuple:
        if self.kind is not None:
            return self.kind if isinstance(self.kind, tuple) else (self.kind,)
        if self.table is not None:
            return (dict,)
        if self.default is None or self.default is REQUIRED:
            return ()
        for t in (bool, int, float, str, list, dict):
            if isinstance(self.default, t):
                return (t,)
        return ()

    def check(self, value, where: Where):
        """The value converted (units to SI, an integer to a float for a number key)."""
        if self.table is not None and isinstance(value, dict):
            return self.table.check(value, where)
        if self.unit is not None:
            value = _quantity(value, self.unit, where)
        else:
            value = _typed(value, self.types(), where)
        if isinstance(value, list) and self.items is not None:
            value = [self.items.check(v, where.at(i)) for i, v in enumerate(value)]
        self._check_range(value, where)
        return value

    def _check_range(self, value, where: Where) -> None:
        for old, new in self.renamed:
            if value == old:
                raise where.err(f"{old!r} is renamed: use {new!r}")
        if self.choices and value not in self.choices:
            raise where.err(f"{value!r} is not one of: {', '.join(map(str, self.choices))}")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return
        if self.low is not None and value < self.low:
            raise where.err(f"must be >= {self.low}, got {value!r}")
        if self.above is not None and not value > self.above:
            raise where.err(f"must be > {self.above}, got {value!r}")
        if self.high is not None and value > self.high:
            raise where.err(f"must be <= {self.high}, got {value!r}")


def _quantity(value, dimension: str, where: Where) -> float:
    try:
        return quantity(value, dimension)
    except UnitError as exc:
        raise where.err(str(exc)) from None


def _is(value, t: type) -> bool:
    if t in (int, float) and isinstance(value, bool):
        return False
    return isinstance(value, (int, float)) if t is float else isinstance(value, t)


def _typed(value, types: tuple, where: Where):
    if not types:
        return value
    for t in types:
        if _is(value, t):
            return float(value) if t is float else value
    names = " or ".join(TYPE_NAMES.get(t, t.__name__) for t in types)
    raise where.err(f"must be {names}, got {type(value).__name__} {value!r}")


@dataclass
class Table:
    """A declared table. ``values``: the declaration of keys not listed in ``keys`` (an open
    table such as ``materials``, keyed by cell tag); ``title`` says whose table it is in
    messages; ``rules`` are checks across keys, ``rule(values, where)`` raising
    :class:`ConfigError` (they may complete ``values``); ``fill``: put the defaults in the
    result (a plugin's table is passed as given: its class merges its own DEFAULTS)."""

    keys: dict[str, Key] = field(default_factory=dict)
    title: str = ""
    values: Key | None = None
    renamed: dict[str, str] = field(default_factory=dict)
    rules: tuple = ()
    fill: bool = True

    def extend(self, keys: dict[str, Key] | None = None, **changes) -> "Table":
        out = copy.copy(self)
        out.keys = {**self.keys, **(keys or {})}
        for k, v in changes.items():
            setattr(out, k, v)
        return out

    def check(self, value, where: Where, run: dict | None = None) -> dict:
        """Validate the TOML table ``value``. ``run``: the values the run provides (``dt``);
        given (a case file), a run key written in the table is an error; None (a program
        building a participant), run keys are ordinary keys."""
        if not isinstance(value, dict):
            raise where.err(f"must be a table, got {type(value).__name__} {value!r}")
        for k in value:
            self._known(k, where, run)
        out = {}
        for k, key in self.keys.items():
            if key.run is not None and run is not None:
                out[k] = run[key.run]
            elif k in value:
                out[k] = key.check(value[k], where.at(k))
            elif key.required:
                raise where.at(k).err(self._missing(key, where))
            elif self.fill and key.default is not None:
                out[k] = key.check(copy.deepcopy(key.default), where.at(k))   # a table's defaults
        for k, v in value.items():
            if k not in self.keys:
                out[k] = self.values.check(v, where.at(k))
        for rule in self.rules:
            rule(out, where)
        return out

    def _known(self, k: str, where: Where, run: dict | None) -> None:
        if k in self.renamed:
            raise where.at(k).err(f"renamed: give it as {self.renamed[k]}")
        key = self.keys.get(k)
        if key is not None and key.run is not None and run is not None:
            raise where.at(k).err(f"not a key of {where.table_name}: {_RUN_KEYS.get(key.run, key.run)}")
        if key is None and self.values is None:
            known = ", ".join(sorted(n for n, x in self.keys.items() if x.run is None or run is None))
            raise where.at(k).err(f"unknown key in {where.table_name}{self._title()}; known keys: {known or 'none'}")

    def _missing(self, key: Key, where: Where) -> str:
        return f"missing required key of {where.table_name}{self._title()}" + (f" ({key.doc})" if key.doc else "")

    def _title(self) -> str:
        return f" ({self.title})" if self.title else ""


_RUN_KEYS = {"dt": "the window size is stated once, as [run] dt (this participant takes one step "
                   "per window)"}


@dataclass
class OneOf:
    """A table whose keys depend on one key (the mesh ``kind``): ``tables[value of on]``."""

    on: str
    tables: dict[str, Table]

    def check(self, value, where: Where, run: dict | None = None) -> dict:
        if not isinstance(value, dict):
            raise where.err(f"must be a table, got {type(value).__name__} {value!r}")
        if self.on not in value:
            raise where.at(self.on).err(f"missing required key (one of: {', '.join(self.tables)})")
        choice = value[self.on]
        if choice not in self.tables:
            raise where.at(self.on).err(f"{choice!r} is not one of: {', '.join(self.tables)}")
        table = self.tables[choice]
        on_key = Key(kind=str, choices=tuple(self.tables))
        return table.extend({self.on: on_key}, title=table.title or f"{self.on} = {choice!r}").check(value, where, run)


def from_defaults(defaults: dict, units: dict | None = None, title: str = "", fill: bool = False) -> Table:
    """The :class:`Table` of a ``DEFAULTS`` (+ ``UNITS``) declaration: every key optional, of
    its default's type (a None default: any type), in its unit where ``units`` gives one."""
    units = units or {}
    return Table({k: Key(d, unit=units.get(k)) for k, d in defaults.items()}, title=title, fill=fill)


def schema_of(cls, title: str = "") -> Table | None:
    """The declared table of a plugin or participant class: ``SCHEMA``, else ``DEFAULTS`` (+
    ``UNITS``); None when the class declares neither."""
    schema = getattr(cls, "SCHEMA", None)
    if schema is not None:
        return schema.extend(title=title) if title else schema
    defaults = getattr(cls, "DEFAULTS", None)
    if defaults is None:
        return None
    return from_defaults(defaults, getattr(cls, "UNITS", {}), title)
