"""The one-page PNG of a run (coupler/report/__init__.py), four panels: iterations per window
(unconverged windows marked), the convergence history of the windows that took the most
iterations (the case's convergence limits drawn in), where the time went, and the watched
quantities against time."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.ticker import MaxNLocator

from .data import RunData, unit


def pyplot():
    """matplotlib.pyplot on the file-only Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def iterations_panel(ax, run: RunData) -> None:
    w = run.windows
    index, it = np.asarray(w.get("index", []), int), np.asarray(w.get("iterations", []), int)
    ax.step(index, it, where="mid", lw=1, label="iterations")
    if len(it):
        ax.axhline(it.mean(), color="k", ls="--", lw=0.8, label=f"mean {it.mean():.2f}")
        bad = ~np.asarray(w["converged"], bool)
        if bad.any():
            ax.plot(index[bad], it[bad], "rx", label="accepted unconverged")
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("window")
    ax.set_ylabel("coupling iterations [-]")
    ax.set_title("iterations per window")
    ax.legend(fontsize=7)


def worst_windows(run: RunData, n: int = 4) -> list[int]:
    """The ``n`` windows with the most iterations (the earliest first among equals)."""
    w = run.windows
    index, it = np.asarray(w.get("index", []), int), np.asarray(w.get("iterations", []), int)
    order = np.argsort(-it, kind="stable")[:n]
    return [int(index[i]) for i in order]


def residual_panel(ax, run: RunData) -> None:
    """Per worst window, every convergence measure (else the residual norms) against the
    iteration; the limits as dotted lines."""
    its = run.iterations
    series = its.get("measure") or its.get("residual") or {}
    kind = "convergence measure [-]" if its.get("measure") else "residual norm |r| [data units]"
    win = np.asarray(its.get("window", []), int)
    k = np.asarray(its.get("iteration", []), int)
    styles = ["-", "--", ":", "-."]
    for c, n in enumerate(worst_windows(run)):
        rows = win == n
        for s, (key, v) in enumerate(sorted(series.items())):
            y = np.asarray(v, float)[rows]
            ax.semilogy(k[rows], np.where(y > 0, y, np.nan), styles[s % 4], color=f"C{c}", marker=".",
                        label=f"window {n}: {key}")
    for key, limit in run.limits.items():
        if key in series:
            ax.axhline(limit, color="k", ls=":", lw=0.8)
            ax.annotate(f"limit {key} = {limit:g}", (0.02, limit), xycoords=("axes fraction", "data"),
                        fontsize=6, va="bottom")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel("iteration in the window")
    ax.set_ylabel(kind)
    ax.set_title("convergence of the windows with the most iterations")
    if series and len(win):
        ax.legend(fontsize=6)


def time_panel(ax, split: dict) -> None:
    names, secs = list(split), [split[k] for k in split]
    total = sum(secs)
    bars = ax.barh(names, secs, color=[f"C{i}" for i in range(len(names))])
    for b, s in zip(bars, secs):
        ax.annotate(f" {s:.2f} s ({100 * s / total if total > 0 else 0:.1f} %)", (b.get_width(), b.get_y() + 0.4),
                    fontsize=7, va="center")
    ax.set_xlabel("wall time over the windows [s]")
    ax.set_title(f"time split (total {total:.2f} s)")
    ax.set_xlim(0, max(secs + [0]) * 1.45 or 1)


def watch_panel(ax, run: RunData) -> None:
    """Every non-constant column of every watch CSV against time."""
    drawn, units = 0, set()
    for stem, cols in run.watch.items():
        units.add(unit(run.watched.get(stem.removeprefix("watch_"))))
        t = cols.get("time")
        for c, v in cols.items():
            if c == "time" or t is None or len(v) == 0 or np.ptp(v) == 0:
                continue
            ax.plot(t, v, label=f"{stem.removeprefix('watch_')}: {c}")
            drawn += 1
    ax.set_xlabel("time [s]")
    only = units.pop() if len(units) == 1 else None
    ax.set_ylabel(f"watched value [{only or 'data units'}]")
    ax.set_title("watched quantities")
    if drawn:
        ax.legend(fontsize=7)
    else:
        ax.text(0.5, 0.5, "no watch points ([run] watch)", ha="center", va="center", transform=ax.transAxes)


def figure(run: RunData, summary: dict, path: str | Path) -> Path:
    """Write the page to ``path``."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5))
    iterations_panel(axes[0, 0], run)
    residual_panel(axes[0, 1], run)
    time_panel(axes[1, 0], summary["time_split"])
    watch_panel(axes[1, 1], run)
    planned = f" of {summary['planned']}" if summary["planned"] is not None else ""
    fig.suptitle(f"{run.path}: {summary['windows']} windows{planned}, status {summary['status'] or 'unknown'}, "
                 f"{summary['iterations_mean']:.2f} iterations per window", fontsize=10)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
