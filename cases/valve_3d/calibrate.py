"""Fit of the lumped model L dQ/dt + R Q = dp (params.py, ``dp_three_lobe_fitted``) to a bench run.

    python -m cases.valve_3d.calibrate build/bench/valve3d.json

Least squares of dp_n = L (Q_n - Q_{n-1}) / dt + R Q_n (backward Euler, Q_0 = 0; Q the
full-valve outlet flow) over the steps up to the first flow reversal; prints L, R, the fit's rms
residual, and the recalibrated DP_DEC_RC = params.dp_dec_for_reversal(L, R).
"""

from __future__ import annotations

import json
import sys

import numpy as np

from . import params as P


def fit(series, dt: float):
    q = np.array([r["flow_rate_sixth"] for r in series]) * 6
    dp = np.array([r["dp"] for r in series])
    rev = np.nonzero((q[1:] < 0) & (q[:-1] >= 0))[0]
    m = (rev[0] + 2) if len(rev) else len(q)
    dq = np.diff(np.concatenate([[0.0], q]))[:m] / dt
    A = np.column_stack([dq, q[:m]])
    (L, R), *_ = np.linalg.lstsq(A, dp[:m], rcond=None)
    rms = float(np.sqrt(np.mean((A @ (L, R) - dp[:m]) ** 2)))
    return float(L), float(R), rms, int(m)


def main(argv=None):
    path = (argv or sys.argv[1:])[0]
    d = json.loads(open(path).read())
    L, R, rms, m = fit(d["series"], d["dt"])
    print(json.dumps(dict(source=path, steps_fitted=m, L=L, R=R, rms_residual_pa=rms,
                          dp_dec=P.DP_DEC, dp_dec_rc=P.dp_dec_for_reversal(L, R))))


if __name__ == "__main__":
    main()
