"""The coupled 1/6 valve of the bench (seed 000, reduced geometry: params.py): the dolfinx
fluid on the root, the leaflet, the control points that couple them and the monolithic Newton
system (solid_fenicsx/valve)."""

from __future__ import annotations

import numpy as np

from solid_fenicsx.valve.coupling import (ComponentDofs, Coupling, PointLocator,
                                          control_points_on_quads, evaluation_matrix)
from solid_fenicsx.valve.fluid import FluidNS
from solid_fenicsx.valve.leaflet import Leaflets
from solid_fenicsx.valve.monolithic import MonolithicValve, NewtonOptions

from . import mesh as M
from . import params as P


# A control point may pass the contact plane by the contact penalty's penetration or, without
# contact, by the free edge's overshoot; within this distance of the fluid mesh (3 % of the seed
# level's h = 1.7 mm) it is evaluated in its closest cell (PointLocator), beyond it the step
# fails. With kappa = 1e9 Pa/m the free edge carries the diastolic load on a band about one
# leaflet thickness wide: a control point 11.7 um beyond the plane stopped a run at 1e-5.
FLUID_LOCATOR_TOLERANCE = 5e-5


def contact_planes(kappa: float):
    """Leaflet contact (Leaflets ``contact``) with the neighbouring leaflet's mirror image, the
    contact plane theta = 60 deg, and with the symmetry plane y = 0 (the leaflet's own mirror
    image); penalty kappa [Pa/m]. Empty for kappa = 0."""
    if not kappa:
        return ()
    return [((-np.sin(P.THETA_C), np.cos(P.THETA_C), 0.0), 0.0, kappa), ((0.0, -1.0, 0.0), 0.0, kappa)]


def build(level: str, dt: float, per_side: int = 1, pair: str = "taylor_hood",
          root: str = "sinus", max_it: int = 25, fixed: bool = False, rho_f: float = P.RHO,
          contact_kappa: float = 0.0):
    """The coupled 1/6 valve. ``fixed``: the leaflet held in its stress-free closed shape (every
    leaflet dof Dirichlet; the held-closed study, bench_closed.py); ``rho_f = 0``: Stokes flow;
    ``contact_kappa`` > 0: leaflet-leaflet contact by a penalty (``contact_planes``)."""
    h_near, h_far, nr, nc, nt = P.LEVELS[level]
    fm, fft = M.fluid_mesh(h_near, h_far, root=root)
    fluid = FluidNS(fm, fft, rho=rho_f, mu=P.ETA, dt=dt, inlet=None,
                    walls=[P.TAG_WALL], outlet=P.TAG_OUTLET, inlet_traction=P.TAG_INLET,
                    extra_zero=[(1, P.TAG_SYM)],
                    normal_zero=[(P.TAG_CONTACT, (-np.sin(P.THETA_C), np.cos(P.THETA_C), 0.0))],
                    backflow_tags=[P.TAG_OUTLET, P.TAG_INLET], pair=pair)
    sm, sft, quads = M.leaflet_mesh(nr, nc, nt)
    leaf = Leaflets(sm, sft, clamped=P.TAG_CLAMP, dt=dt, model="incompressible", G=P.G,
                    rho=P.RHO, inertia=True, extra_zero=[(1, P.TAG_LSYM)],
                    quadrature_degree=4, fixed=fixed, contact=contact_planes(contact_kappa))
    X, w = control_points_on_quads(quads, per_side)
    cpl = Coupling(PointLocator(fm, FLUID_LOCATOR_TOLERANCE), ComponentDofs.mixed_velocity(fluid.W, 3),
                   PointLocator(sm), leaf.dofs, X, w)
    system = MonolithicValve(fluid, leaf, cpl, dt, NewtonOptions(max_it=max_it))
    verts = quads.reshape(-1, 3)
    Ev = evaluation_matrix(PointLocator(sm), leaf.dofs, verts, np.ones(len(verts)))
    return system, fluid, leaf, cpl, quads, Ev
