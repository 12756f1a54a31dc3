"""The 1-D flexible tube (REFERENCES Sec. 3) coupled by the coupler: physics and algorithms."""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from coupler.case import build
from coupler.checks import tube_case
from coupler.history import read
from coupler.participant import Window
from coupler.reference.tube1d import TubeFluid, TubeWall, wave_speed
from coupler.schemes.base import CouplingError

ROOT = Path(__file__).resolve().parents[1]


def test_wave_speed_value():
    assert wave_speed(3e5, 1e-3, 1000.0, 5e-3) == pytest.approx(math.sqrt(30.0))  # 5.477 m/s


def test_static_tube_law():
    w = TubeWall()
    w.start()
    p = np.full((100, 1), 1333.2)
    d = w.solve(Window(1, 0.0, 1e-4), {"pressure": p})["displacement"]
    # r = r0 / (1 - p / (2 rho c0^2)),  2 rho c0^2 = 6e4 Pa
    np.testing.assert_allclose(d, 0.005 / (1 - 1333.2 / 6e4) - 0.005, rtol=1e-13)


def test_fluid_conserves_volume_exactly():
    # continuity summed over the cells telescopes: (V - V_old) / dt = Q_inlet - Q_outlet
    f = TubeFluid()
    f.start()
    w = TubeWall(rho_s=1200.0)
    w.start()
    d = np.zeros((100, 1))
    total_in = 0.0
    v0 = f.volume()
    for n in range(1, 6):
        win = Window(n, (n - 1) * 1e-4, 1e-4)
        for _ in range(300):  # converge the window by relaxed Gauss-Seidel (omega = 0.02)
            p = f.solve(win, {"displacement": d})["pressure"]
            d_new = w.solve(win, {"pressure": p})["displacement"]
            d = d + 0.02 * (d_new - d)
        p = f.solve(win, {"displacement": d})["pressure"]
        q_in, q_out = f.end_fluxes(win)
        total_in += (q_in - q_out) * win.dt
        f.accept(win)
        w.accept(win)
    dv = f.volume() - v0
    assert dv > 1e-9  # the pulse inflates the tube
    assert dv == pytest.approx(total_in, rel=1e-9)


@pytest.fixture(scope="module")
def iqn_run():
    run = build(tube_case(acceleration={"type": "iqn-ils", "initial_relaxation": 0.02, "reuse": 8}, windows=60))
    fl = run.participants["fluid"]
    series = []
    orig = fl.accept

    def accept(w):
        orig(w)
        series.append((w.t_end, 0.5 * (fl.p_old[49] + fl.p_old[50]), fl.volume()))

    fl.accept = accept
    run.execute()
    return run, np.array(series)


def test_pressure_wave_arrives_at_mid_length_near_L_over_2c0(iqn_run):
    _, s = iqn_run
    c0 = math.sqrt(30.0)
    t_expected = 0.025 / c0  # 4.56 ms
    i = int(np.argmax(s[:, 1] > 0.5 * 1333.2))
    assert s[i, 1] > 0.5 * 1333.2
    assert abs(s[i, 0] - t_expected) <= 0.1 * t_expected
    assert s[: int(0.5 * t_expected / 1e-4), 1].max() < 0.2 * 1333.2  # nothing arrives early


def test_iqnils_converges_few_iterations(iqn_run):
    run, _ = iqn_run
    it = np.array(run.timing.iterations)
    assert len(it) == 60 and it.max() < 100
    assert it.mean() < 8


def test_aitken_converges_and_needs_more():
    run = build(tube_case(acceleration={"type": "aitken", "initial_relaxation": 0.02}, windows=8))
    run.execute()
    assert max(run.timing.iterations) < 100 and np.mean(run.timing.iterations) > 10


def test_parallel_implicit_iqn_converges_to_same_solution():
    ser = build(tube_case(acceleration={"type": "iqn-ils", "initial_relaxation": 0.02}, windows=5, tol=1e-9))
    ser.execute()
    par = build(tube_case(scheme="parallel-implicit", acceleration={"type": "iqn-ils", "initial_relaxation": 0.02},
                          windows=5, tol=1e-9))
    par.execute()
    p_s = ser.scheme.data["pressure"].value
    p_p = par.scheme.data["pressure"].value
    assert np.abs(p_s - p_p).max() <= 1e-5 * np.abs(p_s).max()


def test_serial_explicit_blows_up():
    with pytest.raises(CouplingError):
        build(tube_case(scheme="serial-explicit", windows=100)).execute()


def test_cli_runs_case_and_writes_history(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "coupler", "run", str(ROOT / "cases/tube1d/case.toml"), "--windows", "5",
         "--output", str(tmp_path)],
        capture_output=True, text=True, cwd=ROOT, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.count("window ") == 5 and "done: 5 windows" in out.stdout
    h = read(tmp_path / "history.h5")
    assert list(h["windows"]["index"]) == [1, 2, 3, 4, 5]
    assert h["windows"]["converged"].all()
    assert set(h["windows"]["residual"]) == {"pressure", "displacement"}
    assert (h["windows"]["participant_time"]["fluid"] > 0).all()
    assert len(h["iterations"]["window"]) == h["windows"]["iterations"].sum()


def test_cli_reports_config_errors(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text((ROOT / "cases/tube1d/case.toml").read_text().replace("max_iterations", "max_iters"))
    out = subprocess.run([sys.executable, "-m", "coupler", "validate", str(bad)], capture_output=True, text=True,
                         cwd=ROOT, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert out.returncode == 2 and f"{bad}: coupling.max_iters: unknown key" in out.stderr


def test_warm_start_saves_newton_iterations_without_changing_the_answer():
    res = {}
    for warm in (True, False):
        case = tube_case(acceleration={"type": "iqn-ils", "initial_relaxation": 0.02}, windows=10, tol=1e-9)
        case.participants["fluid"].params["warm_start"] = warm
        run = build(case)
        run.execute()
        fl = run.participants["fluid"]
        res[warm] = (fl.pr.copy(), fl.newton_iterations / fl.solves)
    np.testing.assert_allclose(res[True][0], res[False][0], rtol=0, atol=1e-6 * np.abs(res[False][0]).max())
    assert res[True][1] < res[False][1]
