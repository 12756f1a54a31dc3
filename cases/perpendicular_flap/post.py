"""Post-processing of a flap run: the tip's x-displacement over time as a PNG and its first
peak, read from the run's watch-point series (``make run`` after the default case; the bench
draws its figure with :func:`plot_tip` too)."""

from __future__ import annotations

import sys
from pathlib import Path

from cases import bench_tools, runner
from coupler.series import first_peak

RUN = bench_tools.ROOT / "build" / "runs" / "perpendicular_flap"


def plot_tip(tip: dict, path: Path, title: str = "Perpendicular flap: tip x-displacement") -> Path:
    """tip_x of a watch_tip.csv series (:func:`cases.runner.read_csv`) against time."""
    fig, ax = bench_tools.pyplot().subplots(figsize=(7, 3.5))
    ax.plot(tip["time"], tip["tip_x"])
    ax.set_xlabel("time [s]")
    ax.set_ylabel("tip x-displacement [m]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    return bench_tools.save_figure(fig, path)


def main(argv=None) -> int:
    tip = runner.read_csv(RUN / "watch_tip.csv")
    out = plot_tip(tip, bench_tools.ROOT / "build" / "main_job.png")
    peak, t = first_peak(tip["time"], tip["tip_x"])
    print(f"tip x-displacement: first peak {peak:.5f} m at t = {t:.3f} s, "
          f"last {tip['tip_x'][-1]:.5f} m at t = {tip['time'][-1]:.2f} s")
    print(f"plot: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
