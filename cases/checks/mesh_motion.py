"""`make check-mesh-motion`: how far each mesh-motion setting can bend the perpendicular flap's
fluid mesh (cases/perpendicular_flap/mesh.py, 2790 cells) before the first inverted or
unacceptable cell, and the mesh-quality guard stopping a coupled pimpleFoam run on a deliberately
distorted mesh. Real OpenFOAM runs (moveMesh, pimpleFoam); writes build/checks/mesh_motion.json.

  max_tip_deflection   method -> largest prescribed tip deflection (m) with an acceptable mesh:
                       the flap follows d_x = tip * y^2 (fsiBendingDisplacement), tip raised by
                       STEP per moveMesh step; acceptable = no cell with V <= 0, cell
                       determinant >= 0.001, non-orthogonality <= 80 deg, skewness <= 4 (the
                       fsiMeshQuality function object stops moveMesh at the first breach)
  guard_triggered      pimpleFoam + fsiSocketCoupler, distortion-stiffened motion, window 3 gets a displacement
                       that folds the flap: fsiMeshQuality aborts right after the motion, before
                       the flow solve, the Python guard names the window and the worst cell, and
                       window 2 is the last one on disk, NaN-free
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from cases.perpendicular_flap import mesh as flap_mesh
from cases.perpendicular_flap.fluid_case import flap_fluid_case, write_flap_fluid
from coupler.participant import ParticipantError, Window
from fluid_openfoam.foam_fields import time_dirs
from fluid_openfoam.participant import OpenFOAMParticipant
from mesh_motion import settings
from mesh_motion.guard import MeshQualityError, MeshQualityGuard
from mesh_motion.movemesh import Bending, push

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "build" / "checks"
RUNS = ROOT / "build" / "runs" / "check_mesh_motion"
STEP = 0.01          # m of tip deflection per moveMesh step
MAX_TIP = 3.0        # the channel is 3 m wide on either side of the flap
QUALITY = settings.Quality(min_determinant=0.001, max_non_orthogonality=80.0, max_skewness=4.0)

METHODS = {
    "uniform": {"method": "uniform"},
    "inverseDistance": {"method": "inverseDistance", "patches": ["flap"]},
    **{f"stiffened_n{n}": {"method": "distortionStiffened", "n": n} for n in (0, 1, 2, 3)},
}
EXTRA = {
    "quadraticInverseDistance": {"method": "quadraticInverseDistance", "patches": ["flap"]},
    "stiffened_n2_laplacian": {"method": "distortionStiffened", "n": 2, "solver": "laplacian"},
    "stiffened_n2_volume": {"method": "distortionStiffened", "n": 2, "measure": "volume"},
    "stiffened_n2_inverseDistance": {"method": "distortionStiffened", "n": 2, "base": "inverseDistance", "patches": ["flap"]},
    "stiffened_n5": {"method": "distortionStiffened", "n": 5},
}


def boundary() -> dict[str, str]:
    return {n: ("empty" if r == "empty" else "fixed") for n, r in flap_mesh.PATCHES.items()}


def push_all(mesh: Path, methods: dict) -> dict:
    out = {}
    for key, sec in methods.items():
        spec = settings.parse(sec, f"{__name__}:{key}", mesh_patches=flap_mesh.PATCHES)
        r = push(mesh, RUNS / key, boundary(), settings.motion_dict(spec), QUALITY,
                 Bending("flap", STEP, int(round(MAX_TIP / STEP))))
        bad = r.first_bad
        last_ok = [row for row in r.rows if bad is None or row["time"] < bad["time"]]
        out[key] = {"max_tip": round(r.max_tip, 6), "limit": "; ".join(r.reasons) or "none",
                    "diffusivity": settings.diffusivity(spec), "solver": settings.SOLVERS[spec.solver],
                    "at_limit": ({k: last_ok[-1][k] for k in ("minVolRatio", "minDet", "maxNonOrtho", "maxSkew")}
                                 if last_ok else None),
                    "first_bad_cell_centre": ([bad["noX"], bad["noY"]] if bad else None),
                    "wall_s": round(r.wall_s, 2)}
    return out


def _fields_finite(d: Path) -> bool:
    for f in ("U", "p"):
        if (d / f).exists():
            txt = (d / f).read_text().lower()
            if "nan" in txt or "inf " in txt:
                return False
    return True


def fold(x0: np.ndarray) -> np.ndarray:
    """A deliberately bad flap displacement: the tip pushed down through the base."""
    d = np.zeros_like(x0)
    d[:, 1] = -1.5 * np.clip(x0[:, 1], 0, 1) ** 2
    return d


def bend(x0: np.ndarray, tip: float) -> np.ndarray:
    d = np.zeros_like(x0)
    d[:, 0] = tip * np.clip(x0[:, 1], 0, 1) ** 2
    return d


def guarded_run(abort: bool) -> dict:
    """Three windows of the coupled fluid: two gentle bends, then :func:`fold`."""
    motion = settings.from_section({"method": "distortionStiffened", "n": 2}, "check", flap_mesh.PATCHES)
    case = flap_fluid_case(dt=0.01, end_time=1.0, motion=motion,
                           extra_functions={"meshQuality": settings.quality_function(QUALITY, abort=abort)})
    d = write_flap_fluid(case, RUNS / ("guard" if abort else "unguarded"))
    guard = MeshQualityGuard(d, QUALITY)
    p = OpenFOAMParticipant(d, two_d=True)
    res = {"caught": False, "message": "", "window": None, "forces_finite": True, "solver_error": ""}
    t0 = time.perf_counter()
    try:
        x0 = p.start()["fluid-points"].points
        for n in (1, 2, 3):
            w = Window(n, (n - 1) * 0.01, 0.01, write=True)
            disp = bend(x0, 0.02 * n) if n < 3 else fold(x0)
            try:
                p.solve_begin(w, {"Displacement": disp})
                out = p.solve_end()
                res["forces_finite"] = bool(np.isfinite(out["Force"]).all())
            except ParticipantError as exc:
                res["solver_error"] = str(exc).splitlines()[0][:200]
            try:
                res["metrics"] = guard.check(n)
            except MeshQualityError as exc:
                res.update(caught=True, message=str(exc), window=exc.window)
                break
            if res["solver_error"]:
                break
            p.accept(w)
    finally:
        try:
            p.abort("check-mesh-motion: done")
        except Exception:
            pass
    dirs = [t for t in time_dirs(d) if float(t.name) > 0]
    res["last_time_on_disk"] = float(dirs[-1].name) if dirs else 0.0
    res["on_disk_finite"] = all(_fields_finite(t) for t in dirs)
    log = (d / "log.pimpleFoam").read_text() if (d / "log.pimpleFoam").exists() else ""
    tail = log.split("Time = 0.03")[-1] if "Time = 0.03" in log else ""
    res["flow_solved_on_bad_mesh"] = "Solving for Ux" in tail
    res["nan_in_log"] = "nan" in tail.lower()
    res["wall_s"] = round(time.perf_counter() - t0, 2)
    return res


def main() -> dict:
    OUT.mkdir(parents=True, exist_ok=True)
    RUNS.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    mesh = write_flap_fluid(flap_fluid_case(), RUNS / "mesh", 1)
    main_rows = push_all(mesh, METHODS)
    extra_rows = push_all(mesh, EXTRA)
    guarded = guarded_run(abort=True)
    unguarded = guarded_run(abort=False)
    guard_ok = bool(guarded["caught"] and guarded["window"] == 3 and not guarded["flow_solved_on_bad_mesh"]
                    and guarded["on_disk_finite"] and math.isclose(guarded["last_time_on_disk"], 0.02))
    result = {
        "max_tip_deflection": {k: v["max_tip"] for k, v in main_rows.items()},
        "max_tip_deflection_extra": {k: v["max_tip"] for k, v in extra_rows.items()},
        "details": {**main_rows, **extra_rows},
        "step_m": STEP, "thresholds": QUALITY.__dict__, "mesh_cells": flap_mesh.cell_count(1),
        "stiffened_beats_uniform": main_rows["stiffened_n2"]["max_tip"] > main_rows["uniform"]["max_tip"],
        "guard_triggered": guard_ok,
        "guard": guarded,
        "unguarded": unguarded,
        "wall_s": round(time.perf_counter() - t0, 1),
    }
    (OUT / "mesh_motion.json").write_text(json.dumps(result, indent=2))

    print(f"flap fluid mesh ({result['mesh_cells']} cells), tip raised by {STEP} m per moveMesh step;"
          f" acceptable: no V<=0, det>={QUALITY.min_determinant}, non-ortho<={QUALITY.max_non_orthogonality},"
          f" skew<={QUALITY.max_skewness}")
    print(f"{'method':26s} {'max tip [m]':>11s} {'minV/V0':>8s} {'nonOrtho':>8s} {'skew':>6s} {'s':>5s}  limit")
    for k, v in {**main_rows, **extra_rows}.items():
        a = v["at_limit"] or {"minVolRatio": float("nan"), "maxNonOrtho": float("nan"), "maxSkew": float("nan")}
        print(f"{k:26s} {v['max_tip']:11.3f} {a['minVolRatio']:8.3f} {a['maxNonOrtho']:8.1f} "
              f"{a['maxSkew']:6.2f} {v['wall_s']:5.1f}  {v['limit']}")
    print(f"guard_triggered: {guard_ok}  ({guarded['message'][:160]}...)")
    print(f"  last window on disk t = {guarded['last_time_on_disk']}, fields finite: {guarded['on_disk_finite']},"
          f" flow solved on the bad mesh: {guarded['flow_solved_on_bad_mesh']}")
    print(f"without the abort: solver error {unguarded['solver_error']!r}, forces finite "
          f"{unguarded['forces_finite']}, NaN in log {unguarded['nan_in_log']}")
    print(f"wrote {OUT / 'mesh_motion.json'} in {result['wall_s']} s")
    return result


if __name__ == "__main__":
    main()
