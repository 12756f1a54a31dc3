"""Post-processing of a flap run (``make run`` after the default case; the bench draws its
figure with :func:`plot_tip` too):

- the tip's x-displacement over time as a PNG with the project's reference drawn in (the
  tight-tolerance run of ``make bench-flap``, build/bench/flap.csv ``tight_dx``; there is no
  published tip history for this case, docs/references.md section 4) and its first peak, from
  the run's watch-point series;
- the flow at the last written time (fluid_openfoam/flow_picture.py): |U| on the moved fluid
  mesh, the deformed flap drawn in from the interface series (coupler/interface_output.py) and
  the undeformed one dashed;
- the ``.foam`` marker ParaView's OpenFOAM reader opens, and the command that opens the fluid,
  the solid (VTX) and the interface (XDMF) together (cases/perpendicular_flap/paraview_state.py).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from cases import bench_tools, runner
from coupler.interface_output import FILE as INTERFACE, read_steps
from coupler.series import first_peak

RUN = bench_tools.ROOT / "build" / "runs" / "perpendicular_flap"
REFERENCE = bench_tools.BENCH / "flap.csv"
STATE = Path(__file__).resolve().parent / "paraview_state.py"


def bench_reference() -> tuple | None:
    """(time, tip x, label) of the tight run of ``make bench-flap``, if it has been run."""
    if not REFERENCE.is_file():
        return None
    ref = runner.read_csv(REFERENCE)
    return ref["time"], ref["tight_dx"], "reference: tight-tolerance run (make bench-flap)"


def plot_tip(tip: dict, path: Path, title: str = "Perpendicular flap: tip x-displacement",
             reference: tuple | None = None) -> Path:
    """tip_x of a watch_tip.csv series (:func:`cases.runner.read_csv`) against time, with
    ``reference`` (time, x, label), by default :func:`bench_reference`."""
    reference = reference or bench_reference()
    fig, ax = bench_tools.pyplot().subplots(figsize=(7, 3.5))
    ax.plot(tip["time"], tip["tip_x"], lw=2.5, alpha=0.6, label="this run")
    if reference is not None:
        ax.plot(reference[0], reference[1], "k--", lw=1, label=reference[2])
    ax.set_xlabel("time [s]")
    ax.set_ylabel("tip x-displacement [m]")
    ax.set_title(title if reference is not None else title + " (no reference: run make bench-flap)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return bench_tools.save_figure(fig, path)


def outline_order(points: np.ndarray) -> np.ndarray:
    """The order of the wet boundary's points (left, top, right of the convex flap) around
    it: by angle about their centroid, so the polygon closes along the clamped floor."""
    c = points.mean(axis=0)
    return np.argsort(np.arctan2(points[:, 1] - c[1], points[:, 0] - c[0]))


def flow_picture(run: Path, path: Path) -> Path:
    """|U| at the last written time with the flap of the interface series' step nearest to it."""
    from fluid_openfoam.flow_picture import draw, written_times

    fluid = run / "fluid"
    t = written_times(fluid)[-1][0]
    outlines = []
    series = run / INTERFACE
    if series.is_file():
        import meshio

        with meshio.xdmf.TimeSeriesReader(str(series)) as reader:
            points = reader.read_points_cells()[0][:, :2]
        order = outline_order(points)
        steps = read_steps(series)
        ts, pd = min(steps, key=lambda s: abs(s[0] - t))
        moved = points + pd["Displacement"][:, :2]
        outlines = [(points[order], "flap, undeformed", {"fill": False, "ls": "--", "ec": "r", "lw": 1.0}),
                    (moved[order], f"flap at t = {ts:g} s (interface series)",
                     {"fc": "0.6", "ec": "k", "lw": 0.8})]
    return draw(fluid, path, outlines, title="Perpendicular flap, velocity magnitude", time=t)


def paraview_marker(run: Path) -> Path:
    """``<run>/fluid/fluid.foam``: the empty file ParaView's OpenFOAM reader is opened with."""
    marker = run / "fluid" / "fluid.foam"
    marker.touch()
    return marker


def main(argv=None) -> int:
    tip = runner.read_csv(RUN / "watch_tip.csv")
    out = plot_tip(tip, bench_tools.ROOT / "build" / "main_job.png")
    peak, t = first_peak(tip["time"], tip["tip_x"])
    print(f"tip x-displacement: first peak {peak:.5f} m at t = {t:.3f} s, "
          f"last {tip['tip_x'][-1]:.5f} m at t = {tip['time'][-1]:.2f} s")
    print(f"plot: {out}")
    print(f"flow: {flow_picture(RUN, bench_tools.ROOT / 'build' / 'main_job_flow.png')}")
    paraview_marker(RUN)
    print(f"ParaView (fluid, solid, interface): paraview --script={STATE.relative_to(bench_tools.ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
