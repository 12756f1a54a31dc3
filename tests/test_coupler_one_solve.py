"""One fluid solve per window (serial-implicit with the structure as lead, coupler/schemes/lead.py)
on a small dynamic pair with a known fixed point in every window, and on the 1-D tube.

The pair, per interface point i (numpy; backward Euler in both):

    structure  m_i (d - d_n - dt v_n) / dt^2 + k d = F    ->  d = S(F) = g + s_i F,
               s_i = 1 / (m_i / dt^2 + k) (its sensitivity to the load), g from its state
    fluid      F = f(t) - m_a (d - 2 d_n + d_{n-1}) / dt^2   (an added mass m_a: the expensive one)

so H(d) = S(F(d)) has the slope -rho_i, rho_i = s_i m_a / dt^2 (about m_a / m_i, the added-mass
ratio). Given the states at the window start, the window's fixed point is
d* = (g + s (f + c)) / (1 + rho) with c = m_a (2 d_n - d_{n-1}) / dt^2, and for any d the
fluid consumed, d~ = H(d) satisfies d~ - d* = rho / (1 + rho) (d~ - d) exactly: a window accepted
with |r| <= eps |d~| is within rho / (1 + rho) eps |d~| of its fixed point, and the fluid's
state is within eps |d~| of the accepted displacement.

One fluid solve: the lead's pre-solve gives d_0 = S(F_pred), the sweep d~_1 = S(F(d_0)), so
r_1 = s (F(d_0) - F_pred) and |F(d_0) - F_pred| <= (1 + rho) |F* - F_pred| (F* = F(d*)). The
predictor extrapolates accepted loads, and the fluid's state holds consumed displacements, each
within eps |d~| of its window's fixed point and so off by up to (rho / s) eps |d~| in load; with
the weights (2, 1) of the linear predictor and of the fluid's history that is about 6 rho eps |d~|
in r_1, plus the structure's own window errors carried in its state: about 10 rho eps |d~| in
all. One fluid solve per window is thus assured when

    s (1 + rho) e_pred <= eps |d~| / 4   and   10 rho <= 1 / 4,

e_pred the linear predictor's error on the exact loads: a structure with a small sensitivity s
to its load (heavy or stiff) and a small added-mass ratio rho. The test shows both for the heavy
structure (and that without the lead the same pair needs more), and the light one failing both.
"""

import numpy as np
import pytest

from coupler.acceleration.wrapper import AcceleratedData
from coupler.checks import Accepted, tube_case
from coupler.case import build
from coupler.convergence.criteria import Criteria
from coupler.history import History, read
from coupler.observers import Observer, Timing
from coupler.participant import InterfaceMesh, Participant
from coupler.plugins import create, plugin_class
from coupler.schemes.base import CoupledData

DT, K, M_A, EPS = 0.01, 0.0, 0.01, 1e-4     # a free mass (K = 0) under an added mass
D0 = 1.0                                    # the points start at rest at d = 1
F_MEAN, F_AMP, PERIOD = 1.0, 0.5, 0.5       # f(t) = 1 + 0.5 sin(2 pi t / 0.5)
POINTS = np.column_stack([np.arange(4.0), np.zeros(4), np.zeros(4)])
WINDOWS = 100


def drive(t: float) -> float:
    return F_MEAN + F_AMP * np.sin(2 * np.pi * t / PERIOD)


class Structure(Participant):
    """The mass-spring points; solving moves the state (so a missing roll-back is wrong)."""

    reads, writes, components = {"F": "m"}, {"d": "m"}, {"d": 1}

    def __init__(self, mass):
        super().__init__()
        self.name = "solid"
        self.m = np.asarray(mass, float)
        self.s = 1.0 / (self.m / DT**2 + K)
        self.d = np.full(len(self.m), D0)
        self.v = np.zeros(len(self.m))

    def start(self):
        return {"m": InterfaceMesh("m", POINTS)}

    def free(self):
        """g: the displacement under zero load from the window-start state."""
        return self.s * self.m * (self.d + DT * self.v) / DT**2

    def solve(self, window, inputs):
        d = self.free() + self.s * inputs["F"][:, 0]
        self.d, self.v = d, (d - self.d) / DT
        return {"d": d[:, None]}

    def save_state(self):
        self.saved = (self.d.copy(), self.v.copy())

    def restore_state(self):
        self.d, self.v = (a.copy() for a in self.saved)


