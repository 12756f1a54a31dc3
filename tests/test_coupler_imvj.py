"""IQN-IMVJ's matrix-free inverse Jacobian (coupler/acceleration/imvj_jacobian.py) against the
dense one: exact properties of the update J_i = J_{i-1} + (W~_i - J_{i-1} V_i) Z_i.

Without truncation the pairs (A_i, Z_i) sum to the same matrix as the dense recursion, so the
two forms differ by round-off only. The bounds below say how large round-off may be: on a
linear map of condition ~10 the iterates agree to 1e-12 relative (a few hundred ulps after six
windows of products); on the 1-D tube the participants' Newton solvers stop at a tolerance, so
an input changed by one ulp can change an output by that tolerance; the bound there is the dense
form's own response to a one-ulp change of its initial relaxation (measured in the test), times
10.
"""

import math

import numpy as np
import pytest

from coupler.acceleration.imvj_jacobian import LowRankJacobian
from coupler.case import build
from coupler.checks import tube_case
from coupler.observers import Observer
from coupler.plugins import create


def linear_windows(windows=6, iters=5, n=30, **kw):
    rng = np.random.default_rng(1)
    A = 1.5 * rng.standard_normal((n, n)) / math.sqrt(n)
    acc = create("acceleration", "iqn-imvj", initial_relaxation=0.1, filter="QR2", filter_limit=1e-2, **kw)
    rb = np.random.default_rng(7)
    xs = []
    for _ in range(windows):
        b = rb.standard_normal(n)
        acc.new_window()
        x = np.zeros(n)
        for _ in range(iters):
            x = x + acc.update(A @ x + b - x, x)
            xs.append(x.copy())
        acc.end_window()
    return np.array(xs), acc


@pytest.mark.parametrize("kw", [{"restart": "none"}, {"restart": "svd", "truncation": 0.0}])
def test_matrix_free_equals_dense_on_a_linear_map(kw):
    dense, _ = linear_windows(form="dense", restart="none")
    free, acc = linear_windows(**kw)
    assert np.abs(free - dense).max() <= 1e-12 * np.abs(dense).max()
    if kw["restart"] == "svd":   # one pair, of rank at most n
        assert len(acc._jac.pairs) == 1 and acc.stored_columns <= 30


def test_low_rank_jacobian_restarts_bound_the_columns():
    n, rng = 40, np.random.default_rng(3)
    jacs = {r: LowRankJacobian(n, r, chunks=3, truncation=1e-3, max_rank=5) for r in ("slide", "zero", "svd")}
    for _ in range(7):
        A, Zt = rng.standard_normal((n, 2)), rng.standard_normal((n, 2))
        for j in jacs.values():
            j.add(A, Zt)
    assert jacs["slide"].columns == 3 * 2            # the last 3 windows' pairs
    assert jacs["zero"].columns == 1 * 2             # restarted after windows 3 and 6
    assert jacs["svd"].columns == 5                  # max_rank
    x = rng.standard_normal(n)
    slide = jacs["slide"]
    expect = -x + sum(a @ (z.T @ x) for a, z in slide.pairs)
    np.testing.assert_allclose(slide.apply(x), expect, rtol=1e-14)


class Iterates(Observer):
    def __init__(self):
        self.x = []

    def iteration_done(self, scheme, window, record):
        self.x.append((window.index, scheme.data["displacement"].value.ravel().copy()))


def tube_iterates(windows, **acc):
    base = {"type": "iqn-imvj", "initial_relaxation": 0.02, "filter": "QR2", "filter_limit": 1e-2}
    run = build(tube_case(acceleration={**base, **acc}, windows=windows))
    ob = Iterates()
    run.scheme.observers.append(ob)
    run.execute()
    return ob.x, list(run.timing.iterations)


def worst(a, b):
    assert [w for w, _ in a] == [w for w, _ in b]
    return max(np.abs(x - y).max() / np.abs(x).max() for (_, x), (_, y) in zip(a, b))


@pytest.mark.parametrize("kw", [{"restart": "none"}, {"restart": "svd", "truncation": 0.0}])
def test_matrix_free_reproduces_dense_iterates_on_the_1d_tube(kw):
    windows = 12
    dense, it_d = tube_iterates(windows, form="dense", restart="none")
    ulp, _ = tube_iterates(windows, form="dense", restart="none", initial_relaxation=0.02 * (1 + 2**-52))
    free, it_f = tube_iterates(windows, **kw)
    assert it_f == it_d
    first = sum(1 for w, _ in dense if w == 1)      # window 1: J_prev = -I in both, same code
    assert worst(dense[:first], free[:first]) == 0.0
    assert worst(dense, free) <= 10 * worst(dense, ulp)


def test_dense_form_refuses_large_interfaces_and_restarts():
    with pytest.raises(ValueError, match="restart must be 'none'"):
        create("acceleration", "iqn-imvj", form="dense", restart="svd")
    acc = create("acceleration", "iqn-imvj", form="dense", restart="none", max_size=10)
    acc.new_window()
    acc.update(np.ones(11), np.zeros(11))
    with pytest.raises(ValueError, match="max_size=10"):
        acc.update(np.full(11, 0.5), np.full(11, 0.01))
    with pytest.raises(ValueError, match="restart must be one of"):
        create("acceleration", "iqn-imvj", restart="RS-LS")
