"""The aortic-arch bench's tables and figures: the along-arch means and the through-wall profiles
as CSV per run and instant, and the seed's Figs. 3-8 drawn from this framework's runs
(build/bench/arch_<resolution>_*)."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from cases import bench_tools

from . import post
from .findings import profiles
from .plan import ARCH


def write_tables(runs: dict, tag: str) -> list[Path]:
    """arch_<tag>_along_<run>[_<instant>].csv (the along-arch means) and ..._profiles_... (the
    through-wall profiles) of every sample of every run."""
    bench_tools.BENCH.mkdir(parents=True, exist_ok=True)
    paths = []
    items = []
    for key, r in runs.items():
        for inst, s in (r.get("samples") or {}).items():
            if s and "along" in s and "profiles" in s:
                items.append((key if inst == "end" else f"{key}_{inst}", s))
    for key, s in items:
        p = bench_tools.BENCH / f"arch_{tag}_along_{key}.csv"
        a = s["along"]
        with open(p, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["alpha_deg"] + [f"mean_{c}_Pa" for c in post.COMPONENTS])
            for i in range(len(a["alpha"])):
                w.writerow([a["alpha"][i]] + [repr(float(a[c][i])) for c in post.COMPONENTS])
        paths.append(p)
        p = bench_tools.BENCH / f"arch_{tag}_profiles_{key}.csv"
        pr = s["profiles"]
        with open(p, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["alpha_deg", "r_m", "layer"] + [f"{c}_Pa" for c in post.COMPONENTS])
            for al in pr["alphas"]:
                for i, r_ in enumerate(pr["r"]):
                    w.writerow([al, repr(float(r_)), int(pr["layer"][i])] + [repr(float(pr[f"{al:g}"][c][i])) for c in post.COMPONENTS])
        paths.append(p)
    return paths


COMPONENTS = ("tt", "ss", "rr", "rs")
INSTANTS = {"t1": "systolic acceleration", "t2": "peak flow", "t3": "systolic deceleration", "t4": "end flow"}


def figures(runs: dict, tag: str) -> list[Path]:
    """The seed's Fig. 3 (steady runs), Figs. 5-8 (profiles) and Fig. 4 (each pulsatile run)."""
    return steady_along_figure(runs, tag) + profile_figures(runs, tag) + pulsatile_along_figures(runs, tag)


def _along_axes(ax, c: str) -> None:
    ax.set_xlabel("alpha [deg]")
    ax.set_ylabel(f"mean sigma_{c} [kPa]")
    ax.set_title(f"({'abcd'[COMPONENTS.index(c)]}) {post.SEED_NAMES[c]}")
    ax.grid(True, alpha=0.3)


def steady_along_figure(runs: dict, tag: str) -> list[Path]:
    """Fig. 3: the time-averaged along-arch means of every steady run, +- their std in time."""
    steady = {k: r for k, r in runs.items() if k.startswith("steady") and r.get("samples", {}).get("end")}
    if not steady:
        return []
    fig, axs = bench_tools.pyplot().subplots(2, 2, figsize=(11, 8))
    for ax, c in zip(axs.flat, COMPONENTS):
        for k, r in steady.items():
            a = r["samples"]["end"]["along"]
            m, sd = np.asarray(a[c]) / 1e3, np.asarray(a[f"{c}_std"]) / 1e3
            ln, = ax.plot(a["alpha"], m, "-o" if "3layer" in k else "--s", ms=3,
                          label=f"Re {r['Re']:g}, {r['wall']}")
            ax.fill_between(a["alpha"], m - sd, m + sd, color=ln.get_color(), alpha=0.15, lw=0)
        _along_axes(ax, c)
    axs[0, 0].legend(fontsize=8)
    fig.suptitle("Fig. 3 (this framework): mean stresses of the outer wall along the arch, steady inflow\n"
                 "(time average over the last quarter of each run; band: +- one standard deviation in time)", fontsize=10)
    return [bench_tools.save_figure(fig, bench_tools.BENCH / f"arch_{tag}_fig3_steady_along.png", dpi=110)]


