"""Parallel-explicit (Jacobi, loosely coupled) scheme: every participant reads the data of the
previous window (or the predictor's extrapolation), all start (``solve_begin``) before any is
waited for (``solve_end``), so participants in other processes compute at the same time; those
are started first (an in-process participant computes inside its ``solve_begin``)."""

from .base import Scheme


class ParallelExplicit(Scheme):
    implicit = False
    parallel = True

    def begin_order(self) -> list[str]:
        """Participants in other processes (``needs.separate_process``) are started first, so
        that they compute while the in-process ones compute inside their ``solve_begin``."""
        sep = [p for p in self.order if self.participants[p].needs.separate_process]
        return sep + [p for p in self.order if p not in sep]

    def sweep(self, window):
        self._run_parallel(window, self.order)

    def _run_parallel(self, window, names: list[str]) -> None:
        """One parallel sweep over ``names`` (all read before any writes)."""
        inputs = {p: self.inputs_for(p) for p in names}
        for p in self.begin_order():
            if p in names:
                self._call(p, "solve_begin", window, inputs[p])
        outputs = {p: self._call(p, "solve_end") for p in names}
        for p in names:
            self.store_outputs(p, outputs[p])


PLUGIN = ParallelExplicit
