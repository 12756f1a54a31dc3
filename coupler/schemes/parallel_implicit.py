"""Parallel-implicit (Jacobi, strongly coupled) scheme: the parallel sweep is iterated; every
exchanged field is part of the iterate, accelerated together with per-data scaling
(Mehl, Uekermann, Bijl, Blom, Gatzhammer & van Zuijlen, "Parallel coupling numerics for
partitioned fluid-structure interaction simulations", Comput. Math. Appl. 71 (2016)).

``lead`` (``[coupling] lead = ["solid"]``, coupler/schemes/lead.py): the lead participants
solve first in the first iteration of every window, with the predicted data, and their outputs
replace the predictor's extrapolation for the others; from the second iteration on everybody
solves in parallel. Their fields then enter the iterate with a zero first residual.

Why here: in a Jacobi sweep each participant sees only the other's extrapolated output, and on
a structure whose window-end displacement hardly depends on the window's load (its inertia
dominates: the perpendicular flap, rho_s = 3000, rho_f = 1) while the fluid's force depends
strongly on the wall's motion (nu = 1), the first-iteration force error is the displacement
predictor's error, and one more iteration is needed only to carry the solid's answer to the
fluid. The cost is the lead's first solve, not overlapped, once per window.
"""

from .lead import Lead
from .parallel_explicit import ParallelExplicit


class ParallelImplicit(Lead, ParallelExplicit):
    implicit = True
    parallel = True

    def solve_lead(self, window):
        """The lead's solve is its solve of iteration 1."""
        self._run_parallel(window, self.lead)

    def sweep(self, window):
        if self.lead and window.iteration == 1:   # the lead has solved this iteration already
            self._run_parallel(window, [p for p in self.order if p not in self.lead])
        else:
            super().sweep(window)


PLUGIN = ParallelImplicit
