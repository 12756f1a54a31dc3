"""The time-series statistics of the case scripts (coupler/series.py) on analytic signals:
periodic mean, amplitude and frequency exact to the sampling error, with and without the
parabolic refinement of the extremes, and the first peak of a sampled parabola exactly."""

import numpy as np

from coupler.series import crossings, first_peak, periodic_stats


def test_sine_with_offset_and_harmonic():
    t = np.arange(0.0, 5.0, 1e-4)
    x = -2.69 + 2.53 * np.sin(2 * np.pi * 10.9 * t)
    s = periodic_stats(t, x, 3.0)
    assert abs(s["mean"] + 2.69) < 1e-4
    assert abs(s["amplitude"] - 2.53) < 1e-4
    assert abs(s["frequency"] - 10.9) / 10.9 < 1e-4


def test_too_short_gives_none():
    t = np.linspace(0, 0.05, 100)
    assert periodic_stats(t, np.sin(2 * np.pi * t), 0.0)["frequency"] is None


def test_refined_extremes_on_a_coarse_sampling():
    """11 samples per period: the sampled extremes miss the amplitude by up to 1 - cos(pi / 11)
    = 4 %, the parabola through the three samples around each by less than 0.5 %."""
    t = np.arange(0.0, 5.0, 1 / 11 / 1.3)
    y = -3.0 + 2.0 * np.cos(2 * np.pi * 1.3 * t + 0.4)
    raw = periodic_stats(t, y, average=1, skip_first=False)
    fine = periodic_stats(t, y, average=1, skip_first=False, refine=True)
    assert abs(fine["amplitude"] - 2.0) < 0.005 * 2.0 < abs(raw["amplitude"] - 2.0)
    assert fine["frequency"] == raw["frequency"] and abs(fine["frequency"] - 1.3) < 1e-3 * 1.3
    assert fine["t_window"][1] - fine["t_window"][0] == 1.0 / fine["frequency"]


def test_skip_first_needs_two_periods():
    t = np.linspace(0.0, 1.6, 1601)
    x = np.sin(2 * np.pi * t - 0.1)                   # one full period between its two upward crossings
    assert len(crossings(t, x, 0.0)) == 2
    assert periodic_stats(t, x)["frequency"] is None and periodic_stats(t, x)["periods"] == 1
    assert abs(periodic_stats(t, x, skip_first=False)["frequency"] - 1.0) < 1e-6


def test_first_peak_of_a_sampled_parabola():
    t = np.linspace(0.0, 1.0, 11)
    x = 1.0 - (t - 0.437) ** 2
    peak, t_peak = first_peak(t, x)
    assert abs(peak - 1.0) < 1e-14 and abs(t_peak - 0.437) < 1e-14
