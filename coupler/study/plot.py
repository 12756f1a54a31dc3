"""Run time (or another cost) against error: one point per scene (the reference left out: its error is 0 by
definition), the Pareto front (the scenes no other scene beats in both time and error) marked
and joined. matplotlib is imported here only, when the figure is drawn."""

from __future__ import annotations

from pathlib import Path


def cost(r: dict, key: str) -> float:
    """A row's cost column: ``wall_s``, ``loop_s``, ``iterations_mean``, ``solves.<p>``, ..."""
    table, _, participant = key.partition(".")
    return float(r[table][participant] if participant else r[table])


def points(rows: list[dict], cost_key: str, column: str, stat: str) -> list[tuple[str, float, float]]:
    """(label, cost, error) of every finished scene with an error in ``column``; the
    reference row and scenes sharing another's run are left out."""
    out = []
    for r in rows[1:]:
        e = r["errors"].get(column)
        if r["status"] == "ok" and r["same_as"] is None and e is not None:
            out.append((r["label"], cost(r, cost_key), float(e[stat])))
    return out


def pareto(pts: list[tuple[str, float, float]]) -> list[str]:
    """Labels of the points that no other point dominates (no slower and no less accurate,
    better in one), fastest first."""
    front = []
    for label, t, e in pts:
        beaten = any((t2 <= t and e2 <= e) and (t2 < t or e2 < e) for _, t2, e2 in pts)
        if not beaten:
            front.append((t, label))
    return [label for _, label in sorted(front)]


def figure(path: Path, pts: list[tuple[str, float, float]], front: list[str], axes: tuple[str, str],
           title: str) -> Path:
    """Write the plot: cost against error (log error; log cost over more than a decade); an error of exactly 0 (a scene equal to the
    reference) sits on the bottom edge, drawn as a triangle."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    positive = [e for _, _, e in pts if e > 0]
    floor = min(positive) / 10 if positive else 1e-16
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    for label, t, e in pts:
        ax.plot(t, max(e, floor), "v" if e == 0 else "o", color="tab:blue", ms=6)
        ax.annotate(label, (t, max(e, floor)), fontsize=7, xytext=(4, 3), textcoords="offset points")
    by_label = {label: (t, max(e, floor)) for label, t, e in pts}
    if front:
        ft, fe = zip(*(by_label[label] for label in front))
        ax.step(ft, fe, where="post", color="tab:red", lw=1.2, label="Pareto front")
        ax.plot(ft, fe, "o", mfc="none", mec="tab:red", ms=11)
        ax.legend(fontsize=8)
    costs = [t for _, t, _ in pts]
    if min(costs) > 0 and max(costs) > 10 * min(costs):
        ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(axes[0])
    ax.set_ylabel(axes[1])
    ax.set_title(title, fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return Path(path)
