"""Case-file schema and validation (TOML, read with :mod:`tomllib`).

Everything is checked before any participant is constructed or started: unknown keys, wrong
types, wrong units, unknown plugin types or parameters, missing or undeclared participants,
data names used by convergence measures or accelerators that are not exchanged. Every error is
a :class:`ConfigError` whose message starts with ``<file>: <key>:``. The schema is documented in
docs/coupler.md; the result is a tree of plain dataclasses that the case runner
(:mod:`coupler.case`) turns into objects. Algorithms never see the TOML.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from . import plugins
from .units import UnitError, quantity


class ConfigError(ValueError):
    """An invalid case file; the message names the file and the key."""


# -- result tree --------------------------------------------------------------------------------
@dataclass
class RunConfig:
    dt: float
    windows: int
    t_start: float = 0.0
    output_dir: str = ""
    history: bool = True
    write_interval: int = 0
    progress: bool = True
    watch: list = field(default_factory=list)    # [WatchConfig]
    record: list = field(default_factory=list)   # data names recorded per window (data.h5)


@dataclass
class WatchConfig:
    """[[run.watch]]: the value of ``data`` at the interface point nearest to ``point``,
    written per window to <output_dir>/watch_<name>.csv."""
    name: str
    data: str
    point: list


@dataclass
class PluginConfig:
    type: str
    params: dict = field(default_factory=dict)


@dataclass
class AccelerationConfig(PluginConfig):
    data: list[str] | None = None
    scaling: object = "auto"


@dataclass
class CouplingConfig:
    scheme: str
    order: list[str]
    max_iterations: int = 50
    on_max_iterations: str = "error"
    min_iterations: int = 1
    combine: str = "all"
    convergence: list[PluginConfig] = field(default_factory=list)
    acceleration: AccelerationConfig | None = None
    predictor: PluginConfig = field(default_factory=lambda: PluginConfig("constant"))
    lead: list[str] = field(default_factory=list)   # parallel-implicit: solved first in iteration 1

    @property
    def implicit(self) -> bool:
        return plugins.plugin_class("schemes", self.scheme).implicit


@dataclass
class ParticipantConfig:
    name: str
    type: str
    cls: type
    params: dict = field(default_factory=dict)


@dataclass
class DataConfig:
    name: str
    writer: str
    reader: str
    mapping: PluginConfig
    constraint: str = "consistent"
    components: int | None = None


@dataclass
class CaseConfig:
    path: Path
    title: str
    run: RunConfig
    coupling: CouplingConfig
    participants: dict[str, ParticipantConfig]
    data: list[DataConfig]

    def error(self, key: str, msg: str) -> ConfigError:
        return ConfigError(f"{self.path}: {key}: {msg}")


# -- helpers ------------------------------------------------------------------------------------
class _Ctx:
    def __init__(self, path: Path):
        self.path = path

    def err(self, key: str, msg: str) -> ConfigError:
        return ConfigError(f"{self.path}: {key}: {msg}")

    def table(self, key: str, value, allowed: dict | set, required=()) -> dict:
        if not isinstance(value, dict):
            raise self.err(key, f"must be a table, got {type(value).__name__}")
        unknown = [k for k in value if k not in allowed]
        if unknown:
            raise self.err(
                f"{key}.{unknown[0]}" if key else unknown[0],
                f"unknown key (allowed here: {', '.join(sorted(allowed))})",
            )
        for r in required:
            if r not in value:
                raise self.err(f"{key}.{r}" if key else r, "missing required key")
        return value

    def typed(self, key: str, value, kind, choices=None, minimum=None):
        names = {int: "an integer", float: "a number", str: "a string", bool: "a boolean", list: "an array",
                 dict: "a table"}
        ok = isinstance(value, kind) and not (kind in (int, float) and isinstance(value, bool))
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value, ok = float(value), True
        if not ok:
            raise self.err(key, f"must be {names.get(kind, kind.__name__)}, got {type(value).__name__} {value!r}")
        if choices is not None and value not in choices:
            raise self.err(key, f"{value!r} is not one of: {', '.join(map(str, choices))}")
        if minimum is not None and value < minimum:
            raise self.err(key, f"must be >= {minimum}, got {value!r}")
        return value

    def qty(self, key: str, value, dimension: str, positive=False) -> float:
        try:
            v = quantity(value, dimension)
        except UnitError as exc:
            raise self.err(key, str(exc)) from None
        if positive and not v > 0:
            raise self.err(key, f"must be > 0, got {value!r}")
        return v

    def plugin(self, key: str, kind: str, value, reserved=()) -> PluginConfig:
        """A plugin given as a type string or as a table with ``type`` plus its parameters."""
        if isinstance(value, str):
            value = {"type": value}
        if not isinstance(value, dict):
            raise self.err(key, f"must be a type string or a table with 'type', got {type(value).__name__}")
        if "type" not in value:
            raise self.err(f"{key}.type", "missing required key")
        tname = self.typed(f"{key}.type", value["type"], str)
        try:
            cls = plugins.plugin_class(kind, tname)
        except plugins.PluginError as exc:
            raise self.err(f"{key}.type", str(exc)) from None
        params = {k: v for k, v in value.items() if k != "type" and k not in reserved}
        defaults = getattr(cls, "DEFAULTS", {})
        for k, v in params.items():
            if k not in defaults:
                raise self.err(f"{key}.{k}", f"unknown parameter of {kind} type {tname!r} (known: {', '.join(sorted(defaults)) or 'none'})")
            params[k] = self._match_default(f"{key}.{k}", v, defaults[k], getattr(cls, "UNITS", {}).get(k))
        return PluginConfig(tname, params)

    def _match_default(self, key, value, default, dimension=None):
        if dimension is not None:
            return self.qty(key, value, dimension)
        if default is None:
            return value
        if isinstance(default, bool):
            return self.typed(key, value, bool)
        if isinstance(default, int) and not isinstance(default, bool):
            return self.typed(key, value, int)
        if isinstance(default, float):
            return self.typed(key, value, float)
        if isinstance(default, str):
            return self.typed(key, value, str)
        if isinstance(default, (list, tuple)):
            return self.typed(key, value, list)
        if isinstance(default, dict):
            return self.typed(key, value, dict)
        return value


# -- the schema ---------------------------------------------------------------------------------
TOP_KEYS = {"title", "run", "coupling", "participants", "data"}
RUN_KEYS = {"end_time", "windows", "dt", "t_start", "output_dir", "history", "write_interval", "progress",
            "watch", "record"}
WATCH_KEYS = {"name", "data", "point"}
COUPLING_KEYS = {
    "scheme", "participants", "max_iterations", "on_max_iterations", "min_iterations",
    "combine", "convergence", "acceleration", "predictor", "lead",
}
DATA_KEYS = {"name", "from", "to", "mapping", "constraint", "components"}


def load(path: str | Path) -> CaseConfig:
    """Read and validate a case file; raise :class:`ConfigError` naming file and key."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            raw = tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"{path}: case file not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: TOML syntax error: {exc}") from None
    return validate(raw, path)


