"""Accelerators against hand-derived numbers (see each test's derivation)."""

import math

import numpy as np
import pytest

from coupler.acceleration.quasi_newton import gram_filter, qr_filter
from coupler.acceleration.wrapper import AcceleratedData
from coupler.plugins import create


def scalar_run(acc, a, b, x0=0.0, iters=2):
    """Iterate x~ = a x + b with the accelerator; return the iterates."""
    acc.new_window()
    xs = [np.array([x0])]
    for _ in range(iters):
        x = xs[-1]
        xs.append(x + acc.update(a * x + b - x, x))
    return [float(x[0]) for x in xs]


def test_constant_relaxation_update():
    acc = create("acceleration", "constant", omega=0.5)
    acc.new_window()
    np.testing.assert_array_equal(acc.update(np.array([2.0, -4.0]), np.array([1.0, 1.0])), [1.0, -2.0])
    assert acc.relaxation == 0.5
    with pytest.raises(ValueError):
        create("acceleration", "constant", omega=1.5)


def test_aitken_hand_numbers_negative_eigenvalue():
    # x~ = -3 x + 4, x* = 1. x0 = 0: r0 = 4, omega0 = 0.5 -> x1 = 2; r1 = -2 - 2 = -4,
    # dr = -8, omega1 = -0.5 * (4 * -8) / 64 = 0.25 -> x2 = 2 + 0.25 * (-4) = 1 (exact: secant).
    acc = create("acceleration", "aitken", initial_relaxation=0.5)
    xs = scalar_run(acc, -3.0, 4.0)
    assert xs == pytest.approx([0.0, 2.0, 1.0], abs=1e-15)
    assert acc.relaxation == pytest.approx(0.25)
    # next window starts with sign(0.25) * min(0.25, 0.5) = 0.25
    acc.end_window()
    acc.new_window()
    acc.update(np.array([1.0]), np.array([0.0]))
    assert acc.relaxation == pytest.approx(0.25)


def test_aitken_keeps_negative_sign_and_bounds():
    # x~ = 3 x - 2, x* = 1. x0 = 0: r0 = -2, omega0 = 0.5 -> x1 = -1; r1 = -5 + 1 = -4,
    # dr = -2, omega1 = -0.5 * (-2 * -2) / 4 = -0.5 -> x2 = -1 + (-0.5)(-4) = 1.
    acc = create("acceleration", "aitken", initial_relaxation=0.5)
    xs = scalar_run(acc, 3.0, -2.0)
    assert xs == pytest.approx([0.0, -1.0, 1.0], abs=1e-15)
    assert acc.relaxation == pytest.approx(-0.5)
    acc.end_window()
    acc.new_window()
    acc.update(np.array([1.0]), np.array([0.0]))
    assert acc.relaxation == pytest.approx(-0.5)  # sign kept, |omega| <= initial 0.5
    # bounds: |omega| clipped to max_relaxation keeping the sign
    acc = create("acceleration", "aitken", initial_relaxation=0.3, max_relaxation=0.4)
    scalar_run(acc, 3.0, -2.0)
    # x1 = 0.3 * -2 = -0.6, r1 = 3(-0.6) - 2 + 0.6 = -3.2, dr = -1.2,
    # omega1 = -0.3 * (-2 * -1.2) / 1.44 = -0.5 -> clipped to -0.4
    assert acc.relaxation == pytest.approx(-0.4)


def test_iqnils_scalar_is_secant():
    # same scalar problem: x0 = 0, x~0 = 4, x1 = 2 (omega0 = 0.5), x~1 = -2, r1 = -4;
    # V = r1 - r0 = -8, W = x~1 - x~0 = -6, alpha = -r1 / V = -0.5, x2 = x~1 + W alpha = 1.
    acc = create("acceleration", "iqn-ils", initial_relaxation=0.5, reuse=0)
    assert scalar_run(acc, -3.0, 4.0) == pytest.approx([0.0, 2.0, 1.0], abs=1e-14)


