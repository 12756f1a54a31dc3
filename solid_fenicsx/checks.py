"""`python -m solid_fenicsx.checks`: the solid's references, errors and costs side by side.

Writes build/checks/solid.json and prints a table. Cases (docs/references.md): layered Lame
cylinder (section 5; the two-layer check case and seed 001's three-layer wall, Eqs. 33-35),
Turek-Hron CSM1 and CSM3 (section 1), cost of a step / re-solve for the flap (section 4) and
the 3-D tube (section 2), serially and on 2 ranks (the venv's mpiexec).

Options: --quick (coarser, shorter: for a smoke run), --cost-only FILE (internal: the 2-rank
cost run writes its numbers to FILE).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

from .mpi import MPI

from . import benchmarks as bm
from .lame import lame_layers
from .materials import layer_moduli_report

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "build" / "checks" / "solid.json"


def _cost_pair(comm) -> dict:
    return {kind: bm.cost(kind, comm=comm) for kind in ("flap", "tube")}


def _np2_costs() -> dict:
    venv = ROOT / ".venv" / "bin"
    tmp = ROOT / "build" / "checks" / "solid_cost_np2.json"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    cmd = [str(venv / "mpiexec"), "-n", "2", str(venv / "python"), "-m", "solid_fenicsx.checks",
           "--cost-only", str(tmp)]
    subprocess.run(cmd, check=True, env=env, cwd=ROOT, timeout=1200)
    return json.loads(tmp.read_text())


def _lame(args) -> dict:
    """Layered Lame cylinder: the analytic two-layer check values, P2 convergence studies of the
    two-layer case and seed 001's three-layer wall, and the 3-D tube under inner pressure."""
    c2 = {k: v for k, v in bm.TWO_LAYER.items() if k != "ref"}
    an = lame_layers(c2["radii"], c2["E"], c2["nu"], c2["p"])
    ref = bm.TWO_LAYER["ref"]
    out = {"lame_analytic_check": {
        "p_interface": float(an.interface_pressures[0]), "p_interface_ref": ref["p_interface"],
        "sigma_theta_a": float(an.sigma_theta(c2["radii"][0])), "sigma_theta_a_ref": ref["sigma_theta_a"],
        "u_a": float(an.u_r(c2["radii"][0])), "u_a_ref": ref["u_a"]}}
    ns = (1, 2, 4) if args.quick else (2, 4, 8)
    studies = {"two_layer": bm.lame_study(c2, ns), "seed_three_layer_r010": bm.lame_study(bm.seed_three_layer(0.010), ns)}
    out["lame"] = studies
    out["lame_err"] = max(s["err"] for s in studies.values())
    out["lame_order"] = min(s["order"] for s in studies.values())
    ts = bm.tube_static()
    out["tube_static_ur_mm"], out["tube_static_err"] = ts["ur_mm"], ts["rel_err"]
    out["tube_static"] = ts
    return out


def _csm1(args) -> dict:
    c1 = bm.csm1(*((20, 2) if args.quick else (40, 4)))
    return {"csm1": c1, "csm1_ux_mm": c1["ux_mm"], "csm1_uy_mm": c1["uy_mm"]}


def _csm3(args) -> dict:
    c3 = bm.csm3(*((20, 2) if args.quick else (40, 4)), dt=0.005, periods=3.2 if args.quick else 10.2)
    c3.pop("series")
    return {"csm3": c3, "csm3_uy_mean_mm": c3["uy_mean_mm"], "csm3_uy_amp_mm": c3["uy_amp_mm"],
            "csm3_freq_hz": c3["freq_hz"], "csm3_energy_drift": c3["energy_drift"]}


def _flap_f1(args) -> dict:
    """First bending frequency of the flap, linear dynamics, both time schemes."""
    ff = {"newmark": bm.flap_frequency(),
          "generalized_alpha_rho0.8": bm.flap_frequency({"kind": "generalized_alpha", "rho_inf": 0.8})}
    return {"flap_f1": ff, "flap_f1_hz": ff["newmark"]["f1_hz"],
            "flap_f1_hz_genalpha": ff["generalized_alpha_rho0.8"]["f1_hz"]}


def _cost(args) -> dict:
    """Seconds per step and per re-solve, serially and (unless --no-np2) on 2 ranks."""
    out = {"cost": {"np1": _cost_pair(MPI.COMM_WORLD)}}
    runs = {"": out["cost"]["np1"]}
    if not args.no_np2:
        out["cost"]["np2"] = runs["_np2"] = _np2_costs()
    for suffix, cs in runs.items():
        for kind in ("flap", "tube"):
            out[f"step_s_{kind}{suffix}"] = cs[kind]["step_s"]
            out[f"resolve_s_{kind}{suffix}"] = cs[kind]["resolve_s"]
    return out


SECTIONS = (("lame", _lame), ("csm1", _csm1), ("csm3", _csm3), ("flap_f1", _flap_f1), ("cost", _cost))


