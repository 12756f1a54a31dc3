"""Analytic parts of the solid: N-layer Lame solution, seed 001 layer moduli, period statistics."""

import numpy as np
import pytest

from solid_fenicsx.lame import lame_layers
from solid_fenicsx.materials import Material, layer_moduli


def test_two_layer_reference_numbers():
    # docs/references.md section 5
    s = lame_layers([5e-3, 5.5e-3, 6e-3], [1e6, 0.3e6], [0.45, 0.3], 1000.0)
    assert s.interface_pressures[0] == pytest.approx(172.660, abs=5e-4)
    assert s.sigma_theta(5e-3) == pytest.approx(8534.1, abs=0.05)
    assert s.u_r(5e-3) == pytest.approx(3.7292e-5, abs=5e-10)
    assert s.sigma_r(5e-3) == pytest.approx(-1000.0, rel=1e-12)
    assert s.sigma_r(6e-3) == pytest.approx(0.0, abs=1e-9)


def test_single_layer_closed_form():
    a, b, p, E, nu = 0.01, 0.012, 1333.2, 3e5, 0.3
    s = lame_layers([a, b], [E], [nu], p)
    A = p * a**2 / (b**2 - a**2)
    B = p * a**2 * b**2 / (b**2 - a**2)
    assert s.A[0] == pytest.approx(A, rel=1e-12) and s.B[0] == pytest.approx(B, rel=1e-12)
    r = np.linspace(a, b, 7)
    assert np.allclose(s.u_r(r), (1 + nu) / E * ((1 - 2 * nu) * A * r + B / r), rtol=1e-12)


def test_identical_layers_equal_one_layer():
    one = lame_layers([0.01, 0.012], [2e6], [0.45], 500.0)
    three = lame_layers([0.01, 0.0102, 0.0114, 0.012], [2e6] * 3, [0.45] * 3, 500.0)
    assert three.u_r(0.01) == pytest.approx(one.u_r(0.01), rel=1e-12)
    assert np.allclose(three.interface_pressures, -one.sigma_r(np.array([0.0102, 0.0114])), rtol=1e-10)


def test_layer_moduli_seed_rule():
    # seed 001, Eqs. 33-35; docs/references.md section 7 (both readings of the lumen radius)
    Ei, Em, Ea = layer_moduli(lumen_radius=0.010)
    assert Ei / 1e6 == pytest.approx(2.984140, abs=5e-7)
    assert Em / 1e6 == pytest.approx(8.952421, abs=5e-7)
    assert Ea == Ei and Em == pytest.approx(3 * Ei, rel=1e-14)
    Ei, Em, _ = layer_moduli(lumen_radius=0.012)
    assert Ei / 1e6 == pytest.approx(2.979549, abs=5e-7)
    assert Em / 1e6 == pytest.approx(8.938646, abs=5e-7)


def test_material_lame_parameters():
    m = Material.from_mu(0.5e6, 0.4, 1000.0)
    assert m.mu == pytest.approx(0.5e6) and m.E == pytest.approx(1.4e6)
    assert m.lmbda == pytest.approx(2e6)
    with pytest.raises(ValueError):
        Material(1e6, 0.5)


def test_period_stats_synthetic():
    from solid_fenicsx.benchmarks import period_stats
    t = np.linspace(0.0, 5.0, 1001)
    y = -3.0 + 2.0 * np.cos(2 * np.pi * 1.3 * t + 0.4)
    st = period_stats(t, y)
    assert st["mean"] == pytest.approx(-3.0, abs=1e-4)
    assert st["amplitude"] == pytest.approx(2.0, rel=1e-4)
    assert st["frequency"] == pytest.approx(1.3, rel=1e-5)
