"""`make bench-tube-dt`: the time-step study of the 3-D tube's pulse (issue 16 item 2).

case.toml (its acceleration, fluid settings and time schemes) at dt = 2e-4, 1e-4, 5e-5, 2.5e-5
(``--dts``: at least three, halving), 10 ms each. For each dt: the peak of u_r at mid-length and
its time, and the wave speed (cases/elastic_tube_3d/wall_measures.py); for each quantity its
observed order in dt and Richardson-extrapolated value (cases/elastic_tube_3d/richardson.py)
from the finest triple of consecutive dts whose differences shrink monotonically, and how far the
finer runs lie from that value; the cheapest dt whose three quantities are all within 3 % of
their extrapolations, with its wall time.

A dt's run is kept in build/bench/tube_dt/<dt>.json with the case file it ran (its parsed
tables: comments do not count): a second call runs only the dts whose case changed or that are
new. Writes build/bench/tube_dt.json and tube_dt.png.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import sys
import tomllib

import numpy as np

from cases import bench_tools, runner

from .richardson import richardson
from .wall_measures import C_MK, HERE, UR_STATIC, run_case

QUANTITIES = ("peak_ur_mid", "peak_time", "wave_speed")
WITHIN = 0.03
CACHE = bench_tools.BENCH / "tube_dt"


def case_key(dt: float, end: float, ddt: str | None) -> str:
    tables = json.dumps(tomllib.loads((HERE / "case.toml").read_text()), sort_keys=True)
    return hashlib.sha256(f"{tables} {dt!r} {end!r} {ddt!r}".encode()).hexdigest()[:16]


def one_dt(dt: float, end: float, ddt: str | None = None) -> dict:
    """The row of one dt, from the cache when the case file, end time and ``ddt`` are the same
    (``ddt``: the fluid generator's time scheme instead of the case file's)."""
    over = {"participants": {"fluid": {"generator_params": {"ddt": ddt}}}} if ddt else {}
    key = case_key(dt, end, ddt)
    tag = f"{dt:g}" + (f"_{ddt}" if ddt else "")
    path = CACHE / f"{tag}.json"
    if path.is_file():
        row = json.loads(path.read_text())
        if row.get("key") == key:
            print(f"-- dt {dt:g}: done before ({path}), not run again", flush=True)
            row["series"] = {k: np.array(v) for k, v in row["series"].items()}
            return row
    print(f"-- dt {dt:g}: {round(end / dt)} windows", flush=True)
    row = run_case(f"tube_dt{tag}", dt, end, over)
    row["key"] = key
    CACHE.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({**row, "series": {k: list(map(float, v)) for k, v in row["series"].items()}},
                               indent=1, default=float))
    return row


def extrapolation(rows: list[dict], q: str) -> dict:
    """Richardson on the finest triple of consecutive dts whose differences shrink monotonically
    (the finest three first; a non-monotone triple has no order). With it: the dts it used, and
    how far the finer solutions it did not use lie from its value (``finer_scatter``, the
    largest relative distance: how well the extrapolation is known)."""
    values = [row[q] for row in rows]
    for end in range(len(values), 2, -1):
        r = richardson(values[:end])
        if math.isfinite(r["extrapolated"]):
            f0 = r["extrapolated"]
            finer = [abs(v - f0) / abs(f0) for v in values[end:]]
            return {**r, "dts": [row["dt"] for row in rows[end - 3:end]],
                    "finer_scatter": max(finer) if finer else None,
                    "finest_three_order": richardson(values)["order"]}
    return {"order": float("nan"), "extrapolated": float("nan"), "dts": None, "finer_scatter": None,
            "finest_three_order": float("nan")}


def study(rows: list[dict]) -> dict:
    """Orders, extrapolations, each row's errors against them, and the cheapest dt within 3 %."""
    out = {}
    for q in QUANTITIES:
        r = extrapolation(rows, q)
        out[q] = r
        for row in rows:
            ref = r["extrapolated"]
            row[f"err_{q}"] = abs(row[q] - ref) / abs(ref) if math.isfinite(ref) else None
    ok = [row for row in rows if all(row[f"err_{q}"] is not None and row[f"err_{q}"] <= WITHIN for q in QUANTITIES)]
    cheapest = min(ok, key=lambda row: row["wall_s"]) if ok else None
    return {"richardson": out, "cheapest": cheapest}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dts", type=float, nargs="+", default=[2e-4, 1e-4, 5e-5, 2.5e-5])
    ap.add_argument("--end", type=float, default=0.01)
    ap.add_argument("--ddt", default=None, help="the fluid's ddt scheme instead of the case file's (Euler, backward)")
    ap.add_argument("--name", default="tube_dt", help="build/bench/<name>.json and .png")
    args = ap.parse_args(argv)
    dts = sorted(args.dts, reverse=True)
    ratios = {dts[i] / dts[i + 1] for i in range(len(dts) - 1)}
    if len(dts) < 3 or any(abs(r - 2.0) > 1e-9 for r in ratios):
        raise SystemExit(f"--dts: give at least three time steps, each half the one before (got {dts})")
    rows = [one_dt(dt, args.end, args.ddt) for dt in dts]
    s = study(rows)
    cols = ["dt", "windows", "iters_mean", "wall_s", "peak_ur_mid", "err_peak_ur_mid", "peak_time", "err_peak_time",
            "wave_speed", "err_wave_speed"]
    runner.print_table(rows, cols)
    for q, r in s["richardson"].items():
        print(f"{q}: observed order {r['order']:.3f} and Richardson {r['extrapolated']:.6g} from dt {r['dts']}; "
              f"finest three: order {r['finest_three_order']:.3f}; finer runs within "
              + (f"{r['finer_scatter']:.2%}" if r["finer_scatter"] is not None else "-") + " of it")
    ch = s["cheapest"]
    print(f"cheapest dt within {WITHIN:.0%} of the extrapolations: "
          + (f"{ch['dt']:g} ({ch['wall_s']:.1f} s)" if ch else "none"))
    rich = s["richardson"]
    out = {"dts": dts, "end_time": args.end, "ddt": args.ddt or "case.toml", "moens_korteweg": C_MK, "static_lame": UR_STATIC,
           "peak_ur_mid_extrapolated": rich["peak_ur_mid"]["extrapolated"],
           "observed_order_dt": rich["peak_ur_mid"]["order"],
           "peak_time_extrapolated": rich["peak_time"]["extrapolated"],
           "observed_order_dt_peak_time": rich["peak_time"]["order"],
           "wave_speed_extrapolated": rich["wave_speed"]["extrapolated"],
           "observed_order_dt_wave_speed": rich["wave_speed"]["order"],
           "richardson": rich,
           "cheapest_dt_within_3pct": ch["dt"] if ch else None, "cheapest_wall_s": ch["wall_s"] if ch else None,
           "rows": [{k: v for k, v in r.items() if k != "series"} for r in rows]}
    p = runner.write_json(args.name, out)
    plot(rows, out, bench_tools.BENCH / f"{args.name}.png")
    print(f"wrote {p}, {bench_tools.BENCH / (args.name + '.png')}")
    return 0


def plot(rows: list[dict], out: dict, path) -> None:
    fig, (a, b) = bench_tools.pyplot().subplots(1, 2, figsize=(11, 4))
    for r in rows:
        a.plot(r["series"]["time"] * 1e3, r["series"]["ur_mid"] * 1e3, label=f"dt {r['dt']:g}")
    a.axhline(UR_STATIC * 1e3, color="k", lw=0.5, ls="--", label="static Lame")
    a.set_xlabel("t [ms]")
    a.set_ylabel("u_r at mid-length [mm]")
    a.legend(fontsize=7)
    for q in ("peak_ur_mid", "peak_time", "wave_speed"):
        pts = [(r["wall_s"], r[f"err_{q}"]) for r in rows if r.get(f"err_{q}")]
        if pts:
            b.loglog(*zip(*pts), "o-", label=f"{q} vs Richardson")
    b.axhline(WITHIN, color="k", lw=0.5, ls="--")
    b.set_xlabel("wall time [s]")
    b.set_ylabel("relative error")
    b.legend(fontsize=7)
    b.grid(alpha=0.3, which="both")
    bench_tools.save_figure(fig, path)


if __name__ == "__main__":
    sys.exit(main())
