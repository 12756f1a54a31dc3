"""The stand-in for the seed's pressure curves (cases/valve_3d/params.py, ``dp_seed``): the
properties it is built to have, checked analytically (no solve)."""

import numpy as np
from scipy.integrate import quad

from cases.valve_3d import params as P


def test_seed_pressure_curve_properties():
    f = P.dp_seed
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
