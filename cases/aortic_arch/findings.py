"""The seed's findings (seed 001, section 4) measured on the aortic-arch runs: every claim is
computed from the runs, with the criterion stated next to it (nothing is tuned to the claims).
A verdict is ``holds``, ``does-not-hold``, ``not-measured`` (the runs it needs are missing) or
``measured`` (a comparison without a claim)."""

from __future__ import annotations

import numpy as np

from . import geometry as g
from . import post


def findings(runs: dict[str, dict], compare: dict) -> list[dict]:
    """The seed's claims, each with its criterion, what was measured and the verdict, then the
    coupling comparisons. The steady claims are checked on the implicit steady runs only (a
    diverging loose run that reached its end time is in ``compare``, not here)."""
    steady = {k: r for k, r in runs.items() if k.startswith("steady") and r.get("samples", {}).get("end")}
    along = {k: r["samples"]["end"]["along"] for k, r in steady.items()}
    return [re4000_higher(along), hoop_falls_through_one_layer(runs), media_carries_the_stress(runs),
            hoop_minor_peak_ascending(along), longitudinal_peaks(along), pulsatile_instants(runs), *coupling(compare)]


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


def re4000_higher(along: dict) -> dict:
    """Claim 1: the stresses at Re 4000 are higher than at Re 1350 (steady runs)."""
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
    return {"claim": "1. stresses at Re 4000 are higher than at Re 1350 (steady)",
            "criterion": "max over alpha of |mean stress| (greater curvature) higher at Re 4000, for tt, ss, rr, rs and both walls",
            "measured": nums, "verdict": _v(ok)}


def hoop_falls_through_one_layer(runs: dict) -> dict:
    """Claim 2: in the one-layer wall sigma_tt decreases with radius (the seed: "a decreasing
    trend", its Fig. 5 at t1). Measured on the pulsatile one-layer run at t1 (the seed's
    instant) and t4 when it is there, and on the steady runs; the verdict is taken at t1, or on
    the steady runs without it."""
    nums, ok, oks = {}, None, {}
    sources = [("pulsatile_Re4000_1layer", "t1"), ("pulsatile_Re4000_1layer", "t4"),
               ("steady_Re4000_1layer", "end"), ("steady_Re1350_1layer", "end")]
    for key, inst in sources:
        pr = profiles(runs, key, inst)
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
    return {"claim": "2. in the one-layer wall the circumferential stress decreases with radius through the wall",
            "criterion": "a decreasing trend (the seed's words, its Fig. 5 at t1): negative least-squares slope of sigma_tt(r) and sigma_tt(outer) < sigma_tt(inner), at all four alphas; verdict at t1 of the pulsatile run, or on the steady runs when that is missing",
            "measured": nums, "verdict": _v(ok), "verdict_basis": basis,
            "per_source": {k: _v(v) for k, v in oks.items()},
            "note": "the Lame part of the hoop stress falls by exactly p across the wall; on the greater curvature the arch's bending (the outlet is free laterally) adds a through-wall gradient of the other sign; where p is large (t1) the Lame part can win"}


def media_carries_the_stress(runs: dict) -> dict:
    """Claim 3: in the three-layer wall the media carries much more stress than intima and
    adventitia (the seed's Figs. 5-7 at t1; Fig. 8, the shear, at t4)."""
    nums, ok, per, other = {}, None, {}, {}
    srcs = [("pulsatile_Re4000_3layer", "t1"), ("steady_Re4000_3layer", "end"), ("steady_Re1350_3layer", "end"),
            ("pulsatile_Re4000_3layer", "t4")]
    have = [(k, i) for k, i in srcs if profiles(runs, k, i) is not None]
    primary = next(((k, i) for k, i in have if i != "t4"), None)
    for key, inst in have:
        p = profiles(runs, key, inst)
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
    return {"claim": "3. in the three-layer wall the circumferential, longitudinal and radial stresses are much higher in the media than in intima and adventitia",
            "criterion": "layer mean of |sigma| in the media > 1.5 x the larger of intima and adventitia, for tt, ss, rr at all four alphas; at t1 of the pulsatile run (the seed's Figs. 5-7), or steady Re 4000 when that is missing",
            "run": f"{primary[0]}:{primary[1]}" if primary else None, "measured": nums, "verdict": _v(ok),
            "per_component": {c: _v(v) for c, v in per.items()}, "other": other,
            "note": "sigma_rr is continuous across bonded layers (traction continuity) and runs from -p at the lumen to 0 outside, so a media peak of the radial stress cannot appear in this model; 'other' has the same ratios for the other runs and instants, with the shear rs too (the seed's Fig. 8 is at t4)"}


