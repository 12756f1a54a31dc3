"""The stand-in for the seed's pressure curves (cases/valve_3d/params.py, ``dp_three_lobe``): the
properties it is built to have, checked analytically (no solve)."""

import numpy as np
from scipy.integrate import quad

from cases.valve_3d import params as P


def test_seed_pressure_curve_properties():
    f = P.dp_three_lobe
    # zero at the start, sign changes where the text puts peak flow and flow reversal
    assert f(0.0) == 0.0
    assert abs(f(P.T_PEAK)) < 1e-9 and abs(f(P.T_REV)) < 1e-9
    assert f(0.5 * P.T_PEAK) == P.DP_ACC
    # equal impulses of the accelerating and the decelerating lobes (an inertial column that
    # starts at rest is at rest again at T_REV): both 2 DP T / pi
    acc = quad(f, 0.0, P.T_PEAK)[0]
    dec = quad(f, P.T_PEAK, P.T_REV)[0]
    assert np.isclose(acc, 2 * P.DP_ACC * P.T_PEAK / np.pi, rtol=1e-10)
    assert np.isclose(dec, -acc, rtol=1e-10)
    # closing: monotone ramp to -DP_CLOSE at the end of systole
    t = np.linspace(P.T_REV, P.T_SYS, 50)
    v = np.array([f(x) for x in t])
    assert np.all(np.diff(v) <= 1e-12) and np.isclose(v[-1], -P.DP_CLOSE)


def test_resistance_recalibration():
    """dp_three_lobe_fitted: without resistance the weighted-impulse rule gives back the equal impulses;
    with the fitted L, R the lumped column L dQ/dt + R Q = dp is at rest again at T_REV (while
    dp_three_lobe stops it early), and the decelerating lobe is weaker than dp_three_lobe's."""
    assert np.isclose(P.dp_dec_for_reversal(1.0, 0.0), P.DP_DEC, rtol=1e-12)
    L, R = P.L_FIT, P.R_FIT
    assert L > 0 and R > 0
    t, q = P.lumped_flow(P.dp_three_lobe_fitted, L, R, P.T_SYS)
    rev = t[1:][(q[1:] < 0) & (q[:-1] >= 0)][0]
    assert abs(rev - P.T_REV) < 0.005, rev          # backward Euler on 4000 steps: ~1e-3 s
    t0, q0 = P.lumped_flow(P.dp_three_lobe, L, R, P.T_SYS)
    rev0 = t0[1:][(q0[1:] < 0) & (q0[:-1] >= 0)][0]
    assert rev0 < P.T_REV - 0.02, rev0
    dec = quad(P.dp_three_lobe_fitted, P.T_PEAK, P.T_REV)[0]
    assert -dec < quad(P.dp_three_lobe, 0.0, P.T_PEAK)[0]
    assert P.dp_three_lobe_fitted(0.5 * P.T_PEAK) == P.DP_ACC and P.dp_three_lobe_fitted(P.T_SYS) == -P.DP_CLOSE
