"""What the 3-D valve bench reports from its step rows: the opening and closing times, the
leakage, whether the closing has come to rest (the diastole stop), and the state of the closed
valve at the end."""

from __future__ import annotations

import numpy as np

from . import params as P


def phases(rows, area):
    """Opening / closing summary of the orifice-area history (full valve)."""
    tt = np.array([r["time"] for r in rows])
    q = np.array([r["flow_rate_sixth"] for r in rows]) * 6
    i_max = int(np.argmax(area))
    a_max = area[i_max]
    out = dict(t_area_50pct_of_max_opening=None, t_area_50pct_of_max_closing=None,
               t_area_10pct_of_max_closing=None, t_flow_reversal=None,
               orifice_area_min_after_max_m2=float(area[i_max:].min()),
               t_orifice_min_after_max=float(tt[i_max + int(np.argmin(area[i_max:]))]))
    up = np.nonzero(area[:i_max + 1] >= 0.5 * a_max)[0]
    if len(up):
        out["t_area_50pct_of_max_opening"] = float(tt[up[0]])
    for frac, key in ((0.5, "t_area_50pct_of_max_closing"), (0.1, "t_area_10pct_of_max_closing")):
        dn = np.nonzero(area[i_max:] <= frac * a_max)[0]
        if len(dn):
            out[key] = float(tt[i_max + dn[0]])
    rev = np.nonzero((q[1:] < 0) & (q[:-1] >= 0))[0]
    if len(rev):
        out["t_flow_reversal"] = float(tt[rev[0] + 1])
    la = np.array([r["leakage_sixth"]["abs"] for r in rows]) * 6
    ln = np.array([r["leakage_sixth"]["net"] for r in rows]) * 6
    out["leakage_m3s"] = dict(abs_mean=float(la.mean()), abs_max=float(la.max()),
                              net_mean=float(ln.mean()), abs_end=float(la[-1]),
                              net_end=float(ln[-1]),
                              abs_over_mean_abs_flow=float(la.mean() / max(np.abs(q).mean(), 1e-30)))
    return out


SETTLE_STEPS = 5
SETTLE_FRACTION = 0.005
SETTLE_FLOW_FRACTION = 0.02


def settled(area_full, flow_full, n_diastole: int) -> bool:
    """The closing has come to rest: over the last SETTLE_STEPS diastole steps the orifice area
    fell by less than SETTLE_FRACTION of the valve area (0.5 %: 2.3 mm^2 for the full valve) and
    the backflow changed by less than SETTLE_FLOW_FRACTION (2 %) of its value. (The area alone
    stopped a Crouzeix-Raviart run while its backflow was still falling by 9 % per step.)"""
    if n_diastole < SETTLE_STEPS:
        return False
    q0, q1 = flow_full[-1 - SETTLE_STEPS], flow_full[-1]
    return (area_full[-1 - SETTLE_STEPS] - area_full[-1] < SETTLE_FRACTION * np.pi * P.R**2
            and abs(q1 - q0) < SETTLE_FLOW_FRACTION * abs(q1))


def closed_valve(rows):
    """State at the end of the run (diastole), full valve: orifice area, the backflow through
    the valve (minus the outlet flow rate, positive towards the ventricle), the part of it that
    passes through the leaflet (minus the net leakage; positive: towards the ventricle), the
    rest (through the orifice that is left: the central hole and any gaps), and the
    penetration; also averaged over the last SETTLE_STEPS steps."""
    dia = [r for r in rows if r["phase"] == "diastole"]
    if not dia:
        return None
    last = dia[-SETTLE_STEPS:]

    def summary(rs):
        q = -np.mean([r["flow_rate_sixth"] for r in rs]) * 6
        leak = -np.mean([r["leakage_sixth"]["net"] for r in rs]) * 6
        return dict(orifice_area_m2=float(np.mean([r["orifice_area_sixth"] for r in rs]) * 6),
                    backflow_m3s=float(q), backflow_through_leaflet_m3s=float(leak),
                    backflow_through_orifice_m3s=float(q - leak),
                    leakage_abs_m3s=float(np.mean([r["leakage_sixth"]["abs"] for r in rs]) * 6),
                    contact_penetration_m=float(np.mean([r["contact_penetration"] for r in rs])),
                    **{k: float(np.mean([r[k] for r in rs])) for k in ("tip_radius", "free_edge_gap")
                       if k in rs[-1]},
                    **({"orifice_central_m2": float(np.mean([r["orifice_central_sixth"] for r in rs]) * 6)}
                       if "orifice_central_sixth" in rs[-1] else {}))
    area = np.array([r["orifice_area_sixth"] for r in dia]) * 6
    area_all = np.array([r["orifice_area_sixth"] for r in rows]) * 6
    flow_all = np.array([r["flow_rate_sixth"] for r in rows]) * 6
    return dict(t_end=dia[-1]["time"], diastole_steps=len(dia), dp=dia[-1]["dp"],
                settled=bool(settled(area_all, flow_all, len(dia))),
                orifice_area_min_in_diastole_m2=float(area.min()),
                max_contact_penetration_in_diastole_m=float(max(r["contact_penetration"] for r in dia)),
                end=summary(dia[-1:]), last_steps_mean=summary(last))


def summary(rows: list[dict], systole_steps: int, area_closed_sixth: float) -> dict:
    """The run's opening, closing and contact measures (full valve) from its step rows."""
    area = np.array([r["orifice_area_sixth"] for r in rows]) * 6
    return dict(
        orifice_area_closed_m2=area_closed_sixth * 6, orifice_area_max_m2=float(area.max()),
        t_orifice_max=float(rows[int(np.argmax(area))]["time"]),
        orifice_area_end_m2=float(area[-1]), valve_area_m2=np.pi * P.R**2,
        orifice_area_end_of_systole_m2=float(area[min(systole_steps, len(rows)) - 1]),
        closed_valve=closed_valve(rows),
        max_contact_penetration_m=float(max(r["contact_penetration"] for r in rows)),
        t_contact_penetration_max=float(rows[int(np.argmax([r["contact_penetration"] for r in rows]))]["time"]),
        max_contact_plane_flux_m3s=float(max(abs(r["contact_plane_flux_sixth"]) for r in rows) * 6),
        **phases(rows, area))
