"""`make bench-tube`: the pressure wave in the 3-D flexible tube (docs/references.md section 2).

Runs (all 100 windows of 1e-4 s unless stated):
  iqn-ils at fluid levels 0.75, 1, 1.5 (dt 1e-4) and level 1 at dt 5e-5: run time against error
  aitken at level 1 (``--aitken-windows``, default 100)
Measured from the wall's inner surface (the solid's wet vertices): the radial displacement at
mid-length ur_mid(t), and the wave speed from the travelling front: the times at which the
circumferential mean of u_r at stations z = 10 ... 40 mm first reaches half the static Lame
value (0.1208 mm / 2), fitted by a straight line z(t). Compared with Moens-Korteweg
c0 = sqrt(E h / (2 rho_f R)) = 5.48 m/s.

Writes build/bench/tube.json (peak_ur_mid, peak_time, wave_speed, iters_aitken, iters_iqnils,
the table rows), build/bench/tube.csv (time, ur_mid of the level-1 IQN-ILS run) and
build/bench/tube.png (ur_mid(t) and error against run time).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from cases import bench_tools, runner
from coupler.observers import Observer

HERE = Path(__file__).resolve().parent
E, NU, H, R, RHO_F = 3e5, 0.3, 0.001, 0.005, 1000.0
C_MK = math.sqrt(E * H / (2 * RHO_F * R))
UR_STATIC = 0.1208e-3
STATIONS = np.linspace(0.01, 0.04, 7)


class RadialWall(Observer):
    """Circumferential mean of u_r on the inner wall at axial stations, every window."""

    def __init__(self, run):
        pts = run.meshes["solid"]["solid_wet"].points
        r = np.hypot(pts[:, 0], pts[:, 1])
        self.er = np.column_stack([pts[:, 0] / r, pts[:, 1] / r])
        z = pts[:, 2]
        zs = np.unique(np.round(z, 9))
        self.rings = {s: np.abs(z - zs[np.argmin(np.abs(zs - s))]) < 1e-9 for s in list(STATIONS) + [0.025]}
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


def run_one(acc: str, level: float, dt: float, windows: int) -> dict:
    out = bench_tools.RUNS / f"tube_{acc}_l{level:g}_dt{dt:g}"
    accel = ({"type": "iqn-ils", "initial_relaxation": 0.01, "reuse": 8, "filter": "QR2", "filter_limit": 1e-2}
             if acc == "iqn-ils" else {"type": "aitken", "initial_relaxation": 0.01})
    case = bench_tools.scene(HERE / "case.toml", out, {
        "coupling": {"acceleration": runner.Replace(accel)},
        "participants": {"fluid": {"generator_params": {"level": level}}}}, end=windows * dt, dt=dt)
    res = runner.run(case, observers=[RadialWall])
    w = res.observers[0]
    t = np.array(w.t)
    mid = np.array([r[0.025] for r in w.ur])
    k = int(np.argmax(mid))
    c = wave_speed(t, w.ur)
    return {"accelerator": acc, "level": level, "dt": dt, "windows": windows,
            "iters_mean": res.iters_mean, "iters_max": res.iters_max, "wall_s": res.wall_s, "loop_s": res.loop_s,
            "peak_ur_mid": float(mid[k]), "peak_time": float(t[k]), "wave_speed": c,
            "err_wave_speed": abs(c - C_MK) / C_MK if math.isfinite(c) else None,
            "time_split_s": res.times, "series": {"time": t, "ur_mid": mid}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", type=float, nargs="+", default=[0.75, 1.0, 1.5])
    ap.add_argument("--windows", type=int, default=100)
    ap.add_argument("--aitken-windows", type=int, default=100)
    ap.add_argument("--no-small-dt", action="store_true")
    args = ap.parse_args(argv)
    rows = []
    for lev in args.levels:
        print(f"-- iqn-ils level {lev:g}", flush=True)
        rows.append(run_one("iqn-ils", lev, 1e-4, args.windows))
    if not args.no_small_dt:
        print("-- iqn-ils level 1, dt 5e-5", flush=True)
        rows.append(run_one("iqn-ils", 1.0, 5e-5, 2 * args.windows))
    if args.aitken_windows:
        print("-- aitken level 1", flush=True)
        rows.append(run_one("aitken", 1.0, 1e-4, args.aitken_windows))
    main_row = next(r for r in rows if r["accelerator"] == "iqn-ils" and r["level"] == 1.0 and r["dt"] == 1e-4)
    finest = max((r for r in rows if r["accelerator"] == "iqn-ils"), key=lambda r: (r["level"], -r["dt"]))
    for r in rows:
        r["err_peak_vs_finest"] = abs(r["peak_ur_mid"] - finest["peak_ur_mid"]) / abs(finest["peak_ur_mid"])
    cols = ["accelerator", "level", "dt", "windows", "iters_mean", "iters_max", "wall_s", "loop_s",
            "peak_ur_mid", "peak_time", "wave_speed", "err_wave_speed", "err_peak_vs_finest"]
    runner.print_table(rows, cols)
    print(f"Moens-Korteweg c0 = {C_MK:.3f} m/s; static Lame u_r = {UR_STATIC * 1e3:.4f} mm")
    ait = [r for r in rows if r["accelerator"] == "aitken"]
    out = {"peak_ur_mid": main_row["peak_ur_mid"], "peak_time": main_row["peak_time"],
           "wave_speed": main_row["wave_speed"], "moens_korteweg": C_MK,
           "iters_iqnils": main_row["iters_mean"], "iters_aitken": ait[0]["iters_mean"] if ait else None,
           "rows": [{k: v for k, v in r.items() if k != "series"} for r in rows]}
    runner.write_csv("tube", main_row["series"])
    p = runner.write_json("tube", out)
    plot(rows, bench_tools.BENCH / "tube.png")
    print(f"wrote {p}, {bench_tools.BENCH / 'tube.csv'}, {bench_tools.BENCH / 'tube.png'}")
    return 0


def plot(rows: list[dict], path: Path) -> None:
    fig, (a, b) = bench_tools.pyplot().subplots(1, 2, figsize=(11, 4))
    for r in rows:
        a.plot(r["series"]["time"] * 1e3, r["series"]["ur_mid"] * 1e3,
               label=f"{r['accelerator']} level {r['level']:g} dt {r['dt']:g}")
    a.axhline(UR_STATIC * 1e3, color="k", lw=0.5, ls="--", label="static Lame")
    a.set_xlabel("t [ms]")
    a.set_ylabel("u_r at mid-length [mm]")
    a.legend(fontsize=7)
    iq = [r for r in rows if r["accelerator"] == "iqn-ils" and r["err_wave_speed"] is not None]
    b.loglog([r["loop_s"] for r in iq], [max(r["err_wave_speed"], 1e-4) for r in iq], "o-", label="wave speed vs Moens-Korteweg")
    b.loglog([r["loop_s"] for r in iq], [max(r["err_peak_vs_finest"], 1e-4) for r in iq], "s-", label="peak u_r vs finest run")
    b.set_xlabel("wall time of the time loop [s]")
    b.set_ylabel("relative error")
    b.legend(fontsize=7)
    b.grid(alpha=0.3, which="both")
    bench_tools.save_figure(fig, path)


if __name__ == "__main__":
    sys.exit(main())
