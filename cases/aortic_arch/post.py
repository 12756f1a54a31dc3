"""Wall stresses in the seed's terms (seed 001, section 3, Figs. 3-8).

Frame. At a wall point x, e_r points away from the centreline (radial), e_s is the centreline
tangent in the flow direction (longitudinal) and e_t = e_s x e_r (circumferential), taken in the
reference configuration (geometry.Arch.frame). The Cauchy stress sigma of the linear wall
(seed 001, Eqs. 15-16) gives sigma_rr (radial), sigma_tt (circumferential), sigma_ss
(longitudinal) and the shear sigma_rs (radial-longitudinal, the component that carries the
fluid's wall shear into the wall; sigma_rt and sigma_ts are recorded as well).

Along the arch. The arch angle alpha (0..180 degrees, geometry.py) positions a station in the
median longitudinal section y = 0. The "outer wall" is the greater curvature (the wall at
c(alpha) + r n(alpha), r in [R, R + h]); the seed's "mean stress" is the "average stress of
the transverse cross wall", here the through-thickness average along that radial line,

    sigma_mean(alpha) = (1/h) int_R^{R+h} sigma(c(alpha) + r n(alpha)) dr,

evaluated layer by layer with Gauss-Legendre points (exact for the piecewise-polynomial stress
up to degree 2 n_gauss - 1 per layer, ignoring the element boundaries). The same is recorded for
the lesser curvature (-n(alpha)) as extra information.

Through-wall profiles: sigma at ``n_per_layer`` points inside each layer (the stress is
discontinuous at the layer interfaces), at alpha = 22.5, 67.5, 112.5, 157.5 degrees (seed
Figs. 5-8), on the greater curvature.
"""

from __future__ import annotations

import numpy as np

from . import geometry as g

ALPHAS_PROFILE = (22.5, 67.5, 112.5, 157.5)
COMPONENTS = ("rr", "tt", "ss", "rs", "rt", "ts")
SEED_NAMES = {"tt": "circumferential", "ss": "longitudinal", "rr": "radial", "rs": "shear"}


class StressSampler:
    """Cauchy stress of a :class:`solid_fenicsx.solver.WallSolver` at arbitrary wall points."""

    def __init__(self, solver, arch: g.Arch = g.Arch()):
        from dolfinx import fem, geometry

        self.solver, self.arch = solver, arch
        msh = solver.msh
        k = max(solver.degree - 1, 1)
        T = fem.functionspace(msh, ("DG", k, (3, 3)))
        self.sigma = fem.Function(T, name="cauchy_stress")
        self.expr = fem.Expression(solver.cauchy3(solver.u_n), T.element.interpolation_points)
        self._geometry = geometry
        self._bb = geometry.bb_tree(msh, msh.topology.dim)
        self._cells: dict[bytes, np.ndarray] = {}

    def update(self) -> None:
        """Stress of the accepted state u_n."""
        self.sigma.interpolate(self.expr)

    def cells_of(self, x: np.ndarray) -> np.ndarray:
        """The cell that contains each point (-1: none), cached per point set.

        ``solid_fenicsx.meshes.containing_cells``: among the bounding-box candidates, the cell
        whose pull-back lies inside the reference hexahedron (the least outside, for points on a
        face). dolfinx's
        ``compute_colliding_cells`` tests the convex hull of a cell's nodes, which for the
        curved Q2 cells is not the cell: next to a layer interface on a convex side it can
        miss the cell that holds the point and return only the neighbour in the other layer
        (measured: 40 of the 333 along-arch points of the coarse mesh, 5 of the 18 profile
        points at 67.5 deg on the medium mesh, before this test was added)."""
        key = x.tobytes()
        if key in self._cells:
            return self._cells[key]
        from solid_fenicsx.meshes import containing_cells

        out = containing_cells(self.solver.msh, x, self._bb)
        self._cells[key] = out
        return out

    def tensors(self, x: np.ndarray) -> np.ndarray:
        """(n, 3, 3) Cauchy stress at points x (n, 3); serial (the case runs the wall on one rank)."""
        x = np.ascontiguousarray(x, dtype=np.float64)
        cells = self.cells_of(x)
        out = np.full((len(x), 9), np.nan)
        for i in range(len(x)):
            if cells[i] >= 0:
                out[i] = self.sigma.eval(x[i:i + 1], cells[i:i + 1]).reshape(-1)
        s = out.reshape(-1, 3, 3)
        return 0.5 * (s + s.transpose(0, 2, 1))

    def components(self, x: np.ndarray) -> dict[str, np.ndarray]:
        """Local-frame components (COMPONENTS) at points x."""
        s = self.tensors(x)
        _, er, et, es = self.arch.frame(x)
        c = {}
        for name, (a, b) in {"rr": (er, er), "tt": (et, et), "ss": (es, es), "rs": (er, es),
                             "rt": (er, et), "ts": (et, es)}.items():
            c[name] = np.einsum("ni,nij,nj->n", a, s, b)
        return c