class Fluid(Participant):
    """The added-mass load; its state is the displacements it consumed in past windows."""

    reads, writes, components = {"d": "m"}, {"F": "m"}, {"F": 1}

    def __init__(self):
        super().__init__()
        self.name = "fluid"
        self.past = np.full((2, 4), D0)              # d_n, d_{n-1}
        self.used = self.past[0].copy()

    def start(self):
        return {"m": InterfaceMesh("m", POINTS)}

    def history_term(self):
        return M_A * (2 * self.past[0] - self.past[1]) / DT**2

    def solve(self, window, inputs):
        self.used = inputs["d"][:, 0].copy()
        return {"F": (drive(window.t_end) - M_A * self.used / DT**2 + self.history_term())[:, None]}

    def accept(self, window):
        self.past = np.array([self.used, self.past[0]])


class FixedPoint(Observer):
    """Per accepted window: the window's fixed point from the states at its start, the accepted
    displacement and the displacement the fluid consumed."""

    def __init__(self):
        self.rows = []

    def window_started(self, scheme, window):
        solid, fluid = scheme.participants["solid"], scheme.participants["fluid"]
        f = drive(window.t_end) + fluid.history_term()
        self.star = (solid.free() + solid.s * f) / (1.0 + solid.s * M_A / DT**2)

    def window_accepted(self, scheme, window, record):
        d = scheme.data["d"].value[:, 0].copy()
        self.rows.append((self.star, d, scheme.participants["fluid"].used.copy()))


def pair(mass, lead, tmp_path=None):
    """Serial-implicit [fluid, solid], IQN-ILS on d, relative measure EPS on d, linear predictor."""
    parts = {"fluid": Fluid(), "solid": Structure(mass)}
    nn = lambda: create("mapping", "nearest-neighbour").build(parts["fluid"].start()["m"], parts["solid"].start()["m"])
    data = [CoupledData("F", "fluid", "solid", nn(), (4, 1)), CoupledData("d", "solid", "fluid", nn(), (4, 1))]
    data[0].value[:] = F_MEAN
    data[1].value[:] = D0
    acc = AcceleratedData(create("acceleration", "iqn-ils", initial_relaxation=0.1), ["d"], {"d": (4, 1)}, "none")
    observers = [Timing(), FixedPoint()]
    if tmp_path is not None:
        observers.append(History(tmp_path / "h.h5", ["F", "d"], ["fluid", "solid"]))
    return plugin_class("schemes", "serial-implicit")(
        parts, data, order=["fluid", "solid"], criteria=Criteria([create("convergence", "relative", data="d", limit=EPS)]),
        accelerator=acc, predictor=create("predictors", "linear"), max_iterations=50, observers=observers,
        lead=lead)


def rho_of(mass):
    return (1.0 / (np.asarray(mass) / DT**2 + K)) * M_A / DT**2


def check_fixed_points(s, mass):
    """Every accepted window within rho / (1 + rho) EPS |d~| of its fixed point (plus round-off),
    the fluid's state within EPS |d~| of the accepted displacement."""
    rho = rho_of(mass).max()
    for star, d, used in s.observers[1].rows:
        assert np.linalg.norm(d - star) <= rho / (1 + rho) * EPS * np.linalg.norm(d) + 1e-13
        assert np.linalg.norm(used - d) <= EPS * np.linalg.norm(d) * (1 + 1e-12)


def exact_run(mass):
    """The monolithic solution, window by window (the fixed point of every window): the largest
    error of the linear load predictor, max over windows 3.. of |F*_n - 2 F*_{n-1} + F*_{n-2}|,
    and the smallest |d*|."""
    solid, fluid = Structure(mass), Fluid()
    loads, sizes = [], []
    for n in range(1, WINDOWS + 1):
        f = drive(n * DT) + fluid.history_term()
        d = (solid.free() + solid.s * f) / (1.0 + solid.s * M_A / DT**2)
        solid.solve(None, {"F": (f - M_A * d / DT**2)[:, None]})
        fluid.solve(type("W", (), {"t_end": n * DT}), {"d": d[:, None]})
        fluid.accept(None)
        loads.append(f - M_A * d / DT**2)
        sizes.append(np.linalg.norm(d))
    F = np.array(loads)
    return float(np.linalg.norm(F[2:] - 2 * F[1:-1] + F[:-2], axis=1).max()), float(min(sizes))


HEAVY = [1.0, 1.2, 1.5, 2.0]        # rho = 0.01 .. 0.005, s = 1e-4 .. 5e-5
LIGHT = [1e-3, 1.2e-3, 1.5e-3, 2e-3]  # rho = 10 .. 5: plain Gauss-Seidel would diverge