def pulsatile_along_figures(runs: dict, tag: str) -> list[Path]:
    """Fig. 4 of each pulsatile run with all four instants: the along-arch means at t1..t4."""
    paths = []
    for k, r in runs.items():
        if not (k.startswith("pulsatile") and all(t in r.get("samples", {}) for t in INSTANTS)):
            continue
        fig, axs = bench_tools.pyplot().subplots(2, 2, figsize=(11, 8))
        for ax, c in zip(axs.flat, COMPONENTS):
            for t, name in INSTANTS.items():
                sm = r["samples"][t]
                ax.plot(sm["along"]["alpha"], np.asarray(sm["along"][c]) / 1e3, "-o", ms=3,
                        label=f"{t} ({name}, t = {sm['t']:.3f} s)")
            _along_axes(ax, c)
        axs[0, 0].legend(fontsize=7)
        fig.suptitle(f"Fig. 4 (this framework): mean stresses of the outer wall along the arch, pulsatile, {r['wall']}, third cycle")
        paths.append(bench_tools.save_figure(fig, bench_tools.BENCH / f"arch_{tag}_fig4_{k}.png", dpi=110))
    return paths


def profile_figures(runs: dict, tag: str) -> list[Path]:
    """The seed's Figs. 5-8: through-wall profiles at the four alphas, one vs three layers.
    With both pulsatile IQN-ILS runs: rows t1 and t4 of the third cycle (the seed shows
    Figs. 5-7 at t1 and Fig. 8 at t4; both instants are drawn for every component);
    without them the steady Re 4000 runs (Re 1350 if 4000 is missing) stand in."""
    puls = {w: f"pulsatile_Re4000_{w}" for w in ("3layer", "1layer")}
    if all(profiles(runs, k, "t1") is not None and profiles(runs, k, "t4") is not None for k in puls.values()):
        rows = [(t, [(w, k, t) for w, k in puls.items()]) for t in ("t1", "t4")]
        what = "pulsatile Re 4000 (peak), third cycle"
    else:
        steady = [k for k in runs if k.startswith("steady") and profiles(runs, k, "end") is not None]
        key = "4000" if any("Re4000" in k for k in steady) else "1350"
        sel = [(runs[k]["wall"], k, "end") for k in steady if f"Re{key}" in k]
        if not sel:
            return []
        rows = [("steady", sel)]
        what = f"steady Re {key} (time average)"
    names = {"t1": "t1, systolic acceleration", "t4": "t4, end flow", "steady": "steady"}
    paths = []
    for num, c in ((5, "tt"), (6, "ss"), (7, "rr"), (8, "rs")):
        fig, axs = bench_tools.pyplot().subplots(len(rows), 4, figsize=(14, 3.6 * len(rows)), sharey="row", squeeze=False)
        for axr, (inst, sel) in zip(axs, rows):
            for ax, al in zip(axr, post.ALPHAS_PROFILE):
                for wall, k, i in sel:
                    pr = profiles(runs, k, i)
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
        paths.append(bench_tools.save_figure(fig, bench_tools.BENCH / f"arch_{tag}_fig{num}_profile_{c}.png", dpi=110))
    return paths


def study_figure(data: list[dict], keys: list[str]) -> Path:
    """The mesh study (compare.resolution_study): the along-arch means sigma_tt and sigma_ss of
    each steady run ``keys`` at every resolution of ``data`` (arch_<resolution>.json contents)."""
    tags = [d["resolution"] for d in data]
    fig, axs = bench_tools.pyplot().subplots(len(keys), 2, figsize=(11, 3.2 * max(len(keys), 1)), squeeze=False)
    for i, k in enumerate(keys):
        for ax, c in zip(axs[i], ("tt", "ss")):
            for d, t in zip(data, tags):
                a = d["runs"][k]["samples"]["end"]["along"]
                ax.plot(a["alpha"], np.asarray(a[c]) / 1e3, "-o", ms=3, label=t)
            ax.set_title(f"{k}: mean sigma_{c}", fontsize=9)
            ax.set_xlabel("alpha [deg]")
            ax.set_ylabel("kPa")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=8)
    return bench_tools.save_figure(fig, bench_tools.BENCH / "arch_study_along.png", dpi=100)
