"""The steady criterion and the coupling limit tied to it (coupler/steady.py), on closed forms:
a synthetic decaying signal (the stop time solves an equation exactly) and a coupled pair with
first-order relaxation whose discrete solution is geometric (coupler/reference/relaxation.py)."""

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from coupler.convergence.criteria import Criteria
from coupler.convergence.relative import Relative
from coupler.participant import Window
from coupler.reference.relaxation import RelaxingSolid
from coupler.reference.synthetic import SyntheticFluid
from coupler.schemes.base import CoupledData
from coupler.schemes.serial_implicit import SerialImplicit
from coupler.steady import SteadyState, data_sum


def drive(observer, q, dt, windows):
    """Feed q(t_n) to the observer window by window, as the scheme would; the stop time."""
    scheme = SimpleNamespace(stop_reason=None, criteria=None)
    for n in range(1, windows + 1):
        w = Window(n, (n - 1) * dt, dt)
        observer.window_started(scheme, w)
        observer.quantities["q"] = lambda s, t=w.t_end: q(t)
        observer.window_converged(scheme, w)
        if scheme.stop_reason:
            return w.t_end, scheme.stop_reason
    return None, None


def test_stop_time_of_an_exponential_approach_is_the_root_of_the_criterion():
    # q = A + B exp(-t / tau), decreasing: over [t - s, t] its range is
    # B e^{-t/tau} (e^{s/tau} - 1), so (range) / (s q(t)) <= L exactly when
    # t >= t* = -tau ln( L s A / (B (e^{s/tau} - 1 - L s)) ); the first window end >= t* stops.
    A, B, tau, s, L, dt = 2.0, 1.0, 0.7, 0.5, 1e-3, 0.01
    t_star = -tau * math.log(L * s * A / (B * (math.exp(s / tau) - 1.0 - L * s)))
    obs = SteadyState({"q": None}, limit=L, span=s)
    t_stop, reason = drive(obs, lambda t: A + B * math.exp(-t / tau), dt, 10_000)
    assert t_star <= t_stop < t_star + dt + 1e-12
    assert "steady state" in reason and obs.reached and obs.t_reached == t_stop
    assert obs.rates["q"] <= L


def test_no_stop_before_t_min_nor_before_one_span_of_history():
    obs = SteadyState({"q": None}, limit=1e-3, span=0.5, t_min=2.0)
    t_stop, _ = drive(obs, lambda t: 1.0, 0.1, 100)        # constant from the first window
    assert t_stop == pytest.approx(2.0)
    obs = SteadyState({"q": None}, limit=1e-3, span=0.5)
    t_stop, _ = drive(obs, lambda t: 1.0, 0.1, 100)
    assert t_stop == pytest.approx(0.6)                     # the first window whose span [0.1, 0.6] is covered


def test_an_oscillation_does_not_stop_however_quiet_one_window_is():
    # q = 1 + 0.01 sin(2 pi t): range over any 1 s span is 0.02: rate 0.02 > 1e-3, never steady,
    # although dq/dt = 0 at the extrema
    obs = SteadyState({"q": None}, limit=1e-3, span=1.0)
    t_stop, _ = drive(obs, lambda t: 1.0 + 0.01 * math.sin(2 * math.pi * t), 0.05, 400)
    assert t_stop is None


def test_bad_parameters_are_errors_naming_them():
    for kw, key in (({"limit": 0.0}, "limit"), ({"span": -1.0}, "span"), ({"limit": math.nan}, "limit")):
        args = {"limit": 1e-3, "span": 1.0, **kw}
        with pytest.raises(ValueError, match=key):
            SteadyState({"q": lambda s: 1.0}, **args)
    with pytest.raises(ValueError, match="no quantities"):
        SteadyState({}, limit=1e-3, span=1.0)


class Identity:
    def map(self, v):
        return v


def coupled_pair(tau, m, c, f0, dt, windows, steady):
    pts = np.array([[0.0, 0.0, 0.0]])
    area = np.array([1.0])
    fluid = SyntheticFluid(pts, area, f0=f0, added_mass=m)
    solid = RelaxingSolid(pts, area, compliance=c, tau=tau)
    parts = {"fluid": fluid, "solid": solid}
    for p in parts.values():
        p.start()
    data = [CoupledData("force", "fluid", "solid", Identity(), (1, 3)),
            CoupledData("displacement", "solid", "fluid", Identity(), (1, 3))]
    crit = Criteria([Relative(data="displacement", limit=1e-3)])
    scheme = SerialImplicit(parts, data, order=["fluid", "solid"], criteria=crit, max_iterations=200,
                            observers=[steady])
    scheme.run(windows, dt)
    return scheme, solid


