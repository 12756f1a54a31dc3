"""`make run`: the main job, end to end, with a plot.

Runs the default case, the perpendicular flap FSI (cases/perpendicular_flap/case.toml), through
the coupler's command line (``--overwrite``: the main job replaces its previous run in
build/runs/perpendicular_flap), then plots the tip's x-displacement to build/main_job.png and prints
its first peak (cases/perpendicular_flap/post.py)."""

from __future__ import annotations

import sys

from cases import bench_tools
from cases.perpendicular_flap import post
from coupler import cli

CASE = bench_tools.ROOT / "cases" / "perpendicular_flap" / "case.toml"


def main() -> int:
    rc = cli.main(["run", str(CASE), "--overwrite"])
    return rc or post.main([])


if __name__ == "__main__":
    sys.exit(main())
