"""Case-file schema and validation (TOML, read with :mod:`tomllib`).

Everything is checked before any participant is constructed or started: unknown keys, wrong
types, wrong units, unknown plugin types or parameters, missing or undeclared participants,
data names used by convergence measures or accelerators that are not exchanged, and every
participant's own table against the schema its type declares (coupler/schema.py), without
importing the participant's solver. The window size is stated once, ``[run] dt``: participants
receive it, and a ``dt`` in a participant table is an error naming ``[run] dt``. Every error is
a :class:`ConfigError` whose message starts with ``<file>: <key>:``. The schema is documented in
docs/coupler.md; the result is a tree of plain dataclasses that the case runner
(:mod:`coupler.case`) turns into objects. Algorithms never see the TOML.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from . import plugins
from .schema import ConfigError, Key, Table, Where, schema_of

__all__ = ["ConfigError", "CaseConfig", "load", "loads", "validate"]


# -- result tree --------------------------------------------------------------------------------
@dataclass
class RunConfig:
    dt: float
    windows: int
    t_start: float = 0.0
    output_dir: str = ""
    history: bool = True
    history_flush: float = 1.0                   # s between history batches (0: every window)
    write_interval: int = 0
    progress: bool = True
    watch: list = field(default_factory=list)    # [WatchConfig]
    record: list = field(default_factory=list)   # data names recorded per window (data.h5)
    solve_timeout: float | None = None           # s; None: derived from the first windows (coupler/timeouts.py)
    connect_timeout: float | None = None         # s; None: each participant's own default
    steady: dict | None = None                   # [run.steady] (coupler/steady.py), checked; None: march to the end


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
    lead: list[str] = field(default_factory=list)   # implicit schemes: solved first in every window (schemes/lead.py)

    @property
    def implicit(self) -> bool:
        return plugins.plugin_class("schemes", self.scheme).implicit


@dataclass
class ParticipantConfig:
    name: str
    type: str
    params: dict = field(default_factory=dict)   # validated; the run's dt included
    path: Path | str = "<case>"

    @property
    def cls(self) -> type:
        """The participant class, imported only when the case is built (not to validate)."""
        try:
            return plugins.participant_class(self.type)
        except plugins.PluginError as exc:
            raise Where(self.path, f"participants.{self.name}.type").err(str(exc)) from None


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


# -- the declared tables ------------------------------------------------------------------------
def _watch_point(values: dict, where: Where) -> None:
    if not 1 <= len(values["point"]) <= 3:
        raise where.at("point").err(f"must be 2 or 3 coordinates, got {values['point']!r}")


WATCH = Table({
    "name": Key(kind=str),
    "data": Key(kind=str, doc="an exchanged data name"),
    "point": Key(kind=list, items=Key(kind=float), doc="2 or 3 coordinates"),
}, rules=(_watch_point,))

def _finite_times(values: dict, where: Where) -> None:
    """Times must be finite numbers (nan and inf pass the unit check)."""
    for k in ("dt", "end_time", "t_start", "solve_timeout", "connect_timeout"):
        if k in values and not math.isfinite(values[k]):
            raise where.at(k).err(f"must be a finite time, got {values[k]!r}")


def _steady_quantities(values: dict, where: Where) -> None:
    for i, q in enumerate(values["quantities"]):
        parts = q.split(".")
        if not (len(parts) == 2 and parts[1] in "xyz" and len(parts[1]) == 1
                or len(parts) == 3 and parts[1] == "total" and parts[2] in "xyz" and len(parts[2]) == 1):
            raise where.at("quantities").at(i).err(
                f"{q!r} is not '<watch point>.<x|y|z>' or '<data>.total.<x|y|z>'")
    if values["coupling_min"] > values["coupling_max"]:
        raise where.at("coupling_min").err("must not exceed coupling_max")


STEADY = Table({
    "quantities": Key(kind=list, items=Key(kind=str),
                      doc="'<watch point>.<x|y|z>' (a [[run.watch]] name) or '<data>.total.<x|y|z>'"),
    "limit": Key(kind=float, above=0.0, doc="relative change per second that counts as steady"),
    "span": Key(unit="time", above=0.0, doc="the time the change is measured over"),
    "t_min": Key(0.0, unit="time", low=0.0, doc="no stop before"),
    "coupling_factor": Key(0.0, low=0.0, doc="coupling limits = factor x the last window's relative change (0: as given)"),
    "coupling_min": Key(1e-6, above=0.0),
    "coupling_max": Key(1e-3, above=0.0),
}, rules=(_steady_quantities,))


RUN = Table({
    "dt": Key(unit="time", above=0.0, doc="the window size"),
    "end_time": Key(None, unit="time"),
    "windows": Key(None, kind=int, low=1),
    "t_start": Key(0.0, unit="time"),
    "output_dir": Key(None, kind=str),
    "history": Key(True),
    "history_flush": Key(1.0, unit="time", low=0.0, doc="longest time between two history writes (0: every window)"),
    "write_interval": Key(0, low=0),
    "progress": Key(True),
    "watch": Key([], items=Key(table=WATCH)),
    "record": Key([], items=Key(kind=str)),
    "solve_timeout": Key(None, unit="time", above=0.0, doc="one participant solve's limit"),
    "connect_timeout": Key(None, unit="time", above=0.0, doc="a participant's limit to connect in start()"),
    "steady": Key(None, table=STEADY, doc="stop at a steady state (coupler/steady.py)"),
}, rules=(_finite_times,))

COUPLING = Table({
    "scheme": Key(kind=str),
    "participants": Key(None, kind=list, items=Key(kind=str)),
    "max_iterations": Key(50, low=1),
    "on_max_iterations": Key("error", choices=("error", "accept")),
    "min_iterations": Key(1, low=1),
    "combine": Key("all", choices=("all", "any")),
    "convergence": Key([], kind=(list, dict)),
    "acceleration": Key(None, kind=(str, dict)),
    "predictor": Key("constant", kind=(str, dict)),
    "lead": Key([], items=Key(kind=str)),
})

DATA = Table({
    "name": Key(kind=str),
    "from": Key(kind=str),
    "to": Key(kind=str),
    "mapping": Key("nearest-neighbour", kind=(str, dict)),
    "constraint": Key("consistent", choices=("consistent", "conservative")),
    "components": Key(None, kind=int, low=1),
})

TOP = Table({
    "title": Key(None, kind=str),
    "run": Key(kind=dict),
    "coupling": Key(kind=dict),
    "participants": Key(kind=dict),
    "data": Key([], kind=list),
})

# keys added to a plugin's own table
CONVERGENCE_KEYS = {
    "data": Key(kind=str, doc="the data field this measure watches"),
    "on": Key("writer", choices=("writer", "reader")),
}
ACCELERATION_KEYS = {
    "data": Key(None, kind=list, items=Key(kind=str)),
    "scaling": Key("auto", kind=(str, dict)),
}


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
    """Check a whole case file (every participant's table included) and build its tree."""
    top = Where(path)
    t = TOP.check(raw, top)
    run = _run(t["run"], top.at("run"))
    participants = _participants(t["participants"], top.at("participants"), run)
    data = _data(t["data"], top.at("data"), participants)
    names = [d.name for d in data]
    _check_observed(run, names, top.at("run"))
    coupling = _coupling(t["coupling"], top.at("coupling"), participants, data)
    return CaseConfig(path, t.get("title", path.parent.name), run, coupling, participants, data)


# -- [run] --------------------------------------------------------------------------------------
def _windows(r: dict, where: Where) -> int:
    """The number of windows from ``end_time``: a whole number of ``dt``."""
    n = (r["end_time"] - r["t_start"]) / r["dt"]
    windows = int(round(n))
    if windows < 1 or abs(n - windows) > 1e-6 * max(1.0, n):
        raise where.at("end_time").err(
            f"(end_time - t_start) / dt = {n:.6g} is not a positive whole number of windows")
    return windows


def _run(raw: dict, where: Where) -> RunConfig:
    r = RUN.check(raw, where)
    if ("end_time" in r) == ("windows" in r):
        raise where.at("end_time").err("give exactly one of run.end_time and run.windows")
    default_dir = f"build/runs/{Path(where.path).parent.name or 'case'}"
    return RunConfig(
        dt=r["dt"], windows=r.get("windows") or _windows(r, where), t_start=r["t_start"],
        output_dir=r.get("output_dir", default_dir), history=r["history"], history_flush=r["history_flush"],
        write_interval=r["write_interval"], progress=r["progress"],
        watch=[WatchConfig(w["name"], w["data"], w["point"]) for w in r["watch"]],
        record=r["record"], solve_timeout=r.get("solve_timeout"), connect_timeout=r.get("connect_timeout"),
        steady=r.get("steady"))


def _check_observed(run: RunConfig, names: list[str], where: Where) -> None:
    """Watched and recorded data must be exchanged."""
    exchanged = ", ".join(names) or "none"
    for i, w in enumerate(run.watch):
        if w.data not in names:
            raise where.at("watch").at(i).at("data").err(
                f"{w.data!r} is not an exchanged data (exchanged: {exchanged})")
    for i, v in enumerate(run.record):
        if v not in names:
            raise where.at("record").at(i).err(f"{v!r} is not an exchanged data (exchanged: {exchanged})")
    watched = [w.name for w in run.watch]
    for i, q in enumerate((run.steady or {}).get("quantities", [])):
        head = q.split(".")[0]
        if head not in (names if ".total." in q else watched):
            raise where.at("steady").at("quantities").at(i).err(
                f"{head!r} is not a {'data' if '.total.' in q else '[[run.watch]] point'} of this case "
                f"(data: {exchanged}; watch points: {', '.join(watched) or 'none'})")


# -- [participants.<name>] ----------------------------------------------------------------------
def _participant(name: str, p, where: Where, run: RunConfig) -> ParticipantConfig:
    """One participant's table, checked against its type's declared schema; the run's dt is
    passed in (a participant table states no dt of its own)."""
    if not isinstance(p, dict):
        raise where.err("must be a table")
    if "type" not in p:
        raise where.at("type").err("missing required key")
    tname = Key(kind=str).check(p["type"], where.at("type"))
    try:
        schema = plugins.participant_schema(tname)
    except plugins.PluginError as exc:
        raise where.at("type").err(str(exc)) from None
    if schema is None:
        return ParticipantConfig(name, tname, {k: v for k, v in p.items() if k != "type"}, where.path)
    params = schema.extend({"type": Key(kind=str)}).check(p, where, run={"dt": run.dt})
    params.pop("type")
    return ParticipantConfig(name, tname, params, where.path)


def _participants(raw: dict, where: Where, run: RunConfig) -> dict[str, ParticipantConfig]:
    if not raw:
        raise where.err("at least one participant is needed")
    return {name: _participant(name, p, where.at(name), run) for name, p in raw.items()}


# -- [[data]] -----------------------------------------------------------------------------------
def _data(raw: list, where: Where, participants: dict) -> list[DataConfig]:
    # A scene with one participant (a fluid alone, e.g. a rigid-wall variant of a case)
    # exchanges nothing: no [[data]] is then allowed and needed.
    if not raw and len(participants) > 1:
        raise where.err("must be an array of tables ([[data]]) with at least one entry")
    data: list[DataConfig] = []
    for i, d in enumerate(raw):
        w = where.at(i)
        d = DATA.check(d, w)
        if d["name"] in [x.name for x in data]:
            raise w.at("name").err(f"data {d['name']!r} is defined twice")
        for k in ("from", "to"):
            if d[k] not in participants:
                raise w.at(k).err(f"participant {d[k]!r} is not declared (declared: {', '.join(participants)})")
        if d["from"] == d["to"]:
            raise w.at("to").err("a data field must go from one participant to another")
        mapping = _plugin(d["mapping"], "mapping", w.at("mapping"))
        data.append(DataConfig(d["name"], d["from"], d["to"], mapping, d["constraint"], d.get("components")))
    return data


# -- plugins ------------------------------------------------------------------------------------
def _plugin(value, kind: str, where: Where, extra: dict[str, Key] | None = None) -> PluginConfig:
    """A plugin given as a type string or as a table with ``type`` plus its parameters,
    checked against the plugin class's declared table (+ ``extra`` keys)."""
    if isinstance(value, str):
        value = {"type": value}
    if not isinstance(value, dict):
        raise where.err(f"must be a type string or a table with 'type', got {type(value).__name__}")
    if "type" not in value:
        raise where.at("type").err("missing required key")
    tname = Key(kind=str).check(value["type"], where.at("type"))
    try:
        cls = plugins.plugin_class(kind, tname)
    except plugins.PluginError as exc:
        raise where.at("type").err(str(exc)) from None
    title = f"{kind} type {tname!r}"
    schema = schema_of(cls, title) or Table(title=title, fill=False)
    params = schema.extend({"type": Key(kind=str), **(extra or {})}).check(value, where)
    params.pop("type")
    return PluginConfig(tname, params)


# -- [coupling] ---------------------------------------------------------------------------------
def _declared(names: list[str], participants: dict, where: Where) -> None:
    for j, o in enumerate(names):
        if o not in participants:
            raise where.at(j).err(f"participant {o!r} is not declared")


def _order(cr: dict, participants: dict, where: Where) -> list[str]:
    order = cr["participants"] if cr.get("participants") is not None else list(participants)
    _declared(order, participants, where.at("participants"))
    if sorted(order) != sorted(participants):
        raise where.at("participants").err(
            f"must list every declared participant exactly once: {', '.join(participants)}")
    return list(order)


def _lead(cr: dict, scheme_cls, order: list[str], data: list[DataConfig], where: Where) -> list[str]:
    """The scheme's lead participants (a scheme option: only schemes declaring ``lead`` in
    their DEFAULTS have one); the scheme says whether they can lead its sweep."""
    lead = list(dict.fromkeys(cr["lead"]))
    _declared(lead, dict.fromkeys(order), where.at("lead"))
    if lead and "lead" not in scheme_cls.DEFAULTS:
        with_lead = [s for s in plugins.available("schemes") if "lead" in plugins.plugin_class("schemes", s).DEFAULTS]
        raise where.at("lead").err(f"scheme {cr['scheme']!r} has no lead (schemes with one: {', '.join(with_lead)})")
    problem = scheme_cls.lead_problem(lead, order, data) if lead else None
    if problem:
        raise where.at("lead").err(problem)
    return lead


def _exchanged(name: str, names: list[str], where: Where) -> None:
    if name not in names:
        raise where.err(f"data {name!r} is not exchanged (exchanged: {', '.join(names)})")


def _convergence(cr: dict, names: list[str], where: Where) -> list[PluginConfig]:
    conv = cr["convergence"]
    measures = []
    for i, m in enumerate([conv] if isinstance(conv, dict) else conv):
        pc = _plugin(m, "convergence", where.at(i), CONVERGENCE_KEYS)
        _exchanged(pc.params["data"], names, where.at(i).at("data"))
        if "limit" in pc.params:      # a measure's limit: a positive, finite number
            limit = Key(kind=float, above=0.0).check(pc.params["limit"], where.at(i).at("limit"))
            if not math.isfinite(limit):
                raise where.at(i).at("limit").err(f"must be finite, got {limit!r}")
        measures.append(pc)
    return measures


def _scaling(scaling, names: list[str], where: Where):
    if not isinstance(scaling, dict):
        return Key(kind=str, choices=("auto", "none", "value")).check(scaling, where)
    for dn, v in scaling.items():
        if dn not in names:
            raise where.at(dn).err("not an exchanged data field")
        scaling[dn] = Key(kind=float, low=0.0).check(v, where.at(dn))
    return scaling


def _acceleration(cr: dict, scheme_cls, names: list[str], where: Where) -> AccelerationConfig | None:
    if cr.get("acceleration") is None:
        return None
    pc = _plugin(cr["acceleration"], "acceleration", where, ACCELERATION_KEYS)
    data = pc.params.pop("data", None)
    for j, dn in enumerate(data or []):
        _exchanged(dn, names, where.at("data").at(j))
    scaling = _scaling(pc.params.pop("scaling", "auto"), names, where.at("scaling"))
    if not scheme_cls.implicit:
        raise where.err(f"scheme {cr['scheme']!r} is explicit: acceleration needs an implicit scheme")
    return AccelerationConfig(pc.type, pc.params, data, scaling)


def _coupling(raw: dict, where: Where, participants: dict, data: list[DataConfig]) -> CouplingConfig:
    cr = COUPLING.check(raw, where)
    names = [d.name for d in data]
    try:
        scheme_cls = plugins.plugin_class("schemes", cr["scheme"])
    except plugins.PluginError as exc:
        raise where.at("scheme").err(str(exc)) from None
    order = _order(cr, participants, where)
    coupling = CouplingConfig(
        scheme=cr["scheme"], order=order,
        max_iterations=cr["max_iterations"], on_max_iterations=cr["on_max_iterations"],
        min_iterations=cr["min_iterations"], combine=cr["combine"],
        predictor=_plugin(cr["predictor"], "predictors", where.at("predictor")),
        lead=_lead(cr, scheme_cls, order, data, where),
        convergence=_convergence(cr, names, where.at("convergence")))
    if scheme_cls.implicit and not coupling.convergence:
        raise where.at("convergence").err(
            f"scheme {cr['scheme']!r} is implicit: give at least one [[coupling.convergence]] measure")
    coupling.acceleration = _acceleration(cr, scheme_cls, names, where.at("acceleration"))
    return coupling
