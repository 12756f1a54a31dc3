"""What the Turek-Hron benches measure every window: drag and lift on cylinder + flag."""

from __future__ import annotations

from pathlib import Path

from coupler.observers import Observer


class Loads(Observer):
    """Drag and lift per window: the flag's face forces plus the cylinder's monitor total.
    With ``path``, the rows are also appended to a CSV (time, drag, lift) every ``every``
    windows and when the run ends (or stops), so a long run that stops or is killed leaves its
    load history on disk."""

    def __init__(self, run, path: Path | None = None, every: int = 100):
        self.fluid = run.participants["fluid"]
        self.rows = []
        self.path, self.every, self._written = path, every, 0
        if path is not None:
            Path(path).write_text("time,drag,lift\n")

    def window_accepted(self, scheme, window, record):
        f = scheme.data["Force"].value.sum(axis=0) + self.fluid.monitor_forces["cylinder"]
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