def test_heavy_structure_needs_one_fluid_solve_per_window(tmp_path):
    """The one-solve bound holds for the heavy structure: every window from the third on (from
    then the predictor is linear) is accepted after one fluid solve (solid, fluid, solid), at its
    fixed point to the bound; without the lead the same pair needs more fluid solves."""
    e_pred, d_min = exact_run(HEAVY)
    s_max, rho = (1.0 / (np.asarray(HEAVY) / DT**2 + K)).max(), rho_of(HEAVY).max()
    assert s_max * (1 + rho) * e_pred <= EPS * d_min / 4 and 10 * rho <= 1 / 4
    s = pair(HEAVY, ["solid"], tmp_path)
    s.run(WINDOWS, DT)
    check_fixed_points(s, HEAVY)
    solves = s.observers[0].solves
    assert solves["fluid"][2:] == [1] * (WINDOWS - 2)
    assert solves["solid"] == [n + 1 for n in solves["fluid"]]     # the pre-solve, then one per sweep
    h = read(tmp_path / "h.h5")
    np.testing.assert_array_equal(h["windows"]["solves"]["fluid"], solves["fluid"])
    np.testing.assert_array_equal(h["windows"]["iterations"], solves["fluid"])
    plain = pair(HEAVY, None)
    plain.run(WINDOWS, DT)
    assert sum(plain.observers[0].solves["fluid"]) > sum(solves["fluid"])


def test_light_structure_falls_back_to_iterations_with_the_same_answer():
    """rho = 10: the one-solve bound fails by far; the windows iterate (IQN-ILS on d) and every
    window is accepted at its fixed point to the bound rho / (1 + rho) eps |d~|, as without the
    lead. (The two runs' histories are not compared value by value: both carry their windows'
    errors on through the free mass's state.)"""
    e_pred, d_min = exact_run(LIGHT)
    s_max, rho = (1.0 / (np.asarray(LIGHT) / DT**2 + K)).max(), rho_of(LIGHT).max()
    assert s_max * (1 + rho) * e_pred > EPS * d_min and 10 * rho > 1
    solves = {}
    for lead in (None, ["solid"]):
        s = pair(LIGHT, lead)
        s.run(WINDOWS, DT)
        check_fixed_points(s, LIGHT)
        solves[bool(lead)] = s.observers[0].solves["fluid"]
    assert np.mean(solves[True]) >= 2 and sum(solves[True]) <= sum(solves[False])   # measured 2.31, 2.47


def test_lead_pre_solve_is_rolled_back():
    """The structure's state moves when it solves: the lead's pre-solve must be undone before
    the sweep, or the window's answer is not its fixed point (checked in every window above).
    Here the order of hooks of one window: save, solid pre-solve, restore, fluid, solid."""
    s = pair(HEAVY, ["solid"])
    calls = []
    for name in ("fluid", "solid"):
        p = s.participants[name]
        for hook in ("save_state", "restore_state", "solve_begin", "accept"):
            method = getattr(p, hook)
            setattr(p, hook, lambda *a, _m=method, _h=hook, _n=name: (calls.append((_n, _h)), _m(*a))[1])
    s.run(1, DT)
    solves = [c for c in calls if c[1] in ("solve_begin", "restore_state")]
    assert solves[:4] == [("solid", "solve_begin"), ("solid", "restore_state"),
                          ("fluid", "solve_begin"), ("solid", "solve_begin")]


def tube_history(lead, **kw):
    case = tube_case(acceleration={"type": "iqn-ils", "initial_relaxation": 0.02}, **kw)
    case.coupling.lead = lead
    run = build(case)
    d = Accepted(lambda sc: sc.data["displacement"].value[:, 0].copy())
    run.scheme.observers.append(d)
    run.execute()
    return np.array(d.values), run.timing


@pytest.mark.parametrize("rho_s", [1200.0, 1e7])
def test_tube_with_the_lead_gives_the_iqn_ils_history(rho_s):
    """The 1-D tube (relative 1e-6 on displacement and pressure): with the wall as lead the
    converged displacement history is that of serial-implicit IQN-ILS within the tolerance;
    the wall solves once more per window than the fluid (its pre-solve)."""
    tol = 1e-6
    plain, _ = tube_history([], tol=tol, rho_s=rho_s)
    led, timing = tube_history(["wall"], tol=tol, rho_s=rho_s)
    assert np.abs(led - plain).max() <= tol * np.abs(plain).max()
    assert timing.solves["wall"] == [n + 1 for n in timing.solves["fluid"]] and timing.solves["fluid"] == timing.iterations
