"""The 3-D valve bench's figure: orifice area and flow over the run."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from cases import bench_tools

from . import params as P


def plot(rows: list[dict], systole_steps: int, dt: float, path: Path) -> Path:
    """Orifice area / valve area, the outlet flow and p_lv - p_ao against time; the end of
    systole dashed when the run went on into diastole."""
    tt = np.array([r["time"] for r in rows])
    area = np.array([r["orifice_area_sixth"] for r in rows]) * 6
    fig, ax = bench_tools.pyplot().subplots(1, 2, figsize=(10, 4))
    ax[0].plot(tt, area / (np.pi * P.R**2))
    ax[0].set_xlabel("t [s]")
    ax[0].set_ylabel("orifice area / valve area")
    ax[1].plot(tt, np.array([r["flow_rate_sixth"] for r in rows]) * 6e6, label="flow [ml/s]")
    ax[1].plot(tt, [r["dp"] for r in rows], label="p_lv - p_ao [Pa]")
    ax[1].set_xlabel("t [s]")
    ax[1].legend()
    for a in ax:
        a.grid(alpha=0.3)
        if len(rows) > systole_steps:
            a.axvline(systole_steps * dt, color="k", lw=0.8, ls="--")  # end of systole
    return bench_tools.save_figure(fig, path)
