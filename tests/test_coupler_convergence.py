"""Convergence measures and predictors against hand-derived numbers."""

import numpy as np
import pytest

from coupler.convergence.criteria import Criteria
from coupler.plugins import create

R = np.array([3.0, 4.0])       # ||r|| = 5
XT = np.array([0.0, 10.0])     # ||x~|| = 10


def test_absolute():
    m = create("convergence", "absolute", data="d", limit=5.0)
    assert m.measure(R, XT) == (5.0, True)
    m = create("convergence", "absolute", data="d", limit=4.9)
    assert m.measure(R, XT) == (5.0, False)


def test_relative():
    m = create("convergence", "relative", data="d", limit=0.5)
    assert m.measure(R, XT) == (0.5, True)
    m = create("convergence", "relative", data="d", limit=0.49)
    assert m.measure(R, XT) == (0.5, False)
    assert m.measure(np.zeros(2), np.zeros(2)) == (0.0, True)


def test_residual_relative_uses_first_residual_of_window():
    m = create("convergence", "residual-relative", data="d", limit=0.1)
    m.new_window()
    assert m.measure(R, XT) == (1.0, False)
    v, ok = m.measure(R / 10, XT)
    assert v == pytest.approx(0.1) and ok
    m.new_window()
    assert m.measure(R / 10, XT) == (1.0, False)  # new reference


def test_criteria_all_any_and_min_iterations():
    a = create("convergence", "absolute", data="p", limit=1.0)      # |r_p| = 5: not converged
    b = create("convergence", "relative", data="d", limit=0.6)      # 0.5: converged
    res, out = {"p": R, "d": R}, {"p": XT, "d": XT}
    assert not Criteria([a, b], "all").check(1, res, out)
    assert Criteria([a, b], "any").check(1, res, out)
    assert not Criteria([b], "all", min_iterations=2).check(1, res, out)
    c = Criteria([b], "all", min_iterations=2)
    assert c.check(2, res, out)
    assert c.values == {"d:relative:0": 0.5}


def test_predictors_hand_numbers():
    past = [np.array([3.0]), np.array([2.0]), np.array([0.0])]  # x^n, x^{n-1}, x^{n-2}
    assert create("predictors", "constant").predict(past)[0] == 3.0
    assert create("predictors", "linear").predict(past)[0] == 4.0          # 2*3 - 2
    # parabola through (-2, 0), (-1, 2), (0, 3): p(t) = -t^2/2 + t/2 + 3, p(1) = 3
    assert create("predictors", "quadratic").predict(past)[0] == 3.0
    # exactness: quadratic data t^2 at t = 1, 2, 3 -> 16 at t = 4
    q = [np.array([9.0]), np.array([4.0]), np.array([1.0])]
    assert create("predictors", "quadratic").predict(q)[0] == 16.0
    # fall-backs with fewer past values
    assert create("predictors", "quadratic").predict(past[:2])[0] == 4.0
    assert create("predictors", "linear").predict(past[:1])[0] == 3.0


def test_reader_side_measure_ignores_what_the_mapping_discards():
    """A conservative map that sums two writer points onto one reader point: a residual
    (+1, -1) that the reader never feels measures 0 on the reader side and 1 (||r|| / ||x~||)
    on the writer side; a residual the reader feels is measured as mapped."""
    collapse = lambda v: np.asarray(v).reshape(-1, 2, 1).sum(axis=1)      # 2 writer -> 1 reader point
    x = np.array([[1.0], [1.0]])
    writer = Criteria([create("convergence", "relative", data="F", limit=1e-3)])
    reader = Criteria([create("convergence", "relative", data="F", limit=1e-3, on="reader")])
    unfelt = np.array([[1.0], [-1.0]])
    assert not writer.check(1, {"F": unfelt}, {"F": x}, {"F": collapse})
    assert list(writer.values.values())[0] == pytest.approx(1.0)
    assert reader.check(1, {"F": unfelt}, {"F": x}, {"F": collapse})
    assert list(reader.values.values())[0] == 0.0
    felt = np.array([[0.1], [0.1]])
    assert not reader.check(2, {"F": felt}, {"F": x}, {"F": collapse})
    assert list(reader.values.values())[0] == pytest.approx(0.2 / 2.0)
