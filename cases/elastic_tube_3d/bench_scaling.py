"""Strong scaling of the coupled 3-D tube (cases/elastic_tube_3d/case.toml; issue 18 item 5):
the same windows with the fluid on 1 and 2 ranks (``[participants.fluid] n_procs``, a `simple`
split along the tube's axis) and the solid on 1 and 2 ranks (``[participants.solid] n_procs``,
solid_fenicsx/ranks.py), everything else as in the case file.

Per configuration: wall time per window (the mean of windows 2..N: window 1 includes the
solid's first factorisation and the fluid's first-step set-up) and the share of each part, from
the run's history (coupler/history.py: ``wall_time``, ``participant_time/<name>``,
``coupler_time`` per window, booked by coupler/schemes/clock.py as the coupler's process sees
it: a participant's time is the time its calls took, waits for its other process included).
The interface displacement of every window (``[run] record``, data.h5) is compared with the
all-serial run's, relative to its largest value, to show that each configuration solved the
same problem (the coupling stops at relative 1e-4, so an iteration more or less changes it at
about that level).

The machine's load (``os.getloadavg``) is recorded beside each run: on a shared machine these
are not quiet-machine timings.

    python -m cases.elastic_tube_3d.bench_scaling [--windows N]   (make bench-scaling)

Writes build/bench/scaling.json and prints the table.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import shutil
import time
from pathlib import Path

import h5py
import numpy as np

from cases import bench_tools, runner
from coupler.history import read

CASE = Path(__file__).with_name("case.toml")
CONFIGS = [(1, 1), (2, 1), (1, 2), (2, 2)]            # (fluid ranks, solid ranks)


def scene(fluid: int, solid: int, windows: int):
    """The tube's case file with these ranks, ``windows`` windows, the interface displacement
    recorded, and writes only at the end."""
    out = bench_tools.RUNS / "scaling" / f"fluid{fluid}_solid{solid}"
    shutil.rmtree(out, ignore_errors=True)
    over = {"run": {"write_interval": 10 ** 6, "record": ["Displacement"]},
            "participants": {"fluid": {"n_procs": fluid}, "solid": {"n_procs": solid}}}
    raw = bench_tools.scene(CASE, out, over)
    return out, bench_tools.scene(CASE, out, over, end=windows * raw.run.dt)


def shares(history: dict, skip: int = 1) -> dict:
    """Mean seconds per window (windows after the first ``skip``) and each part's share."""
    w = history["windows"]
    wall = np.asarray(w["wall_time"])[skip:]
    parts = {name: np.asarray(v)[skip:] for name, v in w["participant_time"].items()}
    coupler = np.asarray(w["coupler_time"])[skip:]
    total = float(wall.sum())
    row = {"s_per_window": float(wall.mean()), "s_per_window_all": float(np.asarray(w["wall_time"]).mean())}
    for name, v in parts.items():
        row[f"{name}_share"] = float(v.sum()) / total
    row["coupler_share"] = float(coupler.sum()) / total
    row["other_share"] = 1.0 - sum(v for k, v in row.items() if k.endswith("_share"))
    return row


def measure(fluid: int, solid: int, windows: int) -> dict:
    out, case = scene(fluid, solid, windows)
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    result = runner.run(case)
    elapsed = time.perf_counter() - t0
    history = read(result.history)
    with h5py.File(out / "data.h5", "r") as f:
        displacement = np.asarray(f["Displacement"])
    row = {"fluid_ranks": fluid, "solid_ranks": solid, "windows": len(result.iterations),
           "iterations_mean": result.iters_mean, "run_s": elapsed, "loop_s": result.loop_s,
           **shares(history), "load_before": load0[0], "load_after": os.getloadavg()[0],
           "_displacement": displacement}
    return row


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--windows", type=int, default=6)
    args = ap.parse_args(argv)
    rows = [measure(f, s, args.windows) for f, s in CONFIGS]
    ref = rows[0]["_displacement"]
    for r in rows:
        r["speedup"] = rows[0]["s_per_window"] / r["s_per_window"]
        d = r.pop("_displacement")
        r["displacement_vs_serial"] = float(np.abs(d - ref).max() / np.abs(ref).max())
    cols = ["fluid_ranks", "solid_ranks", "windows", "iterations_mean", "s_per_window", "speedup",
            "fluid_share", "solid_share", "coupler_share", "other_share", "displacement_vs_serial",
            "load_before", "load_after"]
    runner.print_table(rows, cols)
    data = {"case": str(CASE.relative_to(runner.ROOT)), "case_sha256": hashlib.sha256(CASE.read_bytes()).hexdigest(),
            "cpus": os.cpu_count(),
            "note": "a shared machine: the load average (1 min) is beside each run; not quiet-machine timings",
            "rows": rows}
    print(f"wrote {runner.write_json('scaling', data)}")
    return data


if __name__ == "__main__":
    main()
