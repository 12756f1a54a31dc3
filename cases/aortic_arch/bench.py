"""`make bench-arch` / `make bench-arch-coarse`: the aortic arch of seed 001, steady inflow at
Re = 1350 and 4000 with one- and three-layer walls (seed Figs. 3, 5-8), coupled with implicit
IQN-ILS; the seed's loose coupling (serial-explicit) and Aitken on the same case for the
coupling comparison; the seed's findings measured (``findings`` in build/bench/arch.json).

Writes build/bench/arch.json (and the same as arch_<resolution>.json), the CSV tables
build/bench/arch_<resolution>_{along,profiles}_<run>.csv and the figures
build/bench/arch_<resolution>_fig{3,5,6,7,8}_*.png, and prints a table with the wall time per
run. ``--coarse``: the CI mesh (a few thousand cells each side),
short comparisons; the default: the medium mesh. ``--pulsatile`` adds the pulsatile runs: the
three- and one-layer walls with IQN-ILS (Figs. 4-8 at t1..t4) and the pulsatile coupling
comparison (``pcompare_*``: loose and Aitken against IQN-ILS, ``--compare-cycles``); with
``--merge --only NAME...`` single runs are added to a saved arch_<resolution>.json.

Nothing here is tuned to the seed's claims: every finding is computed from the runs, with the
criterion stated next to it.
"""

from __future__ import annotations

import argparse
import csv
import math
import time
import traceback
from pathlib import Path

import numpy as np

from cases import runner
from solid_fenicsx.materials import layer_moduli

from . import fluid_case, meshes, post
from . import geometry as g

HERE = Path(__file__).resolve().parent
ARCH = g.Arch()
NU_WALL, E_WALL, RHO_WALL = 0.45, 6.5e6, 1200.0

IQN = {"scheme": "serial-implicit", "max_iterations": 40, "on_max_iterations": "accept", "predictor": "linear",
       "convergence": [{"type": "relative", "data": "Displacement", "limit": 1e-4},
                       {"type": "relative", "data": "Force", "limit": 1e-4}],
       "acceleration": {"type": "iqn-ils", "initial_relaxation": 0.05, "reuse": 8, "filter": "QR2",
                        "filter_limit": 1e-2}}
AITKEN = dict(IQN, acceleration={"type": "aitken", "initial_relaxation": 0.05})
EXPLICIT = {"scheme": "serial-explicit"}
COUPLINGS = {"iqn-ils": IQN, "aitken": AITKEN, "explicit": EXPLICIT}


def materials(wall: str) -> dict:
    """One layer: E = 6.5 MPa, nu = 0.45 on all three cell tags; three layers: seed Eq. 35 with
    the lumen radius of geometry.Arch (0.010 m)."""
    if wall == "1layer":
        E = (E_WALL,) * 3
    else:
        E = layer_moduli(E_WALL, ARCH.h, ARCH.R)
    return {str(k): {"E": float(e), "nu": NU_WALL, "rho": RHO_WALL} for k, e in zip((1, 2, 3), E)}


def overrides(name: str, Re: float, wall: str, coupling: str, resolution: str, dt: float, end: float,
              pulsatile: bool = False) -> dict:
    """Per-run overrides of steady.toml. Pulsatile: the ADAN56 waveform (waveform.py) with Re
    at peak, and a dynamic wall (Newmark, average acceleration; seed Eqs. 22-24)."""
    out = f"build/runs/aortic_arch/{resolution}/{name}"     # one directory per mesh: runs of two meshes may run at once
    if pulsatile:
        extra = {"participants": {"fluid": {"generator_params": {"pulsatile": True, "cycles": int(round(end))}},
                                  "solid": {"time": {"scheme": "newmark", "beta": 0.25, "gamma": 0.5}}}}
        return runner.merge(overrides(name, Re, wall, coupling, resolution, dt, end), extra)
    return {"title": name,
            "run": {"end_time": end, "dt": dt, "output_dir": out},
            "participants": {
                "fluid": {"dt": dt, "work_dir": f"{out}/fluid",
                          "generator_params": {"resolution": resolution, "Re": float(Re)}},
                "solid": {"dt": dt, "materials": materials(wall),
                          "mesh": {"kind": "gmsh", "file": f"../../build/runs/aortic_arch/mesh/wall_{resolution}.msh",
                                   "gdim": 3}}}}


def instant_roles(times: dict, t_end: float, dt: float, pending) -> tuple[list, list, list]:
    """Which instants a window ending at t_end serves: ``exact`` (t_end is the instant),
    ``lower`` (the window before the instant, t - dt < t_end < t) and ``upper`` (the first
    window after it, t < t_end < t + dt, when its lower window is in ``pending``)."""
    tol = 1e-9 * dt
    exact = [k for k, t in times.items() if abs(t_end - t) <= tol]
    lower = [k for k, t in times.items() if t - dt + tol < t_end < t - tol]
    upper = [k for k, t in times.items() if t + tol < t_end < t + dt - tol and k in pending]
    return exact, lower, upper


def interpolate_snapshot(a: dict, b: dict, t: float) -> dict:
    """The stress snapshot at time t, a.t <= t <= b.t, linear in time between the snapshots of
    two consecutive windows (second-order accurate in dt, the order of the wall's Newmark
    scheme; exact for a quasi-static linear wall under a load linear in time). Keeps both
    window times in ``bracket`` and the
    bracketing windows' ascending-aorta pressures in ``p_asc_bracket``, so a reader sees how
    fast the sample moves."""
    w = (t - a["t"]) / (b["t"] - a["t"])

    def lerp(x, y):
        if isinstance(x, dict):
            return {k: lerp(x[k], y[k]) for k in x}
        if isinstance(x, (list, tuple)) and x and not isinstance(x[0], (int, float)):
            return x
        xa = np.asarray(x)
        if xa.dtype.kind != "f":
            return x
        out = (1.0 - w) * xa + w * np.asarray(y, dtype=float)
        return float(out) if out.ndim == 0 else out

    snap = {k: lerp(a[k], b[k]) for k in ("along", "profiles", "p_asc")}
    return dict(snap, t=float(t), bracket=[float(a["t"]), float(b["t"])], p_asc_bracket=[a["p_asc"], b["p_asc"]])


