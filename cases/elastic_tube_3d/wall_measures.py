"""What the tube's benches measure on the wall's inner surface (the solid's wet vertices), and
one run of the case file that measures it (docs/references.md section 2).

* u_r(z, t): the circumferential mean of the radial displacement on the ring of wet vertices
  nearest each axial station, every window (:class:`RadialWall`);
* the peak of u_r at mid-length and its time: the vertex of the parabola through the largest
  sample and its neighbours (cases/elastic_tube_3d/richardson.py);
* the wave speed from the travelling front: the times at which u_r at z = 10 ... 40 mm first
  reaches half the static Lame value (0.1208 mm / 2), linearly interpolated between windows,
  fitted by a straight line z(t). Compared with Moens-Korteweg c0 = sqrt(E h / (2 rho_f R)).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from cases import bench_tools, runner
from coupler.observers import Observer

from .richardson import parabolic_peak

HERE = Path(__file__).resolve().parent
E, NU, H, R, RHO_F = 3e5, 0.3, 0.001, 0.005, 1000.0
C_MK = math.sqrt(E * H / (2 * RHO_F * R))
UR_STATIC = 0.1208e-3
STATIONS = np.linspace(0.01, 0.04, 7)
MID = 0.025


class RadialWall(Observer):
    """Circumferential mean of u_r on the inner wall at axial stations, every window."""

    def __init__(self, run):
        pts = run.meshes["solid"]["solid_wet"].points
        r = np.hypot(pts[:, 0], pts[:, 1])
        self.er = np.column_stack([pts[:, 0] / r, pts[:, 1] / r])
        z = pts[:, 2]
        zs = np.unique(np.round(z, 9))
        self.rings = {s: np.abs(z - zs[np.argmin(np.abs(zs - s))]) < 1e-9 for s in list(STATIONS) + [MID]}
        self.t, self.ur = [], []

    def window_accepted(self, scheme, window, record):
        u = scheme.data["Displacement"].value
        ur = (u[:, :2] * self.er).sum(axis=1)
        self.t.append(window.t_end)
        self.ur.append({s: float(ur[m].mean()) for s, m in self.rings.items()})


def wave_speed(t: np.ndarray, rows: list[dict]) -> float:
    arrivals = []
    for s in STATIONS:
        u = np.array([r[s] for r in rows])
        i = np.flatnonzero(u >= 0.5 * UR_STATIC)
        if len(i) == 0 or i[0] == 0:
            continue
        k = i[0]  # linear interpolation of the crossing
        tc = t[k - 1] + (0.5 * UR_STATIC - u[k - 1]) / (u[k] - u[k - 1]) * (t[k] - t[k - 1])
        arrivals.append((s, tc))
    if len(arrivals) < 3:
        return float("nan")
    z, tc = np.array(arrivals).T
    return float(np.polyfit(tc, z, 1)[0])


def run_case(out: str, dt: float, end: float, *overrides: dict) -> dict:
    """Run case.toml (``overrides`` merged, :func:`cases.bench_tools.scene`) and measure."""
    case = bench_tools.scene(HERE / "case.toml", bench_tools.RUNS / out, *overrides, end=end, dt=dt)
    res = runner.run(case, observers=[RadialWall])
    w = res.observers[0]
    t = np.array(w.t)
    mid = np.array([r[MID] for r in w.ur])
    tp, up = parabolic_peak(t, mid)
    c = wave_speed(t, w.ur)
    return {"dt": dt, "windows": len(t), "iters_mean": res.iters_mean, "iters_max": res.iters_max,
            "wall_s": res.wall_s, "loop_s": res.loop_s, "peak_ur_mid": up, "peak_time": tp, "wave_speed": c,
            "err_wave_speed_mk": abs(c - C_MK) / C_MK if math.isfinite(c) else None,
            "time_split_s": res.times, "series": {"time": t, "ur_mid": mid}}
