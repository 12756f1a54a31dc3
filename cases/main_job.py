"""`make run`: the main job, end to end, with a plot.

Runs the default case, the perpendicular flap FSI (cases/perpendicular_flap/case.toml), through
the coupler's command line (``--overwrite``: the main job replaces its previous run in
build/runs/perpendicular_flap), then plots the tip's x-displacement to build/main_job.png and prints
its first peak, draws the flow at the last written time to build/main_job_flow.png
(cases/perpendicular_flap/post.py) and writes the run report to build/main_job_report.png
(``python -m coupler report``, coupler/report/)."""

from __future__ import annotations

import sys

from cases import bench_tools
from cases.perpendicular_flap import post
from coupler import cli

CASE = bench_tools.ROOT / "cases" / "perpendicular_flap" / "case.toml"


def main() -> int:
    rc = cli.main(["run", str(CASE), "--overwrite"])
    rc = rc or post.main([])
    return rc or cli.main(["report", str(post.RUN), "--output", str(bench_tools.ROOT / "build" / "main_job_report.png")])


if __name__ == "__main__":
    sys.exit(main())