def hoop_minor_peak_ascending(along: dict) -> dict:
    """Claim 4: sigma_tt has a minor peak mid ascending and then decreases along the arch."""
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
    return {"claim": "4. circumferential stress has a minor peak in the mid ascending portion and then decreases along the arch (steady and at peak flow)",
            "criterion": "a significant local maximum (see _peaks) of the mean sigma_tt at alpha in [20, 70] deg and a negative linear-fit slope from it to 180 deg, in every steady run; peak flow (pulsatile) not measured",
            "measured": nums, "verdict": _v(ok)}


def longitudinal_peaks(along: dict) -> dict:
    """Claim 5: sigma_ss peaks at the entrance, the top and the distal end of the arch."""
    nums, ok = {}, None
    for key, a in along.items():
        al, ss, sd = np.asarray(a["alpha"]), np.asarray(a["ss"]), np.asarray(a["ss_std"])
        pk = _peaks(al, ss, sd)
        near = {f"{w:g}": any(p["significant"] and abs(p["alpha"] - w) <= 20.0 for p in pk) for w in (0.0, 90.0, 180.0)}
        nums[key] = {"peaks": pk, "significant_peak_near": near, "ss_alpha0_Pa": float(ss[0]),
                     "ss_alpha90_Pa": float(ss[len(ss) // 2]), "ss_alpha180_Pa": float(ss[-1])}
        hold = all(near.values())
        ok = hold if ok is None else (ok and hold)
    return {"claim": "5. longitudinal stress peaks at the entrance of the ascending portion, the top of the arch and the distal end of the arch",
            "criterion": "significant local maxima (see _peaks) of the mean sigma_ss within 20 deg of alpha = 0, 90 and 180, in every steady run",
            "measured": nums, "verdict": _v(ok)}


def pulsatile_instants(runs: dict) -> dict:
    """Claim 6: under pulsatile flow the normal stresses are highest at t1, the shear at t4."""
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
    return {"claim": "6. under pulsatile flow the normal stresses are highest at systolic acceleration and the shear stress at end flow",
            "criterion": "in the third cycle, the max over alpha of |mean sigma| (greater curvature) is largest at t1 for tt, ss and rr, and |sigma_rs| at t4 (t1..t4 defined in waveform.py)",
            "measured": nums, "verdict": _v(ok),
            "per_part": {k: v for k, v in parts.items() if not k.startswith("_")},
            "note": "" if puls else "the pulsatile run was not part of this bench (bench --pulsatile, or the full bench)"}


def coupling(compare: dict) -> list[dict]:
    """The two coupling comparisons (compare.py), steady and pulsatile, as findings."""
    pc = {k: v for k, v in compare.items() if k.startswith("pcompare")}
    return [{"claim": "coupling: loose (serial-explicit) against Aitken and IQN-ILS; distance of the loose result from the implicit one",
             "criterion": "iterations per window and wall time over the same windows of the steady Re 1350 three-layer case",
             "measured": {k: v for k, v in compare.items() if not k.startswith("pcompare")}, "verdict": "measured",
             "note": "steady start-up (inflow ramp); the pulsatile comparison is the next entry"},
            {"claim": "coupling, pulsatile: loose (serial-explicit) and Aitken against IQN-ILS on the pulsatile Re 4000 three-layer case",
             "criterion": "iterations per window and wall time; window by window the distance of the largest wall displacement (relative to the IQN-ILS value) and of the ascending-aorta wall pressure (relative to the IQN-ILS peak |p_asc|) from the IQN-ILS run with the same dt; a loose run is 'diverged' when it stops (exception) or when its largest displacement exceeds 2x the IQN-ILS one and grows",
             "measured": pc, "verdict": "measured" if pc else "not-measured",
             "note": "" if pc else "not run (bench --pulsatile)"}]


def profiles(runs: dict, key: str, inst: str):
    """Through-wall profiles of run ``key`` at instant ``inst`` ('end': the time average), or None."""
    r = runs.get(key) or {}
    return ((r.get("samples") or {}).get(inst) or {}).get("profiles")


def _v(ok) -> str:
    return "not-measured" if ok is None else ("holds" if ok else "does-not-hold")
