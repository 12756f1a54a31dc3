"""What the 3-D valve bench measures at every step, on the deformed leaflet: the orifice area
(the part of the cross-section its projection leaves open), how far its free edge passes the
contact plane, where the remaining orifice is (coaptation), and the flow through the leaflet
(Leakage)."""

from __future__ import annotations

import numpy as np

from solid_fenicsx.valve.coupling import ComponentDofs, PointLocator, evaluation_matrix

from . import params as P


def _sector_grid(n: int = 160):
    """Cell-centred sample points of the 1/6 cross-section (rho < r, 0 < theta < 60 deg)."""
    xs = (np.arange(n) + 0.5) / n * P.R
    X, Y = np.meshgrid(xs, xs)
    X, Y = X.ravel(), Y.ravel()
    th = np.arctan2(Y, X)
    inside = (np.hypot(X, Y) < P.R) & (th < P.THETA_C)
    return np.column_stack([X[inside], Y[inside]]), (P.R / n) ** 2


GRID, CELL_AREA = _sector_grid()


def _in_triangles(p, a, b, c):
    """Boolean (npts,) whether each point lies in any of the triangles (a, b, c: (nt, 2))."""
    hit = np.zeros(len(p), dtype=bool)
    for ai, bi, ci in zip(a, b, c):
        v0, v1 = bi - ai, ci - ai
        det = v0[0] * v1[1] - v0[1] * v1[0]
        if abs(det) < 1e-30:
            continue
        d = p - ai
        l1 = (d[:, 0] * v1[1] - d[:, 1] * v1[0]) / det
        l2 = (v0[0] * d[:, 1] - v0[1] * d[:, 0]) / det
        hit |= (l1 >= 0) & (l2 >= 0) & (l1 + l2 <= 1)
    return hit


def deformed_face(quads, Ev, z):
    return (quads.reshape(-1, 3) + (Ev @ z).reshape(-1, 3)).reshape(quads.shape)


def orifice_area(quads, Ev, z) -> float:
    """Part of the 1/6 cross-section not covered by the xy-projection of the deformed
    ventricular face (sampled on a 160 x 160 grid; folds and overlaps counted once)."""
    x = deformed_face(quads, Ev, z)[..., :2]
    a, b, c, d = x[:, 0], x[:, 1], x[:, 2], x[:, 3]
    covered = _in_triangles(GRID, np.vstack([a, a]), np.vstack([b, c]), np.vstack([c, d]))
    return float((~covered).sum() * CELL_AREA)


def contact_penetration(quads, Ev, z) -> float:
    """Largest distance by which the leaflet's face vertices pass the contact plane
    theta = 60 deg (into the neighbouring leaflet's sixth); 0 if none."""
    x = deformed_face(quads, Ev, z).reshape(-1, 3)
    n = np.array([-np.sin(P.THETA_C), np.cos(P.THETA_C)])
    return float(max(0.0, (x[:, :2] @ n).max()))


def coaptation(quads, Ev, z) -> dict:
    """Where the remaining orifice of a closing valve is (1/6 valve, m, m^2):
    ``tip_radius``, the smallest radius of the deformed ventricular face (0.6 mm for the
    stress-free leaflet, whose central hole it bounds); ``free_edge_gap``, the largest distance
    of the free edge (the face vertices in the contact plane theta = 60 deg of the reference)
    from that plane (0 where it touches or passes it: the neighbouring leaflet's mirror image);
    ``orifice_central_sixth``, the uncovered part of the cross-section within rho < R / 4."""
    ref = quads.reshape(-1, 3)
    x = deformed_face(quads, Ev, z).reshape(-1, 3)
    edge = np.abs(np.arctan2(ref[:, 1], ref[:, 0]) - P.THETA_C) < 1e-9
    n = np.array([-np.sin(P.THETA_C), np.cos(P.THETA_C)])
    xq = x.reshape(quads.shape)[..., :2]
    a, b, c, d = xq[:, 0], xq[:, 1], xq[:, 2], xq[:, 3]
    central = np.hypot(GRID[:, 0], GRID[:, 1]) < P.R / 4
    covered = _in_triangles(GRID[central], np.vstack([a, a]), np.vstack([b, c]), np.vstack([c, d]))
    return dict(tip_radius=float(np.hypot(x[:, 0], x[:, 1]).min()),
                free_edge_gap=float(max(0.0, -(x[edge, :2] @ n).min())),
                orifice_central_sixth=float((~covered).sum() * CELL_AREA))


