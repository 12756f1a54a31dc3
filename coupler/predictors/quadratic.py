"""Quadratic extrapolation: x_0^{n+1} = 3 x^n - 3 x^{n-1} + x^{n-2} (the parabola through the
last three windows at constant dt, evaluated one step ahead). Falls back to linear/constant."""

from .base import Predictor


class Quadratic(Predictor):
    history_length = 3

    def _predict(self, past):
        if len(past) == 1:
            return past[0].copy()
        if len(past) == 2:
            return 2.0 * past[0] - past[1]
        return 3.0 * past[0] - 3.0 * past[1] + past[2]


PLUGIN = Quadratic
