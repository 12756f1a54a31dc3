"""Combination of convergence measures (several per data field, several fields).

``combine = "all"`` (default): the window is converged when every measure is satisfied;
``"any"``: when at least one is. ``min_iterations`` forbids convergence before that iteration.
"""

from __future__ import annotations

import numpy as np


class Criteria:
    def __init__(self, measures, combine: str = "all", min_iterations: int = 1):
        if combine not in ("all", "any"):
            raise ValueError(f"combine must be 'all' or 'any', got {combine!r}")
        self.measures = list(measures)
        self.combine = combine
        self.min_iterations = int(min_iterations)
        self.values: dict[str, float] = {}

    def new_window(self) -> None:
        for m in self.measures:
            m.new_window()

    def check(self, iteration: int, residuals: dict[str, np.ndarray], outputs: dict[str, np.ndarray],
              to_reader=None) -> bool:
        """``to_reader``: name -> the data's mapping (values on the writer mesh -> values on the
        reader mesh), needed by measures with ``on = "reader"``."""
        oks = []
        self.values = {}
        mapped = {}
        for i, m in enumerate(self.measures):
            if m.on == "reader":
                if to_reader is None or m.data not in to_reader:
                    raise ValueError(f"measure on {m.data!r} wants the reader's view, but no mapping was given")
                if m.data not in mapped:
                    f = to_reader[m.data]
                    mapped[m.data] = (f(residuals[m.data]), f(outputs[m.data]))
                r, x = mapped[m.data]
            else:
                r, x = residuals[m.data], outputs[m.data]
            v, ok = m.measure(r, x)
            self.values[f"{m.data}:{type(m).__name__.lower()}:{i}"] = v
            oks.append(ok)
        if not oks:
            return True
        done = all(oks) if self.combine == "all" else any(oks)
        return done and iteration >= self.min_iterations
