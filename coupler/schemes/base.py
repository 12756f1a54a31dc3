"""The time-window loop, fixed in one place; schemes override only how one coupling iteration
visits the participants (serial or parallel) and whether windows are iterated (implicit).

One window (implicit schemes):

    save_state() on every participant                 (checkpoint at window start)
    x_0 = predictor(converged values of past windows)  (first iterate of the coupled data;
                                                        a lead then solves with it: lead.py)
    for k = 1 .. max_iterations:
        restore_state() on every participant if k > 1
        x~_k = H(x_k)                                  (one serial or parallel sweep)
        r_k = x~_k - x_k;  converged?  -> accept(window) on every participant
        x_{k+1} = x_k + accelerator.update(r_k, x_k)
    at max_iterations: raise CouplingError (policy "error") or accept with a recorded warning

Explicit schemes do one sweep per window and accept (seed 001's loose coupling: fluid, then
solid (then mesh) once per step). Every scheme checkpoints every participant that can
(``needs.checkpoint``) at the start of every window, so that a run that fails can still write
its last accepted window; only implicit schemes restore.

The loop tells its observers (coupler/observers.py) what happens: window started, iteration
done, window accepted, run finished; and ``window_converged(scheme, window)`` after the last
iteration of a window, before accept: an observer that decides the run is done (the steady
criterion of coupler/steady.py) sets ``scheme.stop_reason`` there, the window is then written
(``Window.write``) and the run ends after it. Histories, progress lines, timings, watch points and
recorders are such observers; the loop itself only measures where the time goes (clock.py). The data that are iterated ("accelerated data") are those a
participant reads before they are written in the same sweep: for a serial scheme the data
written by a later participant and read by an earlier one (e.g. the wall displacement read by
the fluid), for a parallel scheme every exchanged data field.

Data live on the writer's mesh; a reader receives them through the data's mapping. Residuals
of non-iterated data are the change between two successive sweeps.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from ..observers import IterationRecord, WindowRecord, notify
from ..participant import Participant, ParticipantError, Window
from .clock import Clock


class CouplingError(RuntimeError):
    """The coupling failed (divergence, max iterations with policy 'error', participant error)."""


@dataclass
class CoupledData:
    """Runtime view of one exchanged data field."""

    name: str
    writer: str
    reader: str
    mapping: object            # has .map(values) -> values on the reader mesh
    shape: tuple               # (n_writer_points, components)
    value: np.ndarray = None   # current value on the writer mesh
    past: list = field(default_factory=list)  # accepted values of past windows, newest first (iterated data)

    def __post_init__(self):
        if self.value is None:
            self.value = np.zeros(self.shape)


def iterated_names(parallel: bool, order: list[str], data) -> list[str]:
    """The data iterated by a scheme: every field for parallel schemes; for serial schemes the
    fields read by a participant that comes no later in the sweep than their writer."""
    if parallel:
        return [d.name for d in data]
    pos = {p: i for i, p in enumerate(order)}
    return [d.name for d in data if pos[d.reader] <= pos[d.writer]]


class Scheme:
    DEFAULTS: dict = {}   # the scheme's own options in the [coupling] table (parallel-implicit: lead)
    implicit = False
    parallel = False

    def __init__(
        self,
        participants: dict[str, Participant],
        data: list[CoupledData],
        *,
        order: list[str] | None = None,
        criteria=None,
        accelerator=None,          # AcceleratedData wrapper or None
        predictor=None,
        max_iterations: int = 1,
        on_max_iterations: str = "error",
        write_interval: int = 0,
        observers: list | None = None,
    ):
        self.participants = participants
        self.order = list(order or participants)
        self.data = {d.name: d for d in data}
        self.criteria = criteria
        self.accelerator = accelerator if self.implicit else None
        self.predictor = predictor
        self.max_iterations = int(max_iterations) if self.implicit else 1
        if on_max_iterations not in ("error", "accept"):
            raise ValueError(f"on_max_iterations must be 'error' or 'accept', got {on_max_iterations!r}")
        self.on_max_iterations = on_max_iterations
        self.write_interval = int(write_interval)
        self.observers: list = list(observers or [])   # coupler/observers.py
        self.stop_reason: str | None = None   # set by an observer (coupler/steady.py): end after this window
        self.iterated = self.iterated_data()
        self.predicted = self.predicted_data()
        self.clock = Clock(self.order)
        if self.implicit:
            for name in self.order:
                if not self.participants[name].needs.checkpoint:
                    raise CouplingError(f"participant {name!r} cannot checkpoint; implicit schemes need it")
        if self.accelerator is not None:
            missing = set(self.accelerator.names) - set(self.data)
            if missing:
                raise CouplingError(f"accelerated data {sorted(missing)} are not exchanged")

    # -- which data are iterated ---------------------------------------------------------------
    def iterated_data(self) -> list[str]:
        return iterated_names(self.parallel, self.order, self.data.values())

    def predicted_data(self) -> list[str]:
        """The data whose first value in a window comes from the predictor (their accepted
        values are kept): the iterated data (a lead adds the data it reads, lead.py)."""
        return list(self.iterated)

    # -- one sweep (override) ------------------------------------------------------------------
    def sweep(self, window: Window) -> None:
        raise NotImplementedError

    # -- helpers used by sweeps ----------------------------------------------------------------
    def inputs_for(self, pname: str) -> dict[str, np.ndarray]:
        with self.clock.coupler_work("mapping"):
            return {d.name: d.mapping.map(d.value) for d in self.data.values() if d.reader == pname}

    def store_outputs(self, pname: str, outputs: dict[str, np.ndarray]) -> None:
        for d in self.data.values():
            if d.writer == pname:
                if d.name not in outputs:
                    raise CouplingError(f"participant {pname!r} did not return data {d.name!r}")
                v = np.asarray(outputs[d.name], float).reshape(d.shape)
                if not np.all(np.isfinite(v)):
                    raise CouplingError(f"participant {pname!r} returned non-finite {d.name!r}")
                d.value = v

    def _call(self, pname: str, method: str, *args):
        part = self.participants[pname]
        t0 = time.perf_counter()
        try:
            return getattr(part, method)(*args)
        finally:
            dt = time.perf_counter() - t0
            self.clock.book(pname, dt, solve=(method == "solve_begin"))
            timings = getattr(part, "timings", None)
            if isinstance(timings, dict):  # the participant's own per-hook totals (seconds)
                key = f"coupler.{method}"  # wall time of the hook as the coupler saw it
                timings[key] = timings.get(key, 0.0) + dt

    def notify(self, event: str, *args) -> None:
        notify(self.observers, event, self, *args)

    # -- the fixed loop ------------------------------------------------------------------------
    def run(self, n_windows: int, dt: float, t0: float = 0.0, first: int = 1) -> list:
        """Run windows ``first`` .. ``n_windows`` of size ``dt``, window n starting at
        t0 + (n - 1) dt (``first`` > 1: a resumed run, coupler/resume.py); returns the observers."""
        try:
            self.notify("run_started")
            for n in range(first, n_windows + 1):
                self.run_window(n, t0 + (n - 1) * dt, dt, last=(n == n_windows))
                if self.stop_reason:
                    break
        except BaseException as exc:
            self.abort(exc)
            if isinstance(exc, ParticipantError):
                raise CouplingError(str(exc)) from exc
            raise
        for p in self.order:
            self.participants[p].finish()
        self.notify("run_finished", None)
        return self.observers

    def abort(self, error: BaseException) -> None:
        """After an error: abort every participant, then tell every observer. Errors on the way
        are ignored; the first one is the one to report."""
        reason = f"{type(error).__name__}: {error}"
        for p in self.order:
            try:
                self.participants[p].abort(reason)
            except Exception:
                pass
        for obs in self.observers:
            try:
                notify([obs], "run_finished", self, error)
            except Exception:
                pass

    def run_window(self, n: int, t_start: float, dt: float, last: bool = False) -> int:
        """One time window: save, predict, iterate, accept. Returns the iterations used."""
        self.clock.start()
        window = Window(n, t_start, dt, write=self.writes_output(n, last))
        self.notify("window_started", window)
        self.save()
        self.predict(window)
        k, converged, residuals = self.iterate(window)
        warning = None if converged else self.not_converged(window, residuals)
        self.notify("window_converged", window)   # an observer may set stop_reason here
        window = replace(window, iteration=k, write=window.write or bool(self.stop_reason))
        self.accept(window)
        record = WindowRecord(k, converged, residuals, self.relaxation(), self.clock.timings(), warning,
                              dict(self.clock.solves))
        self.notify("window_accepted", window, record)
        return k

    def writes_output(self, n: int, last: bool) -> bool:
        """Window.write: every ``write_interval`` windows and the last one."""
        return last or (self.write_interval > 0 and n % self.write_interval == 0)

    # -- the steps of one window ---------------------------------------------------------------
    def save(self) -> None:
        """Checkpoint every participant that can, at the start of the window."""
        for p in self.order:
            if self.participants[p].needs.checkpoint:
                self._call(p, "save_state")

    def restore(self) -> None:
        """Roll every participant back to the window start (implicit schemes, before a repeat)."""
        for p in self.order:
            self._call(p, "restore_state")

    def predict(self, window: Window) -> None:
        """The first iterate of the iterated data (and of the data a lead reads): the
        predictor's extrapolation of the values accepted in past windows."""
        if self.predictor is None:
            return
        for name in self.predicted:
            d = self.data[name]
            if d.past:
                d.value = self.predictor.predict(d.past)

    def iterate(self, window: Window) -> tuple[int, bool, dict[str, float]]:
        """Sweep, residuals, convergence test, acceleration, until converged or at
        max_iterations (explicit schemes: one sweep). Returns the iterations used, whether the
        window converged and the last residual norms."""
        if self.criteria is not None:
            self.criteria.new_window()
        if self.accelerator is not None:
            self.accelerator.new_window()
        previous = {name: d.value.copy() for name, d in self.data.items()}
        for k in range(1, self.max_iterations + 1):
            if k > 1:
                self.restore()
            it_window = replace(window, iteration=k)
            x = {name: self.data[name].value.copy() for name in self.iterated}
            self.sweep(it_window)
            with self.clock.coupler_work():
                residuals = {name: d.value - (x[name] if name in x else previous[name])
                             for name, d in self.data.items()}
                norms = {name: float(np.linalg.norm(r)) for name, r in residuals.items()}
                previous = {name: d.value.copy() for name, d in self.data.items()}
                converged = self.converged(k, residuals)
            done = converged or k == self.max_iterations
            relaxation = None if done else self.accelerate(x)
            if converged and self.accelerator is not None:
                self.accelerator.converged({m: x[m] for m in self.accelerator.names},
                                           {m: self.data[m].value for m in self.accelerator.names})
            self.notify("iteration_done", it_window, IterationRecord(k, norms, self.measures(), relaxation))
            if done:
                return k, converged, norms

    def converged(self, k: int, residuals: dict[str, np.ndarray]) -> bool:
        """Explicit schemes: always; implicit: the convergence criteria on this iteration."""
        if not self.implicit:
            return True
        if self.criteria is None:
            return False
        outputs = {name: d.value for name, d in self.data.items()}
        return self.criteria.check(k, residuals, outputs, {m: d.mapping.map for m, d in self.data.items()})

    def measures(self) -> dict[str, float]:
        return dict(self.criteria.values) if (self.criteria is not None and self.implicit) else {}

    def accelerate(self, x: dict[str, np.ndarray]) -> float | None:
        """x_{k+1} from the sweep's input x and output x~ (the current values); returns the
        relaxation factor used, if the accelerator has one."""
        acc = self.accelerator
        if acc is None:
            return None
        with self.clock.coupler_work("acceleration"):
            new = acc.update({m: x[m] for m in acc.names}, {m: self.data[m].value for m in acc.names})
            for m, v in new.items():
                self.data[m].value = v
        return self.relaxation()

    def relaxation(self) -> float | None:
        return getattr(self.accelerator.acc, "relaxation", None) if self.accelerator is not None else None

    def not_converged(self, window: Window, norms: dict[str, float]) -> str:
        """At max_iterations: raise (policy "error") or return the warning to record."""
        msg = (f"window {window.index} (t = {window.t_end:.6g}): not converged in {self.max_iterations} "
               "iterations " + ", ".join(f"|r[{m}]| = {v:.3e}" for m, v in norms.items()))
        if self.on_max_iterations == "error":
            raise CouplingError(msg)
        return msg

    def accept(self, window: Window) -> None:
        """accept(window) on every participant; the accelerator closes its window; the accepted
        values are kept for the predictor (as many as it extrapolates from)."""
        for p in self.order:
            self._call(p, "accept", window)
        if self.accelerator is not None:
            self.accelerator.end_window()
        keep = self.predictor.history_length if self.predictor is not None else 0
        for name in self.predicted:
            d = self.data[name]
            d.past.insert(0, d.value.copy())
            del d.past[keep:]
