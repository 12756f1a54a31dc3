"""Second order in time, end to end, on the coupled 1-D tube (coupler/reference/tube1d.py):
BDF2 fluid + Newmark average-acceleration wall, serial-implicit IQN-ILS converged tightly.

The bound: with u(dt) = u* + C dt^2 + D dt^3 + e_c, e_c the coupling error (absolute limits
of ~1e-10 of the solution, tube1d_order.DISP_LIMIT / P_LIMIT, against differences of ~1e-6 m
between runs), the observed order p = log2(d_1 / d_2) of the differences d_k = |u(dt_k) -
u(dt_k/2)| is 2 + O(dt D / C) + O(e_c / d): it tends to 2 from the side the dt^3 term gives.
Measured (python -m coupler.reference.tube1d_order, docs/results/tube1d.md): 1.79 from
dt 2e-4 / 1e-4 / 5e-5 and 1.96 from 1e-4 / 5e-5 / 2.5e-5, so the finer triple is in the
asymptotic range and 1.8 is a bound that a first-order coupling (p -> 1) or an O(dt)
inconsistency (the dt-dependent pressure stabilisation) would fail.
"""

import numpy as np
import pytest

from coupler.participant import Window
from coupler.reference import tube1d_order as order
from coupler.reference.tube1d import TubeFluid, TubeWall

END = 6e-3          # the pulse (3 ms) has passed mid-length; the wave is in the tube


@pytest.fixture(scope="module")
def second_order_study():
    return order.study([1e-4, 5e-5, 2.5e-5], END, fluid="bdf2", wall="newmark", stab_dt=1e-4)


def test_coupled_order_in_dt_is_at_least_1_8(second_order_study):
    res = second_order_study
    assert res["order"] >= 1.8
    assert res["order"] <= 2.3          # not a lucky cancellation: the differences fall like dt^2
    d = res["differences"]
    assert d[0] > d[1] > 0.0


def test_richardson_error_of_the_finest_run_is_below_the_difference(second_order_study):
    res = second_order_study
    rows = res["rows"]
    # u(dt/2) - u* = (u(dt/2) - u(dt)) / (2^p - 1) ~ d / 3: the finest run's error is below its difference
    assert rows[-1]["error_vs_extrapolated"] <= res["differences"][-1] / (2.0 ** res["order"] - 1.0) * (1 + 1e-9)
    assert rows[0]["error_vs_extrapolated"] > rows[1]["error_vs_extrapolated"] > rows[2]["error_vs_extrapolated"]


def test_newmark_ring_at_rest_stays_at_rest():
    # p = 0 and the wall at rest at r0 (a_0 = 0): the ring stays exactly at rest
    w = TubeWall(rho_s=1200.0, time_scheme="newmark")
    w.start()
    d = w.solve(Window(1, 0.0, 1e-4), {"pressure": np.zeros((100, 1))})["displacement"]
    assert np.all(d == 0.0)


def test_newmark_conserves_the_ring_energy_of_a_free_oscillation():
    # average acceleration conserves m v^2 / 2 + U(r) exactly for a linear spring; the ring's
    # spring k (1 - r0/r) is nonlinear, but for amplitudes of 1e-6 r0 it is linear to 1e-6, so
    # the energy of a free oscillation stays within ~1e-6 of its start over 200 steps
    # (backward Euler loses a fixed fraction per step: the contrast below).
    def energy_after(scheme):
        w = TubeWall(rho_s=1200.0, time_scheme=scheme, n_cells=1)
        w.start()
        w.r_old[:] = w.r0 * (1 + 1e-6)
        k = 2.0 * w.rho * w.c0**2
        w.acc_old[:] = -k * (1 - w.r0 / w.r_old) / w.mass
        stiff = k / w.r0                       # dF/dr at r0
        e = lambda: 0.5 * w.mass * w.v_old[0]**2 + 0.5 * stiff * (w.r_old[0] - w.r0)**2
        e0 = e()
        period = 2 * np.pi / np.sqrt(stiff / w.mass)
        dt = period / 40
        for n in range(200):
            w.solve(Window(n + 1, n * dt, dt), {"pressure": np.zeros((1, 1))})
            w.accept(Window(n + 1, n * dt, dt))
        return e() / e0
    assert abs(energy_after("newmark") - 1.0) < 1e-5
    assert energy_after("euler") < 0.5


def test_bdf2_fluid_conserves_volume_exactly():
    # BDF2 continuity summed over the cells telescopes to
    # (3 V^{n+1} - 4 V^n + V^{n-1}) / (2 dt) = Q_in - Q_out: check it at window 3
    f = TubeFluid(time_scheme="bdf2", pulse_shape="sine2", stabilisation_dt=1e-4)
    f.start()
    vols, rates = [f.volume()], []
    dt = 1e-4
    for n in range(1, 4):
        win = Window(n, (n - 1) * dt, dt)
        d = np.full((100, 1), 1e-6 * n)        # a prescribed wall motion
        f.solve(win, {"displacement": d})
        q_in, q_out = f.end_fluxes(win)
        rates.append(q_in - q_out)
        f.accept(win)
        vols.append(f.volume())
    lhs = (1.5 * vols[3] - 2.0 * vols[2] + 0.5 * vols[1]) / dt
    assert lhs == pytest.approx(rates[2], rel=1e-9)
    assert (vols[1] - vols[0]) / dt == pytest.approx(rates[0], rel=1e-9)   # window 1: backward Euler


def test_bad_time_scheme_is_an_error_naming_the_key():
    with pytest.raises(ValueError, match="time_scheme = 'bdf3'"):
        TubeFluid(time_scheme="bdf3")
    with pytest.raises(ValueError, match="time_scheme = 'trapezoidal'"):
        TubeWall(time_scheme="trapezoidal")


def test_second_order_case_resumes_bit_identically(tmp_path):
    """The BDF2 / Newmark states (previous window, acceleration) are in the restart files: cut
    at window 25 and resumed to 40 equals the uninterrupted run exactly."""
    from test_coupler_resume import assert_same_run, run_cli, tube_file
    case = tube_file(tmp_path, replace={
        'pulse_duration = "3 ms"\n': 'pulse_duration = "3 ms"\npulse_shape = "sine2"\ntime_scheme = "bdf2"\n'
                                     'stabilisation_dt = "0.1 ms"\n',
        'quasi-static tube law\n': 'quasi-static tube law\ntime_scheme = "newmark"\n'})
    assert run_cli(case, tmp_path / "ref") == 0
    assert run_cli(case, tmp_path / "cut", "--windows", "25") == 0
    assert run_cli(case, tmp_path / "cut", "--resume") == 0
    assert_same_run(tmp_path / "ref", tmp_path / "cut")
