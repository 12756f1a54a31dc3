"""The study file (TOML): a base case file, the overrides every scene shares (``[set]``), the
variations (``[[vary]]``: a key path and a list of values), how they combine (one at a time
against the base, or the full product), the reference run (``[reference]`` overrides; the base
case without it), and the quantities compared. Layout and rules: docs/coupler.md, "Studies".

:func:`load` validates the whole study before anything runs: the study file against its
declared tables (coupler/schema.py), and every scene's case file (the base with its overrides)
against the case-file schema (coupler/config.py). Every error is one :class:`ConfigError` naming
the study file and the key of the study file that caused it (and, for a case-file error, the case
file's message: its file and key).
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import os
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from .. import config as cfg
from ..schema import ConfigError, Key, Table, Where
from . import keypath
from .keypath import Override

HISTORY_SERIES = ("iterations", "relaxation", "wall_time", "coupler_time", "mapping_time",
                  "acceleration_time")   # and residual/<data>, participant_time/<participant>
KINDS = ("watch", "record", "history")


def _vary_rule(values: dict, where: Where) -> None:
    """Exactly one of key, keys and scenes; values with key / keys (with keys, each an array
    of one value per key); labels, if given, one per value."""
    forms = [k for k in ("key", "keys", "scenes") if k in values]
    if len(forms) != 1:
        raise where.at("key").err("give exactly one of key (one path), keys (paths varied together) "
                                  "and scenes (override tables)")
    if ("values" in values) == ("scenes" in values):
        raise where.at("values").err("give values with key or keys, and none with scenes")
    given = values.get("scenes") or values.get("values")
    if not given:
        raise where.at(forms[0] if forms[0] == "scenes" else "values").err("must list at least one value")
    n = len(values.get("keys", [None]))
    for j, v in enumerate(values.get("values") or []):
        if "keys" in values and not (isinstance(v, list) and len(v) == n):
            raise where.at("values").at(j).err(f"must be an array of {n} values, one per key of keys")
    labels = values.get("labels")
    if labels is not None and len(labels) != len(given):
        raise where.at("labels").err(f"must give one label per value ({len(given)})")


VARY = Table({
    "key": Key(None, kind=str, doc="a key path of the case file"),
    "keys": Key(None, kind=list, items=Key(kind=str), doc="key paths varied together"),
    "values": Key(None, kind=list),
    "scenes": Key(None, kind=list, items=Key(kind=dict), doc="override tables, read as [set]"),
    "labels": Key(None, kind=list, items=Key(kind=str)),
}, title="a [[vary]] entry", rules=(_vary_rule,))

COSTS = ("wall_s", "loop_s", "iterations_mean")   # and solves.<p>, solves_per_window.<p>

PLOT = Table({
    "cost": Key("wall_s", kind=str, doc="the x axis: a cost column of the table"),
    "quantity": Key(None, kind=str, doc="a compared column (default: the first)"),
    "error": Key("max", choices=("max", "rms")),
})

STUDY = Table({
    "title": Key(None, kind=str),
    "case": Key(kind=str, doc="the base case file, relative to the study file"),
    "output_dir": Key(None, kind=str),
    "results": Key(None, kind=str),
    "combine": Key("one-at-a-time", choices=("one-at-a-time", "product")),
    "set": Key({}, kind=dict),
    "vary": Key([], items=Key(table=VARY)),
    "reference": Key(None, kind=dict),
    "quantities": Key([], items=Key(kind=str)),
    "plot": Key({}, table=PLOT),
}, title="study file")


@dataclass(frozen=True)
class Quantity:
    """A compared output: ``watch:<name>`` (the columns of watch_<name>.csv), ``record:<data>``
    (a field of data.h5), ``history:<series>`` (a /windows series of history.h5)."""

    spec: str
    kind: str
    name: str


@dataclass
class Scene:
    """One run of the study: its label, overrides, the key of its resolved case tree (equal
    keys: the same run), its output directory and validated case."""

    label: str
    overrides: list[Override]
    key: str
    dir: Path
    case: cfg.CaseConfig
    same_as: str | None = None   # an earlier scene with the same case: its run is used


@dataclass
class Study:
    path: Path
    title: str
    case_path: Path
    output_dir: Path
    results: Path            # <results>.csv, .json, .png
    combine: str
    reference: Scene
    scenes: list[Scene]
    quantities: list[Quantity]
    plot: dict = field(default_factory=dict)


@dataclass
class Vary:
    """One variation: the overrides of each of its values, and their labels."""

    index: int
    choices: list[list[Override]]
    labels: list[str]


def _read_toml(path: Path, what: str) -> dict:
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"{path}: {what} not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: TOML syntax error: {exc}") from None


def _quantities(specs: list[str], where: Where) -> list[Quantity]:
    out = []
    for i, s in enumerate(specs):
        kind, _, name = s.partition(":")
        if kind not in KINDS or not name:
            raise where.at(i).err(f"{s!r}: give <kind>:<name>, kind one of: {', '.join(KINDS)}")
        out.append(Quantity(s, kind, name))
    return out


def _key_form(v: dict, where: Where) -> tuple[list[str], list[list]]:
    """The paths of a key / keys variation (checked) and one list of values per value."""
    paths = v["keys"] if "keys" in v else [v["key"]]
    for p in paths:
        try:
            keypath.steps(p)
        except ValueError as exc:
            raise where.at("keys" if "keys" in v else "key").err(f"key path {p!r}: {exc}") from None
    return list(paths), (v["values"] if "keys" in v else [[x] for x in v["values"]])


def _shown(value) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:g}"
    return value if isinstance(value, str) else json.dumps(value, separators=(",", ":"))


def _scene_form(i: int, v: dict) -> tuple[list[list[Override]], list[str]]:
    """The overrides and labels of a scenes variation (a table's own ``label`` names it)."""
    choices, labels = [], []
    for j, table in enumerate(v["scenes"]):
        table = dict(table)
        label = table.pop("label", None)
        choices.append(keypath.overrides(table, f"vary[{i}].scenes[{j}]"))
        labels.append(label or (v["labels"][j] if v.get("labels") else f"vary{i}-{j + 1}"))
    return choices, labels


def _varies(raw: list[dict], where: Where) -> list[Vary]:
    """The variations; a key / keys variation's values are labelled ``<name>=<value>`` by the
    paths' last names, or by the whole path where two variations share a last name."""
    keyed = {i: _key_form(v, where.at(i)) for i, v in enumerate(raw) if "scenes" not in v}
    shorts = [keypath.short_name(p) for paths, _ in keyed.values() for p in paths]
    names = {p: p if shorts.count(keypath.short_name(p)) > 1 else keypath.short_name(p)
             for paths, _ in keyed.values() for p in paths}
    out = []
    for i, v in enumerate(raw):
        if i not in keyed:
            out.append(Vary(i, *_scene_form(i, v)))
            continue
        paths, values = keyed[i]
        choices = [[Override(p, x, f"vary[{i}].values[{j}]") for p, x in zip(paths, vals)]
                   for j, vals in enumerate(values)]
        labels = v.get("labels") or [", ".join(f"{names[p]}={_shown(x)}" for p, x in zip(paths, vals))
                                     for vals in values]
        out.append(Vary(i, choices, labels))
    return out


def expand(combine: str, varies: list[Vary]) -> list[tuple[str, list[Override]]]:
    """The scenes (label, overrides): one-at-a-time: the base, then each value of each
    variation alone; product: every combination of one value per variation."""
    if combine == "one-at-a-time":
        return [("base", [])] + [(label, ops) for v in varies for label, ops in zip(v.labels, v.choices)]
    scenes = []
    for combo in itertools.product(*[range(len(v.choices)) for v in varies]):
        scenes.append((", ".join(v.labels[j] for v, j in zip(varies, combo)) or "base",
                       [o for v, j in zip(varies, combo) for o in v.choices[j]]))
    return scenes


def _slug(text: str) -> str:
    """A scene's directory name from its label: short, because a participant may put a Unix
    socket in it (the OpenFOAM link's ``.fsi.sock``; a socket path has at most 107 bytes)."""
    return re.sub(r"[^A-Za-z0-9._=+-]+", "_", text).strip("_")[:24] or "scene"


def _key(tree: dict) -> str:
    """The identity of a resolved case tree: scenes with equal keys are one run."""
    text = json.dumps(tree, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _redirected(tree: dict, out: Path) -> dict:
    """The case tree with its run written to ``out`` and every participant's own folders, its
    ``work_dir`` (the fluid's OpenFOAM case) and ``output.dir`` (the solid's VTX files), to
    ``out/<participant>`` (absolute: a participant may read them relative to the case file)."""
    tree = copy.deepcopy(tree)
    tree["run"]["output_dir"] = str(out)
    for name, table in (tree.get("participants") or {}).items():
        if not isinstance(table, dict):
            continue
        own = str(Path(out).resolve() / name)
        if "work_dir" in table:
            table["work_dir"] = own
        if isinstance(table.get("output"), dict) and "dir" in table["output"]:
            table["output"]["dir"] = own
    return tree


def _source(ops: list[Override]) -> str:
    """Where the study file gives a scene's overrides, with the paths and values."""
    return "; ".join(f"{o.source} ({o.path} = {o.value!r})" for o in ops) or "the base case with [set]"


class _Scenes:
    """Resolves and validates scenes against the base case (with [set]); scenes whose case
    trees are equal share the first one's run."""

    def __init__(self, study: Path, case_path: Path, base: dict, shared: list[Override],
                 quantities: list[Quantity], out: Path):
        self.study, self.case_path, self.quantities, self.out = study, case_path, quantities, out
        self.base = keypath.apply(base, shared, study)
        self.owners: dict[str, Scene] = {}

    def tree(self, ops: list[Override]) -> dict:
        """The base with ``ops`` set, its history on, and the recorded quantities recorded."""
        tree = keypath.apply(self.base, ops, self.study)
        run = tree.get("run")
        if isinstance(run, dict):
            run["history"] = True
            recorded = [q.name for q in self.quantities if q.kind == "record"]
            if recorded and isinstance(run.get("record", []), list):
                run["record"] = list(dict.fromkeys(list(run.get("record", [])) + recorded))
        return tree

    def validate(self, tree: dict, source: str) -> cfg.CaseConfig:
        try:
            case = cfg.validate(tree, self.case_path)
        except ConfigError as exc:
            raise ConfigError(f"{self.study}: {source}: {exc}") from None
        self.check_quantities(case, source)
        return case

    def check(self, ops: list[Override]) -> None:
        """Validate the base with ``ops`` (a variation alone: errors name it)."""
        self.validate(_redirected(self.tree(ops), self.out), _source(ops))

    def scene(self, label: str, ops: list[Override], dirname: str) -> Scene:
        tree = self.tree(ops)
        key = _key(tree)
        owner = self.owners.get(key)
        out = owner.dir if owner else self.out / dirname
        case = self.validate(_redirected(tree, out), _source(ops))
        scene = Scene(label, ops, key, out, case, owner.label if owner else None)
        self.owners.setdefault(key, scene)
        return scene

    def check_quantities(self, case: cfg.CaseConfig, source: str) -> None:
        names = {"watch": [w.name for w in case.run.watch], "record": [d.name for d in case.data],
                 "history": list(HISTORY_SERIES) + [f"residual/{d.name}" for d in case.data]
                 + [f"participant_time/{p}" for p in case.coupling.order]}
        what = {"watch": "[[run.watch]] point", "record": "exchanged data", "history": "history series"}
        for i, q in enumerate(self.quantities):
            if q.name not in names[q.kind]:
                raise ConfigError(f"{self.study}: quantities[{i}]: {q.spec!r}: no {what[q.kind]} {q.name!r} "
                                  f"in the case of {source} (there: {', '.join(names[q.kind]) or 'none'})")


def _plot(plot: dict, quantities: list[Quantity], participants: list[str], where: Where) -> dict:
    costs = list(COSTS) + [f"{k}.{p}" for k in ("solves", "solves_per_window") for p in participants]
    if plot["cost"] not in costs:
        raise where.at("cost").err(f"{plot['cost']!r} is not one of: {', '.join(costs)}")
    q = plot.get("quantity")
    if q is not None and not any(q == x.name or q.startswith(f"{x.name}_") for x in quantities):
        raise where.at("quantity").err(f"{q!r} is not a column of the quantities "
                                       f"({', '.join(x.spec for x in quantities) or 'none'})")
    return plot


def load(path: str | Path) -> Study:
    """The validated study (nothing is run): every scene's case file checked."""
    path = Path(path)
    top = Where(path)
    v = STUDY.check(_read_toml(path, "study file"), top)
    case_path = Path(os.path.normpath(path.parent / v["case"]))
    if not case_path.is_file():
        raise top.at("case").err(f"case file {str(case_path)!r} not found")
    quantities = _quantities(v["quantities"], top.at("quantities"))
    varies = _varies(v["vary"], top.at("vary"))
    out = Path(v.get("output_dir") or f"build/studies/{case_path.parent.name}/{path.stem}")
    build = _Scenes(path, case_path, _read_toml(case_path, "case file"), keypath.overrides(v["set"], "set"),
                    quantities, out)
    build.check([])
    reference = build.scene("reference", keypath.overrides(v.get("reference") or {}, "reference"), "reference")
    if v["combine"] == "product":   # each value alone first, so that an error names the variation
        for vary in varies:
            for ops in vary.choices:
                build.check(ops)
    scenes = [build.scene(label, ops, f"{i:02d}-{_slug(label)}")
              for i, (label, ops) in enumerate(expand(v["combine"], varies), 1)]
    return Study(path, v.get("title", path.stem), case_path, out, Path(v.get("results") or out / "study"),
                 v["combine"], reference, scenes, quantities,
                 _plot(v["plot"], quantities, reference.case.coupling.order, top.at("plot")))
