"""What the case scripts share besides :mod:`cases.runner` (which loads and runs a case file and
writes the JSON / CSV tables): the build paths, a scene (a case file with its run moved to its
own directory and overrides), the fluid's cell count, and figures written the same way."""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

from cases import runner
from coupler import config as cfg

ROOT = runner.ROOT
BENCH = runner.BENCH                  # build/bench: what a bench reports (JSON, CSV, PNG)
RUNS = Path("build") / "runs"         # one directory per run, relative to the repository root


def scene(case_file: Path, out: str | Path, *overrides: dict, end: float | None = None,
          dt: float | None = None):
    """The validated case file ``case_file`` with its run written to ``out`` (the fluid's case
    to ``out/fluid``, a participant's ``output.dir`` to ``out/<participant>``), its end time and
    window size ``dt`` replaced when given (``[run] dt``, the only place a case file states it),
    and then each of ``overrides`` merged in turn
    (:func:`cases.runner.merge`: a None deletes a key, a :class:`cases.runner.Replace` table
    replaces the file's)."""
    raw = tomllib.loads(Path(case_file).read_text())
    run = {"output_dir": str(out)}
    if end is not None:
        run["end_time"] = end
    if dt is not None:
        run["dt"] = dt
    tables = raw.get("participants", {})
    base = {"run": run, "participants": {"fluid": {"work_dir": f"{out}/fluid"}} if "fluid" in tables else {}}
    for name, table in tables.items():     # a participant's own output folder (the solid's VTX) too
        if isinstance(table, dict) and isinstance(table.get("output"), dict) and "dir" in table["output"]:
            base["participants"][name] = {"output": {"dir": str(Path(out).resolve() / name)}}
    for over in (base, *overrides):
        raw = runner.merge(raw, over)
    return cfg.validate(raw, Path(case_file))


class Keep:
    """An observer factory for :func:`cases.runner.run` that keeps the observer it made:
    ``Keep(cls, *args, **kw)`` makes ``cls(run, *args, **kw)``. For a run that may stop with an
    exception (then run() returns nothing), so that what it observed can still be read."""

    def __init__(self, cls, *args, **kw):
        self.cls, self.args, self.kw = cls, args, kw
        self.observer = None

    def __call__(self, run):
        self.observer = self.cls(run, *self.args, **self.kw)
        return self.observer


def fluid_cells(case_dir: Path) -> int:
    """Cells of an OpenFOAM case's mesh, from the header of constant/polyMesh/owner (-1: none)."""
    head = (Path(case_dir) / "constant" / "polyMesh" / "owner").read_text()[:2000]
    m = re.search(r"nCells:\s*(\d+)", head)
    return int(m.group(1)) if m else -1


def pyplot():
    """matplotlib.pyplot on the file-only Agg backend (benches run without a display)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: Path, dpi: int = 120) -> Path:
    """Lay out, write and close ``fig``."""
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    pyplot().close(fig)
    return Path(path)
