"""The study's table: one row per scene (the reference first), written as CSV and JSON, and the
one console line per scene.

A row: ``label``, ``status`` (ok | failed: <why>), ``overrides`` (key path -> value),
``run_dir``, ``same_as`` (the scene whose run it shares), ``resumed`` (its run was found done),
``wall_s`` (set-up and windows), ``loop_s`` (the windows), ``windows``, ``iterations_mean``,
``iterations_max``, ``solves`` / ``solves_per_window`` / ``participant_time`` per participant,
``errors`` (column -> {max, rms} against the reference, relative to its range) and
``interpolated``. The CSV flattens the tables into columns ``solves.<participant>``,
``<column>.err_max`` ...
"""

from __future__ import annotations

import csv
import io
import json
import os
from pathlib import Path

PER_PARTICIPANT = ("solves", "solves_per_window", "participant_time")


def row(scene, marker: dict, summary: dict | None, errors: dict, interpolated: bool, resumed: bool) -> dict:
    return {
        "label": scene.label, "status": marker["status"],
        "overrides": {o.path: o.value for o in scene.overrides},
        "run_dir": str(scene.dir), "same_as": scene.same_as, "resumed": resumed,
        "wall_s": marker["wall_s"], "loop_s": marker["loop_s"],
        **(summary or {"windows": 0}), "errors": errors, "interpolated": interpolated,
    }


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (dict, list)):
        return json.dumps(value, separators=(",", ":"))
    return str(value)


def flat(r: dict) -> dict:
    """A row as CSV cells (the per-participant and per-column tables spread into columns)."""
    out = {}
    for k, v in r.items():
        if k in PER_PARTICIPANT:
            out.update({f"{k}.{p}": x for p, x in v.items()})
        elif k == "errors":
            for col, e in v.items():
                out[f"{col}.err_max"] = None if e is None else e["max"]
                out[f"{col}.err_rms"] = None if e is None else e["rms"]
        elif k == "overrides":
            out[k] = "; ".join(f"{p} = {json.dumps(x)}" for p, x in v.items())
        else:
            out[k] = v
    return out


def write_atomic(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file and a rename (never half a file)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
    return path


def write_csv(path: Path, rows: list[dict]) -> Path:
    cells = [flat(r) for r in rows]
    head = list(dict.fromkeys(k for c in cells for k in c))
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(head)
    for c in cells:
        w.writerow([_cell(c.get(k)) for k in head])
    return write_atomic(path, buf.getvalue())


def write_json(path: Path, study, rows: list[dict], ranges: dict, pareto: list[str], plot: str | None) -> Path:
    data = {
        "study": str(study.path), "title": study.title, "case": str(study.case_path),
        "combine": study.combine, "quantities": [q.spec for q in study.quantities],
        "reference_range": ranges, "rows": rows, "pareto": pareto, "plot": plot,
    }
    return write_atomic(path, json.dumps(data, indent=2, default=str) + "\n")


def _how(r: dict, marker_path: Path) -> str:
    if r["same_as"] is not None:
        return f"the same case as {r['same_as']!r}: its run is used ({r['wall_s']:.2f} s)"
    if r["resumed"]:
        return f"done before ({marker_path}): not run again ({r['wall_s']:.2f} s)"
    return f"ran in {r['wall_s']:.2f} s"


def line(tag: str, r: dict, marker_path: Path) -> str:
    """The console line of one scene."""
    text = f"{tag} {r['label']}: {_how(r, marker_path)}"
    if r["status"] != "ok":
        text += f"; {r['status']}"
    if r.get("windows"):
        solves = ", ".join(f"{p} {n}" for p, n in r["solves"].items())
        text += (f"; {r['windows']} windows, {r['iterations_mean']:.2f} iterations/window (max "
                 f"{r['iterations_max']}), solves: {solves}")
    shown = [f"{c} {e['max']:.2e} max / {e['rms']:.2e} rms" for c, e in r["errors"].items() if e is not None]
    if shown:
        text += "; error " + ", ".join(shown)
    if r["interpolated"]:
        text += " (interpolated onto the reference's windows)"
    return text
