"""Observed order and Richardson extrapolation from three solutions at a constant refinement
ratio (Roache, "Quantification of uncertainty in computational fluid dynamics", Annu. Rev.
Fluid Mech. 29 (1997) 123-160, eqs. for the observed order and the extrapolated value):

    f(h) = f0 + C h^p:   p = ln((f1 - f2) / (f2 - f3)) / ln(ratio),
                         f0 = f3 + (f3 - f2) / (ratio^p - 1)

with f1, f2, f3 at h, h / ratio, h / ratio^2 (coarse to fine). And the peak of a sampled
signal by the parabola through its largest sample and the two neighbours.
"""

from __future__ import annotations

import math

import numpy as np


def observed_order(f1: float, f2: float, f3: float, ratio: float = 2.0) -> float:
    """p from three solutions coarse -> fine (nan if the differences do not shrink monotonically)."""
    d12, d23 = f1 - f2, f2 - f3
    if d23 == 0.0 or d12 == 0.0 or (d12 / d23) <= 0.0:
        return float("nan")
    return math.log(d12 / d23) / math.log(ratio)


def extrapolate(f2: float, f3: float, p: float, ratio: float = 2.0) -> float:
    """f0 from the two finest solutions and the order p (nan for a nan or non-positive p)."""
    if not math.isfinite(p) or p <= 0.0:
        return float("nan")
    return f3 + (f3 - f2) / (ratio**p - 1.0)


def richardson(values: list[float], ratio: float = 2.0) -> dict:
    """Order and extrapolation from the three finest of ``values`` (coarse to fine)."""
    if len(values) < 3:
        raise ValueError(f"Richardson extrapolation needs three solutions, got {len(values)}")
    f1, f2, f3 = values[-3:]
    p = observed_order(f1, f2, f3, ratio)
    return {"order": p, "extrapolated": extrapolate(f2, f3, p, ratio)}


def parabolic_peak(t: np.ndarray, f: np.ndarray) -> tuple[float, float]:
    """(time, value) of the maximum of f(t) on uniform samples: the vertex of the parabola
    through the largest sample and its neighbours (the sample itself at an end)."""
    k = int(np.argmax(f))
    if k == 0 or k == len(f) - 1:
        return float(t[k]), float(f[k])
    a, b, c = f[k - 1], f[k], f[k + 1]
    den = a - 2.0 * b + c
    if den == 0.0:
        return float(t[k]), float(b)
    s = 0.5 * (a - c) / den                 # offset in samples, |s| <= 1/2
    h = t[k + 1] - t[k]
    return float(t[k] + s * h), float(b - 0.25 * (a - c) * s)
