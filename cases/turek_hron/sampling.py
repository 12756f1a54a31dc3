"""What the Turek-Hron benches measure every window: drag and lift on cylinder + flag."""

from __future__ import annotations

from pathlib import Path

from coupler.observers import Observer
from coupler.series import periodic_stats


class Loads(Observer):
    """Drag and lift per window: the flag's face forces plus the cylinder's monitor total (a
    rigid flag, CFD3: both monitor totals).
    With ``path``, the rows are also appended to a CSV (time, drag, lift) every ``every``
    windows and when the run ends (or stops), so a long run that stops or is killed leaves its
    load history on disk. ``resume_t``: a resumed run, continuing at time ``resume_t``: the
    CSV keeps its rows up to that time and drops the later ones (computed after the state the
    run resumes from, and computed again)."""

    def __init__(self, run, path: Path | None = None, every: int = 100, resume_t: float | None = None):
        self.fluid = run.participants["fluid"]
        self.rows = []
        self.path, self.every, self._written = path, every, 0
        if path is None:
            return
        if resume_t is not None and Path(path).is_file():
            keep_rows_until(Path(path), resume_t)
        else:
            Path(path).write_text("time,drag,lift\n")

    def window_accepted(self, scheme, window, record):
        f = sum(self.fluid.monitor_forces.values())     # the cylinder's (and a rigid flag's) totals
        if "Force" in scheme.data:                        # the coupled flag's face forces
            f = f + scheme.data["Force"].value.sum(axis=0)
        self.rows.append((window.t_end, f[0], f[1]))
        if self.path is not None and len(self.rows) - self._written >= self.every:
            self.flush()

    def run_finished(self, scheme, error):
        self.flush()

    def flush(self) -> None:
        if self.path is None:
            return
        with open(self.path, "a") as fh:
            for row in self.rows[self._written:]:
                fh.write(",".join(repr(float(x)) for x in row) + "\n")
        self._written = len(self.rows)


def keep_rows_until(path: Path, t: float) -> None:
    """Rewrite the CSV ``path`` (header, then rows led by their time) without the rows after
    time ``t`` (a relative 1e-9 of t allows for the window end's round-off)."""
    lines = path.read_text().splitlines()
    kept = [ln for ln in lines[1:] if ln and float(ln.split(",", 1)[0]) <= t * (1 + 1e-9)]
    path.write_text("\n".join([lines[0], *kept]) + "\n")


def against_reference(t, x, t_from: float, ref: tuple[float, float, float]) -> dict:
    """Mean, amplitude and frequency of x(t) over t >= t_from (coupler/series.py
    ``periodic_stats``) with the reference (mean, amplitude, Hz) and the relative errors
    |computed - reference| / |reference| (none when the span has too few periods)."""
    s = periodic_stats(t, x, t_from)
    mean, amp, f = ref
    s["reference"] = {"mean": mean, "amplitude": amp, "frequency": f}
    if s["frequency"] is not None:
        s["err_mean"] = abs(s["mean"] - mean) / max(abs(mean), 1e-300)
        s["err_amplitude"] = abs(s["amplitude"] - amp) / amp
        s["err_frequency"] = abs(s["frequency"] - f) / f
    return s


def table_row(name: str, s: dict) -> dict:
    """One row of a bench's table from :func:`against_reference`'s result."""
    r = s["reference"]
    return {"quantity": name, "mean": s["mean"], "amplitude": s["amplitude"], "frequency": s["frequency"],
            "ref": f"{r['mean']} +- {r['amplitude']} [{r['frequency']}]", "err_amp": s.get("err_amplitude"),
            "err_freq": s.get("err_frequency")}


TABLE = ["quantity", "mean", "amplitude", "frequency", "ref", "err_amp", "err_freq"]


P_SOLVERS = ("PCG", "GAMG")


def p_solver_table(solver: str) -> dict:
    """The override of a case file's ``solvers.p`` table (merged: None deletes a key) that
    makes the pressure's linear solver ``solver`` with the table's tolerances: PCG with DIC
    (the flap's measured choice), or GAMG with its DIC smoother. pFinal and pcorr inherit it
    (fluid_openfoam/solver_settings.py)."""
    if solver == "GAMG":
        return {"solver": "GAMG", "preconditioner": None, "smoother": "DIC"}
    return {"solver": "PCG", "preconditioner": "DIC", "smoother": None}
