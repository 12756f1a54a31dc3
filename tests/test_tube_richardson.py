"""Richardson extrapolation of the tube's dt study (cases/elastic_tube_3d/richardson.py):
exact for f(h) = f0 + C h^p, and the parabolic peak exact for a parabola."""

import math

import numpy as np
import pytest

from cases.elastic_tube_3d.richardson import parabolic_peak, richardson


@pytest.mark.parametrize("p", [1.0, 2.0, 1.37])
def test_richardson_recovers_order_and_limit_of_a_power_law(p):
    f0, C = 0.1288e-3, 3.1
    hs = [2e-4, 1e-4, 5e-5, 2.5e-5]
    r = richardson([f0 + C * h**p for h in hs])
    # three terms of an exact power law: order and limit to round-off of the differences
    assert r["order"] == pytest.approx(p, rel=1e-9)
    assert r["extrapolated"] == pytest.approx(f0, rel=1e-9)


def test_richardson_reports_a_non_monotone_sequence_as_nan():
    r = richardson([1.0, 2.0, 1.5])
    assert math.isnan(r["order"]) and math.isnan(r["extrapolated"])
    with pytest.raises(ValueError, match="three solutions"):
        richardson([1.0, 2.0])


def test_parabolic_peak_is_exact_for_a_parabola():
    t = np.arange(0, 10) * 1e-4
    f = 2.0 - (t - 4.3e-4) ** 2 * 1e6
    tp, fp = parabolic_peak(t, f)
    assert tp == pytest.approx(4.3e-4, rel=1e-12)
    assert fp == pytest.approx(2.0, rel=1e-12)


def test_dt_study_picks_the_cheapest_dt_within_3_percent():
    from cases.elastic_tube_3d.bench_dt import study

    # second order with C chosen so that dt = 2e-4 is 4.0 % off, 1e-4 1.0 %, 5e-5 0.25 %
    f0 = 0.13e-3
    rows = [{"dt": h, "wall_s": 1e-2 / h, "peak_ur_mid": f0 * (1 + 0.04 * (h / 2e-4) ** 2),
             "peak_time": 7e-3, "wave_speed": 4.9} for h in (2e-4, 1e-4, 5e-5)]
    rows[1]["peak_time"] = rows[2]["peak_time"] = 7e-3   # constant: order nan, no extrapolation
    s = study(rows)
    assert s["richardson"]["peak_ur_mid"]["order"] == pytest.approx(2.0, rel=1e-9)
    assert rows[0]["err_peak_ur_mid"] == pytest.approx(0.04, rel=1e-9)
    # a quantity without an extrapolation (constant in dt) qualifies no dt: none is chosen
    assert s["cheapest"] is None
    for r, h in zip(rows, (2e-4, 1e-4, 5e-5)):
        r["peak_time"] = 7e-3 + 0.1 * h
        r["wave_speed"] = 4.9 * (1 + 0.01 * (h / 2e-4))
    s = study(rows)
    assert s["cheapest"]["dt"] == 1e-4     # 2e-4 is 4 % off in the peak; 1e-4 the cheaper of the rest
