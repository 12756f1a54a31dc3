"""Predictor interface: ``history_length`` past values used, ``predict(past)`` -> first iterate."""

from __future__ import annotations

import numpy as np


class Predictor:
    DEFAULTS: dict = {}
    history_length = 1  # past windows it extrapolates from (the scheme keeps as many)

    def __init__(self, **params):
        self.params = {**self.DEFAULTS, **params}

    def predict(self, past: list[np.ndarray]) -> np.ndarray:
        if not past:
            raise ValueError("predictor needs at least one past value")
        return self._predict(past[: self.history_length])

    def _predict(self, past):  # override
        raise NotImplementedError
