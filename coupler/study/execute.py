"""Running a study: the reference first, then every scene, one after another in this process,
each in its own output directory; then the table and the plot.

A scene is done when its marker ``<scene dir>/scene.json`` exists and names the same resolved
case (its key): the marker is written atomically after the run has finished (or failed with a
coupling error, or a case check that needs the started participants, such as IQN-IMVJ's
``max_size``: a failure is a result too, and would repeat), so an interrupted study continues
where it stopped and says so for every scene it does not run again. A scene whose case equals an
earlier one's (the reference among them) uses that run.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from ..participant import ParticipantError
from ..schema import ConfigError
from ..schemes.base import CouplingError
from . import plot as plotting
from . import results, table
from .spec import Scene, Study

MARKER = "scene.json"


def marker_path(scene: Scene) -> Path:
    return scene.dir / MARKER


def finished(scene: Scene) -> dict | None:
    """The scene's marker, if its run is done for this very case."""
    path = marker_path(scene)
    try:
        marker = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return marker if marker.get("key") == scene.key else None


def run_scene(scene: Scene) -> dict:
    """Build and run the scene's case here; write and return its marker."""
    from ..case import build

    scene.dir.mkdir(parents=True, exist_ok=True)
    t0 = t1 = time.perf_counter()
    try:
        run = build(scene.case)
        t1 = time.perf_counter()
        run.execute()
        status = "ok"
    except (CouplingError, ParticipantError, ConfigError) as exc:   # ConfigError: checks after start-up
        status = f"failed: {exc}"
    t2 = time.perf_counter()
    marker = {"label": scene.label, "key": scene.key, "overrides": {o.path: o.value for o in scene.overrides},
              "status": status, "wall_s": t2 - t0, "loop_s": t2 - t1}
    table.write_atomic(marker_path(scene), json.dumps(marker, indent=2, default=str) + "\n")
    return marker


def visit(scene: Scene, markers: dict) -> tuple[dict, bool]:
    """(the scene's marker, whether it was found done instead of run now)."""
    if scene.key in markers:
        return markers[scene.key], True
    marker = finished(scene)
    resumed = marker is not None
    if not resumed:
        marker = run_scene(scene)
    markers[scene.key] = marker
    return marker, resumed


def read(scene: Scene, study: Study) -> dict:
    return {q.spec: results.series(scene.dir, q) for q in study.quantities}


def scene_row(scene: Scene, marker: dict, resumed: bool, study: Study, reference: dict | None) -> dict:
    """The table row of a visited scene: its history summary and, if it and the reference
    finished, the errors of its quantities."""
    has_history = (scene.dir / "history.h5").is_file()
    summary = results.summary(scene.dir, scene.case.coupling.order) if has_history else None
    errors, interpolated = {}, False
    if marker["status"] == "ok" and reference is not None:
        errors, interpolated = results.errors(reference, read(scene, study))
    return table.row(scene, marker, summary, errors, interpolated, resumed)


def run(study: Study, limit: int | None = None, plot: bool = True, echo=print) -> dict | None:
    """Run (or continue) the study; returns what the JSON holds, or None when ``limit`` (the
    number of scenes after the reference) stopped it before the end."""
    markers: dict = {}
    n = len(study.scenes)
    marker, resumed = visit(study.reference, markers)
    reference = read(study.reference, study) if marker["status"] == "ok" else None
    rows = [scene_row(study.reference, marker, resumed, study, reference)]
    echo(table.line("[ref]", rows[0], marker_path(study.reference)))
    if reference is None:
        echo("the reference failed: no errors are computed")
    for i, scene in enumerate(study.scenes, 1):
        if limit is not None and i > limit:
            echo(f"stopped after {limit} of {n} scenes (--scenes): run the same command again to continue")
            return None
        marker, resumed = visit(scene, markers)
        rows.append(scene_row(scene, marker, resumed, study, reference))
        echo(table.line(f"[{i}/{n}]", rows[-1], marker_path(scene)))
    return write(study, rows, reference, plot, echo)


def write(study: Study, rows: list[dict], reference: dict | None, plot: bool, echo=print) -> dict:
    """The CSV, the JSON and (with quantities and a reference) the plot."""
    ranges = {c: results.signal_range(v) for _, cols in (reference or {}).values() for c, v in cols.items()}
    column = study.plot.get("quantity") or next(iter(ranges), None)
    pts = plotting.points(rows, study.plot["cost"], column, study.plot["error"]) if column else []
    front = plotting.pareto(pts)
    png = None
    if plot and pts:
        unit = " (s)" if study.plot["cost"].endswith("_s") else ""
        axes = (study.plot["cost"] + unit, f"{column}: {study.plot['error']} error / reference range")
        png = str(plotting.figure(study.results.with_suffix(".png"), pts, front, axes, study.title))
    csv_path = table.write_csv(study.results.with_suffix(".csv"), rows)
    json_path = table.write_json(study.results.with_suffix(".json"), study, rows, ranges, front, png)
    echo(f"table: {csv_path}, {json_path}" + (f"; plot: {png}" if png else "")
         + (f"; Pareto front ({column}): {', '.join(front)}" if front else ""))
    return json.loads(json_path.read_text())
