"""Lead participants of the implicit schemes (``[coupling] lead = ["solid"]``, this project's
option, not preCICE's): after the predictor, the lead participants solve alone with the
predicted data, and their outputs replace the predictor's extrapolation of the fields they
write. It is a better first iterate, not a change of the fixed point: a converged window is the
same with or without a lead.

Why: a structure whose window-end displacement hardly depends on the window's load (its inertia
or stiffness dominates in one window: the perpendicular flap at rho_s = 3000) turns even a poor
load prediction into a good displacement, d_0 = S(F_pred), far better than extrapolating the
displacement of past windows, and its solve is cheap (a back-substitution). How the schemes use
it:

* parallel-implicit: the lead's solve is its solve of iteration 1 (the others solve with its
  output); from the second iteration on everybody solves in parallel. The led fields enter the
  iterate with a zero first residual.
* serial-implicit with the lead last in the sweep (``participants = ["fluid", "solid"]``,
  ``lead = ["solid"]``): the lead's pre-solve gives the first iterate d_0 of the Gauss-Seidel
  iteration on the displacement, then the lead is rolled back (``restore_state``) and the sweep
  runs as usual: the fluid solves with d_0, the solid with the fluid's new load, and the window
  is accepted when |S(F(d_0)) - d_0| meets the measures. With H = S o F and
  |H(a) - H(b)| <= rho |a - b| (rho = |dS/dF| |dF/dd|, small for a heavy or stiff structure),
  r_1 = S(F(d_0)) - S(F_pred) is the load's prediction error damped by the structure's
  sensitivity, so one fluid solve per window suffices whenever |dS/dF| |F(d_0) - F_pred| meets
  the measure; otherwise the fluid solves again with the accelerated displacement (ordinary
  iterations). Accepted values satisfy |d~ - d*| <= rho / (1 - rho) |r| and the fluid used a
  displacement within |r| of the accepted one (Kuettler & Wall, Comput. Mech. 43 (2008) 61, the
  interface fixed point d = S(F(d)) of Gauss-Seidel coupling).
"""

from __future__ import annotations

from .base import CouplingError, iterated_names


class Lead:
    """Mixin of an implicit scheme (before the scheme's class in the bases): the ``lead``
    option, the data its pre-solve needs predicted, and the pre-solve after the predictor. A
    scheme using it defines :meth:`solve_lead`."""

    DEFAULTS = {"lead": []}

    def __init__(self, participants, data, *, lead: list[str] | None = None, **options):
        self.lead = list(lead or [])
        super().__init__(participants, data, **options)
        problem = self.lead_problem(self.lead, self.order, list(self.data.values()))
        if problem:
            raise CouplingError(f"lead: {problem}")

    @classmethod
    def lead_problem(cls, lead: list[str], order: list[str], data) -> str | None:
        """Why ``lead`` cannot lead this scheme's sweep over ``order`` exchanging ``data``
        (objects with name, writer, reader), or None. Used by the case-file validation too."""
        unknown = [p for p in lead if p not in order]
        if unknown:
            return f"participants {unknown} are not coupled"
        if lead and len(set(lead)) == len(order):
            return "at least one participant must follow the lead"
        iterated = iterated_names(cls.parallel, order, data)
        for p in lead:
            if not any(d.writer == p and d.name in iterated for d in data):
                return (f"{p!r} writes none of the iterated data ({', '.join(iterated)}): its first solve "
                        "would be repeated with the same input; put it after the participants it reads from")
        return None

    def predicted_data(self) -> list[str]:
        """The iterated data and, for the lead's pre-solve, the data the lead reads."""
        own = super().predicted_data()
        return own + [d.name for d in self.data.values() if d.reader in self.lead and d.name not in own]

    def predict(self, window):
        """The predictor's extrapolation, then the lead participants solve with it: their
        outputs are the first iterate of the fields they write."""
        super().predict(window)
        if self.lead:
            self.solve_lead(window)

    def solve_lead(self, window) -> None:
        raise NotImplementedError
