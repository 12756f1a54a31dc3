"""`make stress-flap`: numerical stability of the coupling on the flap, the solid density
lowered from 3000 (the case) to 42 and 1 (ever stronger added mass), for serial-explicit
(the arch paper's loose coupling), Aitken (serial-implicit), IQN-ILS (parallel-implicit, the
flap as lead in the first iteration, displacement and force measured) and the case file's
one-solve coupling (serial-implicit IQN-ILS with the flap as lead: one fluid solve per window
where the flap allows it, ordinary iterations where it does not). Where both converge, the
one-solve tip history is compared with the IQN-ILS one (``one_solve_vs_iqn_ils_tip_max``, m).

A run that diverges (non-finite data, a solver crash, an inverted or unacceptable cell caught
by the fsiMeshQuality guard before the flow solve, or max iterations) stops with the reason;
the fluid then writes the last accepted window (the adapter rolls back to it). Writes
build/bench/stress_flap.json and prints a table.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from cases import bench_tools, runner
from coupler.schemes.base import CouplingError

from .bench import PARALLEL, fluid_solves_per_window

HERE = Path(__file__).resolve().parent
SCHEMES = {
    "serial-explicit": {"scheme": "serial-explicit", "acceleration": None, "lead": None},
    "aitken": {"scheme": "serial-implicit", "lead": None,
               "acceleration": runner.Replace({"type": "aitken", "initial_relaxation": 0.1})},
    "iqn-ils": PARALLEL,
    "one-solve": {},                                      # the case file's coupling
}
QUALITY = {"min_volume_ratio": 0.05, "max_non_orthogonality": 85.0}


def run_one(rho: float, name: str, end: float) -> dict:
    out = bench_tools.RUNS / f"stress_flap_rho{rho:g}_{name}"
    # write every accepted window: a solver stopped by the mesh guard keeps the last good one
    over = {"run": {"record": [], "write_interval": 1},
            "coupling": SCHEMES[name],
            "participants": {"fluid": {"generator_params": {"mesh_quality": QUALITY}},
                             "solid": {"materials": {"1": {"rho": rho}}}}}
    case = bench_tools.scene(HERE / "case.toml", out, over, end=end)
    row = {"rho_s": rho, "coupling": name, "windows": case.run.windows}
    try:
        res = runner.run(case)
        row.update(status="converged", iters_mean=res.iters_mean, iters_max=res.iters_max, wall_s=res.wall_s,
                   fluid_solves_per_window=fluid_solves_per_window(res.history))
    except CouplingError as exc:
        lines = [ln for ln in str(exc).splitlines() if ln.strip()]
        row.update(status="diverged", reason=lines[0][:300],
                   detail=[ln for ln in lines if "FOAM FATAL" in ln or "guard" in ln or "inverted" in ln][:3])
    tip = runner.read_csv(out / "watch_tip.csv") if (out / "watch_tip.csv").stat().st_size > 30 else None
    if tip is not None and len(tip["time"]):
        row["windows_done"] = int(len(tip["time"]))
        row["final_tip_dx"] = float(tip["tip_x"][-1])
        row["max_abs_tip_dx"] = float(np.max(np.abs(tip["tip_x"])))
    written = sorted(float(p.name) for p in (out / "fluid").iterdir()
                     if p.is_dir() and p.name.replace(".", "").isdigit() and p.name != "0")
    row["last_fluid_time_on_disk"] = written[-1] if written else None
    return row


def one_solve_vs_iqn_ils(rows: list[dict], rho: float) -> float | None:
    """Largest |tip x| difference (m) of the one-solve run from the IQN-ILS run at ``rho``, when
    both converged."""
    ok = {r["coupling"] for r in rows if r["rho_s"] == rho and r.get("status") == "converged"}
    if not {"one-solve", "iqn-ils"} <= ok:
        return None
    tips = [runner.read_csv(bench_tools.RUNS / f"stress_flap_rho{rho:g}_{n}" / "watch_tip.csv")["tip_x"]
            for n in ("one-solve", "iqn-ils")]
    return float(np.max(np.abs(tips[0] - tips[1])))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--end", type=float, default=1.0)
    ap.add_argument("--rho", type=float, nargs="+", default=[3000.0, 42.0, 1.0])
    ap.add_argument("--schemes", nargs="+", default=list(SCHEMES))
    args = ap.parse_args(argv)
    rows = []
    for rho in args.rho:
        for name in args.schemes:
            print(f"-- rho_s {rho:g}, {name}", flush=True)
            rows.append(run_one(rho, name, args.end))
            print("   ", rows[-1].get("status"), rows[-1].get("reason", ""), flush=True)
    runner.print_table(rows, ["rho_s", "coupling", "status", "windows", "windows_done", "iters_mean",
                              "iters_max", "fluid_solves_per_window", "final_tip_dx", "last_fluid_time_on_disk"])
    diffs = {f"{rho:g}": one_solve_vs_iqn_ils(rows, rho) for rho in args.rho}
    for rho, d in diffs.items():
        print(f"rho_s {rho}: one-solve tip history within {d:.2e} m of IQN-ILS" if d is not None
              else f"rho_s {rho}: not compared (a run did not converge or did not run)")
    p = runner.write_json("stress_flap", {"end_time": args.end, "quality_thresholds": QUALITY, "rows": rows,
                                          "one_solve_vs_iqn_ils_tip_max": diffs})
    print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