@pytest.mark.parametrize("solver", ["qr", "gram"])
def test_iqnils_two_dimensional_hand_numbers(solver):
    # x~ = A x + b, A = diag(-3, 0.5), b = (4, 1); x0 = 0, omega0 = 0.5:
    # x1 = (2, 0.5); x~1 = (-2, 1.25); r0 = (4, 1), r1 = (-4, 0.75)
    # V = (-8, -0.25), W = (-6, 0.25); alpha = -(V.r1)/(V.V) = -(509/16)/(1025/16) = -509/1025
    # x2 = x~1 + W alpha = (-2 + 6*509/1025, 1.25 - 0.25*509/1025)
    A, b = np.diag([-3.0, 0.5]), np.array([4.0, 1.0])
    acc = create("acceleration", "iqn-ils", initial_relaxation=0.5, reuse=0, solver=solver, filter="none")
    acc.new_window()
    x = np.zeros(2)
    x = x + acc.update(A @ x + b - x, x)
    np.testing.assert_allclose(x, [2.0, 0.5])
    x = x + acc.update(A @ x + b - x, x)
    alpha = -509 / 1025
    np.testing.assert_allclose(x, [-2 - 6 * alpha, 1.25 + 0.25 * alpha], rtol=1e-14)


@pytest.mark.parametrize("solver", ["qr", "gram"])
@pytest.mark.parametrize("n", [5, 12, 25])
def test_iqnils_linear_n_plus_one(n, solver):
    rng = np.random.default_rng(n)
    A = 2.0 * rng.standard_normal((n, n)) / math.sqrt(n)
    assert np.abs(np.linalg.eigvals(A)).max() > 1.0  # plain iteration diverges
    b = rng.standard_normal(n)
    xs = np.linalg.solve(np.eye(n) - A, b)
    acc = create("acceleration", "iqn-ils", initial_relaxation=0.1, reuse=0, filter="none",
                 max_columns=4 * n, solver=solver)
    acc.new_window()
    x = np.zeros(n)
    for k in range(n + 1):
        x = x + acc.update(A @ x + b - x, x)
    assert np.linalg.norm(x - xs) <= 1e-10 * np.linalg.norm(xs)


def test_iqnils_reuse_solves_next_window_at_once():
    # linear problem with the same Jacobian in every window (b changes): after one window that
    # collected n columns, the next window's first update is already exact.
    n = 6
    rng = np.random.default_rng(0)
    A = 1.5 * rng.standard_normal((n, n)) / math.sqrt(n)
    acc = create("acceleration", "iqn-ils", initial_relaxation=0.1, reuse=2, filter="none")
    for w in range(2):
        b = rng.standard_normal(n)
        xs = np.linalg.solve(np.eye(n) - A, b)
        acc.new_window()
        x = np.zeros(n)
        for k in range(n + 1):
            x = x + acc.update(A @ x + b - x, x)
            if w == 1 and k == 0:
                assert np.linalg.norm(x - xs) <= 1e-9 * np.linalg.norm(xs)
        acc.end_window()


def test_qr_filters_hand_example():
    # newest first: v0 = e1, v1 = e1 + 1e-3 e2 (orthogonal part 1e-3), v2 = e3
    V = np.array([[1.0, 1.0, 0.0], [0.0, 1e-3, 0.0], [0.0, 0.0, 1.0]])
    np.testing.assert_array_equal(qr_filter(V, "QR2", 1e-2), [0, 2])
    np.testing.assert_array_equal(qr_filter(V, "QR2", 1e-4), [0, 1, 2])
    # QR1: |R_11| = 1e-3 (approximately) against eps * ||V||_2 = eps * 1.618...
    np.testing.assert_array_equal(qr_filter(V, "QR1", 1e-2), [0, 2])
    np.testing.assert_array_equal(qr_filter(V, "QR1", 1e-4), [0, 1, 2])
    keep, L = gram_filter(V.T @ V, "QR2", 1e-4)
    np.testing.assert_allclose(np.abs(np.diag(L)), np.abs(np.diag(np.linalg.qr(V)[1])), rtol=1e-9)


