"""`make check-fluid`: the OpenFOAM side under the coupler's control, measured on real
pimpleFoam runs of the flap's fluid case (docs/references.md section 4). Writes
build/checks/fluid.json and prints a table.

  prescribed_motion_max_err   the flap patch driven by a known displacement history moves
                              exactly (patch points vs points0 + d, every window)
  rollback_*_max_abs_diff     every window solved 3 times (2 deliberately wrong
                              displacements, then the right one) vs single passes: largest
                              difference in the written U, p, phi and mesh points (Euler, backward;
                              PCG on p, and _gamg, and the solver settings of
                              check_rollback_settings: _smooth, _reltol, _..._consistent)
  parallel_force_rel_diff     2 ranks vs serial, total interface force, every window
  crash_detect_s              pimpleFoam killed mid-window: seconds until the participant raises
  bad_patch_error             the message for a misspelt patch, raised before any time step
  exchange_ms_1e4/_1e5        socket round trip (displacements in, forces out) for 1e4 / 1e5
                              interface points, median of repeats
  exchange_fraction           that round trip's share of one fluid time step on the flap case
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from pathlib import Path

import numpy as np

from cases.perpendicular_flap.fluid_case import flap_fluid_case, motion_settings, write_flap_fluid
from coupler.participant import ParticipantError, Window
from fluid_openfoam.box_case import write_box_case
from fluid_openfoam.foam_fields import max_abs_diff, time_dirs
from fluid_openfoam.participant import OpenFOAMParticipant

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "build" / "checks"
RUNS = ROOT / "build" / "runs" / "check_fluid"
DT = 0.01


def bend(points0: np.ndarray, t: float, amp: float = 0.05) -> np.ndarray:
    """A known flap motion: tip x-displacement amp*sin(2 pi t / 0.1), quadratic along the flap."""
    d = np.zeros_like(points0)
    d[:, 0] = amp * np.sin(2 * np.pi * t / 0.1) * np.clip(points0[:, 1], 0, 1) ** 2
    return d


def drive(p: OpenFOAMParticipant, n_windows: int, repeats: int = 1, write: bool = True,
          positions: bool = False) -> dict:
    """Run ``n_windows`` windows with the :func:`bend` history. With ``repeats`` > 1 each window
    is first solved ``repeats - 1`` times with wrong displacements and rolled back."""
    meshes = p.start()
    x0 = meshes[f"{p.name}-points"].points
    forces, errs, steps = [], [], []
    for n in range(1, n_windows + 1):
        w = Window(n, (n - 1) * DT, DT, write=write)
        p.save_state()
        for k in range(repeats):
            right = bend(x0, n * DT)
            wrong = (1.7 - 0.6 * k) * right + 0.003 * np.sin(7 * x0 + k)
            wrong[:, 2] = 0
            t0 = time.perf_counter()
            p.solve_begin(w, {"Displacement": right if k == repeats - 1 else wrong})
            out = p.solve_end()
            steps.append(time.perf_counter() - t0)
            if k < repeats - 1:
                p.restore_state()
        forces.append(out["Force"].sum(axis=0))
        if positions:
            errs.append(float(np.abs(p.positions() - (x0 + bend(x0, n * DT))).max()))
        p.accept(w)
    p.finish()
    return {"forces": np.array(forces), "errs": errs, "step_s": steps}


def case_dir(tag: str) -> Path:
    return RUNS / tag


def check_prescribed(n_windows: int = 10) -> dict:
    d = write_flap_fluid(flap_fluid_case(dt=DT, end_time=1.0), case_dir("prescribed"))
    r = drive(OpenFOAMParticipant(d, two_d=True), n_windows, positions=True)
    return {"prescribed_motion_max_err": max(r["errs"]),
            "prescribed_motion_force_per_window": r["forces"][:, :2].tolist(),
            "flap_step_s_median": float(np.median(r["step_s"]))}


def compare_runs(a: Path, b: Path) -> float:
    worst = 0.0
    ta, tb = time_dirs(a), time_dirs(b)
    if [t.name for t in ta] != [t.name for t in tb] or not ta:
        return float("inf")
    for da, db in zip(ta, tb):
        for f in ("U", "p", "phi", "polyMesh/points"):
            worst = max(worst, max_abs_diff(da / f, db / f))
    return worst


# solver settings (the case file's [participants.fluid.solvers] tables) whose rollback is checked
SMOOTH = {"U": {"solver": "smoothSolver", "smoother": "symGaussSeidel", "tolerance": 1e-6, "rel_tol": 1e-4},
          "cellDisplacement": {"solver": "smoothSolver", "smoother": "symGaussSeidel", "tolerance": 1e-6,
                               "rel_tol": 1e-4, "min_iter": 2}}
REL_TOL = {"p": {"rel_tol": 1e-3}, "pFinal": {"rel_tol": 0.0}}


def check_rollback(ddt: str, n_windows: int = 6, p_solver: str = "PCG", solvers: dict | None = None,
                   consistent: bool | None = None, tag: str = "") -> float:
    """Single passes vs every window solved three times. With p_solver="GAMG" the repeats
    differ at the level of the pressure tolerance even without the agglomeration cache: v1912's
    GAMG carries something from one solve to the next that the rollback cannot reach (measured:
    the same pcorr system from the same start took 35 iterations in one run and 21 in the
    other); the checkpoint itself is exact, shown with PCG. ``solvers`` / ``consistent``: the
    case file's solver settings (fluid_openfoam/solver_settings.py) over the flap's."""
    kw = dict(dt=DT, end_time=1.0, ddt=ddt, p_solver=p_solver, solvers=solvers or {}, consistent=consistent)
    once = write_flap_fluid(flap_fluid_case(**kw), case_dir(f"once_{ddt}{tag}"))
    drive(OpenFOAMParticipant(once, two_d=True), n_windows)
    thrice = write_flap_fluid(flap_fluid_case(**kw), case_dir(f"thrice_{ddt}{tag}"))
    drive(OpenFOAMParticipant(thrice, two_d=True), n_windows, repeats=3)
    return compare_runs(once, thrice)


def check_rollback_settings() -> dict:
    """The rollback with the solver settings a case file may choose: smoothSolver /
    symGaussSeidel for U and the motion (minIter 2), relTol 1e-3 on p (pFinal 0), both with
    PIMPLE consistent, and relTol with GAMG."""
    return {
        "rollback_euler_max_abs_diff_smooth": check_rollback("Euler", solvers=SMOOTH, tag="_smooth"),
        "rollback_euler_max_abs_diff_reltol": check_rollback("Euler", solvers=REL_TOL, tag="_reltol"),
        "rollback_euler_max_abs_diff_smooth_reltol_consistent": check_rollback(
            "Euler", solvers={**SMOOTH, **REL_TOL}, consistent=True, tag="_all"),
        "rollback_backward_max_abs_diff_smooth_reltol_consistent": check_rollback(
            "backward", solvers={**SMOOTH, **REL_TOL}, consistent=True, tag="_all"),
        "rollback_euler_max_abs_diff_gamg_reltol": check_rollback("Euler", p_solver="GAMG", solvers=REL_TOL,
                                                                  tag="_gamg_reltol"),
    }


# deterministic solvers: a repeated window is bit-identical (GAMG with relTol is not)
EXACT_SETTINGS = ("rollback_euler_max_abs_diff_smooth", "rollback_euler_max_abs_diff_reltol",
                  "rollback_euler_max_abs_diff_smooth_reltol_consistent",
                  "rollback_backward_max_abs_diff_smooth_reltol_consistent")


def check_parallel(diffusivity: str, n_windows: int = 5) -> float:
    """Serial vs 2 ranks with tight solver tolerances. With a uniform motion diffusivity the
    moved meshes agree to round-off; with inverseDistance the wall distance itself is computed
    differently across processor boundaries (measured: 3.8e-6 in the force, unchanged from
    minIter 200 to 1000 on the motion solver, so it is not under-convergence)."""
    totals = {}
    for n in (1, 2):
        case = flap_fluid_case(dt=DT, end_time=1.0, n_procs=n, tight=True, motion=motion_settings(diffusivity))
        d = write_flap_fluid(case, case_dir(f"np{n}"))
        totals[n] = drive(OpenFOAMParticipant(d, two_d=True, n_procs=n), n_windows, write=False)["forces"]
    return float(np.max(np.linalg.norm(totals[2] - totals[1], axis=1) / np.linalg.norm(totals[1], axis=1)))


def check_crash() -> float:
    d = write_flap_fluid(flap_fluid_case(dt=DT, end_time=1.0, n_correctors=50), case_dir("crash"))
    p = OpenFOAMParticipant(d, two_d=True)
    x0 = p.start()["fluid-points"].points
    for n in (1, 2):
        w = Window(n, (n - 1) * DT, DT)
        p.solve_begin(w, {"Displacement": bend(x0, n * DT)})
        p.solve_end()
        p.accept(w)
    p.solve_begin(Window(3, 2 * DT, DT), {"Displacement": bend(x0, 3 * DT)})
    time.sleep(0.05)
    os.kill(p.proc.pid, signal.SIGKILL)
    t0 = time.perf_counter()
    try:
        p.solve_end()
    except ParticipantError:
        return time.perf_counter() - t0
    return float("inf")


def check_bad_patch() -> str:
    d = write_flap_fluid(flap_fluid_case(dt=DT, end_time=1.0), case_dir("bad_patch"))
    cd = d / "system" / "controlDict"
    cd.write_text(cd.read_text().replace("patches         (flap);", "patches         (flapp);"))
    p = OpenFOAMParticipant(d, two_d=True)
    try:
        p.start()
    except ParticipantError as exc:
        return str(exc).splitlines()[0]
    p.abort("unexpected")
    return "NO ERROR RAISED"


def exchange_round_trip(p: OpenFOAMParticipant, n_points: int, repeats: int) -> float:
    disp = np.zeros((n_points, 3))
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        p.exchange(disp)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def check_exchange(flap_step_s: float) -> dict:
    out = {}
    for tag, n in (("1e4", 99), ("1e5", 315)):
        d = write_box_case(case_dir(f"box_{tag}"), n, n)
        p = OpenFOAMParticipant(d, moving=False)
        meshes = p.start()
        npts = meshes["fluid-points"].size
        out[f"exchange_ms_{tag}"] = 1e3 * exchange_round_trip(p, npts, 20)
        out[f"exchange_points_{tag}"] = npts
        p.finish()
    d = write_flap_fluid(flap_fluid_case(dt=DT, end_time=1.0), case_dir("exchange_flap"))
    p = OpenFOAMParticipant(d, two_d=True)
    npts = p.start()["fluid-points"].size
    rt = exchange_round_trip(p, npts, 50)
    p.finish()
    out["exchange_ms_flap"] = 1e3 * rt
    out["exchange_fraction"] = rt / flap_step_s
    return out


def main() -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    res: dict = {}
    t0 = time.perf_counter()
    res.update(check_prescribed())
    res["rollback_euler_max_abs_diff"] = check_rollback("Euler")
    res["rollback_backward_max_abs_diff"] = check_rollback("backward")
    res["rollback_euler_max_abs_diff_gamg"] = check_rollback("Euler", p_solver="GAMG")
    res.update(check_rollback_settings())
    res["parallel_force_rel_diff"] = check_parallel("uniform")
    res["parallel_force_rel_diff_inverseDistance"] = check_parallel("quadratic inverseDistance (flap)")
    res["crash_detect_s"] = check_crash()
    res["bad_patch_error"] = check_bad_patch()
    res.update(check_exchange(res["flap_step_s_median"]))
    res["wall_s"] = time.perf_counter() - t0
    (OUT / "fluid.json").write_text(json.dumps(res, indent=2))
    goals = {"prescribed_motion_max_err": "<= 1e-9", "rollback_euler_max_abs_diff": "== 0.0",
             "rollback_backward_max_abs_diff": "== 0.0", "parallel_force_rel_diff": "<= 1e-8",
             "crash_detect_s": "<= 5", "exchange_fraction": "< 0.02",
             **{k: "== 0.0" for k in EXACT_SETTINGS}}
    print(f"{'check':56s} {'value':>14s}  goal")
    for k, v in res.items():
        if k == "prescribed_motion_force_per_window":
            continue
        val = f"{v:14.4g}" if isinstance(v, float) else f"{v!s:>14}"
        print(f"{k:56s} {val}  {goals.get(k, '')}")
    print(f"wrote {OUT / 'fluid.json'}")
    ok = (res["prescribed_motion_max_err"] <= 1e-9 and res["rollback_euler_max_abs_diff"] == 0.0
          and res["rollback_backward_max_abs_diff"] == 0.0 and res["parallel_force_rel_diff"] <= 1e-8
          and res["crash_detect_s"] <= 5 and "flapp" in res["bad_patch_error"]
          and all(res[k] == 0.0 for k in EXACT_SETTINGS))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
