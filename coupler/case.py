"""Case runner: a validated :class:`~coupler.config.CaseConfig` -> participants, meshes,
mappings, accelerator, measures, predictor, scheme, history -> run.

Order of events (nothing starts before the case file is fully validated):
construct participants (``from_config``; each is given ``run_dir`` and ``set_timeouts``) ->
check their declared reads/writes against the [[data]] table -> on a resumed run,
``resume_at(t, index)`` on every participant -> ``start()`` every participant -> build every
mapping once -> on a resumed run, the coupler's saved state back (coupler/resume.py) -> the
scheme with its observers (timing, history, watch points, recorder, progress, solve timeouts,
the state writer) -> run. Whatever stops the set-up (an error, Ctrl-C) aborts every participant
constructed so far, started or not.

The output directory's policy (one run at a time, an earlier run kept unless asked) is the
command line's (coupler/run_dir.py ``RunDir``); ``build`` writes where it is told.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import config as cfg
from . import plugins, resume as resuming
from .acceleration.wrapper import AcceleratedData
from .convergence.criteria import Criteria
from .history import History
from .observers import DataRecorder, Progress, Timing, WatchPoint
from .run_dir import HISTORY, RECORD, STATE
from .schemes.base import CoupledData, CouplingError, Scheme, iterated_names
from .steady import steady_from_case
from .timeouts import STARTUP_SOLVE_S, SolveTimeouts


@dataclass
class Run:
    case: cfg.CaseConfig
    participants: dict
    scheme: Scheme
    history_path: Path | None
    meshes: dict
    timing: Timing             # iterations and seconds of the run (one of scheme.observers)
    setup_time: float = 0.0
    first_window: int = 1      # > 1: a resumed run

    def execute(self) -> list:
        """Run every window (from ``first_window``); returns the scheme's observers."""
        r = self.case.run
        return self.scheme.run(r.windows, r.dt, r.t_start, first=self.first_window)


def build(case: cfg.CaseConfig, progress=None, output_dir: str | None = None, history: bool | None = None,
          resume: resuming.ResumePoint | None = None, on_participant=None) -> Run:
    """The run of a validated case: participants constructed and checked against [[data]],
    then started, the mappings built, and the scheme assembled with its observers.
    ``resume``: continue the run whose state it is (coupler/resume.py; the case is checked
    against it first). ``on_participant(p)`` is told of every participant when it is
    constructed (the command line's interrupt handling kills them on a second Ctrl-C)."""
    t0 = time.perf_counter()
    out_dir = Path(output_dir or case.run.output_dir)
    want_history = case.run.history if history is None else history
    if resume is not None:
        resuming.check_case(case, resume, out_dir / HISTORY if want_history else None)
    parts: dict = {}
    try:
        construct(case, parts, out_dir, on_participant)
        check_data(case, parts)
        scheme_cls = plugins.plugin_class("schemes", case.coupling.scheme)
        # the scheme decides which data are iterated; the accelerator works on those (or on a subset)
        iterated = iterated_names(scheme_cls.parallel, case.coupling.order, case.data)
        check_accelerated(case, iterated)
        if resume is not None:
            for name in case.coupling.order:
                parts[name].resume_at(resume.t, resume.index)
        meshes = start(case, parts)
        data = coupled_data(case, parts, meshes)
        cc = case.coupling
        algorithms = {"criteria": criteria(cc), "accelerator": accelerator(case, scheme_cls, iterated, data),
                      "predictor": plugins.create("predictors", cc.predictor.type, **cc.predictor.params)}
        if resume is not None:
            resuming.restore(resume, data, algorithms["accelerator"])
        hist_path = out_dir / HISTORY if want_history else None
        timing = Timing()
        observers = [timing] + run_observers(case, data, meshes, parts, out_dir, hist_path, progress,
                                             None if resume is None else resume.index)
        scheme = scheme_cls(
            parts, data, order=cc.order, **algorithms,
            max_iterations=cc.max_iterations, on_max_iterations=cc.on_max_iterations,
            write_interval=case.run.write_interval, observers=observers,
            **{key: getattr(cc, key) for key in scheme_cls.DEFAULTS},   # the scheme's own options
        )
    except BaseException as exc:
        abort_all(parts, f"set-up failed: {type(exc).__name__}: {exc}")
        raise
    first = 1 if resume is None else resume.index + 1
    return Run(case, parts, scheme, hist_path, meshes, timing, time.perf_counter() - t0, first)


def abort_all(parts: dict, reason: str) -> None:
    """``abort`` on every constructed participant (started or not); their errors are ignored:
    the set-up's own error is the one to report."""
    for p in parts.values():
        try:
            p.abort(reason)
        except Exception:
            pass


