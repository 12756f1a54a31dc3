"""The time-window loop, fixed in one place; schemes override only how one coupling iteration
visits the participants (serial or parallel) and whether windows are iterated (implicit).

One window (implicit schemes):

    save_state() on every participant                 (checkpoint at window start)
    x_0 = predictor(converged values of past windows)  (first iterate of the coupled data)
    for k = 1 .. max_iterations:
        restore_state() on every participant if k > 1
        x~_k = H(x_k)                                  (one serial or parallel sweep)
        r_k = x~_k - x_k;  converged?  -> accept(window) on every participant
        x_{k+1} = x_k + accelerator.update(r_k, x_k)
    at max_iterations: raise CouplingError (policy "error") or accept with a recorded warning

Explicit schemes do one sweep per window and accept (seed 001's loose coupling: fluid, then
solid (then mesh) once per step). The data that are iterated ("accelerated data") are those a
participant reads before they are written in the same sweep: for a serial scheme the data
written by a later participant and read by an earlier one (e.g. the wall displacement read by
the fluid), for a parallel scheme every exchanged data field.

Data live on the writer's mesh; a reader receives them through the data's mapping. Residuals
of non-iterated data are the change between two successive sweeps.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..participant import Participant, ParticipantError, Window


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
    past: list = field(default_factory=list)  # converged values of past windows, newest first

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
    DEFAULTS: dict = {}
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
        history=None,
        progress=None,             # callable(str) or None
        write_interval: int = 0,
        lead: list[str] | None = None,   # parallel-implicit only (see parallel_implicit.py)
    ):
        self.participants = participants
        self.order = list(order or participants)
        self.data = {d.name: d for d in data}
        self.criteria = criteria
        self.accelerator = accelerator
        self.predictor = predictor
        self.max_iterations = int(max_iterations) if self.implicit else 1
        if on_max_iterations not in ("error", "accept"):
            raise ValueError(f"on_max_iterations must be 'error' or 'accept', got {on_max_iterations!r}")
        self.on_max_iterations = on_max_iterations
        self.history = history
        self.progress = progress
        self.write_interval = int(write_interval)
        self.lead = list(lead or [])
        self.iterated = self.iterated_data()
        self.warnings: list[str] = []
        # observers: objects with window(scheme, window) called after every accepted window
        # (watch points, data recorders; coupler/observers.py)
        self.observers: list = []
        self.iterations: list[int] = []
        self.t_participant = {p: 0.0 for p in self.order}
        self.t_coupler = 0.0
        self.t_mapping = 0.0
        self.t_acceleration = 0.0
        self.total_iterations = 0
        if self.implicit:
            for name in self.order:
                if not self.participants[name].needs.checkpoint:
                    raise CouplingError(f"participant {name!r} cannot checkpoint; implicit schemes need it")
        if self.implicit and self.accelerator is not None:
            missing = set(self.accelerator.names) - set(self.data)
            if missing:
                raise CouplingError(f"accelerated data {sorted(missing)} are not exchanged")

    # -- which data are iterated ---------------------------------------------------------------
    def iterated_data(self) -> list[str]:
        return iterated_names(self.parallel, self.order, self.data.values())

    # -- one sweep (override) ------------------------------------------------------------------
    def sweep(self, window: Window) -> None:
        raise NotImplementedError

    def lead_sweep(self, window: Window) -> None:
        """Before the first sweep of a window: nothing (override: parallel-implicit lead)."""

    # -- helpers used by sweeps ----------------------------------------------------------------
    def inputs_for(self, pname: str) -> dict[str, np.ndarray]:
        t0 = time.perf_counter()
        out = {d.name: d.mapping.map(d.value) for d in self.data.values() if d.reader == pname}
        dt = time.perf_counter() - t0
        self.t_mapping += dt
        self.t_coupler += dt
        return out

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
            self.t_participant[pname] += dt
            timings = getattr(part, "timings", None)
            if isinstance(timings, dict):  # the participant's own per-hook totals (seconds)
                key = f"coupler.{method}"  # wall time of the hook as the coupler saw it
                timings[key] = timings.get(key, 0.0) + dt

    # -- the fixed loop ------------------------------------------------------------------------
    def run(self, n_windows: int, dt: float, t0: float = 0.0) -> None:
        try:
            for n in range(1, n_windows + 1):
                self.run_window(n, t0 + (n - 1) * dt, dt, last=(n == n_windows))
        except BaseException as exc:
            reason = f"{type(exc).__name__}: {exc}"
            for p in self.order:
                try:
                    self.participants[p].abort(reason)
                except Exception:
                    pass
            for obs in self.observers:
                try:
                    getattr(obs, "close", lambda: None)()
                except Exception:
                    pass
            if self.history is not None:
                self.history.warning(len(self.iterations) + 1, f"aborted: {reason}")
                self.history.close()
            if isinstance(exc, ParticipantError):
                raise CouplingError(str(exc)) from exc
            raise
        for p in self.order:
            self.participants[p].finish()
        for obs in self.observers:
            getattr(obs, "close", lambda: None)()
        if self.history is not None:
            self.history.close()

    def run_window(self, n: int, t_start: float, dt: float, last: bool = False) -> int:
        wall0 = time.perf_counter()
        tp0 = dict(self.t_participant)
        tc0, tm0, ta0 = self.t_coupler, self.t_mapping, self.t_acceleration
        write = last or (self.write_interval > 0 and n % self.write_interval == 0)
        if self.implicit:
            for p in self.order:
                self._call(p, "save_state")
        # predictor: first iterate of the iterated data
        if self.predictor is not None:
            for name in self.iterated:
                d = self.data[name]
                if d.past:
                    d.value = self.predictor.predict(d.past)
        prev_out = {name: d.value.copy() for name, d in self.data.items()}
        if self.criteria is not None:
            self.criteria.new_window()
        acc = self.accelerator if self.implicit else None
        if acc is not None:
            acc.new_window({name: self.data[name].value for name in acc.names})
        converged, warning = not self.implicit, None
        res_norms: dict[str, float] = {}
        k = 0
        for k in range(1, self.max_iterations + 1):
            if k > 1:
                for p in self.order:
                    self._call(p, "restore_state")
            window = Window(n, t_start, dt, iteration=k, write=write, last=last)
            if k == 1:
                self.lead_sweep(window)
            x = {name: self.data[name].value.copy() for name in self.iterated}
            self.sweep(window)
            t_c = time.perf_counter()
            x_tilde = {name: d.value for name, d in self.data.items()}
            residuals = {
                name: x_tilde[name] - (x[name] if name in x else prev_out[name]) for name in self.data
            }
            res_norms = {name: float(np.linalg.norm(r)) for name, r in residuals.items()}
            prev_out = {name: v.copy() for name, v in x_tilde.items()}
            if self.implicit:
                converged = self.criteria.check(
                    k, residuals, x_tilde, {m: d.mapping.map for m, d in self.data.items()}) if self.criteria else False
            self.t_coupler += time.perf_counter() - t_c
            measures = dict(self.criteria.values) if (self.criteria is not None and self.implicit) else {}
            done = (not self.implicit) or converged or k == self.max_iterations
            relax = None
            if not done and acc is not None:
                t_a = time.perf_counter()
                new = acc.update({m: x[m] for m in acc.names}, {m: x_tilde[m] for m in acc.names})
                for m, v in new.items():
                    self.data[m].value = v
                dta = time.perf_counter() - t_a
                self.t_acceleration += dta
                self.t_coupler += dta
                relax = getattr(acc.acc, "relaxation", None)
            if self.history is not None:
                # relaxation: the factor applied to this iteration's residual (None for
                # quasi-Newton updates and for the last iteration of a window)
                self.history.iteration(n, k, res_norms, measures, relax)
            if done:
                break
        if self.implicit and not converged:
            msg = f"window {n} (t = {t_start + dt:.6g}): not converged in {self.max_iterations} iterations " + ", ".join(
                f"|r[{m}]| = {v:.3e}" for m, v in res_norms.items()
            )
            if self.on_max_iterations == "error":
                if self.history is not None:
                    self.history.warning(n, msg)
                raise CouplingError(msg)
            warning = msg
            self.warnings.append(msg)
        window = Window(n, t_start, dt, iteration=k, write=write, last=last)
        for p in self.order:
            self._call(p, "accept", window)
        if acc is not None:
            acc.end_window()
        for d in self.data.values():
            d.past.insert(0, d.value.copy())
            del d.past[3:]
        self.iterations.append(k)
        self.total_iterations += k
        if self.history is not None:
            self.history.window(
                index=n,
                time=t_start + dt,
                iterations=k,
                converged=bool(converged),
                residuals=res_norms,
                relaxation=(getattr(acc.acc, "relaxation", None) if acc is not None else None),
                participant_times={p: self.t_participant[p] - tp0[p] for p in self.order},
                coupler_time=self.t_coupler - tc0,
                mapping_time=self.t_mapping - tm0,
                acceleration_time=self.t_acceleration - ta0,
                wall_time=time.perf_counter() - wall0,
                warning=warning,
            )
        for obs in self.observers:
            obs.window(self, window)
        if self.progress is not None:
            flag = "" if converged else "  (NOT CONVERGED, accepted)"
            if self.implicit and self.criteria is not None and self.criteria.values:
                shown = {"/".join(key.split(":")[:2]): v for key, v in self.criteria.values.items()}
            else:
                shown = {f"|r[{m}]|": v for m, v in res_norms.items()}
            self.progress(
                f"window {n:5d}  t = {t_start + dt:.4e}  it = {k:3d}  "
                + "  ".join(f"{m} = {v:.2e}" for m, v in shown.items())
                + flag
            )
        return k