def test_coupled_relaxation_stops_with_the_error_the_geometric_sequence_allows():
    # d_n = d* (1 - rho^n): at the stop window the range over the span (m windows) is
    # d* rho^(n-m) (1 - rho^m) <= L s d_n, and d* - d_n = d* rho^n = range rho^m / (1 - rho^m),
    # so |d_n - d*| / d_n <= L s rho^m / (1 - rho^m), up to the coupling error (limit 1e-7 at
    # the end: the limit tied to the change per window, floored at coupling_min).
    tau, m, c, f0, dt, s, L = 1.0, 0.5, 1.0, 1.0, 0.05, 0.5, 1e-3
    steady = SteadyState({"d": data_sum("displacement", 0)}, limit=L, span=s,
                         coupling_factor=0.1, coupling_min=1e-9, coupling_max=1e-2)
    scheme, solid = coupled_pair(tau, m, c, f0, dt, 10_000, steady)
    d_star = c * f0 / (1 + m * c)
    rho = 1.0 / (1.0 + dt * (1 + m * c) / tau)
    windows = int(round(s / dt))
    d_n = solid.d_old[0, 0]
    bound = L * s * rho**windows / (1 - rho**windows)
    assert steady.reached and scheme.stop_reason
    assert abs(d_n - d_star) / d_n <= bound * (1 + 1e-3) + 1e-6
    # the stop time from the closed form: the first n with (rho^(n-m) - rho^n) <= L s (1 - rho^n)
    n = next(n for n in range(windows + 1, 10_000)
             if rho**(n - windows) - rho**n <= L * s * (1 - rho**n))
    # (within one window: the coupled values carry the coupling error, up to 1e-9 relative at the end)
    assert steady.t_reached == pytest.approx(n * dt, abs=1e-9 + dt * 1.01)
    # the run ended at the stop window, and wrote it
    assert solid.written == [round(steady.t_reached / dt)]
    # the coupling limit: loosest first, then 0.1 x the relative change of the last window
    assert steady.limits[0] == 1e-2 and steady.limits[1] == 1e-2
    v = steady.values["d"]
    assert steady.limits[-1] == pytest.approx(min(1e-2, max(1e-9, 0.1 * abs(v[-2] - v[-3]) / abs(v[-2]))))


def test_fsi1_steady_case_validates():
    # the case bench-fsi1 runs (cases/turek_hron/fsi1_steady.toml): valid, with the damped flag
    from pathlib import Path

    from coupler import config as cfg
    case = cfg.load(Path(__file__).resolve().parents[1] / "cases" / "turek_hron" / "fsi1_steady.toml")
    solid = case.participants["solid"].params
    assert solid["time"]["scheme"] == "generalized_alpha" and solid["time"]["rho_inf"] == 0.0
    assert case.run.dt == 0.1


TUBE = Path(__file__).resolve().parents[1] / "cases" / "tube1d" / "case.toml"


def tube_with_steady(tmp_path, steady: dict, watch=True):
    from cases import runner
    over = {"run": {"output_dir": str(tmp_path / "run"), "history": False, "steady": steady}}
    if watch:
        over["run"]["watch"] = [{"name": "mid", "data": "displacement", "point": [0.025, 0.0, 0.0]}]
    return runner, runner.load(TUBE, over)


def test_a_case_file_steady_table_stops_the_run_where_the_criterion_says(tmp_path):
    # [run.steady] with a limit no signal can exceed (1e9 per second): the criterion holds as
    # soon as one span of windows is recorded, i.e. at the window ending at t0 + dt + span
    # (test_no_stop_before_t_min_nor_before_one_span_of_history), here window 1 + 5 = 6 of 100
    runner, case = tube_with_steady(tmp_path, {"quantities": ["mid.x", "pressure.total.x"], "limit": 1e9,
                                           "span": "0.5 ms"})
    res = runner.run(case)
    assert len(res.iterations) == 6 and case.run.windows == 100


@pytest.mark.parametrize("steady, key, words", [
    ({"quantities": ["mid.w"], "limit": 1e-3, "span": 1.0}, "run.steady.quantities[0]", "is not '<watch point>"),
    ({"quantities": ["nowhere.x"], "limit": 1e-3, "span": 1.0}, "run.steady.quantities[0]", "is not a [[run.watch]] point"),
    ({"quantities": ["Force.total.x"], "limit": 1e-3, "span": 1.0}, "run.steady.quantities[0]", "is not a data"),
    ({"quantities": ["mid.x"], "span": 1.0}, "run.steady.limit", "missing"),
    ({"quantities": ["mid.x"], "limit": 1e-3, "span": 1.0, "coupling_min": 1e-2}, "run.steady.coupling_min", "must not exceed"),
])
def test_a_bad_steady_table_is_an_error_naming_the_key(tmp_path, steady, key, words):
    from coupler import config as cfg
    with pytest.raises(cfg.ConfigError) as exc:
        tube_with_steady(tmp_path, steady)
    assert key in str(exc.value) and words in str(exc.value), str(exc.value)
