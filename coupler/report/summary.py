"""The printed summary of a run (coupler/report/__init__.py): windows, iterations, unconverged
windows, where the time went, the slowest windows. Every number is a count or a sum of the
history's per-window series (coupler/history.py), nothing is estimated."""

from __future__ import annotations

import numpy as np

from .data import RunData


def time_split(w: dict) -> dict:
    """Seconds per participant (their hooks), in the coupler (mapping, residuals, convergence,
    acceleration) and ``other`` (the window's wall time less both: the observers' writing,
    Python's own loop), summed over the windows."""
    parts = {name: float(np.sum(v)) for name, v in w.get("participant_time", {}).items()}
    coupler = float(np.sum(w.get("coupler_time", [])))
    wall = float(np.sum(w.get("wall_time", [])))
    return {**parts, "coupler": coupler, "other": wall - coupler - sum(parts.values())}


def summarize(run: RunData, slowest: int = 5) -> dict:
    """The summary as a dict (what :func:`format_summary` prints)."""
    w = run.windows
    it = np.asarray(w.get("iterations", []), int)
    index = np.asarray(w.get("index", []), int)
    conv = np.asarray(w.get("converged", []), bool)
    wall = np.asarray(w.get("wall_time", []), float)
    planned = run.attrs.get("windows")
    order = np.argsort(-wall, kind="stable")[:slowest]
    return {
        "windows": int(len(index)), "planned": None if planned is None else int(planned),
        "first": int(index[0]) if len(index) else None, "last": int(index[-1]) if len(index) else None,
        "t_end": float(w["time"][-1]) if len(index) else None,
        "status": run.status,
        "iterations": int(it.sum()), "iterations_mean": float(it.mean()) if len(it) else 0.0,
        "iterations_max": int(it.max()) if len(it) else 0,
        "iterations_max_window": int(index[np.argmax(it)]) if len(it) else None,
        "unconverged": index[~conv].tolist(),
        "wall": float(wall.sum()), "time_split": time_split(w),
        "slowest": [(int(index[i]), float(wall[i]), int(it[i])) for i in order],
        "warnings": list(run.warnings),
    }


def format_summary(s: dict, name: str = "") -> str:
    """The summary as lines of text."""
    done = s["windows"]
    planned = s["planned"]
    stopped = planned is not None and s["last"] != planned
    head = f"run {name}: {done} windows" + (f" of {planned}" if planned is not None else "")
    if done:
        head += f" (windows {s['first']}-{s['last']}, t = {s['t_end']:.6g} s)"
    head += f", status: {s['status'] or 'unknown (no run.json)'}" + ("  STOPPED EARLY" if stopped else "")
    lines = [head]
    if not done:
        return "\n".join(lines + ["no accepted window in the history"] + [f"  {x}" for x in s["warnings"]])
    lines.append(f"iterations: {s['iterations']} in all, mean {s['iterations_mean']:.2f} per window, "
                 f"max {s['iterations_max']} (window {s['iterations_max_window']})")
    unc = s["unconverged"]
    shown = ", ".join(map(str, unc[:10])) + (", ..." if len(unc) > 10 else "")
    lines.append(f"unconverged windows (accepted): {len(unc)}" + (f": {shown}" if unc else ""))
    wall = s["wall"]
    lines.append(f"time: {wall:.2f} s in the windows: " + ", ".join(
        f"{k} {v:.2f} s ({100 * v / wall if wall > 0 else 0:.1f} %)" for k, v in s["time_split"].items()))
    lines.append("slowest windows: " + ", ".join(f"{n} ({t:.3f} s, {k} it)" for n, t, k in s["slowest"]))
    if s["warnings"]:
        lines.append(f"warnings: {len(s['warnings'])}")
        lines += [f"  {x}" for x in s["warnings"][:5]] + (["  ..."] if len(s["warnings"]) > 5 else [])
    return "\n".join(lines)