def test_iqnimvj_matches_iqnils_in_first_window_and_learns():
    n = 8
    rng = np.random.default_rng(4)
    A = 1.5 * rng.standard_normal((n, n)) / math.sqrt(n)
    b = rng.standard_normal(n)
    traj = {}
    for typ in ("iqn-ils", "iqn-imvj"):
        acc = create("acceleration", typ, initial_relaxation=0.1, reuse=0, filter="none")
        acc.new_window()
        x = np.zeros(n)
        xs_ = []
        for k in range(4):
            x = x + acc.update(A @ x + b - x, x)
            xs_.append(x.copy())
        traj[typ] = np.array(xs_)
    np.testing.assert_allclose(traj["iqn-imvj"], traj["iqn-ils"], rtol=1e-10, atol=1e-12)
    # IMVJ keeps the Jacobian: a window after a full one converges in one update
    acc = create("acceleration", "iqn-imvj", initial_relaxation=0.1, filter="none")
    for w in range(2):
        b = rng.standard_normal(n)
        xs = np.linalg.solve(np.eye(n) - A, b)
        acc.new_window()
        x = np.zeros(n)
        for k in range(n + 1):
            x = x + acc.update(A @ x + b - x, x)
            if w == 1 and k == 0:
                assert np.linalg.norm(x - xs) <= 1e-8 * np.linalg.norm(xs)
        acc.end_window()


def test_wrapper_concatenates_and_scales():
    acc = create("acceleration", "constant", omega=0.5)
    wr = AcceleratedData(acc, ["p", "d"], {"p": (2, 1), "d": (3, 1)}, scaling="value")
    x = {"p": np.array([[3.0], [4.0]]), "d": np.zeros((3, 1))}
    wr.new_window()
    xt = {"p": np.array([[5.0], [6.0]]), "d": np.full((3, 1), 2.0)}
    new = wr.update(x, xt)
    # weights fixed at the first update: 1/||p|| = 1/5 on p; d is all zero in x, so its first
    # output x~_d (norm 2 sqrt 3) scales it
    np.testing.assert_allclose(acc.weights, [0.2, 0.2] + [1 / (2 * np.sqrt(3))] * 3)
    np.testing.assert_allclose(new["p"], [[4.0], [5.0]])
    np.testing.assert_allclose(new["d"], np.ones((3, 1)))


def test_gram_and_qr_solvers_agree_with_changing_weights():
    # parallel-scheme situation: weights change every window, columns are reused
    n = 10
    rng = np.random.default_rng(7)
    A = 1.6 * rng.standard_normal((n, n)) / math.sqrt(n)
    runs = {}
    for solver in ("qr", "gram"):
        acc = create("acceleration", "iqn-ils", initial_relaxation=0.1, reuse=3, filter="QR2",
                     filter_limit=1e-1, solver=solver)
        rng_b = np.random.default_rng(8)
        traj = []
        for w in range(4):
            acc.weights = np.concatenate([np.full(5, 1.0 + w), np.full(5, 1.0 / (1.0 + w))])
            acc.new_window()
            b = rng_b.standard_normal(n)
            x = np.zeros(n)
            for k in range(6):
                x = x + acc.update(A @ x + b - x, x)
                traj.append(x.copy())
            acc.end_window()
        runs[solver] = np.array(traj)
    np.testing.assert_allclose(runs["gram"], runs["qr"], rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("keep", [True, False])
def test_iqnils_converged_columns_complete_the_secant_model(keep):
    """A linear map with the same Jacobian in every window (b changes), n unknowns: the first
    window runs n updates (n - 1 columns) and ends at x_n. With ``converged_columns`` the column of
    that last iteration is kept too: n independent secant pairs determine the inverse Jacobian
    exactly, so the next window's first update is the fixed point (to round-off); without it
    the model has rank n - 1 and misses it (4e-3 relative here)."""
    n = 5
    rng = np.random.default_rng(3)
    A = 1.5 * rng.standard_normal((n, n)) / math.sqrt(n)
    acc = create("acceleration", "iqn-ils", initial_relaxation=0.1, reuse=2, filter="none",
                 converged_columns=keep)
    for w in range(2):
        b = rng.standard_normal(n)
        xs = np.linalg.solve(np.eye(n) - A, b)
        acc.new_window()
        x = np.zeros(n)
        if w == 1:
            x = x + acc.update(A @ x + b - x, x)
            err = np.linalg.norm(x - xs) / np.linalg.norm(xs)
            assert err <= 1e-9 if keep else err > 1e-6, err
            break
        for _ in range(n):
            x = x + acc.update(A @ x + b - x, x)
        acc.converged(A @ x + b - x, x)
        acc.end_window()
        assert acc._k == (n if keep else n - 1)


def test_iqnils_converged_columns_must_be_a_bool():
    with pytest.raises(ValueError, match="converged_columns must be true or false"):
        create("acceleration", "iqn-ils", converged_columns="yes")