class Leakage:
    """Flow through the leaflet: the relative velocity (v_f - v_s) . n over the ventricular face
    gamma^i, sampled at 3 x 3 Gauss points per quad (between and at the control points) on the
    start-of-step interface (where the step's constraint was enforced), with the deformed face's
    normal and area. ``abs`` is int |(v_f - v_s).n| dA, ``net`` int (v_f - v_s).n dA (n towards
    the aorta side; positive: fluid passing through the leaflet downstream), both for 1/6."""

    def __init__(self, quads, leaf, fluid, dt):
        g = (1 + np.array([-np.sqrt(3 / 5), 0.0, np.sqrt(3 / 5)])) / 2
        gw = np.array([5, 8, 5]) / 18
        U, V = np.meshgrid(g, g, indexing="ij")
        self.uv = np.column_stack([U.ravel(), V.ravel()])
        self.gw = np.outer(gw, gw).ravel()
        a, b, c, d = (quads[:, i, None, :] for i in range(4))
        u, v = self.uv[None, :, 0, None], self.uv[None, :, 1, None]
        X = (1 - u) * (1 - v) * a + u * (1 - v) * b + u * v * c + (1 - u) * v * d
        self.nq = len(quads)
        self.X = X.reshape(-1, 3)
        sl = PointLocator(leaf.mesh)
        self.Es = evaluation_matrix(sl, leaf.dofs, self.X, np.ones(len(self.X)))
        verts = quads.reshape(-1, 3)
        self.Ev = evaluation_matrix(sl, leaf.dofs, verts, np.ones(len(verts)))
        self.quads = quads
        self.fl = PointLocator(fluid.mesh)
        self.fdofs = ComponentDofs.mixed_velocity(fluid.W, 3)
        self.leaf, self.fluid, self.dt = leaf, fluid, dt

    def __call__(self, dt=None):
        dt = dt or self.dt
        z, zn = self.leaf.z.x.array, self.leaf.z_n.x.array
        xk = self.X + (self.Es @ zn).reshape(-1, 3)
        # sample points of a free edge that has passed the contact plane (the penetration
        # measured below, a fraction of a mm) are put back onto it: the fluid lives in the wedge
        nc = np.array([-np.sin(P.THETA_C), np.cos(P.THETA_C), 0.0])
        out = xk @ nc
        xk = xk - np.maximum(out, 0.0)[:, None] * nc[None, :]
        xk[:, 1] = np.maximum(xk[:, 1], 0.0)
        vs = (self.Es @ (z - zn)).reshape(-1, 3) / dt
        Ef = evaluation_matrix(self.fl, self.fdofs, xk, np.ones(len(xk)))
        vf = (Ef @ self.fluid.w.x.array).reshape(-1, 3)
        xq = (self.quads.reshape(-1, 3) + (self.Ev @ zn).reshape(-1, 3)).reshape(self.quads.shape)
        a, b, c, d = (xq[:, i, None, :] for i in range(4))
        u, v = self.uv[None, :, 0, None], self.uv[None, :, 1, None]
        xu = (1 - v) * (b - a) + v * (c - d)      # d x / d u of the bilinear face
        xv = (1 - u) * (d - a) + u * (c - b)
        nA = np.cross(xu, xv) * self.gw[None, :, None]   # area-weighted normal
        nA = nA.reshape(-1, 3)
        if nA[:, 2].sum() < 0:  # orient towards the aorta (+z for the closed leaflet)
            nA = -nA
        fl = np.sum((vf - vs) * nA, axis=1)
        return dict(abs=float(np.abs(fl).sum()), net=float(fl.sum()))


def step_row(t, phase, dpn, info, fluid, leaf, quads, Ev, leak, dt) -> dict:
    """Everything measured after one step (1/6 valve values are ``*_sixth``)."""
    z = leaf.z.x.array
    return dict(time=t, phase=phase, dp=dpn, orifice_area_sixth=orifice_area(quads, Ev, z),
                flow_rate_sixth=fluid.flux(P.TAG_OUTLET),
                inflow_rate_sixth=-fluid.flux(P.TAG_INLET),
                contact_plane_flux_sixth=fluid.flux(P.TAG_CONTACT),
                # the leaflet velocity of the last substep, if the step was split
                leakage_sixth=leak(dt / info.substeps), substeps=info.substeps,
                newton=info.newton_iterations,
                contact_penetration=contact_penetration(quads, Ev, z),
                **coaptation(quads, Ev, z),
                seconds=info.seconds,
                max_displacement=float(np.abs(z * leaf.disp_mask).max()))


def print_row(row: dict) -> None:
    """One line per step, full-valve values in mm^2, ml/s and mm."""
    print(f"t={row['time']:.4f} dp={row['dp']:7.1f} area={row['orifice_area_sixth'] * 6e6:7.2f} mm^2 "
          f"Q={row['flow_rate_sixth'] * 6e6:8.2f} ml/s "
          f"Qin={row['inflow_rate_sixth'] * 6e6:8.2f} "
          f"Qc={row['contact_plane_flux_sixth'] * 6e6:.1e} "
          f"leak={row['leakage_sixth']['abs'] * 6e6:.2f}/{row['leakage_sixth']['net'] * 6e6:.2f} "
          f"newton={row['newton']} "
          f"{row['seconds']:.1f}s dmax={row['max_displacement'] * 1e3:.3f}mm "
          f"pen={row['contact_penetration'] * 1e3:.3f}mm "
          f"tip={row['tip_radius'] * 1e3:.2f}mm gap={row['free_edge_gap'] * 1e3:.2f}mm",
          flush=True)