class ArchObserver:
    """Per window: iterations, the largest wall displacement, the ring-mean radial
    displacement of the mid ascending aorta (z in [0.015, 0.025]: dilation, no bending part),
    the mean wall pressure of the ascending segment (sum of F . e_r over its wall faces /
    (2 pi R L_a)); over the last ``average`` fraction of the run the seed's stresses
    (post.py), sampled every window and averaged (the Re 4000 flow does not settle on these
    meshes: the average and the standard deviation are both kept)."""

    def __init__(self, run, end: float, average: float = 0.25, sample_times: dict | None = None):
        self.run = run
        self.sample_times = dict(sample_times or {})     # name -> time: a snapshot at that instant
        self._below: dict = {}                            # name -> the snapshot of the window before it
        self.instants: dict = {}
        self.end = end
        self.t_avg = end * (1.0 - average)
        self.solid = run.participants["solid"]
        fl = run.participants["fluid"]
        self.fpts = run.meshes["fluid"][fl.writes["Force"]].points
        self.er = ARCH.frame(self.fpts)[1]
        self.asc = (self.fpts[:, 0] < ARCH.Rc) & (self.fpts[:, 2] <= ARCH.L_a)
        spts = run.meshes["solid"][self.solid.writes["Displacement"]].points
        self.band = (spts[:, 0] < ARCH.Rc) & (spts[:, 2] > 0.015) & (spts[:, 2] < 0.025)
        self.er_s = ARCH.frame(spts[self.band])[1]
        self.rows = []
        self.snaps: list[dict] = []
        self.sampler = None

    def window(self, scheme, window):
        F = scheme.data["Force"].value
        u = scheme.data["Displacement"].value
        p_asc = float((F[self.asc] * self.er[self.asc]).sum() / (2 * math.pi * ARCH.R * ARCH.L_a))
        umax = float(np.linalg.norm(u, axis=1).max())
        ur = float((u[self.band] * self.er_s).sum(axis=1).mean())
        self.rows.append((window.t_end, scheme.iterations[-1] if scheme.iterations else 1, umax, p_asc, ur))
        # the instants t1..t4: the two windows that bracket each are sampled and the sample is
        # interpolated linearly to the instant itself (so it does not depend on the window grid)
        exact, lower, upper = instant_roles(self.sample_times, window.t_end, window.dt, self._below)
        if exact or lower or upper:
            if self.sampler is None:
                self.sampler = post.StressSampler(self.solid.solver, ARCH)
            self.sampler.update()
            snap = {"t": window.t_end, "along": post.along_arch(self.sampler),
                    "profiles": post.through_wall(self.sampler), "p_asc": p_asc}
            for k in exact:
                self.instants[k] = dict(snap, bracket=[window.t_end, window.t_end])
            for k in lower:
                self._below[k] = snap
            for k in upper:
                self.instants[k] = interpolate_snapshot(self._below.pop(k), snap, self.sample_times[k])
        if not self.sample_times and window.t_end > self.t_avg + 1e-12:
            if self.sampler is None:
                self.sampler = post.StressSampler(self.solid.solver, ARCH)
            self.sampler.update()
            self.snaps.append({"t": window.t_end, "along": post.along_arch(self.sampler),
                               "along_lesser": post.along_arch(self.sampler, side=-1.0),
                               "profiles": post.through_wall(self.sampler), "p_asc": p_asc})

    def averaged(self) -> dict:
        """Mean (and std of the along-arch means) over the sampled windows."""
        if not self.snaps:
            return {}
        def stack(get):
            return np.array([get(s) for s in self.snaps])
        out = {"t_from": self.snaps[0]["t"], "t_to": self.snaps[-1]["t"], "n": len(self.snaps),
               "p_asc": float(np.mean([s["p_asc"] for s in self.snaps]))}
        for key in ("along", "along_lesser"):
            d = {"alpha": self.snaps[0][key]["alpha"]}
            for c in post.COMPONENTS:
                v = stack(lambda s: s[key][c])
                d[c], d[f"{c}_std"] = v.mean(axis=0), v.std(axis=0)
            out[key] = d
        pr = {"r": self.snaps[0]["profiles"]["r"], "layer": self.snaps[0]["profiles"]["layer"],
              "alphas": self.snaps[0]["profiles"]["alphas"]}
        for a in pr["alphas"]:
            pr[f"{a:g}"] = {c: stack(lambda s: s["profiles"][f"{a:g}"][c]).mean(axis=0) for c in post.COMPONENTS}
        out["profiles"] = pr
        return out


def load_case(name, Re, wall, coupling, resolution, dt, end, extra: dict | None = None, pulsatile: bool = False):
    """steady.toml with the run's overrides and its [coupling] table replaced by COUPLINGS[coupling]
    (validated like any case file); ``extra`` is merged last."""
    import tomllib

    from coupler import config as cfg

    path = HERE / "steady.toml"
    raw = runner.merge(tomllib.loads(path.read_text()), overrides(name, Re, wall, coupling, resolution, dt, end, pulsatile))
    raw = runner.merge(raw, extra or {})
    raw["coupling"] = dict(COUPLINGS[coupling], participants=["fluid", "solid"])
    return cfg.validate(raw, path)


