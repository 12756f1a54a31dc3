"""Serial-explicit (loosely coupled, staggered) scheme: once per window, participants solve in
order, each with the latest data (seed 001's CFD -> CSD -> CMD once per step; Felippa, Park &
Farhat, CMAME 190 (2001) 3247, conventional serial staggered procedure). The data read before
they are written in the window come from the predictor (default: the last window's values).
No checkpoints, no convergence test; unstable with strong added mass (Causin, Gerbeau & Nobile,
CMAME 194 (2005) 4506)."""

from .base import Scheme


class SerialExplicit(Scheme):
    implicit = False
    parallel = False

    def sweep(self, window):
        self.solve_serial(window, self.order)

    def solve_serial(self, window, names: list[str]) -> None:
        """``names`` solve one after the other, each with the latest data."""
        for p in names:
            inputs = self.inputs_for(p)
            self._call(p, "solve_begin", window, inputs)
            self.store_outputs(p, self._call(p, "solve_end"))


PLUGIN = SerialExplicit
