"""What the aortic-arch bench measures every window (ArchObserver): iterations, the largest wall
displacement, the dilation and the wall pressure of the ascending aorta, and the seed's wall
stresses (post.py), averaged over the end of a steady run or sampled at the instants t1..t4 of a
pulsatile one (interpolated in time between the two windows around each instant)."""

from __future__ import annotations

import math

import numpy as np

from coupler.observers import Observer

from . import post
from .plan import ARCH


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


class ArchObserver(Observer):
    """Per window: iterations, the largest wall displacement, the ring-mean radial
    displacement of the mid ascending aorta (z in [0.015, 0.025]: dilation, no bending part),
    the mean wall pressure of the ascending segment (sum of F . e_r over its wall faces /
    (2 pi R L_a)); over the last ``average`` fraction of the run the seed's stresses
    (post.py), sampled every window and averaged (the Re 4000 flow does not settle on these
    meshes: the average and the standard deviation are both kept)."""

    def __init__(self, run, end: float, average: float = 0.25, sample_times: dict | None = None):
        self.sample_times = dict(sample_times or {})     # name -> time: a snapshot at that instant
        self._below: dict = {}                            # name -> the snapshot of the window before it
        self.instants: dict = {}
        self.t_avg = end * (1.0 - average)
        self.solid = run.participants["solid"]
        fl = run.participants["fluid"]
        fpts = run.meshes["fluid"][fl.writes["Force"]].points
        self.er = ARCH.frame(fpts)[1]
        self.asc = (fpts[:, 0] < ARCH.Rc) & (fpts[:, 2] <= ARCH.L_a)
        spts = run.meshes["solid"][self.solid.writes["Displacement"]].points
        self.band = (spts[:, 0] < ARCH.Rc) & (spts[:, 2] > 0.015) & (spts[:, 2] < 0.025)
        self.er_s = ARCH.frame(spts[self.band])[1]
        self.rows = []
        self.snaps: list[dict] = []
        self.sampler = None

    def window_accepted(self, scheme, window, record):
        F = scheme.data["Force"].value
        u = scheme.data["Displacement"].value
        p_asc = float((F[self.asc] * self.er[self.asc]).sum() / (2 * math.pi * ARCH.R * ARCH.L_a))
        umax = float(np.linalg.norm(u, axis=1).max())
        ur = float((u[self.band] * self.er_s).sum(axis=1).mean())
        self.rows.append((window.t_end, record.iterations, umax, p_asc, ur))
        self._sample_instants(window, p_asc)
        if not self.sample_times and window.t_end > self.t_avg + 1e-12:
            s = self._stress()
            self.snaps.append({"t": window.t_end, "along": post.along_arch(s),
                               "along_lesser": post.along_arch(s, side=-1.0),
                               "profiles": post.through_wall(s), "p_asc": p_asc})

    def _stress(self) -> post.StressSampler:
        """The sampler, updated to the accepted wall state (made at its first use)."""
        if self.sampler is None:
            self.sampler = post.StressSampler(self.solid.solver, ARCH)
        self.sampler.update()
        return self.sampler

    def _sample_instants(self, window, p_asc: float) -> None:
        """The instants t1..t4: the two windows that bracket each are sampled and the sample is
        interpolated linearly to the instant itself (so it does not depend on the window grid)."""
        exact, lower, upper = instant_roles(self.sample_times, window.t_end, window.dt, self._below)
        if not (exact or lower or upper):
            return
        s = self._stress()
        snap = {"t": window.t_end, "along": post.along_arch(s), "profiles": post.through_wall(s), "p_asc": p_asc}
        for k in exact:
            self.instants[k] = dict(snap, bracket=[window.t_end, window.t_end])
        for k in lower:
            self._below[k] = snap
        for k in upper:
            self.instants[k] = interpolate_snapshot(self._below.pop(k), snap, self.sample_times[k])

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