def run_case(name, Re, wall, coupling, resolution, dt, end, average: float = 0.25, sample_times=()) -> dict:
    case = load_case(name, Re, wall, coupling, resolution, dt, end, pulsatile=bool(sample_times))
    obs: list[ArchObserver] = []
    t0 = time.perf_counter()
    status, err = "ok", ""
    try:
        res = runner.run(case, observers=[lambda r: obs.append(ArchObserver(r, end, average, sample_times)) or obs[-1]])
        iters, wall_s, loop_s, split = res.iterations, res.wall_s, res.loop_s, res.times
    except Exception as exc:   # a diverging loose coupling ends in a fluid crash: record it
        status, err = "diverged", f"{type(exc).__name__}: {str(exc).splitlines()[0][:200]}"
        iters, wall_s, loop_s, split = [r[1] for r in obs[0].rows] if obs else [], time.perf_counter() - t0, None, {}
        traceback.print_exc(limit=1)
    o = obs[0] if obs else None
    rows = np.array(o.rows) if o and o.rows else np.zeros((0, 5))
    out = {"name": name, "Re": Re, "wall": wall, "coupling": coupling, "resolution": resolution, "dt": dt,
           "end": end, "status": status, "error": err, "windows": len(rows),
           "iters_mean": float(np.mean(iters)) if len(iters) else None,
           "iters_max": int(max(iters)) if len(iters) else None, "wall_s": wall_s, "loop_s": loop_s,
           "time_split_s": split, "U_mean": fluid_case.mean_velocity(Re),
           "series": {"t": rows[:, 0].tolist(), "iterations": rows[:, 1].tolist(),
                      "u_max": rows[:, 2].tolist(), "p_asc": rows[:, 3].tolist(), "ur_asc": rows[:, 4].tolist()}}
    if len(rows) >= 8:
        # steadiness over the averaging part of the run: (max - min) / |mean|
        last = rows[-max(len(rows) // 4, 3):]
        for i, k in ((2, "u_max"), (3, "p_asc"), (4, "ur_asc")):
            out[f"steady_change_{k}"] = float(np.ptp(last[:, i]) / max(abs(last[:, i].mean()), 1e-300))
    if o is not None and status == "ok":
        out["samples"] = {"end": o.averaged(), **o.instants}
    if len(rows):
        out["p_asc"], out["u_max"], out["ur_asc"] = float(rows[-1, 3]), float(rows[-1, 2]), float(rows[-1, 4])
    return out


# -- findings -----------------------------------------------------------------------------------
def _peaks(a: np.ndarray, v: np.ndarray, sd: np.ndarray) -> list[dict]:
    """Local maxima of v(a) (end points included by mirror padding) with their topographic
    prominence; ``significant`` when the prominence exceeds both twice the standard deviation in
    time at that angle and 2 % of the mean |v| (so wiggles of the coarse mesh or of the
    unsettled flow do not count as peaks)."""
    from scipy.signal import find_peaks

    w = np.r_[v[1], v, v[-2]]
    idx, props = find_peaks(w, prominence=0.0)
    out = []
    for i, pr in zip(idx - 1, props["prominences"]):
        thr = max(2.0 * float(sd[i]), 0.02 * float(np.mean(np.abs(v))))
        out.append({"alpha": float(a[i]), "value": float(v[i]), "prominence": float(pr), "significant": bool(pr > thr)})
    return out


def findings(runs: dict[str, dict], compare: dict) -> list[dict]:
    F = []
    # the seed's steady claims are checked on the implicit steady runs only (a diverging loose run
    # that reached its end time is in `compare`, not here)
    steady = {k: r for k, r in runs.items() if k.startswith("steady") and r.get("samples", {}).get("end")}
    along = {k: r["samples"]["end"]["along"] for k, r in steady.items()}
    prof = {k: r["samples"]["end"]["profiles"] for k, r in steady.items()}

    # 1. Re 4000 > Re 1350 (steady)
    nums, ok = {}, True
    for wall in ("1layer", "3layer"):
        a, b = along.get(f"steady_Re1350_{wall}"), along.get(f"steady_Re4000_{wall}")
        if a is None or b is None:
            ok = None
            continue
        for c in ("tt", "ss", "rr", "rs"):
            lo, hi = float(np.max(np.abs(a[c]))), float(np.max(np.abs(b[c])))
            nums[f"{wall}_{c}_max_abs_Pa"] = {"Re1350": lo, "Re4000": hi, "ratio": hi / lo if lo else None}
            ok = ok and hi > lo
    F.append({"claim": "1. stresses at Re 4000 are higher than at Re 1350 (steady)",
              "criterion": "max over alpha of |mean stress| (greater curvature) higher at Re 4000, for tt, ss, rr, rs and both walls",
              "measured": nums, "verdict": _v(ok)})

    # 2. one layer: sigma_tt decreases with radius (the seed: "a decreasing trend", its Fig. 5 at t1)
    # measured on the pulsatile one-layer run at t1 (the seed's instant) and t4 when it is there,
    # and on the steady runs; the verdict is taken at t1, or on the steady runs without it
    nums, ok, oks = {}, None, {}
    sources = [("pulsatile_Re4000_1layer", "t1"), ("pulsatile_Re4000_1layer", "t4"),
               ("steady_Re4000_1layer", "end"), ("steady_Re1350_1layer", "end")]
    for key, inst in sources:
        pr = _profiles(runs, key, inst)
        if pr is None:
            continue
        o = True
        r = np.asarray(pr["r"])
        for a in post.ALPHAS_PROFILE:
            tt = np.asarray(pr[f"{a:g}"]["tt"])
            slope = float(np.polyfit(r, tt, 1)[0])
            tag = f"{key}_alpha{a:g}" if inst == "end" else f"{key}_{inst}_alpha{a:g}"
            nums[tag] = {"tt_inner_Pa": float(tt[0]), "tt_outer_Pa": float(tt[-1]),
                         "fit_slope_Pa_per_mm": slope * 1e-3,
                         "strictly_decreasing": bool(np.all(np.diff(tt) < 0))}
            o = o and slope < 0 and tt[-1] < tt[0]
        oks[f"{key}:{inst}"] = o
    basis = [k for k in oks if k.endswith(":t1")] or [k for k in oks if k.startswith("steady")]
    if basis:
        ok = all(oks[k] for k in basis)
    F.append({"claim": "2. in the one-layer wall the circumferential stress decreases with radius through the wall",
              "criterion": "a decreasing trend (the seed's words, its Fig. 5 at t1): negative least-squares slope of sigma_tt(r) and sigma_tt(outer) < sigma_tt(inner), at all four alphas; verdict at t1 of the pulsatile run, or on the steady runs when that is missing",
              "measured": nums, "verdict": _v(ok), "verdict_basis": basis,
              "per_source": {k: _v(v) for k, v in oks.items()},
              "note": "the Lame part of the hoop stress falls by exactly p across the wall; on the greater curvature the arch's bending (the outlet is free laterally) adds a through-wall gradient of the other sign; where p is large (t1) the Lame part can win"})

    # 3. three layers: media >> intima, adventitia (the seed's Figs. 5-7 at t1; Fig. 8, shear, at t4)
    nums, ok, per, other = {}, None, {}, {}
    srcs = [("pulsatile_Re4000_3layer", "t1"), ("steady_Re4000_3layer", "end"), ("steady_Re1350_3layer", "end"),
            ("pulsatile_Re4000_3layer", "t4")]
    have = [(k, i) for k, i in srcs if _profiles(runs, k, i) is not None]
    primary = next(((k, i) for k, i in have if i != "t4"), None)
    for key, inst in have:
        p = _profiles(runs, key, inst)
        lay = np.asarray(p["layer"])
        tab, o, pc = {}, True, {}
        for c in ("tt", "ss", "rr", "rs"):
            for a in post.ALPHAS_PROFILE:
                v = np.abs(np.asarray(p[f"{a:g}"][c]))
                m = {n: float(v[lay == t].mean()) for t, n in g.LAYER_NAMES.items()}
                ratio = m["media"] / max(m["intima"], m["adventitia"])
                tab[f"{c}_alpha{a:g}"] = {**{f"{n}_mean_abs_Pa": x for n, x in m.items()}, "media_over_max_other": ratio}
                if c != "rs":
                    o = o and ratio > 1.5
                pc[c] = pc.get(c, True) and ratio > 1.5
        if (key, inst) == primary:
            nums, ok, per = {kk: vv for kk, vv in tab.items() if not kk.startswith("rs")}, o, {c: v for c, v in pc.items() if c != "rs"}
        else:
            other[f"{key}:{inst}"] = {"measured": tab, "per_component": {c: _v(v) for c, v in pc.items()}}
    F.append({"claim": "3. in the three-layer wall the circumferential, longitudinal and radial stresses are much higher in the media than in intima and adventitia",
              "criterion": "layer mean of |sigma| in the media > 1.5 x the larger of intima and adventitia, for tt, ss, rr at all four alphas; at t1 of the pulsatile run (the seed's Figs. 5-7), or steady Re 4000 when that is missing",
              "run": f"{primary[0]}:{primary[1]}" if primary else None, "measured": nums, "verdict": _v(ok),
              "per_component": {c: _v(v) for c, v in per.items()}, "other": other,
              "note": "sigma_rr is continuous across bonded layers (traction continuity) and runs from -p at the lumen to 0 outside, so a media peak of the radial stress cannot appear in this model; 'other' has the same ratios for the other runs and instants, with the shear rs too (the seed's Fig. 8 is at t4)"})

    # 4. sigma_tt minor peak mid ascending, then decreasing
    nums, ok = {}, None
    for key, a in along.items():
        al, tt, sd = np.asarray(a["alpha"]), np.asarray(a["tt"]), np.asarray(a["tt_std"])
        pk = _peaks(al, tt, sd)
        mid = [p for p in pk if p["significant"] and 20.0 <= p["alpha"] <= 70.0]
        start = mid[0]["alpha"] if mid else 45.0
        after = al >= start
        slope = float(np.polyfit(al[after], tt[after], 1)[0])
        hold = bool(mid) and slope < 0
        nums[key] = {"peaks": pk, "slope_after_peak_Pa_per_deg": slope, "tt_alpha0_Pa": float(tt[0]),
                     "tt_alpha90_Pa": float(tt[len(tt) // 2]), "tt_alpha180_Pa": float(tt[-1]),
                     "mid_ascending_peak": bool(mid), "decreasing_after": slope < 0}
        ok = hold if ok is None else (ok and hold)
    F.append({"claim": "4. circumferential stress has a minor peak in the mid ascending portion and then decreases along the arch (steady and at peak flow)",
              "criterion": "a significant local maximum (see _peaks) of the mean sigma_tt at alpha in [20, 70] deg and a negative linear-fit slope from it to 180 deg, in every steady run; peak flow (pulsatile) not measured",
              "measured": nums, "verdict": _v(ok)})

    # 5. sigma_ss peaks at entrance, top, distal end
    nums, ok = {}, None
    for key, a in along.items():
        al, ss, sd = np.asarray(a["alpha"]), np.asarray(a["ss"]), np.asarray(a["ss_std"])
        pk = _peaks(al, ss, sd)
        near = {f"{w:g}": any(p["significant"] and abs(p["alpha"] - w) <= 20.0 for p in pk) for w in (0.0, 90.0, 180.0)}
        nums[key] = {"peaks": pk, "significant_peak_near": near, "ss_alpha0_Pa": float(ss[0]),
                     "ss_alpha90_Pa": float(ss[len(ss) // 2]), "ss_alpha180_Pa": float(ss[-1])}
        hold = all(near.values())
        ok = hold if ok is None else (ok and hold)
    F.append({"claim": "5. longitudinal stress peaks at the entrance of the ascending portion, the top of the arch and the distal end of the arch",
              "criterion": "significant local maxima (see _peaks) of the mean sigma_ss within 20 deg of alpha = 0, 90 and 180, in every steady run",
              "measured": nums, "verdict": _v(ok)})

    # 6. pulsatile: normal stresses highest at t1, shear at t4
    puls = {k: r for k, r in runs.items() if k.startswith("pulsatile") and all(
        t in r.get("samples", {}) for t in ("t1", "t2", "t3", "t4"))}
    nums, ok, parts = {}, None, {}
    for key, r in puls.items():
        tab = {t: {c: float(np.max(np.abs(np.asarray(r["samples"][t]["along"][c])))) for c in ("tt", "ss", "rr", "rs")}
               for t in ("t1", "t2", "t3", "t4")}
        top = {c: max(tab, key=lambda t: tab[t][c]) for c in ("tt", "ss", "rr", "rs")}
        normal, shear = all(top[c] == "t1" for c in ("tt", "ss", "rr")), top["rs"] == "t4"
        if "_dt" not in key:
            parts = {"normal_highest_at_t1": _v(normal if not parts else (parts["_n"] and normal)),
                     "shear_highest_at_t4": _v(shear if not parts else (parts["_s"] and shear)), "_n": normal, "_s": shear}
        hold = normal and shear
        # margin: the largest over the second largest instant (near 1: the verdict is fragile);
        # p_asc at the two windows each instant is interpolated between (how steep it sits)
        margin = {c: tab[top[c]][c] / max(sorted(tab[t][c] for t in tab)[-2], 1e-300) for c in top}
        nums[key] = {"max_abs_mean_stress_Pa": tab, "highest_at": top, "margin": margin,
                     "times_s": {t: r["samples"][t]["t"] for t in ("t1", "t2", "t3", "t4")},
                     "p_asc_Pa": {t: r["samples"][t]["p_asc"] for t in ("t1", "t2", "t3", "t4")},
                     "p_asc_bracket_Pa": {t: r["samples"][t].get("p_asc_bracket") for t in ("t1", "t2", "t3", "t4")}}
        if "_dt" in key:      # a time-step check run: measured, not part of the verdict
            nums[key]["in_verdict"] = False
            continue
        ok = hold if ok is None else (ok and hold)
    F.append({"claim": "6. under pulsatile flow the normal stresses are highest at systolic acceleration and the shear stress at end flow",
              "criterion": "in the third cycle, the max over alpha of |mean sigma| (greater curvature) is largest at t1 for tt, ss and rr, and |sigma_rs| at t4 (t1..t4 defined in waveform.py)",
              "measured": nums, "verdict": _v(ok),
              "per_part": {k: v for k, v in parts.items() if not k.startswith("_")},
              "note": "" if puls else "the pulsatile run was not part of this bench (bench --pulsatile, or the full bench)"})
    F.append({"claim": "coupling: loose (serial-explicit) against Aitken and IQN-ILS; distance of the loose result from the implicit one",
              "criterion": "iterations per window and wall time over the same windows of the steady Re 1350 three-layer case",
              "measured": {k: v for k, v in compare.items() if not k.startswith("pcompare")}, "verdict": "measured",
              "note": "steady start-up (inflow ramp); the pulsatile comparison is the next entry"})
    pc = {k: v for k, v in compare.items() if k.startswith("pcompare")}
    F.append({"claim": "coupling, pulsatile: loose (serial-explicit) and Aitken against IQN-ILS on the pulsatile Re 4000 three-layer case",
              "criterion": "iterations per window and wall time; window by window the distance of the largest wall displacement (relative to the IQN-ILS value) and of the ascending-aorta wall pressure (relative to the IQN-ILS peak |p_asc|) from the IQN-ILS run with the same dt; a loose run is 'diverged' when it stops (exception) or when its largest displacement exceeds 2x the IQN-ILS one and grows",
              "measured": pc, "verdict": "measured" if pc else "not-measured",
              "note": "" if pc else "not run (bench --pulsatile)"})
    return F


def _profiles(runs: dict, key: str, inst: str):
    """Through-wall profiles of run ``key`` at instant ``inst`` ('end': the time average), or None."""
    r = runs.get(key) or {}
    return ((r.get("samples") or {}).get(inst) or {}).get("profiles")


def _v(ok) -> str:
    return "not-measured" if ok is None else ("holds" if ok else "does-not-hold")


# -- tables and figures -----------------------------------------------------------------------------
def write_tables(runs: dict, tag: str) -> list[Path]:
    runner.BENCH.mkdir(parents=True, exist_ok=True)
    paths = []
    items = []
    for key, r in runs.items():
        for inst, s in (r.get("samples") or {}).items():
            if s and "along" in s and "profiles" in s:
                items.append((key if inst == "end" else f"{key}_{inst}", s))
    for key, s in items:
        p = runner.BENCH / f"arch_{tag}_along_{key}.csv"
        a = s["along"]
        with open(p, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["alpha_deg"] + [f"mean_{c}_Pa" for c in post.COMPONENTS])
            for i in range(len(a["alpha"])):
                w.writerow([a["alpha"][i]] + [repr(float(a[c][i])) for c in post.COMPONENTS])
        paths.append(p)
        p = runner.BENCH / f"arch_{tag}_profiles_{key}.csv"
        pr = s["profiles"]
        with open(p, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["alpha_deg", "r_m", "layer"] + [f"{c}_Pa" for c in post.COMPONENTS])
            for al in pr["alphas"]:
                for i, r_ in enumerate(pr["r"]):
                    w.writerow([al, repr(float(r_)), int(pr["layer"][i])] + [repr(float(pr[f"{al:g}"][c][i])) for c in post.COMPONENTS])
        paths.append(p)
    return paths


def figures(runs: dict, tag: str) -> list[Path]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    steady = {k: r for k, r in runs.items() if k.startswith("steady") and r.get("samples", {}).get("end")}
    if steady:
        fig, axs = plt.subplots(2, 2, figsize=(11, 8))
        for ax, c in zip(axs.flat, ("tt", "ss", "rr", "rs")):
            for k, r in steady.items():
                a = r["samples"]["end"]["along"]
                m, sd = np.asarray(a[c]) / 1e3, np.asarray(a[f"{c}_std"]) / 1e3
                ln, = ax.plot(a["alpha"], m, "-o" if "3layer" in k else "--s", ms=3,
                              label=f"Re {r['Re']:g}, {r['wall']}")
                ax.fill_between(a["alpha"], m - sd, m + sd, color=ln.get_color(), alpha=0.15, lw=0)
            ax.set_xlabel("alpha [deg]")
            ax.set_ylabel(f"mean sigma_{c} [kPa]")
            ax.set_title(f"({'abcd'[('tt', 'ss', 'rr', 'rs').index(c)]}) {post.SEED_NAMES[c]}")
            ax.grid(True, alpha=0.3)
        axs[0, 0].legend(fontsize=8)
        fig.suptitle("Fig. 3 (this framework): mean stresses of the outer wall along the arch, steady inflow\n"
                     "(time average over the last quarter of each run; band: +- one standard deviation in time)", fontsize=10)
        fig.tight_layout()
        p = runner.BENCH / f"arch_{tag}_fig3_steady_along.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    paths += profile_figures(runs, tag)
    for k, r in runs.items():
        if not (k.startswith("pulsatile") and all(t in r.get("samples", {}) for t in ("t1", "t2", "t3", "t4"))):
            continue
        fig, axs = plt.subplots(2, 2, figsize=(11, 8))
        names = {"t1": "systolic acceleration", "t2": "peak flow", "t3": "systolic deceleration", "t4": "end flow"}
        for ax, c in zip(axs.flat, ("tt", "ss", "rr", "rs")):
            for t in ("t1", "t2", "t3", "t4"):
                sm = r["samples"][t]
                ax.plot(sm["along"]["alpha"], np.asarray(sm["along"][c]) / 1e3, "-o", ms=3,
                        label=f"{t} ({names[t]}, t = {sm['t']:.3f} s)")
            ax.set_xlabel("alpha [deg]")
            ax.set_ylabel(f"mean sigma_{c} [kPa]")
            ax.set_title(f"({'abcd'[('tt', 'ss', 'rr', 'rs').index(c)]}) {post.SEED_NAMES[c]}")
            ax.grid(True, alpha=0.3)
        axs[0, 0].legend(fontsize=7)
        fig.suptitle(f"Fig. 4 (this framework): mean stresses of the outer wall along the arch, pulsatile, {r['wall']}, third cycle")
        fig.tight_layout()
        p = runner.BENCH / f"arch_{tag}_fig4_{k}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths


def profile_figures(runs: dict, tag: str) -> list[Path]:
    """The seed's Figs. 5-8: through-wall profiles at the four alphas, one vs three layers.
    With both pulsatile IQN-ILS runs: rows t1 and t4 of the third cycle (the seed shows
    Figs. 5-7 at t1 and Fig. 8 at t4; both instants are drawn for every component);
    without them the steady Re 4000 runs (Re 1350 if 4000 is missing) stand in."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    puls = {w: f"pulsatile_Re4000_{w}" for w in ("3layer", "1layer")}
    if all(_profiles(runs, k, "t1") is not None and _profiles(runs, k, "t4") is not None for k in puls.values()):
        rows = [(t, [(w, k, t) for w, k in puls.items()]) for t in ("t1", "t4")]
        what = "pulsatile Re 4000 (peak), third cycle"
    else:
        steady = [k for k in runs if k.startswith("steady") and _profiles(runs, k, "end") is not None]
        key = "4000" if any("Re4000" in k for k in steady) else "1350"
        sel = [(runs[k]["wall"], k, "end") for k in steady if f"Re{key}" in k]
        if not sel:
            return []
        rows = [("steady", sel)]
        what = f"steady Re {key} (time average)"
    names = {"t1": "t1, systolic acceleration", "t4": "t4, end flow", "steady": "steady"}
    paths = []
    for num, c in ((5, "tt"), (6, "ss"), (7, "rr"), (8, "rs")):
        fig, axs = plt.subplots(len(rows), 4, figsize=(14, 3.6 * len(rows)), sharey="row", squeeze=False)
        for axr, (inst, sel) in zip(axs, rows):
            for ax, al in zip(axr, post.ALPHAS_PROFILE):
                for wall, k, i in sel:
                    pr = _profiles(runs, k, i)
                    ax.plot((np.asarray(pr["r"]) - ARCH.R) * 1e3, np.asarray(pr[f"{al:g}"][c]) / 1e3,
                            "-o" if wall == "3layer" else "--s", ms=3, label=wall)
                for rr in ARCH.radii[1:-1]:
                    ax.axvline((rr - ARCH.R) * 1e3, color="0.7", lw=0.8)
                ax.set_title(f"{names[inst]}: alpha = {al:g} deg", fontsize=9)
                ax.set_xlabel("r - R [mm]")
                ax.grid(True, alpha=0.3)
            axr[0].set_ylabel(f"sigma_{c} [kPa]")
            axr[0].legend(fontsize=8)
        fig.suptitle(f"Fig. {num} (this framework): {post.SEED_NAMES[c]} stress across the wall, {what}")
        fig.tight_layout()
        p = runner.BENCH / f"arch_{tag}_fig{num}_profile_{c}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths


def _strip(r: dict) -> dict:
    """JSON-friendly copy (numpy arrays -> lists)."""
    def conv(x):
        if isinstance(x, dict):
            return {str(k): conv(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [conv(v) for v in x]
        if isinstance(x, np.ndarray):
            return x.tolist()
        if isinstance(x, np.generic):
            return x.item()
        return x
    return conv(r)


def coupling_compare(runs: dict, n_cmp: int) -> dict:
    """Loose coupling and Aitken against IQN-ILS on the steady Re 1350 three-layer case:
    iterations and wall time over the same windows, the relative distance of the largest wall
    displacement window by window (same dt), the growth per window of a diverging loose run,
    and for a loose run that reaches the end the distance of its time-averaged along-arch
    stresses from the implicit ones."""
    compare = {}
    ref = runs.get("steady_Re1350_3layer")
    for key, r in runs.items():
        if not key.startswith("compare") and key != "steady_Re1350_3layer":
            continue
        n = r["windows"] if key.startswith("compare") else min(n_cmp, r["windows"])
        item = {"coupling": r["coupling"], "dt": r["dt"], "status": r["status"], "windows": r["windows"],
                "iters_mean_first_windows": float(np.mean(r["series"]["iterations"][:n])) if n else None,
                "wall_s": r["wall_s"], "loop_s": r["loop_s"],
                "u_max_series": r["series"]["u_max"][:n]}
        if ref is not None and key != "steady_Re1350_3layer" and abs(r["dt"] - ref["dt"]) < 1e-12 and n:
            a = np.asarray(r["series"]["u_max"][:n])
            b = np.asarray(ref["series"]["u_max"][:n])
            m = min(len(a), len(b))
            item["rel_diff_u_max_vs_iqn"] = (np.abs(a[:m] - b[:m]) / np.maximum(np.abs(b[:m]), 1e-300)).tolist()
        if "rel_diff_u_max_vs_iqn" in item and r["status"] == "ok" and item["rel_diff_u_max_vs_iqn"][-1] > 1.0:
            item["status"] = "diverging (largest displacement more than twice the implicit one and growing)"
        if len(r["series"]["u_max"]) >= 4 and r["coupling"] == "explicit":
            u = np.asarray(r["series"]["u_max"])
            item["growth_per_window_last3"] = (u[-3:] / np.maximum(u[-4:-1], 1e-300)).tolist()
        s_end = r.get("samples", {}).get("end")
        if ref is not None and key != "steady_Re1350_3layer" and s_end and ref.get("samples", {}).get("end"):
            a, b = s_end["along"], ref["samples"]["end"]["along"]
            item["steady_stress_rel_diff_vs_iqn"] = {
                c: float(np.max(np.abs(np.asarray(a[c]) - np.asarray(b[c]))) / np.max(np.abs(np.asarray(b[c]))))
                for c in ("tt", "ss", "rr", "rs")}
            item["p_asc_vs_iqn"] = [r.get("p_asc"), ref.get("p_asc")]
        compare[key] = item
    return compare


def time_step_study(runs: dict) -> dict:
    """The pulsatile three-layer IQN-ILS runs of one mesh at different dt (pulsatile_Re4000_3layer
    and pulsatile_Re4000_3layer_dt*): the ascending-aorta wall pressure at t1..t4 of every cycle
    each run covers (linear in time between the bracketing windows, as the stress samples), and
    the max over alpha of |mean sigma| at the run's own samples (its last cycle)."""
    from .waveform import load_waveform, phases

    keys = [k for k in runs if k == "pulsatile_Re4000_3layer" or k.startswith("pulsatile_Re4000_3layer_dt")]
    keys = [k for k in keys if runs[k].get("status") == "ok"]
    if len(keys) < 2:
        return {}
    ph = phases(*load_waveform())
    out = {}
    for k in sorted(keys, key=lambda k: -runs[k]["dt"]):
        r = runs[k]
        t, p = np.asarray(r["series"]["t"]), np.asarray(r["series"]["p_asc"])
        cycles = {}
        for c in range(int(round(r["end"]))):
            if c + max(ph.values()) <= t[-1]:
                cycles[str(c + 1)] = {n: float(np.interp(c + v, t, p)) for n, v in ph.items()}
        smp = r.get("samples", {})
        out[k] = {"dt": r["dt"], "windows": r["windows"], "iters_mean": r["iters_mean"], "wall_s": r["wall_s"],
                  "p_asc_at_instants_Pa": cycles,
                  "samples_t_s": {n: smp[n]["t"] for n in ph if n in smp},
                  "max_abs_mean_stress_Pa": {n: {c: float(np.max(np.abs(np.asarray(smp[n]["along"][c]))))
                                                 for c in ("tt", "ss", "rr", "rs")} for n in ph if n in smp}}
    return out


def pulsatile_compare(runs: dict) -> dict:
    """The pulsatile coupling comparison: every pcompare_* run (loose, Aitken) against the
    IQN-ILS pulsatile three-layer run with the same dt. Per window: iterations, the relative
    distance of u_max, and of p_asc relative to the IQN-ILS peak |p_asc| (p_asc changes sign);
    per cycle: mean iterations and the largest distances; the growth per window of a loose
    run; where both have the t1..t4 samples, the largest distance of the along-arch means
    (relative to the IQN-ILS max |value| at that instant)."""
    out = {}
    ref = runs.get("pulsatile_Re4000_3layer")
    if ref is None:
        return out
    rs = ref["series"]
    for key, r in runs.items():
        if not key.startswith("pcompare"):
            continue
        s_ = r["series"]
        n = min(len(s_["t"]), len(rs["t"]))
        item = {"coupling": r["coupling"], "dt": r["dt"], "status": r["status"], "error": r.get("error", ""),
                "windows": r["windows"], "end": r["end"], "iters_mean": r["iters_mean"], "iters_max": r["iters_max"],
                "wall_s": r["wall_s"], "loop_s": r["loop_s"], "time_split_s": r.get("time_split_s"),
                "ref_iters_mean_same_windows": float(np.mean(rs["iterations"][:n])) if n else None,
                "ref_wall_s_pro_rata": ref["wall_s"] * n / max(ref["windows"], 1)}
        if abs(r["dt"] - ref["dt"]) > 1e-12 or not n:
            out[key] = item
            continue
        t = np.asarray(s_["t"][:n])
        a, b = np.asarray(s_["u_max"][:n]), np.asarray(rs["u_max"][:n])
        pa, pb = np.asarray(s_["p_asc"][:n]), np.asarray(rs["p_asc"][:n])
        du = np.abs(a - b) / np.maximum(np.abs(b), 1e-300)
        dp = np.abs(pa - pb) / max(float(np.max(np.abs(rs["p_asc"]))), 1e-300)
        it = np.asarray(s_["iterations"][:n])
        item.update({"t": t.tolist(), "iterations": it.tolist(), "u_max": a.tolist(), "u_max_iqn": b.tolist(),
                     "p_asc": pa.tolist(), "p_asc_iqn": pb.tolist(),
                     "rel_diff_u_max_vs_iqn": du.tolist(), "diff_p_asc_vs_iqn_over_peak": dp.tolist()})
        cyc = {}
        for c in range(int(math.ceil(t[-1] - 1e-9))):
            m = (t > c + 1e-9) & (t <= c + 1 + 1e-9)
            if m.any():
                cyc[str(c + 1)] = {"windows": int(m.sum()), "iters_mean": float(it[m].mean()),
                                   "iters_mean_iqn": float(np.asarray(rs["iterations"][:n])[m].mean()),
                                   "rel_diff_u_max_max": float(du[m].max()), "rel_diff_u_max_median": float(np.median(du[m])),
                                   "diff_p_asc_over_peak_max": float(dp[m].max()),
                                   "diff_p_asc_over_peak_median": float(np.median(dp[m]))}
        item["per_cycle"] = cyc
        if r["coupling"] == "explicit":
            grow = a[1:] / np.maximum(a[:-1], 1e-300)
            bad = np.nonzero((du > 1.0) & (np.r_[0.0, grow] > 1.0))[0]
            item["first_window_over_2x_iqn"] = int(bad[0]) + 1 if len(bad) else None
            item["t_first_over_2x_iqn"] = float(t[bad[0]]) if len(bad) else None
            if len(a) >= 4:
                item["growth_per_window_last3"] = (a[-3:] / np.maximum(a[-4:-1], 1e-300)).tolist()
            # the loose run's error against IQN-ILS, window to window: |p - p_iqn| and |u - u_iqn|
            ep, eu = np.abs(pa - pb), np.abs(a - b)
            item["growth_p_asc_diff_per_window"] = (ep[1:] / np.maximum(ep[:-1], 1e-300)).tolist()
            item["growth_u_max_diff_per_window"] = (eu[1:] / np.maximum(eu[:-1], 1e-300)).tolist()
            over = np.nonzero(dp > 1.0)[0]
            item["first_window_p_asc_diff_over_peak"] = int(over[0]) + 1 if len(over) else None
            if r["status"] == "ok" and len(bad) and du[-1] > 1.0:
                item["status"] = "diverging (largest displacement more than twice the implicit one and growing)"
        inst = {}
        for k_ in ("t1", "t2", "t3", "t4"):
            sa, sb = (r.get("samples") or {}).get(k_), (ref.get("samples") or {}).get(k_)
            if sa and sb and abs(sa["t"] - sb["t"]) < 1e-9:
                inst[k_] = {c: float(np.max(np.abs(np.asarray(sa["along"][c]) - np.asarray(sb["along"][c])))
                                 / np.max(np.abs(np.asarray(sb["along"][c])))) for c in ("tt", "ss", "rr", "rs")}
                inst[k_]["t"] = sa["t"]
        if inst:
            item["along_rel_diff_vs_iqn"] = inst
        out[key] = item
    return out


def resolution_study(paths: list[Path]) -> dict:
    """Mesh dependence of the steady results: for every steady run present in all the given
    arch_<resolution>.json files, the mean wall pressure, the ring-mean dilation and the
    along-arch mean stresses per resolution, with the largest difference of each stress
    component from the finest file (relative to that file's max |value|). Writes
    build/bench/arch_study.json and arch_study_along.png."""
    import json

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = [json.loads(Path(p).read_text()) for p in paths]
    tags = [d["resolution"] for d in data]
    keys = [k for k in data[-1]["runs"] if k.startswith("steady") and all(k in d["runs"] for d in data)]
    out = {"resolutions": tags, "cells": [d["cells"] for d in data], "runs": {}}
    fig, axs = plt.subplots(len(keys), 2, figsize=(11, 3.2 * max(len(keys), 1)), squeeze=False)
    for i, k in enumerate(keys):
        fine = data[-1]["runs"][k]["samples"]["end"]["along"]
        row = {"p_asc_Pa": [d["runs"][k].get("p_asc") for d in data],
               "ur_asc_m": [d["runs"][k].get("ur_asc") for d in data],
               "iters_mean": [d["runs"][k].get("iters_mean") for d in data],
               "wall_s": [d["runs"][k].get("wall_s") for d in data]}
        for c in ("tt", "ss", "rr", "rs"):
            ref = np.asarray(fine[c])
            row[f"{c}_max_rel_diff_to_{tags[-1]}"] = [
                float(np.max(np.abs(np.asarray(d["runs"][k]["samples"]["end"]["along"][c]) - ref)) / np.max(np.abs(ref)))
                for d in data]
        out["runs"][k] = row
        for ax, c in zip(axs[i], ("tt", "ss")):
            for d, t in zip(data, tags):
                a = d["runs"][k]["samples"]["end"]["along"]
                ax.plot(a["alpha"], np.asarray(a[c]) / 1e3, "-o", ms=3, label=t)
            ax.set_title(f"{k}: mean sigma_{c}", fontsize=9)
            ax.set_xlabel("alpha [deg]")
            ax.set_ylabel("kPa")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(runner.BENCH / "arch_study_along.png", dpi=100)
    plt.close(fig)
    runner.write_json("arch_study", _strip(out))
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--coarse", action="store_true", help="CI mesh and short runs (< 20 min)")
    ap.add_argument("--only", nargs="*", default=None, help="run only these runs (names in the table)")
    ap.add_argument("--pulsatile", action="store_true",
                    help="add the pulsatile runs (three cycles of the ADAN56 waveform): three- and one-layer "
                         "IQN-ILS, and the loose / Aitken comparison (pcompare_*); without it --coarse has none "
                         "and the medium plan only the three-layer IQN-ILS one")
    ap.add_argument("--compare-cycles", type=int, default=3,
                    help="with --pulsatile: cycles of the pulsatile loose / Aitken comparison runs (default 3)")
    ap.add_argument("--merge", action="store_true",
                    help="keep the runs of the saved arch_<resolution>.json that are not rerun")
    ap.add_argument("--refind", type=Path, default=None,
                    help="recompute findings, tables and figures from a saved arch JSON (no runs)")
    ap.add_argument("--study", type=Path, nargs="+", default=None,
                    help="compare saved arch_<resolution>.json files, coarsest first (no runs)")
    args = ap.parse_args(argv)
    if args.study:
        out = resolution_study(args.study)
        for k, row in out["runs"].items():
            print(k, {kk: vv for kk, vv in row.items()})
        return 0
    if args.refind is not None:
        import json
        data = json.loads(args.refind.read_text())
        runs = data["runs"]
        data["compare"] = {**{k: v for k, v in data["compare"].items() if not k.startswith("pcompare")},
                           **pulsatile_compare(runs)}
        data["findings"] = findings(runs, data["compare"])
        data["time_step_study"] = time_step_study(runs)
        tag = data["resolution"]
        write_tables(runs, tag)
        data["figures"] = [str(p) for p in figures(runs, tag)]
        runner.write_json(f"arch_{tag}", _strip(data))
        p = runner.write_json("arch", _strip(data))
        for f in data["findings"]:
            print(f"{f['verdict']:>14}  {f['claim']}")
        print(f"wrote {p}")
        return 0
    res = "coarse" if args.coarse else "medium"
    t_all = time.perf_counter()
    meshes.wall_mesh(res)
    # steady runs: (Re, dt, end); the end is about one flow-through of the centreline at U_mean
    # (plus the 0.1 s ramp); the steadiness reached is reported (steady_change_*)
    steady = {1350.0: (0.02, 1.4), 4000.0: (0.0075, 0.6)} if args.coarse else {1350.0: (0.01, 1.4), 4000.0: (0.005, 0.6)}
    plan = []
    for Re, (dt, end) in steady.items():
        for wall in ("3layer", "1layer"):
            plan.append((f"steady_Re{Re:g}_{wall}", Re, wall, "iqn-ils", dt, end))
    n_cmp = 12 if args.coarse else 30
    dt_cmp = steady[1350.0][0]
    for cp in ("explicit", "aitken"):
        plan.append((f"compare_Re1350_3layer_{cp}", 1350.0, "3layer", cp, dt_cmp, n_cmp * dt_cmp))
    plan.append(("compare_Re1350_3layer_explicit_dt0.005", 1350.0, "3layer", "explicit", 0.005, 12 * 0.005))
    # the seed's loose coupling at a large step, to the steady state (is it stable there?)
    plan.append(("compare_Re1350_3layer_explicit_dt0.04_long", 1350.0, "3layer", "explicit", 0.04, steady[1350.0][1]))
    dt_p = 0.01 if args.coarse else 0.005
    if args.pulsatile or not args.coarse:
        plan.append(("pulsatile_Re4000_3layer", 4000.0, "3layer", "iqn-ils", dt_p, 3.0))
    if args.pulsatile:
        # one- vs three-layer at t1..t4 (Figs. 5-8), and the coupling comparison on the pulsatile
        # case: the seed's loose coupling and Aitken against the IQN-ILS run above (same dt)
        plan.append(("pulsatile_Re4000_1layer", 4000.0, "1layer", "iqn-ils", dt_p, 3.0))
        plan.append(("pcompare_Re4000_3layer_explicit", 4000.0, "3layer", "explicit", dt_p, float(args.compare_cycles)))
        plan.append(("pcompare_Re4000_3layer_aitken", 4000.0, "3layer", "aitken", dt_p, float(args.compare_cycles)))
        if args.coarse:
            # the time-step study on the coarse mesh: the medium plan's dt and half of it (is the
            # end-systolic pressure dip at t4 resolved in time?); make bench-arch-pulsatile runs the first
            # (the 2.5 ms run covers the first cycle only: its samples are at the first cycle's instants)
            for dt_chk, cycles in ((0.005, 3.0), (0.0025, 1.0)):
                plan.append((f"pulsatile_Re4000_3layer_dt{dt_chk:g}", 4000.0, "3layer", "iqn-ils", dt_chk, cycles))
    runs = {}
    for name, Re, wall, cp, dt, end in plan:
        if args.only is not None and name not in args.only:
            continue
        print(f"-- {name}: Re {Re:g}, {wall}, {cp}, dt {dt:g}, to {end:g} s", flush=True)
        if name.startswith(("pulsatile", "pcompare")):
            from .waveform import load_waveform, phases
            ph = phases(*load_waveform())
            last = end - 1.0          # the waveform's period is 1 s: sample in the last cycle
            times = {k: last + v for k, v in ph.items()}
            runs[name] = run_case(name, Re, wall, cp, res, dt, end, average=0.0, sample_times=times)
        else:
            runs[name] = run_case(name, Re, wall, cp, res, dt, end,
                                  average=0.25 if name.startswith("steady") or name.endswith("_long") else 0.0)
        r = runs[name]
        print(f"   {r['status']}: {r['windows']} windows, {r['wall_s']:.1f} s, iterations mean {r['iters_mean']}", flush=True)

    if args.merge:
        old = runner.BENCH / f"arch_{res}.json"
        if old.exists():
            import json
            runs = {**json.loads(old.read_text())["runs"], **runs}
    compare = {**coupling_compare(runs, n_cmp), **pulsatile_compare(runs)}

    table = []
    for key, r in runs.items():
        table.append({"run": key, "status": r["status"], "windows": r["windows"], "dt": r["dt"],
                      "iters_mean": r["iters_mean"], "iters_max": r["iters_max"], "wall_s": r["wall_s"],
                      "u_max_um": (r.get("u_max") or float("nan")) * 1e6, "p_asc_Pa": r.get("p_asc"),
                      "ur_asc_um": (r.get("ur_asc") or float("nan")) * 1e6,
                      "chg_p": r.get("steady_change_p_asc"), "chg_u": r.get("steady_change_u_max")})
    print()
    runner.print_table(table, ["run", "status", "windows", "dt", "iters_mean", "iters_max", "wall_s", "u_max_um",
                               "ur_asc_um", "p_asc_Pa", "chg_p", "chg_u"])
    F = findings(runs, compare)
    write_tables(runs, res)
    figs = figures(runs, res)
    data = {"resolution": res, "cells": {"fluid": g.RESOLUTIONS[res].fluid_cells(), "wall": g.RESOLUTIONS[res].wall_cells()},
            "geometry": {"R_lumen": ARCH.R, "h": ARCH.h, "Rc": ARCH.Rc, "L_a": ARCH.L_a, "L_d": ARCH.L_d,
                         "reading": "0.024 m = outer diameter, lumen radius 0.010 m (the seed's Eq. 35 moduli)"},
            "layer_moduli_Pa": dict(zip(("E_i", "E_m", "E_a"), layer_moduli(E_WALL, ARCH.h, ARCH.R))),
            "table": table, "findings": F, "compare": compare, "time_step_study": time_step_study(runs),
            "runs": {k: _strip({kk: vv for kk, vv in r.items()}) for k, r in runs.items()},
            "figures": [str(p) for p in figs], "total_wall_s": time.perf_counter() - t_all}
    runner.write_json(f"arch_{res}", _strip(data))
    p = runner.write_json("arch", _strip(data))
    print()
    for f in F:
        print(f"{f['verdict']:>14}  {f['claim']}")
    print(f"\nwrote {p} ({data['total_wall_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
