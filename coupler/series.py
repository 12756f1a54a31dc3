"""Statistics of a sampled time series (numpy only), shared by the case scripts, the solid's
benchmarks and the study command: upward crossings of a level,
the vertex of the parabola through three samples, the first peak, and the periodic statistics
"mean +- amplitude [frequency]" of Turek & Hron (2006): mean = (max + min) / 2 and amplitude =
(max - min) / 2 over one full period (docs/references.md section 1)."""

from __future__ import annotations

import numpy as np


def crossings(t: np.ndarray, x: np.ndarray, level: float) -> np.ndarray:
    """Times at which x(t) crosses ``level`` upwards (linear interpolation between samples)."""
    s = x - level
    i = np.flatnonzero((s[:-1] < 0) & (s[1:] >= 0))
    return t[i] - s[i] * (t[i + 1] - t[i]) / (s[i + 1] - s[i])


def parabola_vertex(a: float, b: float, c: float) -> tuple[float, float]:
    """Vertex of the parabola through (-1, a), (0, b), (1, c): its value and its offset in
    samples (0 when the three are collinear)."""
    den = a - 2 * b + c
    s = 0.5 * (a - c) / den if den != 0 else 0.0
    return b - 0.25 * (a - c) * s, s


def first_peak(t: np.ndarray, x: np.ndarray) -> tuple[float, float]:
    """First local maximum of x(t), refined by the parabola through its three samples: (value,
    time); the largest sample when x has no interior maximum."""
    for i in range(1, len(x) - 1):
        if x[i] >= x[i - 1] and x[i] > x[i + 1]:
            value, s = parabola_vertex(x[i - 1], x[i], x[i + 1])
            return float(value), float(t[i] + s * (t[i] - t[i - 1]))
    return float(x.max()), float(t[int(np.argmax(x))])


def _refined(x: np.ndarray, j: int) -> float:
    """The extreme at sample j refined by the parabola through j - 1, j, j + 1."""
    j = int(np.clip(j, 1, len(x) - 2))
    return parabola_vertex(x[j - 1], x[j], x[j + 1])[0]


def periodic_stats(t: np.ndarray, x: np.ndarray, t_from: float | None = None, *, average: int = 2,
                   skip_first: bool = True, refine: bool = False) -> dict:
    """Mean, amplitude and frequency of a periodic x(t) over the span t >= t_from, found
    without help. The upward crossings of the span's mid level (max + min) / 2 delimit its full
    periods; the frequency is one over the mean length of the last ``average`` of them (the
    span's first full period is never used with ``skip_first``: it may still carry the
    start-up); mean and amplitude come from the extremes of the last full period, refined by a
    parabola through the three samples around each with ``refine``. The values are None when the
    span has fewer than 10 samples or too few periods (``periods`` says how many it has)."""
    if t_from is not None:
        m = np.asarray(t) >= t_from
        t, x = np.asarray(t)[m], np.asarray(x)[m]
    t, x = np.asarray(t, float), np.asarray(x, float)
    none = {"mean": None, "amplitude": None, "frequency": None}
    if len(t) < 10:
        return {**none, "periods": 0}
    up = crossings(t, x, 0.5 * (x.max() + x.min()))
    n = len(up) - 1                          # full periods in the span
    usable = n - 1 if skip_first else n
    if usable < 1:
        return {**none, "periods": max(n, 0)}
    k = min(average, usable)
    period = float(np.mean(np.diff(up[-(k + 1):]))) if k > 1 else float(up[-1] - up[-2])
    last = np.flatnonzero((t >= up[-2]) & (t <= up[-1]))
    if refine:
        hi, lo = _refined(x, last[np.argmax(x[last])]), _refined(x, last[np.argmin(x[last])])
    else:
        hi, lo = float(x[last].max()), float(x[last].min())
    return {"mean": float(0.5 * (hi + lo)), "amplitude": float(0.5 * (hi - lo)), "frequency": 1.0 / period,
            "periods": n, "t_window": (float(up[-2]), float(up[-1]))}
