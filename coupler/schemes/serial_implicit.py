"""Serial-implicit (Gauss-Seidel, strongly coupled) scheme: the serial sweep is iterated within
each window until the convergence criteria hold; the data read by the first participant and
written by a later one are the iterate x of the fixed-point problem x = H(x) that the
accelerator solves (the interface fixed-point formulation of Degroote, Bathe & Vierendeels,
Comput. Struct. 87 (2009) 793, and of Kuettler & Wall, Comput. Mech. 43 (2008) 61).

``lead`` (``participants = ["fluid", "solid"]``, ``lead = ["solid"]``; coupler/schemes/lead.py):
the structure solves first with the predicted load, its displacement d_0 = S(F_pred) is the
first iterate, it is rolled back, and the sweep runs: fluid with d_0, solid with the new load.
On a structure that hardly responds to its load within one window the first residual
S(F(d_0)) - d_0 already meets the measures: one fluid solve per window (solid, fluid, solid).
Otherwise the iterations go on as without a lead, from a better first iterate.
"""

from .lead import Lead
from .serial_explicit import SerialExplicit


class SerialImplicit(Lead, SerialExplicit):
    implicit = True
    parallel = False

    def solve_lead(self, window):
        """The lead participants solve in sweep order with the predicted data, then roll back:
        the sweep of iteration 1 solves them again with what the others give."""
        lead = [p for p in self.order if p in self.lead]
        self.solve_serial(window, lead)
        for p in lead:
            self._call(p, "restore_state")


PLUGIN = SerialImplicit
