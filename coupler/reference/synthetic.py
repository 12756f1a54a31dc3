"""Synthetic linear participants on arbitrary interface point clouds (pure numpy), for mapping
and overhead benchmarks: a "fluid" whose force responds to the wall displacement like an added
mass, and a "solid" whose displacement responds to the force pointwise.

    fluid:  F_i = (f0 - m_a * d_i) * A_i      (per face, d mapped onto the fluid faces)
    solid:  d_j = c * F_j / A_j               (per node, F mapped conservatively)

With m_a c > 1 the Gauss-Seidel iteration diverges (like strong added mass) and the fixed point
is d = c f0 / (1 + m_a c) where the meshes match. Neither has a state: both resume anywhere.
"""

from __future__ import annotations

import numpy as np

from ..participant import InterfaceMesh, Participant


class SyntheticFluid(Participant):
    reads = {"displacement": "faces"}
    writes = {"force": "faces"}
    components = {"force": 3}

    def __init__(self, points, areas, f0=1.0, added_mass=5.0, name="fluid"):
        super().__init__()
        self.name = name
        self.points, self.areas = np.asarray(points, float), np.asarray(areas, float)
        self.f0, self.m = float(f0), float(added_mass)

    def start(self):
        return {"faces": InterfaceMesh("faces", self.points)}

    def solve(self, window, inputs):
        d = inputs["displacement"]
        return {"force": (self.f0 - self.m * d) * self.areas[:, None]}

    def resume_at(self, t, index):
        """Nothing to restore: the force depends on the window's input alone."""


class SyntheticSolid(Participant):
    reads = {"force": "nodes"}
    writes = {"displacement": "nodes"}
    components = {"displacement": 3}

    def __init__(self, points, areas, compliance=1.0, name="solid"):
        super().__init__()
        self.name = name
        self.points, self.areas = np.asarray(points, float), np.asarray(areas, float)
        self.c = float(compliance)

    def start(self):
        return {"nodes": InterfaceMesh("nodes", self.points)}

    def solve(self, window, inputs):
        return {"displacement": self.c * inputs["force"] / self.areas[:, None]}

    def resume_at(self, t, index):
        """Nothing to restore: the displacement depends on the window's input alone."""


def cylinder_cloud(n_theta: int, n_z: int, radius=0.005, length=0.05, shift=0.0):
    """Cell-centre-like points on a cylinder surface and their (equal) areas."""
    th = (np.arange(n_theta) + 0.5 + shift) * 2 * np.pi / n_theta
    z = (np.arange(n_z) + 0.5) * length / n_z
    T, Z = np.meshgrid(th, z, indexing="ij")
    pts = np.column_stack([radius * np.cos(T.ravel()), radius * np.sin(T.ravel()), Z.ravel()])
    area = np.full(len(pts), 2 * np.pi * radius * length / len(pts))
    return pts, area
