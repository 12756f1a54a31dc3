"""Linear extrapolation: x_0^{n+1} = 2 x^n - x^{n-1} (exact for data linear in time at
constant dt; the first-order extrapolation predictor used e.g. by Kuettler & Wall 2008 and in
the 1-D tube studies of Degroote et al.). Falls back to constant with one past value."""

from .base import Predictor


class Linear(Predictor):
    history_length = 2

    def _predict(self, past):
        if len(past) < 2:
            return past[0].copy()
        return 2.0 * past[0] - past[1]


PLUGIN = Linear