def construct(case: cfg.CaseConfig, parts: dict | None = None, run_dir: Path | None = None,
              on_participant=None) -> dict:
    """Every participant constructed (not started) from its table, into ``parts`` (so that
    a set-up stopped halfway knows whom to abort); each gets ``run_dir`` and its timeouts."""
    parts = {} if parts is None else parts
    r = case.run
    for name, pc in case.participants.items():
        try:
            p = pc.cls.from_config(name, dict(pc.params), case.path.parent)
        except (TypeError, ValueError) as exc:
            raise case.error(f"participants.{name}", f"cannot construct {pc.type!r}: {exc}") from None
        parts[name] = p
        if on_participant is not None:
            on_participant(p)
        p.run_dir = None if run_dir is None else Path(run_dir)
        p.set_timeouts(r.solve_timeout if r.solve_timeout is not None else STARTUP_SOLVE_S, r.connect_timeout)
    return parts


def check_data(case: cfg.CaseConfig, parts: dict) -> None:
    """Declared reads/writes must match the [[data]] table."""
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


def check_accelerated(case: cfg.CaseConfig, iterated: list[str]) -> None:
    """A user-given subset of accelerated data must be iterated by the scheme."""
    acc = case.coupling.acceleration
    if acc is not None and acc.data:
        bad = [n for n in acc.data if n not in iterated]
        if bad:
            raise case.error("coupling.acceleration.data",
                             f"{bad} are not iterated by scheme {case.coupling.scheme!r} (iterated: {iterated})")


def start(case: cfg.CaseConfig, parts: dict) -> dict:
    """``start()`` every participant in coupling order; returns their interface meshes."""
    return {name: parts[name].start() for name in case.coupling.order}


def coupled_data(case: cfg.CaseConfig, parts: dict, meshes: dict) -> list[CoupledData]:
    """One CoupledData per [[data]] entry, its mapping built once, its initial value the
    writer's ``initial_data()`` (default zeros)."""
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
    return data


def criteria(cc: cfg.CouplingConfig) -> Criteria | None:
    if not cc.convergence:
        return None
    return Criteria([plugins.create("convergence", m.type, **m.params) for m in cc.convergence],
                    cc.combine, cc.min_iterations)


def accelerator(case: cfg.CaseConfig, scheme_cls, iterated: list[str], data: list[CoupledData]):
    """The accelerator over the iterated data (or the given subset), with its scaling."""
    acc_cfg = case.coupling.acceleration
    if acc_cfg is None:
        return None
    names = acc_cfg.data or iterated
    scaling = acc_cfg.scaling
    if scaling == "auto":
        scaling = "value" if scheme_cls.parallel else "none"
    acc = plugins.create("acceleration", acc_cfg.type, **acc_cfg.params)
    wrapped = AcceleratedData(acc, names, {n: next(x.shape for x in data if x.name == n) for n in names}, scaling)
    limit = getattr(acc, "max_size", None)
    if limit is not None and wrapped.n > limit:
        raise case.error("coupling.acceleration.type", f"{acc_cfg.type} keeps a dense Jacobian: "
                         f"{wrapped.n} unknowns > max_size = {limit} (use iqn-ils)")
    return wrapped


def run_observers(case: cfg.CaseConfig, data: list[CoupledData], meshes: dict, parts: dict, out_dir: Path,
                  hist_path: Path | None, progress, resume: int | None = None) -> list:
    """The history, the watch points and data recorder declared in [run], the progress
    printer (coupler/observers.py), the solve timeouts (coupler/timeouts.py) and, last, the
    state writer (coupler/resume.py), in the order they are told of each window. ``resume``:
    the window a resumed run continues after (the files are continued, not rewritten)."""
    def writer_mesh(name):
        d = next(x for x in case.data if x.name == name)
        return meshes[d.writer][parts[d.writer].writes[name]].points

    obs = []
    if hist_path is not None:
        cc = case.coupling
        obs.append(History(hist_path, [d.name for d in data], cc.order, {
            "case": str(case.path), "scheme": cc.scheme,
            "accelerator": cc.acceleration.type if cc.acceleration else "none",
            "dt": case.run.dt, "windows": case.run.windows,
        }, resume=resume, flush_s=case.run.history_flush))
    obs += [WatchPoint(w.name, w.data, writer_mesh(w.data), w.point, out_dir / f"watch_{w.name}.csv", resume)
            for w in case.run.watch]
    if case.run.record:
        obs.append(DataRecorder(out_dir / RECORD, case.run.record,
                                {n: writer_mesh(n) for n in case.run.record}, resume))
    if progress is not None and case.run.progress:
        obs.append(Progress(progress))
    if case.run.steady is not None:
        obs.append(steady_from_case(case.run.steady, {w.name: (w.data, writer_mesh(w.data), w.point)
                                                      for w in case.run.watch}))
    obs.append(SolveTimeouts(parts.values(), case.run.solve_timeout, case.run.connect_timeout))
    obs.append(resuming.StateWriter(out_dir / STATE, resuming.fingerprint(case)))
    return obs


__all__ = ["build", "Run", "CouplingError"]