def _rows(res: dict) -> list[tuple[str, str, str, str]]:
    """The printed table: quantity, computed, reference, seconds of its section."""
    lm, an, ts = res["layer_moduli"], res["lame_analytic_check"], res["tube_static"]
    c3, ff, timing = res["csm3"], res["flap_f1"], res["timing_s"]
    rows = [
        ("layer moduli r=0.010 E_i / E_m [MPa]", f"{lm['r=0.010']['E_i']/1e6:.6f} / {lm['r=0.010']['E_m']/1e6:.6f}", "2.984140 / 8.952421", ""),
        ("layer moduli r=0.012 E_i / E_m [MPa]", f"{lm['r=0.012']['E_i']/1e6:.6f} / {lm['r=0.012']['E_m']/1e6:.6f}", "2.979549 / 8.938646", ""),
        ("Lame 2-layer analytic p_i [Pa]", f"{an['p_interface']:.3f}", f"{an['p_interface_ref']}", ""),
        ("Lame 2-layer analytic sigma_t(a) [Pa]", f"{an['sigma_theta_a']:.1f}", f"{an['sigma_theta_a_ref']}", ""),
        ("Lame 2-layer analytic u(a) [m]", f"{an['u_a']:.4e}", f"{an['u_a_ref']}", ""),
        ("lame_err (finest, worst)", f"{res['lame_err']:.3e}", "-", f"{timing['lame']:.1f} s"),
        ("lame_order (observed, worst)", f"{res['lame_order']:.2f}", "P2: ~3", ""),
        ("tube_static_ur_mm (3-D, Q2)", f"{ts['ur_mm']:.5f}", f"{ts['ref_mm']:.5f} (Lame)", ""),
        ("csm1_ux_mm", f"{res['csm1_ux_mm']:.3f}", "-7.187 (1 %)", f"{timing['csm1']:.1f} s"),
        ("csm1_uy_mm", f"{res['csm1_uy_mm']:.2f}", "-66.10 (1 %)", ""),
        ("csm3_uy_mean_mm", f"{res['csm3_uy_mean_mm']:.3f}", "-63.607 (2 %)", f"{timing['csm3']:.1f} s"),
        ("csm3_uy_amp_mm", f"{res['csm3_uy_amp_mm']:.3f}", "65.160 (2 %)", ""),
        ("csm3_freq_hz", f"{res['csm3_freq_hz']:.4f}", "1.0995 (2 %)", ""),
        ("csm3 ux mean / amp [mm] (extra)", f"{c3['ux_mean_mm']:.3f} / {c3['ux_amp_mm']:.3f}", "-14.305 / 14.305", ""),
        ("csm3_energy_drift", f"{res['csm3_energy_drift']:.2e}", "small", ""),
        ("flap_f1_hz (Newmark / gen-alpha 0.8)", f"{res['flap_f1_hz']:.4f} / {res['flap_f1_hz_genalpha']:.4f}",
         f"{ff['newmark']['f1_euler_bernoulli_hz']:.4f} (E-B, ~1 % high)", f"{timing['flap_f1']:.1f} s"),
    ]
    for k in ("flap", "tube"):
        for what in ("step_s", "resolve_s"):
            v1 = res[f"{what}_{k}"]
            v2 = res.get(f"{what}_{k}_np2")
            rows.append((f"{what}_{k} (np1 / np2)", f"{v1:.4f} / {v2:.4f}" if v2 is not None else f"{v1:.4f}",
                         f"{res['cost']['np1'][k]['ndofs']} dofs", ""))
    return rows


def _print_table(rows) -> None:
    w = max(len(r[0]) for r in rows)
    print(f"{'quantity':<{w}}  {'computed':>24}  {'reference':>22}  time")
    for r in rows:
        print(f"{r[0]:<{w}}  {r[1]:>24}  {r[2]:>22}  {r[3]}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m solid_fenicsx.checks")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--cost-only", default=None)
    ap.add_argument("--no-np2", action="store_true")
    args = ap.parse_args(argv)
    comm = MPI.COMM_WORLD
    if args.cost_only:
        res = _cost_pair(comm)
        if comm.rank == 0:
            Path(args.cost_only).write_text(json.dumps(res, indent=1))
        return 0
    if comm.size > 1:
        print("run the checks serially; they start their own 2-rank part")
        return 2
    t_all = time.perf_counter()
    res: dict = {"layer_moduli": layer_moduli_report()}   # seed 001, Eqs. 33-35
    timing: dict = {}
    for name, run in SECTIONS:
        t0 = time.perf_counter()
        res.update(run(args))
        timing[name] = time.perf_counter() - t0
    timing["total"] = time.perf_counter() - t_all
    res["timing_s"] = timing
    res["quick"] = bool(args.quick)
    _print_table(_rows(res))
    print(f"total {timing['total']:.1f} s")
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(res, indent=1, default=float))
    print(f"wrote {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
