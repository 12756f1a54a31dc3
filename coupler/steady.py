"""Steady state by pseudo-time marching: stop when the watched quantities stop changing, and
tie the coupling tolerance to how much they still change.

A steady problem (Turek-Hron FSI1) marched in time reaches its answer only as t -> infinity;
what a user needs is the first window at which the watched quantities q_i (a displacement at a
point, a total force) have stopped changing to a stated level. :class:`SteadyState` is an
observer of the window loop (coupler/observers.py) that

- **stops the run** at the first window n with t_n >= ``t_min`` at which, for every q_i,

      (max q_i - min q_i over the windows in [t_n - span, t_n]) / (span |q_i(t_n)|) <= limit

  (the relative change per unit time, 1/s, measured over ``span`` seconds so that the
  criterion is not fooled by one quiet window of an oscillation). It sets
  ``scheme.stop_reason`` when the window has converged, before it is accepted, so the scheme
  writes that window's output (``Window.write``) and ends the run after it.
- **ties the coupling tolerance to the steady residual** (``coupling_factor`` > 0): at the start
  of window n every convergence measure's limit is

      limit_n = min(coupling_max, max(coupling_min, coupling_factor * s_(n-1)))

  with s_(n-1) = max_i |q_i(t_(n-1)) - q_i(t_(n-2))| / |q_i(t_(n-1))|, the relative change of
  the last window. An iterate need only be converged to a fraction of the change the window
  still makes: in pseudo-transient continuation the inner solves are inexact with a forcing
  term proportional to the outer residual (Kelley & Keyes, SIAM J. Numer. Anal. 35 (1998)
  508-523; the forcing terms of Eisenstat & Walker, SIAM J. Sci. Comput. 17 (1996) 16-32).
  Early windows (a start-up with tiny loads, where a relative measure is hard to meet) get the
  loose ``coupling_max``; near the steady state the limit falls to ``coupling_min``, which
  bounds the coupling error of the answer.

A quantity is a callable ``f(scheme) -> float`` evaluated on the window's converged data
(:func:`data_at_point`, :func:`data_sum` build the usual ones). Components that are exactly
zero (z in 2-D) should not be watched: their relative change is undefined (a zero |q| makes
the criterion unmet).

In a case file: ``[run.steady]`` (coupler/config.py) with ``quantities`` such as
``["A.x", "A.y", "Force.total.x"]`` (a ``[[run.watch]]`` point's component, or a data's sum over
the interface) and the keys of :class:`SteadyState`; :func:`steady_from_case` builds it. A
resumed run measures the change again from its first window.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from .observers import Observer


def data_at_point(data: str, points: np.ndarray, point, component: int) -> Callable:
    """The ``component`` of data ``data`` at the writer-mesh point nearest to ``point``."""
    q = np.zeros(3)
    q[: len(point)] = point
    index = int(np.argmin(np.linalg.norm(np.asarray(points, float) - q, axis=1)))
    return lambda scheme: float(np.asarray(scheme.data[data].value)[index, component])


def data_sum(data: str, component: int) -> Callable:
    """The sum over the interface of a component of ``data`` (a total force)."""
    return lambda scheme: float(np.asarray(scheme.data[data].value)[:, component].sum())


class SteadyState(Observer):
    """Stops the run at a steady state and sets the coupling limits (module docstring).
    ``quantities``: name -> f(scheme) -> float. After the run, ``reached`` says whether the
    criterion was met, ``t_reached`` at which window end, ``rates`` the last relative
    changes per unit time and ``limits`` the coupling limit used in every window."""

    def __init__(self, quantities: dict[str, Callable], limit: float, span: float, t_min: float = 0.0,
                 coupling_factor: float = 0.0, coupling_min: float = 1e-6, coupling_max: float = 1e-3):
        if not quantities:
            raise ValueError("SteadyState: no quantities to watch")
        for key, v in (("limit", limit), ("span", span), ("coupling_min", coupling_min),
                       ("coupling_max", coupling_max)):
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"SteadyState: {key} must be a positive finite number, got {v!r}")
        if coupling_factor < 0.0 or t_min < 0.0 or coupling_min > coupling_max:
            raise ValueError("SteadyState: coupling_factor and t_min must be >= 0 and coupling_min <= coupling_max")
        self.quantities = dict(quantities)
        self.limit, self.span, self.t_min = float(limit), float(span), float(t_min)
        self.factor, self.cmin, self.cmax = float(coupling_factor), float(coupling_min), float(coupling_max)
        self.times: list[float] = []
        self.values: dict[str, list[float]] = {k: [] for k in self.quantities}
        self.rates: dict[str, float] = {}
        self.limits: list[float] = []
        self.reached, self.t_reached = False, None

    def window_started(self, scheme, window) -> None:
        """The coupling limits of this window from the last window's relative change."""
        if self.factor == 0.0 or scheme.criteria is None:
            return
        limit = self.cmax
        if len(self.times) >= 2:
            change = max(abs(v[-1] - v[-2]) / abs(v[-1]) if v[-1] != 0.0 else math.inf
                         for v in self.values.values())
            limit = min(self.cmax, max(self.cmin, self.factor * change))
        for m in scheme.criteria.measures:
            m.limit = limit
        self.limits.append(limit)

    def window_converged(self, scheme, window) -> None:
        """Record the window's quantities; at a steady state ask the scheme to stop after it."""
        self.times.append(window.t_end)
        for name, f in self.quantities.items():
            self.values[name].append(f(scheme))
        if self.steady(window.t_end):
            self.reached, self.t_reached = True, window.t_end
            scheme.stop_reason = (f"steady state at t = {window.t_end:.6g}: relative change per unit time "
                                  + ", ".join(f"{k} {r:.2e}" for k, r in self.rates.items())
                                  + f" <= {self.limit:g} over {self.span:g}")

    def steady(self, t: float) -> bool:
        """The criterion at window end ``t`` (the rates are kept in ``rates``)."""
        if t < self.t_min - 1e-12 * max(1.0, abs(t)) or t - self.times[0] < self.span - 1e-9 * self.span:
            return False
        tt = np.array(self.times)
        inside = tt >= t - self.span - 1e-9 * self.span
        for name, vals in self.values.items():
            v = np.array(vals)[inside]
            self.rates[name] = float(np.ptp(v) / (self.span * abs(v[-1]))) if v[-1] != 0.0 else math.inf
        return all(r <= self.limit for r in self.rates.values())


def steady_from_case(table: dict, watch: dict) -> SteadyState:
    """:class:`SteadyState` from a checked ``[run.steady]`` table; ``watch``: watch point name ->
    (data, the data's writer-mesh points, the point)."""
    quantities = {}
    for q in table["quantities"]:
        parts = q.split(".")
        component = "xyz".index(parts[-1])
        if len(parts) == 3:
            quantities[q] = data_sum(parts[0], component)
        else:
            data, points, point = watch[parts[0]]
            quantities[q] = data_at_point(data, points, point, component)
    return SteadyState(quantities, limit=table["limit"], span=table["span"], t_min=table["t_min"],
                       coupling_factor=table["coupling_factor"], coupling_min=table["coupling_min"],
                       coupling_max=table["coupling_max"])
