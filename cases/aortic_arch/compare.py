"""The coupling and time-step comparisons of the aortic-arch runs: loose coupling (serial-explicit)
and Aitken against IQN-ILS, steady and pulsatile, and the pulsatile three-layer runs at
different dt."""

from __future__ import annotations

import math

import numpy as np

from .waveform import load_waveform, phases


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


def time_step_study(runs: dict) -> dict:
    """The pulsatile three-layer IQN-ILS runs of one mesh at different dt (pulsatile_Re4000_3layer
    and pulsatile_Re4000_3layer_dt*): the ascending-aorta wall pressure at t1..t4 of every cycle
    each run covers (linear in time between the bracketing windows, as the stress samples), and
    the max over alpha of |mean sigma| at the run's own samples (its last cycle)."""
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


def resolution_study(data: list[dict]) -> dict:
    """Mesh dependence of the steady results, from saved arch_<resolution>.json contents
    (coarsest first): for every steady run present in all of them, the mean wall pressure, the
    ring-mean dilation and the along-arch mean stresses per resolution, with the largest
    difference of each stress component from the finest (relative to its max |value|)."""
    tags = [d["resolution"] for d in data]
    keys = [k for k in data[-1]["runs"] if k.startswith("steady") and all(k in d["runs"] for d in data)]
    out = {"resolutions": tags, "cells": [d["cells"] for d in data], "runs": {}}
    for k in keys:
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
    return out