def gauss_through_wall(arch: g.Arch, n_gauss: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Radii and weights w (sum 1) for (1/h) int_R^{R+h} f dr, n_gauss Gauss points per layer."""
    xi, wi = np.polynomial.legendre.leggauss(n_gauss)
    r, w = [], []
    radii = arch.radii
    for a, b in zip(radii[:-1], radii[1:]):
        r.extend(0.5 * (a + b) + 0.5 * (b - a) * xi)
        w.extend(0.5 * (b - a) * wi / arch.h)
    return np.array(r), np.array(w)


def profile_radii(arch: g.Arch, n_per_layer: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """Radii strictly inside each layer (cell-centred in n_per_layer slices) and layer tags."""
    r, lay = [], []
    radii = arch.radii
    for k, (a, b) in enumerate(zip(radii[:-1], radii[1:]), start=1):
        r.extend(a + (b - a) * (np.arange(n_per_layer) + 0.5) / n_per_layer)
        lay.extend([k] * n_per_layer)
    return np.array(r), np.array(lay)


def wall_points(arch: g.Arch, alpha_deg: float, radii: np.ndarray, side: float = 1.0) -> np.ndarray:
    """Points c(alpha) + side r n(alpha) in the median section (side +1 greater curvature)."""
    return arch.centre(alpha_deg)[None, :] + side * np.outer(radii, arch.normal(alpha_deg))


def along_arch(sampler: StressSampler, alphas=np.arange(0.0, 180.01, 5.0), n_gauss: int = 3,
               side: float = 1.0) -> dict[str, np.ndarray]:
    """Through-thickness mean of each component at each alpha (module docstring)."""
    arch = sampler.arch
    r, w = gauss_through_wall(arch, n_gauss)
    pts = np.concatenate([wall_points(arch, a, r, side) for a in alphas])
    comp = sampler.components(pts)
    out = {"alpha": np.asarray(alphas, float)}
    for k, v in comp.items():
        out[k] = (v.reshape(len(alphas), len(r)) * w[None, :]).sum(axis=1)
    return out


def through_wall(sampler: StressSampler, alphas=ALPHAS_PROFILE, n_per_layer: int = 6) -> dict:
    """Profiles sigma(r) at the given alphas on the greater curvature."""
    arch = sampler.arch
    r, lay = profile_radii(arch, n_per_layer)
    out = {"r": r, "layer": lay, "alphas": list(alphas)}
    for a in alphas:
        comp = sampler.components(wall_points(arch, a, r))
        out[f"{a:g}"] = comp
    return out


def lame_mean_hoop(p: float, arch: g.Arch = g.Arch()) -> float:
    """Through-thickness mean circumferential stress of a thick cylinder under inner pressure p:
    exactly p R / h (equilibrium of half the ring), the thin-wall (Laplace) value."""
    return p * arch.R / arch.h
