"""The closed 3-D valve (cases/valve_3d): the coaptation measures of the bench, and the flow
through the leaflet held shut in its stress-free closed shape (cases/valve_3d/bench_closed.py), Stokes
on the paper_size sinus mesh with 2 x 2 control points per leaflet face. docs/valve.md, "Flow
through the held closed valve", has the full density study these pin."""

import numpy as np
import pytest
import scipy.sparse as sp

pytest.importorskip("dolfinx_solver")
from cases.valve_3d import bench_closed as C  # noqa: E402
from cases.valve_3d import findings as F  # noqa: E402
from cases.valve_3d import mesh as M  # noqa: E402
from cases.valve_3d import params as P  # noqa: E402
from cases.valve_3d import sampling as S  # noqa: E402


def _reference_quads():
    _, _, nr, nc, nt = P.LEVELS["paper_size"]
    return M.leaflet_mesh(nr, nc, nt)[2]


def test_coaptation_measures_of_the_closed_and_a_rotated_leaflet():
    """Stress-free leaflet: the tip bounds the central hole (radius RHO0 r), the free edge lies
    in the contact plane, and the uncovered centre is the hole (to the 160 x 160 sampling grid,
    cell 0.075 mm). Rotated rigidly about the axis by -delta: the free edge leaves the plane by
    r_max sin(delta) exactly, and the uncovered centre grows by the wedge that opens there."""
    quads = _reference_quads()
    Ev = sp.identity(quads.size, format="csr")
    c = S.coaptation(quads, Ev, np.zeros(quads.size))
    hole = 0.5 * P.THETA_C * (P.RHO0 * P.R) ** 2
    assert c["tip_radius"] == pytest.approx(P.RHO0 * P.R, rel=1e-12)
    assert c["free_edge_gap"] < 1e-15
    assert c["orifice_central_sixth"] == pytest.approx(hole, rel=0.1)
    delta = np.radians(2.0)
    x = quads.reshape(-1, 3)
    rot = np.array([[np.cos(delta), np.sin(delta), 0], [-np.sin(delta), np.cos(delta), 0], [0, 0, 1]])
    c2 = S.coaptation(quads, Ev, (x @ rot.T - x).ravel())
    r_edge = np.hypot(x[:, 0], x[:, 1]).max()
    assert c2["free_edge_gap"] == pytest.approx(r_edge * np.sin(delta), rel=1e-9)
    wedge = 0.5 * delta * (P.R / 4) ** 2 - 0.5 * delta * (P.RHO0 * P.R) ** 2
    assert c2["orifice_central_sixth"] - c["orifice_central_sixth"] == pytest.approx(wedge, rel=0.15)


@pytest.mark.dolfinx
@pytest.mark.parametrize("pair, most, least", [("crouzeix_raviart", 0.005, 0.0),
                                               ("taylor_hood", 0.2, 0.05)])
def test_held_closed_valve_backflow(pair, most, least):
    """Held shut under a reversed pressure difference, the valve passes (fraction of the Stokes
    backflow through the same wedge without a leaflet): Crouzeix-Raviart 0.24 %, all of it
    through the leaflet between the control points (the face integral accounts for it to 15 %);
    Taylor-Hood 9.6 %, as in 2-D a leak its weakly divergence-free velocity lets through."""
    st = C.stokes_study([2], [pair])[0]
    assert "failure" not in st
    assert least < st["backflow_fraction"] < most
    assert abs(st["through_hole"]) < 0.01 * st["backflow"]
    if pair == "crouzeix_raviart":
        assert abs(st["unaccounted"]) < 0.15 * st["backflow"]


def test_diastole_stops_only_when_area_and_backflow_have_settled():
    """findings.settled: over the last SETTLE_STEPS steps the area must have fallen by less than
    SETTLE_FRACTION of the valve area and the backflow changed by less than
    SETTLE_FLOW_FRACTION of itself; a run whose area has stopped but whose backflow still
    falls by 9 % per step (the first contact run) goes on."""
    n = F.SETTLE_STEPS
    a_valve = np.pi * P.R**2
    area = np.full(n + 1, 0.04 * a_valve)
    steady = np.full(n + 1, -60e-6)
    falling = -60e-6 * 0.91 ** np.arange(n + 1)
    assert F.settled(area, steady, n)
    assert not F.settled(area, steady, n - 1)          # too few diastole steps
    assert not F.settled(area, falling, n)
    closing = area - np.linspace(0, 2 * F.SETTLE_FRACTION * a_valve, n + 1)
    assert not F.settled(closing, steady, n)
    reopening = area + np.linspace(0, 0.1 * a_valve, n + 1)  # prolapse: the area grows
    assert F.settled(reopening, steady, n)
