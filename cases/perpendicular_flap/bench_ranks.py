"""The flap with the fluid on 2 ranks against serial (issue 18 item 5): what a decomposition
changes in the tip history, and why. Writes build/bench/flap_ranks.json and prints a table.

A decomposition changes (i) the order of the sums in every reduction (round-off) and (ii) the
preconditioners (DIC / DILU act per subdomain), so the linear iterates differ and only the
converged solutions agree, to the solver tolerance; (iii) with a distance-weighted motion
diffusivity the wall distance is computed differently across processor boundaries (measured
by make check-fluid: 3.8e-6 in the force, unchanged from minIter 200 to 1000, so not
under-convergence). Four settings separate these, each run serial and on 2 ranks for
``WINDOWS`` windows:

  case       the case file as it is (inverseDistance diffusivity, relTol on p, U and the motion)
  uniform    the case file with a uniform diffusivity
  tight      inverseDistance, every solve to 1e-14 absolute, the coupling to 1e-10 relative
  both       uniform and tight (what tests/test_parallel_coupled.py asserts to 1e-8)

    python -m cases.perpendicular_flap.bench_ranks       (part of make bench-scaling)
"""

from __future__ import annotations

import os
import shutil
import time
from pathlib import Path

import numpy as np

from cases import bench_tools, runner

CASE = Path(__file__).with_name("case.toml")
WINDOWS = 5
TIGHT = {"solver": "PCG", "preconditioner": "DIC", "tolerance": 1e-14, "rel_tol": 0.0}


def overrides(fluid_ranks: int = 1, solid_ranks: int = 1, uniform: bool = True, tight: bool = True) -> dict:
    """The flap's case file with these ranks; ``uniform``: a uniform motion diffusivity;
    ``tight``: every linear solve to 1e-14 absolute and the coupling to 1e-10 relative."""
    fluid: dict = {"n_procs": fluid_ranks}
    over: dict = {"run": {"write_interval": 100}, "participants": {"fluid": fluid}}
    if solid_ranks != 1:
        over["participants"]["solid"] = {"n_procs": solid_ranks}
    if uniform:
        fluid["generator_params"] = {"diffusivity": "uniform"}
    if tight:
        fluid["solvers"] = runner.Replace({
            "p": TIGHT, "cellDisplacement": dict(TIGHT, min_iter=1),
            "U": {"solver": "PBiCGStab", "preconditioner": "DILU", "tolerance": 1e-14, "rel_tol": 0.0}})
        over["coupling"] = {"max_iterations": 60,
                            "convergence": [{"type": "relative", "data": "Displacement", "limit": 1e-10}]}
    return over


def run(out: Path, over: dict, windows: int = WINDOWS) -> tuple[np.ndarray, list[int], float]:
    """The tip's (x, y) displacement per window, the iterations per window, the run's seconds."""
    shutil.rmtree(out, ignore_errors=True)
    t0 = time.perf_counter()
    result = runner.run(bench_tools.scene(CASE, out, over, end=0.01 * windows))
    tip = runner.read_csv(Path(out) / "watch_tip.csv")
    return np.column_stack([tip["tip_x"], tip["tip_y"]]), result.iterations, time.perf_counter() - t0


def relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


def main() -> dict:
    settings = {"case": (False, False), "uniform": (True, False), "tight": (False, True), "both": (True, True)}
    rows = []
    for name, (uniform, tight) in settings.items():
        base = bench_tools.RUNS / "flap_ranks" / name
        tip1, it1, s1 = run(base / "serial", overrides(1, 1, uniform, tight))
        load = os.getloadavg()[0]
        tip2, it2, s2 = run(base / "fluid2", overrides(2, 1, uniform, tight))
        rows.append({"setting": name, "windows": len(it1), "iterations_serial": sum(it1),
                     "iterations_2_ranks": sum(it2), "tip_rel_diff": relative(tip2, tip1),
                     "serial_s": s1, "two_ranks_s": s2, "load": load})
    runner.print_table(rows, ["setting", "windows", "iterations_serial", "iterations_2_ranks", "tip_rel_diff",
                              "serial_s", "two_ranks_s", "load"])
    data = {"case": str(CASE.relative_to(runner.ROOT)), "rows": rows}
    print(f"wrote {runner.write_json('flap_ranks', data)}")
    return data


if __name__ == "__main__":
    main()
