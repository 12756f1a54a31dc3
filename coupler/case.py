"""Case runner: a validated :class:`~coupler.config.CaseConfig` -> participants, meshes,
mappings, accelerator, measures, predictor, scheme, history -> run.

Order of events (nothing starts before the case file is fully validated):
construct participants (``from_config``) -> check their declared reads/writes against the
[[data]] table -> ``start()`` every participant -> build every mapping once -> run the scheme.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import config as cfg
from . import plugins
from .acceleration.wrapper import AcceleratedData
from .convergence.criteria import Criteria
from .history import History
from .schemes.base import CoupledData, CouplingError, Scheme, iterated_names


@dataclass
class Run:
    case: cfg.CaseConfig
    participants: dict
    scheme: Scheme
    history_path: Path | None
    meshes: dict
    setup_time: float = 0.0

    def execute(self) -> Scheme:
        self.scheme.run(self.case.run.windows, self.case.run.dt, self.case.run.t_start)
        return self.scheme


def build(case: cfg.CaseConfig, progress=None, output_dir: str | None = None, history: bool | None = None) -> Run:
    t0 = time.perf_counter()
    # 1. construct (not start) the participants
    parts = {}
    for name, pc in case.participants.items():
        try:
            parts[name] = pc.cls.from_config(name, dict(pc.params), case.path.parent)
        except (TypeError, ValueError) as exc:
            raise case.error(f"participants.{name}", f"cannot construct {pc.type!r}: {exc}") from None
    # 2. declared reads/writes must match the [[data]] table
    for i, d in enumerate(case.data):
        w, r = parts[d.writer], parts[d.reader]
        if d.name not in w.writes:
            raise case.error(f"data[{i}].from", f"participant {d.writer!r} ({case.participants[d.writer].type}) does not write {d.name!r}; it writes: {', '.join(w.writes) or 'nothing'}")
        if d.name not in r.reads:
            raise case.error(f"data[{i}].to", f"participant {d.reader!r} ({case.participants[d.reader].type}) does not read {d.name!r}; it reads: {', '.join(r.reads) or 'nothing'}")
    for name, p in parts.items():
        fed = {d.name for d in case.data if d.reader == name}
        missing = [k for k in p.reads if k not in fed]
        if missing:
            raise case.error("data", f"participant {name!r} reads {', '.join(map(repr, missing))} but no [[data]] entry provides it")
    # the scheme decides which data are iterated; the accelerator works on those (or on a
    # user-given subset)
    scheme_cls = plugins.plugin_class("schemes", case.coupling.scheme)
    iterated = iterated_names(scheme_cls.parallel, case.coupling.order, case.data)
    if case.coupling.acceleration is not None and case.coupling.acceleration.data:
        bad = [n for n in case.coupling.acceleration.data if n not in iterated]
        if bad:
            raise case.error("coupling.acceleration.data",
                             f"{bad} are not iterated by scheme {case.coupling.scheme!r} (iterated: {iterated})")
    # 3. start, 4. mappings
    started = []
    try:
        meshes = {}
        for name in case.coupling.order:
            meshes[name] = parts[name].start()
            started.append(name)
        data = []
        for i, d in enumerate(case.data):
            w, r = parts[d.writer], parts[d.reader]
            try:
                src = meshes[d.writer][w.writes[d.name]]
                tgt = meshes[d.reader][r.reads[d.name]]
            except KeyError as exc:
                raise case.error(f"data[{i}]", f"interface mesh {exc} not returned by start()") from None
            mapping = plugins.create("mapping", d.mapping.type, **d.mapping.params).build(src, tgt, d.constraint)
            comps = d.components or getattr(w, "components", {}).get(d.name, 3)
            cd = CoupledData(d.name, d.writer, d.reader, mapping, (src.size, comps))
            init = w.initial_data().get(d.name)
            if init is not None:
                cd.value = np.asarray(init, float).reshape(cd.shape).copy()
            data.append(cd)
        cc = case.coupling
        criteria = Criteria([plugins.create("convergence", m.type, **m.params) for m in cc.convergence],
                            cc.combine, cc.min_iterations) if cc.convergence else None
        predictor = plugins.create("predictors", cc.predictor.type, **cc.predictor.params)
        accelerator = None
        if cc.acceleration is not None:
            names = cc.acceleration.data or iterated
            scaling = cc.acceleration.scaling
            if scaling == "auto":
                scaling = "value" if scheme_cls.parallel else "none"
            acc = plugins.create("acceleration", cc.acceleration.type, **cc.acceleration.params)
            accelerator = AcceleratedData(acc, names, {n: next(x.shape for x in data if x.name == n) for n in names}, scaling)
            limit = getattr(acc, "max_size", None)
            if limit is not None and accelerator.n > limit:
                raise case.error("coupling.acceleration.type", f"{cc.acceleration.type} keeps a dense Jacobian: "
                                 f"{accelerator.n} unknowns > max_size = {limit} (use iqn-ils)")
        out_dir = Path(output_dir or case.run.output_dir)
        want_history = case.run.history if history is None else history
        hist_path = out_dir / "history.h5" if want_history else None
        hist = None
        if hist_path is not None:
            hist = History(hist_path, [d.name for d in data], cc.order, {
                "case": str(case.path), "scheme": cc.scheme,
                "accelerator": cc.acceleration.type if cc.acceleration else "none",
                "dt": case.run.dt, "windows": case.run.windows,
            })
        scheme = scheme_cls(
            parts, data, order=cc.order, criteria=criteria, accelerator=accelerator, predictor=predictor,
            max_iterations=cc.max_iterations, on_max_iterations=cc.on_max_iterations, history=hist,
            progress=progress if case.run.progress else None, write_interval=case.run.write_interval,
            lead=cc.lead,
        )
        scheme.observers.extend(_observers(case, meshes, parts, out_dir))
    except BaseException as exc:
        for name in started:
            try:
                parts[name].abort(f"set-up failed: {exc}")
            except Exception:
                pass
        raise
    return Run(case, parts, scheme, hist_path, meshes, time.perf_counter() - t0)


def _observers(case: cfg.CaseConfig, meshes: dict, parts: dict, out_dir: Path) -> list:
    """Watch points and data recorders declared in [run] (coupler/observers.py)."""
    from .observers import DataRecorder, WatchPoint

    def writer_mesh(name):
        d = next(x for x in case.data if x.name == name)
        return meshes[d.writer][parts[d.writer].writes[name]].points

    obs = [WatchPoint(w.name, w.data, writer_mesh(w.data), w.point, out_dir / f"watch_{w.name}.csv")
           for w in case.run.watch]
    if case.run.record:
        obs.append(DataRecorder(out_dir / "data.h5", case.run.record,
                                {n: writer_mesh(n) for n in case.run.record}))
    return obs


def run_case(path, progress=print, **kw) -> Run:
    case = cfg.load(path)
    run = build(case, progress=progress, **kw)
    run.execute()
    return run


__all__ = ["build", "run_case", "Run", "CouplingError"]
