"""Small-mesh versions of the coupled cases, a few windows each, asserting physics: the
interface force balance (what the fluid exerts is what the solid is loaded with), symmetry
where the case has it, and regression values with stated tolerances."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cases import bench_tools, runner
from coupler.observers import Observer
from fluid_openfoam.participant import ADAPTER_LIB

pytestmark = pytest.mark.skipif(not ADAPTER_LIB.exists(), reason="adapter not built: run make setup")
ROOT = runner.ROOT


class Capture(Observer):
    """Every window: the fluid's total force and the total of what the solid receives."""

    def __init__(self, run):
        self.run = run
        self.fluid_total, self.solid_total, self.disp, self.gross = [], [], [], []

    def window_accepted(self, scheme, window, record):
        d = scheme.data["Force"]
        self.fluid_total.append(d.value.sum(axis=0))
        self.gross.append(np.abs(d.value).sum(axis=0))
        self.solid_total.append(d.mapping.map(d.value).sum(axis=0))
        self.disp.append(scheme.data["Displacement"].value.copy())


def _run(case_file: str, tmp: Path, windows: int, overrides: dict | None = None):
    path = ROOT / case_file
    dt = runner.load(path).run.dt
    case = bench_tools.scene(path, tmp, {"run": {"history": False}}, overrides or {}, end=windows * dt)
    res = runner.run(case, observers=[Capture])
    return res, res.observers[0]


def test_flap_force_balance_and_tip_regression(tmp_path):
    res, cap = _run("cases/perpendicular_flap/case.toml", tmp_path, 5)
    f, s = np.array(cap.fluid_total), np.array(cap.solid_total)
    assert np.allclose(s, f, rtol=1e-10, atol=1e-12 * np.abs(f).max())   # conservative transfer
    assert np.all(f[:, 0] > 0)                                            # drag pushes downstream
    tip = runner.read_csv(tmp_path / "watch_tip.csv")
    # regression (this code, 2790-cell mesh, dt 0.01): tip_x(0.05) = 4.99e-3 m, within 3 %
    assert tip["tip_x"][-1] == pytest.approx(4.99e-3, rel=0.03)
    assert res.iters_max <= 8


# The tube's meshes are symmetric under quarter turns, so the wall pressure's radial forces cancel
# up to what is left unconverged: the fluid's linear solves (here 1e-12, no relative stop) and the
# coupling's fixed point (here 1e-9 relative on the displacement). The fixed-point error has an
# asymmetric part up to the limit, and the force's relative change is 100-170x the displacement's
# on this case (docs/results/elastic_tube_3d.md), so net / gross < 170 x 1e-9 < 2e-7 (measured
# 1.1e-11; the case file's own 1e-5 coupling limit gives 2.8e-6).
TIGHT_SOLVES = {"participants": {"fluid": {"solvers": runner.Replace(
    {f: {"tolerance": 1e-12, "rel_tol": 0.0} for f in ("p", "U", "cellDisplacement")})}},
    "coupling": {"convergence": [{"type": "relative", "data": "Displacement", "limit": 1e-9}]}}


def test_tube_force_balance_and_axisymmetry(tmp_path):
    res, cap = _run("cases/elastic_tube_3d/case.toml", tmp_path, 3, TIGHT_SOLVES)
    f, s = np.array(cap.fluid_total), np.array(cap.solid_total)
    assert np.allclose(s, f, rtol=1e-9, atol=1e-9 * np.abs(f).max())
    # the wall pressure's radial forces cancel around the tube (bound derived at TIGHT_SOLVES)
    assert np.all(np.abs(f[:, :2]) < 2e-7 * np.array(cap.gross)[:, :2])
    run = cap.run
    pts = run.meshes["solid"]["solid_wet"].points
    r = np.hypot(pts[:, 0], pts[:, 1])
    ur = (cap.disp[-1][:, :2] * pts[:, :2]).sum(axis=1) / r
    ring = np.abs(pts[:, 2] - pts[np.argmin(np.abs(pts[:, 2] - 0.005)), 2]) < 1e-9
    assert ur[ring].mean() > 0                                  # the pressure pulse pushes outward
    assert ur[ring].std() < 0.02 * ur[ring].mean()              # axisymmetric response
    assert res.iters_max <= 20


def test_fsi1_force_balance_and_early_drag(tmp_path):
    res, cap = _run("cases/turek_hron/case.toml", tmp_path, 5,
                    {"participants": {"fluid": {"generator_params": {"level": 1}}}})
    f, s = np.array(cap.fluid_total), np.array(cap.solid_total)
    assert np.allclose(s, f, rtol=1e-10, atol=1e-12 * np.abs(f).max())
    # by symmetry of the ramped inflow about y = 0.205 (up to the flag's asymmetric mounting),
    # the flag's lift is small compared with its drag in the first windows
    assert np.all(np.abs(f[:, 1]) < 0.2 * np.abs(f[:, 0]))