def loads(text: str, path: str | Path = "<string>") -> CaseConfig:
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: TOML syntax error: {exc}") from None
    return validate(raw, Path(path))


def validate(raw: dict, path: Path) -> CaseConfig:
    c = _Ctx(path)
    c.table("", raw, TOP_KEYS, required=("run", "coupling", "participants"))
    title = c.typed("title", raw.get("title", path.parent.name), str)

    # [run]
    r = c.table("run", raw["run"], RUN_KEYS, required=("dt",))
    dt = c.qty("run.dt", r["dt"], "time", positive=True)
    t_start = c.qty("run.t_start", r.get("t_start", 0.0), "time")
    if ("end_time" in r) == ("windows" in r):
        raise c.err("run.end_time", "give exactly one of run.end_time and run.windows")
    if "windows" in r:
        windows = c.typed("run.windows", r["windows"], int, minimum=1)
    else:
        end = c.qty("run.end_time", r["end_time"], "time")
        n = (end - t_start) / dt
        windows = int(round(n))
        if windows < 1 or abs(n - windows) > 1e-6 * max(1.0, n):
            raise c.err("run.end_time", f"(end_time - t_start) / dt = {n:.6g} is not a positive whole number of windows")
    run = RunConfig(
        dt=dt,
        windows=windows,
        t_start=t_start,
        output_dir=c.typed("run.output_dir", r.get("output_dir", f"build/runs/{path.parent.name or 'case'}"), str),
        history=c.typed("run.history", r.get("history", True), bool),
        write_interval=c.typed("run.write_interval", r.get("write_interval", 0), int, minimum=0),
        progress=c.typed("run.progress", r.get("progress", True), bool),
    )
    for i, w in enumerate(c.typed("run.watch", r.get("watch", []), list)):
        key = f"run.watch[{i}]"
        c.table(key, w, WATCH_KEYS, required=("name", "data", "point"))
        pt = c.typed(f"{key}.point", w["point"], list)
        if not 1 <= len(pt) <= 3 or not all(isinstance(v, (int, float)) for v in pt):
            raise c.err(f"{key}.point", f"must be 2 or 3 coordinates, got {pt!r}")
        run.watch.append(WatchConfig(c.typed(f"{key}.name", w["name"], str),
                                     c.typed(f"{key}.data", w["data"], str), [float(v) for v in pt]))
    run.record = [c.typed(f"run.record[{i}]", v, str) for i, v in
                  enumerate(c.typed("run.record", r.get("record", []), list))]

    # [participants.<name>]
    praw = c.table("participants", raw["participants"], set(raw["participants"]) if isinstance(raw["participants"], dict) else set())
    if not praw:
        raise c.err("participants", "at least one participant is needed")
    participants: dict[str, ParticipantConfig] = {}
    for name, p in praw.items():
        key = f"participants.{name}"
        if not isinstance(p, dict):
            raise c.err(key, "must be a table")
        if "type" not in p:
            raise c.err(f"{key}.type", "missing required key")
        tname = c.typed(f"{key}.type", p["type"], str)
        try:
            cls = plugins.participant_class(tname)
        except plugins.PluginError as exc:
            raise c.err(f"{key}.type", str(exc)) from None
        params = {k: v for k, v in p.items() if k != "type"}
        defaults = getattr(cls, "DEFAULTS", None)
        if defaults is not None:
            units = getattr(cls, "UNITS", {})
            for k, v in params.items():
                if k not in defaults:
                    raise c.err(f"{key}.{k}", f"unknown parameter of participant type {tname!r} (known: {', '.join(sorted(defaults))})")
                params[k] = c._match_default(f"{key}.{k}", v, defaults[k], units.get(k))
        participants[name] = ParticipantConfig(name, tname, cls, params)

    # [[data]]
    # A scene with one participant (a fluid alone, e.g. a rigid-wall variant of a case)
    # exchanges nothing: no [[data]] is then allowed and needed.
    draw = raw.get("data", [])
    if not isinstance(draw, list) or (not draw and len(participants) > 1):
        raise c.err("data", "must be an array of tables ([[data]]) with at least one entry")
    data: list[DataConfig] = []
    seen = set()
    for i, d in enumerate(draw):
        key = f"data[{i}]"
        c.table(key, d, DATA_KEYS, required=("name", "from", "to"))
        name = c.typed(f"{key}.name", d["name"], str)
        if name in seen:
            raise c.err(f"{key}.name", f"data {name!r} is defined twice")
        seen.add(name)
        for k in ("from", "to"):
            who = c.typed(f"{key}.{k}", d[k], str)
            if who not in participants:
                raise c.err(f"{key}.{k}", f"participant {who!r} is not declared (declared: {', '.join(participants)})")
        if d["from"] == d["to"]:
            raise c.err(f"{key}.to", "a data field must go from one participant to another")
        mapping = c.plugin(f"{key}.mapping", "mapping", d.get("mapping", "nearest-neighbour"))
        constraint = c.typed(f"{key}.constraint", d.get("constraint", "consistent"), str, choices=("consistent", "conservative"))
        comps = d.get("components")
        if comps is not None:
            comps = c.typed(f"{key}.components", comps, int, minimum=1)
        data.append(DataConfig(name, d["from"], d["to"], mapping, constraint, comps))
    names = [d.name for d in data]
    for i, w in enumerate(run.watch):
        if w.data not in names:
            raise c.err(f"run.watch[{i}].data", f"{w.data!r} is not an exchanged data (exchanged: {', '.join(names) or 'none'})")
    for i, v in enumerate(run.record):
        if v not in names:
            raise c.err(f"run.record[{i}]", f"{v!r} is not an exchanged data (exchanged: {', '.join(names) or 'none'})")

    # [coupling]
    cr = c.table("coupling", raw["coupling"], COUPLING_KEYS, required=("scheme",))
    scheme = c.typed("coupling.scheme", cr["scheme"], str)
    try:
        scheme_cls = plugins.plugin_class("schemes", scheme)
    except plugins.PluginError as exc:
        raise c.err("coupling.scheme", str(exc)) from None
    order = cr.get("participants", list(participants))
    c.typed("coupling.participants", order, list)
    for j, o in enumerate(order):
        if o not in participants:
            raise c.err(f"coupling.participants[{j}]", f"participant {o!r} is not declared")
    if sorted(order) != sorted(participants):
        raise c.err("coupling.participants", f"must list every declared participant exactly once: {', '.join(participants)}")
    coupling = CouplingConfig(
        scheme=scheme,
        order=list(order),
        max_iterations=c.typed("coupling.max_iterations", cr.get("max_iterations", 50), int, minimum=1),
        on_max_iterations=c.typed("coupling.on_max_iterations", cr.get("on_max_iterations", "error"), str, choices=("error", "accept")),
        min_iterations=c.typed("coupling.min_iterations", cr.get("min_iterations", 1), int, minimum=1),
        combine=c.typed("coupling.combine", cr.get("combine", "all"), str, choices=("all", "any")),
        predictor=c.plugin("coupling.predictor", "predictors", cr.get("predictor", "constant")),
    )
    lead = c.typed("coupling.lead", cr.get("lead", []), list)
    for j, o in enumerate(lead):
        if o not in participants:
            raise c.err(f"coupling.lead[{j}]", f"participant {o!r} is not declared")
    if lead and not (scheme_cls.parallel and scheme_cls.implicit):
        raise c.err("coupling.lead", f"only parallel-implicit schemes have a lead (scheme is {scheme!r})")
    if lead and len(set(lead)) == len(participants):
        raise c.err("coupling.lead", "at least one participant must follow the lead")
    coupling.lead = list(dict.fromkeys(lead))
    conv = cr.get("convergence", [])
    if isinstance(conv, dict):
        conv = [conv]
    c.typed("coupling.convergence", conv, list)
    for i, m in enumerate(conv):
        key = f"coupling.convergence[{i}]"
        pc = c.plugin(key, "convergence", m)
        if "data" not in pc.params:
            raise c.err(f"{key}.data", "missing required key (the data field this measure watches)")
        if pc.params["data"] not in names:
            raise c.err(f"{key}.data", f"data {pc.params['data']!r} is not exchanged (exchanged: {', '.join(names)})")
        if pc.params.get("on", "writer") not in ("writer", "reader"):
            raise c.err(f"{key}.on", f"{pc.params['on']!r}: must be 'writer' or 'reader'")
        coupling.convergence.append(pc)
    if scheme_cls.implicit and not coupling.convergence:
        raise c.err("coupling.convergence", f"scheme {scheme!r} is implicit: give at least one [[coupling.convergence]] measure")
    if "acceleration" in cr:
        key = "coupling.acceleration"
        a = cr["acceleration"]
        if isinstance(a, str):
            a = {"type": a}
        pc = c.plugin(key, "acceleration", a, reserved=("data", "scaling"))
        acc_data = a.get("data")
        if acc_data is not None:
            c.typed(f"{key}.data", acc_data, list)
            for j, dn in enumerate(acc_data):
                if dn not in names:
                    raise c.err(f"{key}.data[{j}]", f"data {dn!r} is not exchanged (exchanged: {', '.join(names)})")
        scaling = a.get("scaling", "auto")
        if isinstance(scaling, dict):
            for dn, v in scaling.items():
                if dn not in names:
                    raise c.err(f"{key}.scaling.{dn}", "not an exchanged data field")
                c.typed(f"{key}.scaling.{dn}", v, float, minimum=0.0)
        else:
            c.typed(f"{key}.scaling", scaling, str, choices=("auto", "none", "value"))
        if not scheme_cls.implicit:
            raise c.err(key, f"scheme {scheme!r} is explicit: acceleration needs an implicit scheme")
        coupling.acceleration = AccelerationConfig(pc.type, pc.params, acc_data, scaling)
    return CaseConfig(path, title, run, coupling, participants, data)
