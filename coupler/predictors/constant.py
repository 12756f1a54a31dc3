"""Constant predictor: x_0^{n+1} = x^n (no extrapolation)."""

from .base import Predictor


class Constant(Predictor):
    history_length = 1

    def _predict(self, past):
        return past[0].copy()


PLUGIN = Constant
