"""Motion extrapolation: where every particle is, period after period.

With the pairing f (f[j] = i: particle i takes place j at the start of the
next period), the role of recorded particle j in extrapolated period k
(k = 1 for [t1, t1 + tau]) is played by particle P_k[j], where P_0 is the
identity and P_k = P_{k-1}[f] (:func:`extrapolate.method.extrapolation.periods`
yields them).  During that period particle P_k[j] follows
j's recorded trajectory, shifted by k tau.
"""
from __future__ import annotations

import numpy as np


def place(recorded, p):
    """Positions by particle, given the recorded positions of the roles.

    recorded : (N, 3) float, m, recorded positions of roles j (at t0 + s).
    p : (N,) int, P_k.
    Returns (N, 3), m: x[P_k[j]] = recorded[j], i.e. where each particle is
    at time t0 + k tau + s.
    """
    out = np.empty_like(np.asarray(recorded, dtype=np.float64))
    out[p] = recorded
    return out
